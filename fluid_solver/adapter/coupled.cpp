#include "fsi/fluid/coupled.hpp"

#include <checkpoint/checkpoint.hpp>
#include <io/periodic.hpp>
#include <participant/participant.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <optional>
#include <sstream>

#include "fsi/fluid/added_mass.hpp"
#include "fsi/fluid/run.hpp"
#include "fsi/fluid/surface_markers.hpp"
#include "ibm/factory.hpp"
#include "ibm/immersed_boundary.hpp"

namespace fsi::fluid::adapter {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using io::fmt;

// [fluid.coupling]: what only a coupled fluid needs (docs/fsi.md §1).
struct CouplingOptions {
  double marker_spacing = 1.0;      // in grid cells h
  double retraction = 0.0;          // r_d: markers moved r_d h into the body (Breugem 2012; solids only)
  int forcing_iterations = 2;       // N_s (Breugem 2012)
  double startup_time = 0;          // fluid-only run around the rigid body before the coupling (L0/U0)
  double startup_tolerance = 0;     // stop the start-up early once the body force changes less than this per unit time
  std::string startup_state = "fluid_startup.state";  // relative to the output directory
  bool reuse_startup = true;        // reload a matching saved start-up instead of recomputing it
  // The fluid a closed surface encloses (ibm/enclosed_fluid.hpp): "measured" adds its momentum
  // change to the structure's load (Uhlmann 2005, eq. 24), "ignored" leaves the load −Σ F_l ΔV_l.
  bool enclosed_fluid = false;
  // Where the markers sit during a window's fluid step: "window_end" at X(t_n+1) (first order in
  // the window), or "midpoint" at ½(X(t_n) + X(t_n+1)), where the window-mean velocity the
  // structure sends belongs (the midpoint rule: second order).
  bool midpoint_markers = false;
};

CouplingOptions read_options(const scene::Table& fluid) {
  CouplingOptions o;
  if (auto c = fluid.sub_opt("coupling")) {
    o.marker_spacing = c->number_or("marker_spacing", 1.0, scene::Range::between(0.25, 4.0));
    o.retraction = c->number_or("retraction", 0.0, scene::Range::between(0.0, 1.0));
    o.forcing_iterations = int(c->integer_or("forcing_iterations", 2, scene::Range::between(1, 50)));
    o.startup_time = c->number_or("startup_time", 0.0, scene::Range::non_negative());
    o.startup_tolerance = c->number_or("startup_tolerance", 0.0, scene::Range::non_negative());
    o.startup_state = c->string_or("startup_state", o.startup_state);
    o.reuse_startup = c->boolean_or("reuse_startup", true);
    o.enclosed_fluid = c->string_or("enclosed_fluid", "ignored", {"ignored", "measured"}) == "measured";
    o.midpoint_markers = c->string_or("marker_position", "window_end", {"window_end", "midpoint"}) == "midpoint";
    c->finish();
  }
  return o;
}

// The coupled run's forcing: the IBM (scene bodies + the structure's surfaces), plus the coupling
// figures in the part summary.
class CoupledForcing final : public ImmersedForcing {
 public:
  explicit CoupledForcing(std::unique_ptr<ibm::ImmersedBoundary> ib) : ib_(std::move(ib)) {}
  ibm::ImmersedBoundary& ib() { return *ib_; }
  void apply(Field& u, Field& v, double dt_k, double t_k, int k) override { ib_->apply(u, v, dt_k, t_k, k); }
  void end_step(const FlowView& f) override { ib_->end_step(f); }
  void write_output(const std::string& dir, int frame, const FlowView& f) override { ib_->write_output(dir, frame, f); }
  void set_output_units(const OutputUnits& units) override { ib_->set_output_units(units); }
  void add_summary(nlohmann::json& s) const override {
    ib_->add_summary(s);
    for (auto& [k, v] : extra.items()) s[k] = v;
    for (auto& [k, v] : extra_headline.items()) s["headline"][k] = v;
  }
  double max_body_speed() const override { return ib_->max_body_speed(); }
  nlohmann::json extra = nlohmann::json::object(), extra_headline = nlohmann::json::object();

 private:
  std::unique_ptr<ibm::ImmersedBoundary> ib_;
};

std::atomic<bool> g_signal{false};
extern "C" void on_signal(int) {
  g_signal = true;
  fsi::Participant::request_stop();
}

// The surfaces built from the structure's interface, in mesh order.
struct Surfaces {
  std::vector<MarkerChain> chains;
  std::vector<double> xy0, dv;  // all markers: reference positions and volumes
  std::size_t size() const { return dv.size(); }
  std::vector<fsi::Vec2> mesh() const {  // the markers as the coupler's mesh
    std::vector<fsi::Vec2> m(size());
    for (std::size_t l = 0; l < size(); ++l) m[l] = {xy0[2 * l], xy0[2 * l + 1]};
    return m;
  }
};

// IBM markers on the structure's interface as the coupler forwarded it (in L0): polylines
// resampled at the marker spacing (surface_markers.hpp), all inside the fluid domain.
Surfaces surfaces_from_peer(const fsi::Participant& p, double spacing, double retraction, double h, const Grid& g,
                            const std::string& name) {
  Surfaces sf;
  const auto pts = p.peer_points();
  if (pts.size() < 2)
    throw CouplingError("the structure '" + p.peer_name() + "' declared " + std::to_string(pts.size()) +
                        " interface points; the fluid needs at least 2 to place markers");
  sf.chains = resample_surface({reinterpret_cast<const double*>(pts.data()), 2 * pts.size()}, spacing * h, h);
  for (auto& c : sf.chains) retract_chain(c, retraction * h);
  for (auto& c : sf.chains) {
    sf.xy0.insert(sf.xy0.end(), c.xy.begin(), c.xy.end());
    sf.dv.insert(sf.dv.end(), c.dv.begin(), c.dv.end());
  }
  for (std::size_t l = 0; l < sf.size(); ++l)
    if (!(sf.xy0[2 * l] > 0 && sf.xy0[2 * l] < g.lx && sf.xy0[2 * l + 1] > 0 && sf.xy0[2 * l + 1] < g.ly))
      throw CouplingError("marker " + std::to_string(l) + " of the structure's surface lies at (" + fmt(sf.xy0[2 * l]) + ", " +
                          fmt(sf.xy0[2 * l + 1]) + ") L0, outside the fluid domain [0, " + fmt(g.lx) + "] x [0, " + fmt(g.ly) +
                          "]: place the body inside the channel (constrained nodes are not coupled)");
  std::fprintf(stderr, "%s: %zu IBM markers on %zu surface chain(s) from %zu interface points of '%s' (spacing %g h)\n",
               name.c_str(), sf.size(), sf.chains.size(), pts.size(), p.peer_name().c_str(), spacing);
  return sf;
}

void add_surfaces(ibm::ImmersedBoundary& ib, const Surfaces& s, const std::string& peer, int iterations,
                  std::vector<ibm::DeformableSurface*>& out) {
  out.clear();
  for (std::size_t c = 0; c < s.chains.size(); ++c) {
    const auto& ch = s.chains[c];
    out.push_back(&ib.add_surface(std::make_unique<ibm::DeformableSurface>(
        peer + (s.chains.size() > 1 ? std::to_string(c) : ""), ch.xy, ch.dv, ch.closed, iterations)));
  }
}

// Σ over the surfaces of F_l ΔV_l on the fluid (interface = false), or of F_l ΔV_l − dp_l/dt, whose
// reaction is the structure's load (interface = true; the same without the enclosed fluid).
std::array<double, 2> total_force(const std::vector<ibm::DeformableSurface*>& surfaces, bool interface = false) {
  std::array<double, 2> f{0, 0};
  for (auto* s : surfaces) {
    auto t = interface ? s->total_interface_force_nd() : s->total_force_on_fluid_nd();
    f[0] += t[0], f[1] += t[1];
  }
  return f;
}

// Columns of a CSV written by io::CsvWriter (header row of names, then numbers), by name.
std::vector<std::vector<double>> read_csv_columns(const fs::path& path, const std::vector<std::string>& names) {
  std::vector<std::vector<double>> out(names.size());
  std::ifstream f(path);
  std::string line;
  if (!std::getline(f, line)) return out;
  std::vector<int> index(names.size(), -1);
  {
    std::istringstream h(line);
    std::string col;
    for (int c = 0; std::getline(h, col, ','); ++c)
      for (std::size_t k = 0; k < names.size(); ++k)
        if (col == names[k]) index[k] = c;
  }
  std::vector<double> row;
  while (std::getline(f, line)) {
    row.clear();
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    for (std::size_t k = 0; k < names.size(); ++k)
      if (index[k] >= 0 && std::size_t(index[k]) < row.size()) out[k].push_back(row[std::size_t(index[k])]);
  }
  return out;
}

// The coupled fluid in the phases of participant.hpp's skeleton; the members are what the phases
// share. Every phase after the scene throws; fail() is the one place that turns an exception into
// the exit code, the message to the coupler and the failed part summary.
class CoupledFluid {
 public:
  CoupledFluid(std::string scene_path, std::string out_dir, std::string endpoint, std::string name, long restart_window)
      : scene_path_(std::move(scene_path)), out_dir_(std::move(out_dir)), endpoint_(std::move(endpoint)),
        name_(std::move(name)), restart_window_(restart_window), out_(out_dir_) {}

  // ---- scene: returns the exit code when the run stops here (--check, a bad scene), else -1 ----
  int read_scene(bool check) {
    check_ = check;
    try {
      scene_doc_ = scene::Scene::load(scene_path_);
      const auto root = scene_doc_->root();
      if (!root.has("coupling"))
        root.fail("fluid", "fsi-fluid --endpoint needs a scene with a [coupling] table (or run it without --endpoint)");
      const auto fluid = root.sub("fluid");
      opt_ = read_options(fluid);  // read first: read_fluid_scene's finish() then accepts [fluid.coupling]
      auto setup = read_fluid_scene(fluid);
      if (!setup.reference.given)
        fluid.fail("reference", "a coupled fluid needs [fluid.reference] length_m, velocity_m_s, density_kg_m3 (its unit system)");
      if (!(setup.time.dt > 0))
        fluid.fail("time", "a coupled fluid needs a fixed step [fluid.time] dt (the coupling window), not cfl");
      if (!setup.time.exact_end)
        fluid.sub("time").fail("exact_end",
                               "exact_end = false has no effect in a coupled run (the coupler sets the windows from "
                               "[coupling]); remove the key");
      run_ = std::make_unique<FluidRun>(std::move(setup), name_);
      ib_ = ibm::make_immersed_boundary(fluid, run_->solver().grid());
      startup_ib_ = ibm::make_immersed_boundary(fluid, run_->solver().grid());
      std::ostringstream os;
      os << *scene_doc_->raw()["fluid"].as_table();
      fluid_text_ = os.str();
    } catch (const scene::SceneError& e) {
      return bad_scene(e.what());
    } catch (const InputError& e) {
      return bad_scene(e.what());
    } catch (const std::invalid_argument& e) {
      return bad_scene(std::string(e.what()) + " (" + scene_path_ + ")");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fsi-fluid: %s\n", e.what());
      return 1;
    }
    if (check) return 0;
    if (endpoint_.empty())
      return bad_scene(scene_path_ + ": the scene has [coupling]; run it with ./fsi run (fsi-fluid needs --endpoint)");
    return -1;
  }

  // ---- restart (docs/reliability.md): the policy is [coupling] checkpoint_every; a restart reads
  // the flow and the run's bookkeeping now, the IBM's and the loop's once they exist ----
  int read_restart() {
    try {
      policy_ = checkpoint::read_policy(scene_path_);
      if (policy_.enabled() || restart_window_ >= 0) scene_hash_ = checkpoint::scene_hash(scene_path_);
      if (restart_window_ >= 0) {
        const auto w = std::uint64_t(restart_window_);
        resume_.emplace(checkpoint::open(checkpoint::file_name(out_dir_, name_, w), name_, scene_hash_, w));
        checkpoint::Reader& r = *resume_;
        const FlowSolver& S = run_->solver();
        const std::size_t nu = S.u().data.size(), nv = S.v().data.size(), np = S.p().data.size();
        resumed_flow_.u = r.numbers("flow.u", nu), resumed_flow_.v = r.numbers("flow.v", nv), resumed_flow_.p = r.numbers("flow.p", np);
        resumed_flow_.t = r.number("flow.t");
        resumed_flow_.steps = long(r.integer("flow.steps"));
        const auto c = r.numbers("run.counters", 6);
        resumed_run_ = {c[0], c[1], c[2], c[3], c[4], c[5], int(r.integer("run.frame")), std::uint64_t(r.integer("run.csv_bytes")),
                        r.text("run.frames")};
        resumed_startup_ = nlohmann::json::parse(r.text("startup"));
      }
    } catch (const checkpoint::CheckpointError& e) {
      return bad_scene(std::string("fsi-fluid: cannot restart: ") + e.what());
    }
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    fs::create_directories(out_);
    return -1;
  }

  // ---- initialize: the Hello, then the markers on the structure's interface (MeshUpdate) ----
  void initialize() {
    const FluidSetup& setup = run_->setup();
    participant_ = std::make_unique<fsi::Participant>(name_, endpoint_);
    fsi::Participant& p = *participant_;
    p.set_role(fsi::Role::Fluid);
    p.set_units(fsi::UnitSystem::nondimensional(setup.reference.length_m, setup.reference.velocity_m_s,
                                                setup.reference.density_kg_m3));
    p.set_time_step(setup.time.dt);
    p.set_depth_m(1.0);  // 2D: per metre of depth, as the structure's node volumes
    p.initialize();      // no mesh in the Hello: the markers come from the structure's surface
    if (resume_) p.resume_at(unsigned(restart_window_));
    sf_ = surfaces_from_peer(p, opt_.marker_spacing, opt_.retraction, h(), grid(), name_);
    p.set_mesh(sf_.mesh(), sf_.dv);  // MeshUpdate: the coupler maps between these markers and the nodes
  }

  void start_up();      // the flow around the rigid body (seed §5), saved and reloaded
  void begin_windows();  // the IBM and the loop from the checkpoint, or a fresh start
  void run_windows();
  void finish();
  int fail(std::exception_ptr e);

 private:
  FlowSolver& solver() { return run_->solver(); }
  const Grid& grid() { return run_->solver().grid(); }
  double h() { return std::max(grid().dx, grid().dy); }

  int bad_scene(const std::string& msg) {
    std::fprintf(stderr, "%s\n", msg.c_str());
    if (!check_) {
      io::PartSummary s;
      fs::create_directories(out_dir_);
      s.write(out_dir_, name_, "failed", msg, io::since(t_launch_));
    }
    return scene::exit_code_bad_scene;
  }
  // the coupling calls (waiting for and exchanging messages), timed apart from the adapter's work
  template <class Call>
  auto coupling_call(Call call) {
    const auto t = Clock::now();
    const double c = io::process_cpu_time_s();
    auto r = call();
    coupling_calls_s_ += io::since(t);
    coupling_cpu_s_ += io::process_cpu_time_s() - c;
    return r;
  }
  void rebuild_markers();
  void set_markers(fsi::Participant& p);
  void measure_enclosed_fluid();  // [fluid.coupling] enclosed_fluid = "measured": every closed surface
  void save_checkpoint(unsigned window);

  const std::string scene_path_, out_dir_, endpoint_, name_;
  const long restart_window_;
  const fs::path out_;
  const Clock::time_point t_launch_ = Clock::now();
  bool check_ = false;
  // scene
  std::optional<scene::Scene> scene_doc_;
  CouplingOptions opt_;
  std::unique_ptr<FluidRun> run_;
  std::unique_ptr<ibm::ImmersedBoundary> ib_, startup_ib_;
  std::string fluid_text_;
  // restart
  checkpoint::Policy policy_;
  std::uint64_t scene_hash_ = 0;
  std::optional<checkpoint::Reader> resume_;
  FlowState resumed_flow_;
  FluidRun::Progressed resumed_run_;
  nlohmann::json resumed_startup_;
  // coupling
  std::unique_ptr<fsi::Participant> participant_;
  Surfaces sf_;
  CoupledForcing* forcing_ = nullptr;
  std::vector<ibm::DeformableSurface*> surfaces_;
  std::optional<io::CsvWriter> csv_;
  FlowState iterate_;  // the implicit iteration's checkpoint (the window's start)
  std::vector<double> xy_, vel_;
  // marker_position = "midpoint": the displacement of this iterate (x, y per marker) and the
  // accepted one at the window's start (zero at t = 0: the structure starts at rest)
  std::vector<double> disp_, disp_start_;
  bool disp_start_from_current_ = false;  // after a re-mesh: no start value on the new markers
  std::vector<fsi::Vec2> force_;
  long marker_rebuilds_ = 0, markers_held_ = 0, windows_done_ = 0;
  bool begun_ = false;
  double startup_wall_s_ = 0, compute_s_ = 0, output_s_ = 0, coupled_wall_s_ = 0, coupling_cpu_s_ = 0, coupling_calls_s_ = 0;
  double max_disp_ = 0;
  // F of the last accepted windows (a ring; the window with count m sits at (m - 1) mod its size),
  // for telling an added-mass divergence from other failures (added_mass.hpp)
  static constexpr std::size_t kRing = added_mass_changes + 1;
  std::array<std::array<double, 2>, kRing> recent_force_{};
};

void CoupledFluid::start_up() {
  fsi::Participant& p = *participant_;
  FlowSolver& S = solver();
  const double dt = run_->setup().time.dt;
  const auto t0 = Clock::now();
  std::vector<ibm::DeformableSurface*> rigid;
  add_surfaces(*startup_ib_, sf_, p.peer_name(), opt_.forcing_iterations, rigid);
  std::ostringstream key;
  key.precision(17);
  key << fluid_text_ << "|markers";
  for (double v : sf_.xy0) key << ' ' << v;
  key << "|N_s " << opt_.forcing_iterations << "|startup " << opt_.startup_time << ' ' << opt_.startup_tolerance;
  const std::uint64_t fp = fingerprint(key.str());
  const fs::path state_path = fs::path(opt_.startup_state).is_absolute() ? fs::path(opt_.startup_state) : out_ / opt_.startup_state;
  FlowState st;
  std::string why;
  nlohmann::json su;
  su["time"] = opt_.startup_time;
  su["state_file"] = state_path.string();
  if (resume_) {
    su = resumed_startup_;  // the flow comes from the checkpoint (begin_windows)
  } else if (opt_.startup_time > 0 && opt_.reuse_startup && load_flow_state(state_path, fp, S.u().data.size(), st, why)) {
    S.restore_state(st);
    su["reloaded"] = true;
    su["time_reached"] = st.t;
    std::fprintf(stderr, "%s: start-up state reloaded from %s (t = %g)\n", name_.c_str(), state_path.string().c_str(), st.t);
  } else if (opt_.startup_time > 0) {
    if (opt_.reuse_startup) std::fprintf(stderr, "%s: computing the start-up (%s)\n", name_.c_str(), why.c_str());
    S.set_forcing(startup_ib_.get());
    io::Progress progress(name_ + " start-up: ", opt_.startup_time, 2.0, run_->setup().reference.time_s());
    double check_t = S.time() + 1.0, f_prev = 0, change = -1;
    bool steady = false;
    const double tol = 1e-12 * std::max(1.0, opt_.startup_time);
    while (S.time() < opt_.startup_time - tol && !steady) {
      if (g_signal) throw CouplingError("stopped by a signal during the start-up");
      const double step = std::min(dt, opt_.startup_time - S.time());
      S.step(step);
      S.check_finite();
      if (step > 1.5 * S.stable_dt())
        throw NumericalFailure("start-up: dt = " + fmt(step) + " exceeds the stability limit " + fmt(S.stable_dt()) +
                                   " at t = " + fmt(S.time()) + "; lower [fluid.time] dt",
                               S.steps(), "u", 0, 0);
      startup_ib_->end_step(S.view(step));
      if (S.time() >= check_t) {  // relative change of the body force over one time unit
        const auto F = total_force(rigid);
        const double mag = std::hypot(F[0], F[1]);
        change = mag > 0 ? std::abs(mag - f_prev) / mag : 1.0;
        steady = opt_.startup_tolerance > 0 && change < opt_.startup_tolerance;
        f_prev = mag;
        check_t += 1.0;
      }
      progress.update(S.time(), S.steps());
    }
    progress.finish(S.time(), S.steps());
    S.set_forcing(nullptr);
    st = S.save_state();
    save_flow_state(state_path, st, fp);
    su["reloaded"] = false;
    su["time_reached"] = S.time();
    su["steady"] = steady;
    su["force_change_per_unit_time"] = change;
    const auto F = total_force(rigid);
    su["force_on_fluid_nd"] = {F[0], F[1]};
  }
  startup_wall_s_ = io::since(t0);
  su["wall_s"] = startup_wall_s_;
  // The coupled run starts at t = 0 from the start-up's flow; the inflow's clock goes on from
  // where the start-up left it (a ramp does not restart)
  const double startup_reached = su.value("time_reached", 0.0);
  S.set_time(0.0);
  S.set_boundary_clock_offset(startup_reached);
  su["boundary_clock_offset"] = startup_reached;
  startup_ib_.reset();
  auto cf = std::make_unique<CoupledForcing>(std::move(ib_));
  forcing_ = cf.get();
  add_surfaces(forcing_->ib(), sf_, p.peer_name(), opt_.forcing_iterations, surfaces_);
  measure_enclosed_fluid();
  forcing_->extra["startup"] = su;
  run_->set_forcing(std::move(cf));
}

void CoupledFluid::begin_windows() {
  const std::size_t n = sf_.size();
  xy_.resize(2 * n), vel_.resize(2 * n), force_.resize(n), disp_.assign(2 * n, 0.0), disp_start_.assign(2 * n, 0.0);
  // SI, the unit in each name (docs/conventions.md "Units in output files"); run_windows converts
  const std::vector<std::string> csv_cols{"t_s", "window", "iterations", "force_on_fluid_x_N_m", "force_on_fluid_y_N_m",
                                          "max_marker_displacement_m", "slip_error_m_s", "drag_N_m", "lift_N_m",
                                          "force_on_structure_x_N_m", "force_on_structure_y_N_m"};
  std::uint64_t csv_resume_bytes = 0;
  if (resume_) {  // the rest of the checkpoint: the IBM, then the loop
    forcing_->ib().restore_state(*resume_, out_.string());
    windows_done_ = long(resume_->integer("windows_done"));
    if (opt_.midpoint_markers) {
      const auto d0 = resume_->numbers("markers.start_displacement");
      if (d0.size() != disp_start_.size())
        throw std::runtime_error("restart: the checkpoint's markers.start_displacement has " + std::to_string(d0.size()) +
                                 " numbers, the interface " + std::to_string(disp_start_.size()) +
                                 " (the checkpoint was written with another [fluid.coupling] marker_position or mesh)");
      disp_start_.assign(d0.begin(), d0.end());
    }
    csv_resume_bytes = std::uint64_t(resume_->integer("csv_bytes"));
    resume_->finish();
  }
  const fs::path csv_path = out_ / (name_ + "_interface.csv");
  if (resume_) csv_.emplace(io::CsvWriter::resume(csv_path, csv_cols, csv_resume_bytes));
  else csv_.emplace(csv_path, csv_cols);
  run_->defer_output(true);  // frames and monitors of accepted windows only (written below)
  // the progress line's end: what the coupler runs (windows x window), not [fluid.time] end_time
  run_->set_progress_end_time(participant_->window_length() * double(participant_->windows()));
  if (resume_) {
    solver().restore_state(resumed_flow_);
    run_->resume(out_, resumed_run_);
    forcing_->extra["restarted_from_window"] = restart_window_;
    std::fprintf(stderr, "%s: resuming at window %ld (t = %g)\n", name_.c_str(), restart_window_, solver().time());
  } else {
    run_->begin(out_);
  }
  begun_ = true;
}

void CoupledFluid::save_checkpoint(unsigned window) {
  FlowSolver& S = solver();
  checkpoint::Writer w;
  w.numbers("flow.u", S.u().data), w.numbers("flow.v", S.v().data), w.numbers("flow.p", S.p().data);
  w.number("flow.t", S.time());
  w.integer("flow.steps", S.steps());
  const auto rp = run_->progressed();
  const double c[] = {rp.next_output_t, rp.last_frame_t, rp.last_dt, rp.max_div, rp.max_div_rel, rp.step_wall_s};
  w.numbers("run.counters", c);
  w.integer("run.frame", rp.frame);
  w.integer("run.csv_bytes", std::int64_t(rp.csv_bytes));
  w.text("run.frames", rp.frames);
  w.text("startup", forcing_->extra["startup"].dump());
  forcing_->ib().save_state(w);
  w.integer("windows_done", windows_done_);
  if (opt_.midpoint_markers) w.numbers("markers.start_displacement", disp_start_);
  w.integer("csv_bytes", std::int64_t(csv_->bytes()));
  checkpoint::Header hd;
  hd.scene_hash = scene_hash_, hd.window = window, hd.time = S.time(), hd.name = name_;
  checkpoint::write(checkpoint::file_name(out_, name_, window), hd, w);
  checkpoint::prune(out_, name_);
}

// The structure re-meshed (crack faces opened, a piece broke off): new markers on its new
// surface; the coupler then re-sends this window's motion mapped onto them.
void CoupledFluid::rebuild_markers() {
  fsi::Participant& p = *participant_;
  sf_ = surfaces_from_peer(p, opt_.marker_spacing, opt_.retraction, h(), grid(), name_);
  forcing_->ib().remove_surfaces();
  add_surfaces(forcing_->ib(), sf_, p.peer_name(), opt_.forcing_iterations, surfaces_);
  measure_enclosed_fluid();
  const std::size_t n = sf_.size();
  xy_.resize(2 * n), vel_.resize(2 * n), force_.resize(n), disp_.assign(2 * n, 0.0), disp_start_.assign(2 * n, 0.0);
  disp_start_from_current_ = true;  // the new markers' first window: from its own end positions
  p.set_mesh(sf_.mesh(), sf_.dv);
  ++marker_rebuilds_;
}

void CoupledFluid::measure_enclosed_fluid() {
  if (!opt_.enclosed_fluid) return;
  for (auto* s : surfaces_)  // solids only, like the retraction: an open chain closes through its ends
    if (s->size() >= 3) s->measure_enclosed_fluid(opt_.retraction * h());
}

// The markers where the structure's motion puts them (ΔX_l = u_i / L0, mapped by the coupler).
void CoupledFluid::set_markers(fsi::Participant& p) {
  const Grid& g = grid();
  const std::size_t n = sf_.size();
  const auto d = p.read(fsi::fields::displacements);
  const auto v = p.read(fsi::fields::velocities);
  max_disp_ = 0;
  for (std::size_t l = 0; l < n; ++l) disp_[2 * l] = d[l].x, disp_[2 * l + 1] = d[l].y;
  if (disp_start_from_current_) disp_start_ = disp_, disp_start_from_current_ = false;
  const double w_end = opt_.midpoint_markers ? 0.5 : 1.0;  // X = X0 + w d(t_n+1) + (1 − w) d(t_n)
  for (std::size_t l = 0; l < n; ++l) {
    xy_[2 * l] = sf_.xy0[2 * l] + w_end * d[l].x + (1 - w_end) * disp_start_[2 * l];
    xy_[2 * l + 1] = sf_.xy0[2 * l + 1] + w_end * d[l].y + (1 - w_end) * disp_start_[2 * l + 1];
    vel_[2 * l] = v[l].x;
    vel_[2 * l + 1] = v[l].y;
    max_disp_ = std::max(max_disp_, std::hypot(d[l].x, d[l].y));
  }
  // A breaking body pressed against a wall (or an implicit iterate) may put a marker up to a
  // cell outside the box: hold it on the boundary, where the wall condition holds anyway.
  // Farther out the IBM refuses it (numerical failure).
  for (std::size_t l = 0; l < n; ++l) {
    double& x = xy_[2 * l];
    double& y = xy_[2 * l + 1];
    const double cx = std::clamp(x, 0.0, g.lx), cy = std::clamp(y, 0.0, g.ly);
    if ((cx != x || cy != y) && std::hypot(cx - x, cy - y) <= h()) x = cx, y = cy, ++markers_held_;
  }
  std::size_t off = 0;
  for (auto* s : surfaces_) {
    const std::size_t m = s->size();
    s->set_markers(std::span(xy_).subspan(2 * off, 2 * m), std::span(vel_).subspan(2 * off, 2 * m));
    off += m;
  }
}

void CoupledFluid::run_windows() {
  fsi::Participant& p = *participant_;
  FlowSolver& S = solver();
  const double dt = run_->setup().time.dt, T0 = run_->setup().reference.time_s();
  const auto& ref = run_->setup().reference;
  const double force_unit_N_m = ref.pressure_pa() * ref.length_m;  // ρ_f U0² L0 per metre of depth
  const auto t_coupled = Clock::now();
  while (coupling_call([&] { return p.coupling_ongoing(); })) {
    if (p.requires_writing_checkpoint()) {  // in place: no allocation per window
      iterate_.u = S.u().data, iterate_.v = S.v().data, iterate_.p = S.p().data;
      iterate_.t = S.time(), iterate_.steps = S.steps();
    }
    if (p.peer_mesh_changed()) rebuild_markers();
    set_markers(p);
    forcing_->ib().begin_step(S.u(), S.v());  // the enclosed fluid's momentum at the window's start
    const double step = std::min(dt, p.max_time_step());
    const auto t0 = Clock::now();
    run_->advance(step);  // RK3 + projection with the IBM forcing toward the marker velocities
    compute_s_ += io::since(t0);
    std::size_t off = 0;
    for (auto* s : surfaces_) {
      const auto f = s->interface_force_nd();  // F_l ΔV_l on the fluid (− dp_l/dt of the enclosed fluid), step average
      for (std::size_t l = 0; l < s->size(); ++l) force_[off + l] = {f[2 * l], f[2 * l + 1]};
      off += s->size();
    }
    p.write(fsi::fields::marker_forces, force_);
    const unsigned window = p.window(), iteration = p.iteration();
    coupling_call([&] { return p.advance(step), 0; });
    if (p.requires_reading_checkpoint()) {
      S.restore_state(iterate_);
      continue;
    }
    const auto t1 = Clock::now();
    run_->write_step_output();  // the window is accepted: its frame and monitors show the converged iterate
    ++windows_done_;
    disp_start_ = disp_;  // the next window starts where this one ended
    const auto F = total_force(surfaces_), L = total_force(surfaces_, true);
    recent_force_[std::size_t(windows_done_ - 1) % kRing] = {L[0], L[1]};
    const auto load = forcing_->ib().composite_load_nd();  // fixed bodies + the structure, on the body
    csv_->row({S.time() * T0, double(window), double(iteration + 1), force_unit_N_m * F[0], force_unit_N_m * F[1],
               ref.length_m * max_disp_, ref.velocity_m_s * forcing_->ib().slip_error(), load[0] * force_unit_N_m,
               load[1] * force_unit_N_m, -force_unit_N_m * L[0], -force_unit_N_m * L[1]});  // the load on the structure, per metre of depth
    if (policy_.due(p.window(), p.windows()) && p.coupling_ongoing()) save_checkpoint(p.window());
    output_s_ += io::since(t1);
  }
  coupled_wall_s_ = io::since(t_coupled);
  if (policy_.enabled() && p.window() < p.windows()) save_checkpoint(p.window());  // the coupler's checkpoint stop
}

// The fluid's own timing; the launcher adds the structure's and the communication (docs/fsi.md §5).
void CoupledFluid::finish() {
  fsi::Participant& p = *participant_;
  // adapter work: the rest of the loop that is neither compute, output nor a coupling call
  const double adapter_s = std::max(0.0, coupled_wall_s_ - compute_s_ - output_s_ - coupling_calls_s_);
  p.finalize();
  forcing_->extra["timing"] = {{"startup_s", startup_wall_s_},   {"coupled_wall_s", coupled_wall_s_},
                               {"fluid_s", compute_s_},          {"fluid_output_s", output_s_},
                               {"fluid_adapter_s", adapter_s},
                               {"fluid_coupling_cpu_s", coupling_cpu_s_},
                               {"fluid_wait_s", p.wait_time_s()}, {"fluid_exchange_s", p.exchange_time_s()}};
  forcing_->extra["markers"] = sf_.size();
  forcing_->extra["marker_rebuilds"] = marker_rebuilds_;
  forcing_->extra["markers_held_on_boundary"] = markers_held_;  // marker-steps held inside the box
  forcing_->extra["marker_chains"] = sf_.chains.size();
  forcing_->extra["enclosed_fluid"] = opt_.enclosed_fluid ? "measured" : "ignored";
  forcing_->extra["windows"] = windows_done_;
  forcing_->extra["scheme"] = scheme_name(p.scheme());
  {  // the composite body's drag and lift over the accepted windows, from the CSV (it holds them across a restart)
    csv_.reset();  // flushed and closed
    const auto c = read_csv_columns(out_ / (name_ + "_interface.csv"), {"t_s", "drag_N_m", "lift_N_m"});
    const double from = c[0].empty() ? 0.0 : c[0].back() * (1.0 - forcing_->ib().options().stats_window);
    forcing_->extra_headline["drag"] = io::periodic_json(io::periodic_stats(c[0], c[1], from), "N/m");
    forcing_->extra_headline["lift"] = io::periodic_json(io::periodic_stats(c[0], c[2], from), "N/m");
  }
  run_->finish("ok");
}

int CoupledFluid::fail(std::exception_ptr e) {
  // shown: after "fsi-fluid: " on stderr; told: to the coupler ("" tells nothing); recorded: the summary's error
  auto failed = [&](const std::string& shown, const std::string& told, const std::string& recorded, int code) {
    std::fprintf(stderr, "fsi-fluid: %s\n", shown.c_str());
    if (participant_ && !told.empty()) participant_->abort(told);
    if (begun_) {
      run_->finish("failed", recorded);
    } else {
      io::PartSummary s;
      s.data["windows"] = windows_done_;
      s.write(out_, name_, "failed", recorded, io::since(t_launch_));
    }
    return code;
  };
  // A blow-up during explicit coupling after the interface force swung from window to window with
  // a growing amplitude is the coupling diverging (added_mass.hpp), not the flow solver failing;
  // any other failure is not reported as added mass.
  auto added_mass = [&] {
    const auto k = participant_ ? participant_->scheme() : SchemeKind::ImplicitSerial;
    if (windows_done_ < long(kRing) || (k != SchemeKind::ExplicitSerial && k != SchemeKind::ExplicitParallel)) return false;
    std::array<double, added_mass_changes> change{};
    for (std::size_t j = 0; j < added_mass_changes; ++j) {  // oldest first
      const auto& a = recent_force_[(std::size_t(windows_done_) + j) % kRing];
      const auto& b = recent_force_[(std::size_t(windows_done_) + j + 1) % kRing];
      change[j] = std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    return added_mass_signature(change);
  };
  auto numerical = [&](const std::string& what) {
    std::string msg = what;
    if (added_mass())
      msg += " [after " + std::to_string(windows_done_) + " coupled windows of explicit coupling: the coupled solution "
             "diverged (added-mass instability: the structure is light against the fluid it moves); use [coupling] "
             "scheme = \"implicit-serial\" or \"implicit-parallel\" with an acceleration]";
    return failed("numerical failure: " + msg, "fsi-fluid: numerical failure: " + msg, msg, 3);
  };
  try {
    std::rethrow_exception(e);
  } catch (const fsi::CouplingError& x) {
    return failed(std::string("coupling failure: ") + x.what(), "", x.what(), fsi::exit_code_coupling_failure);
  } catch (const NumericalFailure& x) {
    return numerical(x.what());
  } catch (const ibm::NumericalError& x) {
    return numerical(x.what());
  } catch (const checkpoint::CheckpointError& x) {  // a restart whose checkpoint does not fit (bad input)
    return failed(std::string("cannot restart: ") + x.what(), std::string("fsi-fluid: cannot restart: ") + x.what(), x.what(),
                  checkpoint::exit_code_bad_checkpoint);
  } catch (const std::exception& x) {
    return failed(std::string("error: ") + x.what(), std::string("fsi-fluid: ") + x.what(), x.what(), 1);
  }
}

}  // namespace

int main_coupled(const std::string& scene_path, const std::string& out_dir, const std::string& endpoint,
                 const std::string& name, bool check, long restart_window) {
  CoupledFluid fluid(scene_path, out_dir, endpoint, name, restart_window);
  if (const int code = fluid.read_scene(check); code >= 0) return code;  // scene (--check ends here)
  if (const int code = fluid.read_restart(); code >= 0) return code;     // restart
  try {
    fluid.initialize();     // Hello, markers on the structure's interface
    fluid.start_up();       // fluid only, around the rigid body
    fluid.begin_windows();  // from the checkpoint or from the start-up's flow
    fluid.run_windows();
    fluid.finish();
    return 0;
  } catch (...) {
    return fluid.fail(std::current_exception());
  }
}

}  // namespace fsi::fluid::adapter
