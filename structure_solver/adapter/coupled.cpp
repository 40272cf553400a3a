// The coupled peridynamics participant (fsi-structure --endpoint, docs/fsi.md §2): one loop for
// every body, in the phases of participant.hpp's skeleton; what a kind of body adds (an intact
// body's load hold and filter, a breaking body's cracks, fragments and re-meshing) comes in
// through its hooks (body_hooks.hpp), as a LAMMPS fix.
#include "fsi/structure/coupled.hpp"

#include <participant/participant.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <iostream>
#include <optional>

#include "body_hooks.hpp"
#include "checkpoint/checkpoint.hpp"
#include "fsi/structure/interface.hpp"
#include "fsi/structure/structure_run.hpp"
#include "setup.hpp"

namespace fsi::structure::adapter {

namespace {

using setup::Clock;
using setup::since;
// CPU seconds of this process (all threads, the transport's I/O thread included)
using io::process_cpu_time_s;

// [structure.coupling]: the keys of every body, then the body's own (docs/fsi.md §2).
CouplingOptions read_options(const scene::Table& s, BodyHooks& hooks) {
  CouplingOptions o;
  if (auto c = s.sub_opt("coupling")) {
    o.frame_interval_s = c->number_or("frame_interval_s", 0.0, scene::Range::non_negative());
    o.tip_watch = c->string_or("tip_watch", "");
    o.max_displacement_m = c->number_or("max_displacement_m", 0.0, scene::Range::non_negative());
    o.check_every = c->integer_or("check_every", 1, scene::Range::at_least(1));
    o.window_mean_velocity = c->string_or("velocity", "window_mean", {"window_mean", "instantaneous"}) == "window_mean";
    hooks.read_options(*c);
    c->finish();
  }
  return o;
}

class CoupledBody {
 public:
  CoupledBody(std::string scene_path, std::string out_dir, std::string endpoint, std::string name, bool check,
              long restart_window)
      : scene_path_(std::move(scene_path)), out_(out_dir), endpoint_(std::move(endpoint)), name_(std::move(name)),
        check_(check), restart_window_(restart_window), fail_(summary_, std::move(out_dir), name_, check) {}

  // scene -> model; -1: go on, else the exit code (a --check run ends here)
  int read_scene() {
    try {
      auto scene = scene::Scene::load(scene_path_);
      hooks_ = scene_asks_for_fracture(scene) ? make_fracture_hooks() : make_intact_body();
      const auto st = setup::coupled_structure_table(scene.root());
      opt_ = read_options(st, *hooks_);  // read first: read_run_config's finish() then accepts them
      hooks_->read_scene(st);
      cfg_ = read_run_config(st, std::filesystem::path(scene_path_).parent_path());
      read_coupling_window(scene.root(), cfg_);  // dt_s omitted: derived from the window (setup::structure_dt)
      setup::require_coupled_structure(st, cfg_);
      hooks_->adjust(st, cfg_);
      model_ = std::make_unique<PdModel>(cfg_.pd);
      apply_setup(*model_, cfg_, false);  // gravity joins the coupler's load (hooks)
      const auto constrained = setup::constrained_nodes(*model_, cfg_);
      hooks_->set_up(st, *model_, constrained);
      constrained_ = constrained;
      dt_s_ = setup::structure_dt(cfg_, hooks_->stable_dt_s(*model_), [&] { return hooks_->stability_limit_dt_s(*model_); },
                                  hooks_->stable_dt_limit());
      setup::require_tip_watch(st, opt_.tip_watch, cfg_);
    } catch (...) {
      return fail_.set_up_failed(scene_path_);
    }
    if (check_) return 0;
    if (endpoint_.empty()) return fail_(2, setup::missing_endpoint_message(scene_path_));
    return -1;
  }

  // checkpoints: the policy is the coupler's [coupling] checkpoint_every; a restart loads the
  // model's state now (a checkpoint of another model is refused before the coupling starts)
  int read_restart() {
    try {
      resumed_ = setup::open_restart<LoopRecord>(scene_path_, out_.string(), name_, restart_window_, *model_, policy_,
                                                 scene_hash_, [&](checkpoint::Reader& r) { return hooks_->restore(r, *model_); });
    } catch (const checkpoint::CheckpointError& e) {
      return fail_(2, std::string("cannot restart: ") + e.what());
    } catch (const std::invalid_argument& e) {
      return fail_(2, std::string("cannot restart: ") + e.what());
    }
    return -1;
  }

  // the Hello: the wetted interface; the coupler's window must be N steps of dt_s
  void initialize() {
    setup::install_stop_signals();
    std::filesystem::create_directories(out_);
    hooks_->initialize(*model_, constrained_, resumed_.has_value());
    p_ = setup::make_participant(name_, endpoint_, dt_s_, cfg_);
    announce_interface();
    p_->initialize();
    if (resumed_) p_->resume_at(unsigned(restart_window_));
    setup::require_window(*p_, dt_s_);
    N_ = p_->substeps();
    window_s_ = p_->window_length();
    t_end_ = window_s_ * p_->windows();
    frame_dt_ = opt_.frame_interval_s > 0 ? opt_.frame_interval_s : t_end_ / 20.0;
  }

  // the state the first window starts from: the checkpoint's, or the initial one
  void start_up() {
    PdModel& m = *model_;
    hooks_->start(m, {cfg_, opt_, out_, name_, window_s_, resumed_.has_value()});
    pvd_ = io::PvdSeries(out_, name_);
    loop_.next_frame_t = frame_dt_;
    if (resumed_) {
      loop_ = *resumed_;
      pvd_.resume(loop_.frames);
      summary_.data["restarted_from_window"] = restart_window_;
      std::cerr << name_ << ": resuming at window " << restart_window_ << " (t = " << m.time_s() << " s"
                << hooks_->resume_note() << ")\n";
      // where the uninterrupted run re-announced after its checkpoint
      if (hooks_->remesh(m, *p_)) announce_interface();
    } else {
      write_frame();
    }
  }

  void run_windows() {
    PdModel& m = *model_;
    fsi::Participant& p = *p_;
    io::Progress progress(name_ + ": ", t_end_);
    const auto t_coupled = Clock::now();
    while (ongoing()) {
      if (p.requires_writing_checkpoint()) iterate_ = m.save_state();
      if (step_in_window_ == 0) read_load();
      const double dt = std::min(dt_s_, p.max_time_step());
      const auto t0 = Clock::now();
      hooks_->step(m, dt, double(step_in_window_ + 1) / double(N_));
      compute_s_ += since(t0);
      const bool window_end = ++step_in_window_ == N_;
      if (window_end) write_motion();
      const unsigned window = p.window(), iteration = p.iteration();
      advance(dt, window_end);
      if (!window_end) continue;
      step_in_window_ = 0;
      if (p.requires_reading_checkpoint()) {  // implicit: the window is repeated
        m.restore_state(iterate_);
        hooks_->on_window_repeated();
        continue;
      }
      accept_window(window, iteration);
      progress.update(m.time_s(), loop_.windows_done);
    }
    coupled_wall_s_ = since(t_coupled);
    adapter_s_ = std::max(0.0, coupled_wall_s_ - compute_s_ - output_s_ - coupling_calls_s_);
    progress.finish(m.time_s(), loop_.windows_done);
  }

  void finish() {
    if (policy_.enabled() && p_->window() < p_->windows()) save_checkpoint(p_->window());  // the coupler's checkpoint stop
    p_->finalize();
    if (hooks_->final_frame_due(pvd_, model_->time_s())) write_frame();
    write_summary();
  }

  // inside `catch (...)`: the coupler told, the exit code of docs/conventions.md
  int fail() { return setup::loop_failure(p_.get(), summary_.data, long(loop_.windows_done), fail_); }

 private:
  // the coupling calls that wait for and exchange messages: neither compute nor adapter work.
  // Mid-window the call only checks the state (the input is there): timing it would cost more
  // than the call (getrusage is a system call, ~4 µs, twice per sub-step) and would put that
  // cost into the communication share (docs/fsi.md §5)
  bool ongoing() {
    if (step_in_window_ != 0) return p_->coupling_ongoing();
    const auto t = Clock::now();
    const double c = process_cpu_time_s();
    const bool on = p_->coupling_ongoing();
    coupling_calls_s_ += since(t);
    coupling_cpu_s_ += process_cpu_time_s() - c;
    return on;
  }
  void advance(double dt, bool window_end) {  // at a window's end: sends its output, waits for the next input
    if (!window_end) return p_->advance(dt);
    const auto t = Clock::now();
    const double c = process_cpu_time_s();
    p_->advance(dt);
    coupling_calls_s_ += since(t);
    coupling_cpu_s_ += process_cpu_time_s() - c;
  }

  // the interface mesh (reference positions, node volumes) in the Hello or a MeshUpdate
  void announce_interface() {
    const auto& iface = hooks_->interface();
    const std::size_t n = iface.size();
    std::vector<fsi::Vec2> points(n);
    std::vector<double> volumes(n);
    const auto xy = interface_points(*model_, iface, hooks_->body_surface());  // [structure.coupling] interface
    for (std::size_t k = 0; k < n; ++k) {
      points[k] = {xy[2 * k], xy[2 * k + 1]};
      volumes[k] = model_->node_volume_m3(iface[k]);
    }
    p_->set_mesh(points, volumes);  // after initialize(): a MeshUpdate; the coupler re-sends this window's input on it
    ux_.resize(n), uy_.resize(n), vx_.resize(n), vy_.resize(n), ux_start_.resize(n), uy_start_.resize(n);
    wu_.resize(n), wv_.resize(n), uv_raw_.resize(2 * n), uv_f_.resize(2 * n);
  }

  // body-force densities (N/m^3), converted and mapped by the coupler; the window's start
  void read_load() {
    const auto& iface = hooks_->interface();
    const auto b = p_->read(fsi::fields::body_force_density);
    if (b.size() != iface.size())
      throw CouplingError("read " + std::to_string(b.size()) + " body forces for " + std::to_string(iface.size()) +
                          " interface nodes");
    hooks_->read_load(*model_, b);
    model_->displacement(iface, ux_start_, uy_start_);
  }

  // the interface's displacements and velocities at the window's end
  void write_motion() {
    const auto& iface = hooks_->interface();
    const std::size_t n = iface.size();
    model_->displacement(iface, ux_, uy_);
    if (opt_.window_mean_velocity) {
      // the velocity the markers move with over the window, (u_{k+1} - u_k) / dt_window: the fluid
      // cannot resolve the structure's vibrations within a window (seed §4), so they are filtered
      for (std::size_t k = 0; k < n; ++k) vx_[k] = (ux_[k] - ux_start_[k]) / window_s_, vy_[k] = (uy_[k] - uy_start_[k]) / window_s_;
    } else {
      model_->velocity(iface, vx_, vy_);
    }
    smoothed(ux_, uy_, wu_);
    smoothed(vx_, vy_, wv_);
    p_->write(fsi::fields::displacements, wu_);
    p_->write(fsi::fields::velocities, wv_);
  }
  void smoothed(const std::vector<double>& x, const std::vector<double>& y, std::vector<fsi::Vec2>& out) {
    for (std::size_t k = 0; k < x.size(); ++k) uv_raw_[2 * k] = x[k], uv_raw_[2 * k + 1] = y[k];
    hooks_->smooth(uv_raw_, uv_f_);
    for (std::size_t k = 0; k < x.size(); ++k) out[k] = {uv_f_[2 * k], uv_f_[2 * k + 1]};
  }

  void accept_window(unsigned window, unsigned iteration) {
    PdModel& m = *model_;
    const auto t1 = Clock::now();
    ++loop_.windows_done;
    loop_.iterations_total += iteration + 1;
    loop_.iterations_max = std::max<std::int64_t>(loop_.iterations_max, iteration + 1);
    hooks_->after_window(m, {window, iteration + 1, long(loop_.windows_done), ux_, uy_});
    output_s_ += since(t1);
    if (m.time_s() >= loop_.next_frame_t - 1e-9 * window_s_) {
      write_frame();
      while (loop_.next_frame_t <= m.time_s() + 1e-9 * window_s_) loop_.next_frame_t += frame_dt_;
    }
    if (policy_.due(p_->window(), p_->windows()) && p_->coupling_ongoing()) save_checkpoint(p_->window());
    if (hooks_->remesh(m, *p_)) announce_interface();
  }

  void write_frame() {
    const auto t0 = Clock::now();
    const PdModel& m = *model_;
    const int nn = m.num_nodes();
    std::vector<double> xy(2 * nn), u(2 * nn), v(2 * nn), scratch;
    for (int i = 0; i < nn; ++i) {  // deformed configuration, displacement and velocity as arrays
      u[2 * i] = m.ux(i), u[2 * i + 1] = m.uy(i);
      v[2 * i] = m.vx(i), v[2 * i + 1] = m.vy(i);
      xy[2 * i] = m.ref_x(i) + u[2 * i], xy[2 * i + 1] = m.ref_y(i) + u[2 * i + 1];
    }
    const auto d = m.damage();
    std::vector<io::VtkArray> fields{{"displacement_m", 2, u}, {"velocity_m_s", 2, v}, {"damage", 1, d}};
    hooks_->frame_fields(m, scratch, fields);
    auto path = pvd_.next_frame(".vtp");
    io::write_vtp(path, xy, fields, m.time_s());
    pvd_.add(path, m.time_s());
    output_s_ += since(t0);
  }

  void save_checkpoint(unsigned window) {
    const auto t0 = Clock::now();
    checkpoint::Writer w;
    setup::save_pd_state(w, model_->save_state());
    loop_.frames = pvd_.entries_text();
    hooks_->save(w, *model_, loop_);
    checkpoint::Header h;
    h.scene_hash = scene_hash_, h.window = window, h.time = model_->time_s(), h.name = name_;
    checkpoint::write(checkpoint::file_name(out_, name_, window), h, w);
    checkpoint::prune(out_, name_);
    output_s_ += since(t0);
  }

  void write_summary() {
    const PdModel& m = *model_;
    auto& sd = summary_.data;
    sd["solver"] = "peridynamics";
    sd["coupled"] = true;
    sd["nodes"] = m.num_nodes();
    sd["bonds"] = m.num_bonds();
    sd["spacing_m"] = m.dx_m();
    sd["dt_s"] = dt_s_;
    sd["velocity"] = opt_.window_mean_velocity ? "window_mean" : "instantaneous";
    sd["steps"] = m.steps();
    sd["time_s"] = m.time_s();
    sd["windows"] = loop_.windows_done;
    sd["timing"] = {{"compute_s", compute_s_},
                    {"output_s", output_s_},
                    {"adapter_s", adapter_s_},
                    {"coupling_cpu_s", coupling_cpu_s_},  // CPU inside the coupling calls (waits, messages)
                    {"wait_s", p_->wait_time_s()},
                    {"exchange_s", p_->exchange_time_s()},
                    {"coupled_wall_s", coupled_wall_s_},
                    {"ns_per_bond_step", m.steps() > 0 ? 1e9 * compute_s_ / (double(m.steps()) * double(m.num_bonds())) : 0.0}};
    // iterations per window as this participant saw them (the coupler's headline has the same figures)
    const auto windows = loop_.windows_done;
    sd["coupling_iterations_mean"] = windows > 0 ? double(loop_.iterations_total) / double(windows) : 0.0;
    sd["coupling_iterations_max"] = loop_.iterations_max;
    auto& h = summary_.headline();
    h = nlohmann::json::object();
    h["max_damage"] = [&] {
      const auto d = m.damage();
      return d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
    }();
    hooks_->summarize(m, cfg_, sd, h);
    summary_.write(out_.string(), name_, "ok", "", fail_.elapsed_s());
  }

  const std::string scene_path_;
  const std::filesystem::path out_;
  const std::string endpoint_, name_;
  const bool check_;
  const long restart_window_;
  io::PartSummary summary_;
  setup::Failure fail_;
  // scene
  std::unique_ptr<BodyHooks> hooks_;
  CouplingOptions opt_;
  RunConfig cfg_;
  std::unique_ptr<PdModel> model_;
  std::vector<int> constrained_;
  double dt_s_ = 0;
  // restart
  checkpoint::Policy policy_;
  std::uint64_t scene_hash_ = 0;
  std::optional<LoopRecord> resumed_;
  // the coupling
  std::unique_ptr<fsi::Participant> p_;
  unsigned N_ = 1;
  double window_s_ = 0, t_end_ = 0, frame_dt_ = 0;
  io::PvdSeries pvd_;
  LoopRecord loop_;
  PdState iterate_;  // the implicit iteration's checkpoint (the window's start)
  unsigned step_in_window_ = 0;
  std::vector<double> ux_, uy_, vx_, vy_, ux_start_, uy_start_, uv_raw_, uv_f_;
  std::vector<fsi::Vec2> wu_, wv_;
  double compute_s_ = 0, output_s_ = 0, coupled_wall_s_ = 0, adapter_s_ = 0, coupling_cpu_s_ = 0, coupling_calls_s_ = 0;
};

}  // namespace

int main_coupled(const std::string& scene_path, const std::string& out_dir, const std::string& endpoint,
                 const std::string& name, bool check, long restart_window) {
  CoupledBody body(scene_path, out_dir, endpoint, name, check, restart_window);
  if (const int code = body.read_scene(); code >= 0) return code;  // scene (--check ends here)
  if (const int code = body.read_restart(); code >= 0) return code;     // restart
  try {
    body.initialize();  // Hello with the wetted interface
    body.start_up();    // the checkpoint's state or the initial one
    body.run_windows();
    body.finish();
    return 0;
  } catch (...) {
    return body.fail();
  }
}

}  // namespace fsi::structure::adapter
