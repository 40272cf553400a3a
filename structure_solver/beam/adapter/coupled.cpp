#include "fsi/beam/coupled.hpp"

#ifdef FSI_BEAM_HAVE_PARTICIPANT
#include <io/periodic.hpp>
#include <participant/participant.hpp>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "checkpoint/checkpoint.hpp"

namespace fsi::beam_app {

#ifdef FSI_BEAM_HAVE_PARTICIPANT

namespace {
// Statistics of a sampled series over t >= t_from (the PD participant's `tip` headline keys):
// final, mean, amplitude (max − min)/2, extremes, and the dominant frequency from the upward
// crossings of the mean (null with fewer than three, or for a ripple below the threshold).
nlohmann::json series_json(const std::vector<double>& t, const std::vector<double>& x, double t_from) {
  std::size_t i0 = 0;
  while (i0 + 1 < t.size() && t[i0] < t_from) ++i0;
  double sum = 0, lo = x[i0], hi = x[i0];
  for (std::size_t i = i0; i < t.size(); ++i) sum += x[i], lo = std::min(lo, x[i]), hi = std::max(hi, x[i]);
  const double mean = sum / double(t.size() - i0);
  std::vector<double> up;
  for (std::size_t i = i0 + 1; i < t.size(); ++i) {
    const double a = x[i - 1] - mean, b = x[i] - mean;
    if (a < 0 && b >= 0) up.push_back(t[i] - (t[i] - t[i - 1]) * b / (b - a));
  }
  // no frequency for a ripple below 0.5 % of |mean| (as the PD participant's series_stats)
  const bool ripple = 0.5 * (hi - lo) < io::default_ripple_threshold * std::abs(mean);
  const nlohmann::json f = up.size() >= 3 && !ripple ? nlohmann::json(double(up.size() - 1) / (up.back() - up.front())) : nlohmann::json();
  return {{"final", x.back()}, {"mean", mean}, {"amplitude", 0.5 * (hi - lo)}, {"frequency_hz", f},
          {"ripple_threshold", io::default_ripple_threshold},
          {"frequency_threshold", "null (none) when the amplitude is below 0.5 % of |mean|"},
          {"max", *std::max_element(x.begin(), x.end())}, {"min", *std::min_element(x.begin(), x.end())}};
}

using io::since;

// ---- checkpoint/restart (docs/reliability.md "Checkpoint/restart") ----------------------------
// The beam's state vectors (d, v, a, the load vector generalised-α needs), the output's
// bookkeeping and what the coupled loop carries from one window to the next.
std::span<const double> span_of(const beam::Vec& v) { return {v.data(), std::size_t(v.size())}; }
std::vector<double> flat(const std::vector<beam::Vec2>& v) {
  std::vector<double> f(2 * v.size());
  for (std::size_t k = 0; k < v.size(); ++k) f[2 * k] = v[k].x(), f[2 * k + 1] = v[k].y();
  return f;
}
std::vector<beam::Vec2> vec2s(const std::vector<double>& f) {
  std::vector<beam::Vec2> v(f.size() / 2);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = beam::Vec2(f[2 * k], f[2 * k + 1]);
  return v;
}

struct LoopState {
  beam::State beam;
  BeamOutput::Saved output;
  std::vector<beam::Vec2> b_prev, u_start;
  std::int64_t windows_done = 0, iterations_total = 0, iterations_max = 0, newton_total = 0;
  std::vector<double> tip_t, tip_ux, tip_uy;
};

void save_loop(checkpoint::Writer& w, const LoopState& s) {
  w.number("beam.time_s", s.beam.time_s);
  w.integer("beam.steps", s.beam.steps);
  w.numbers("beam.d", span_of(s.beam.d)), w.numbers("beam.v", span_of(s.beam.v)), w.numbers("beam.a", span_of(s.beam.a));
  w.numbers("beam.f_ext", span_of(s.beam.f_ext));
  w.text("output.frames", s.output.frames);
  w.integer("output.csv_bytes", std::int64_t(s.output.csv_bytes));
  w.number("output.next_frame_t", s.output.next_frame_t), w.number("output.max_deflection", s.output.max_deflection);
  w.numbers("output.t_hist", s.output.t_hist), w.numbers("output.defl_hist", s.output.defl_hist);
  w.numbers("b_prev", flat(s.b_prev)), w.numbers("u_start", flat(s.u_start));
  w.integer("windows_done", s.windows_done), w.integer("iterations_total", s.iterations_total);
  w.integer("iterations_max", s.iterations_max), w.integer("newton_total", s.newton_total);
  w.numbers("tip_t", s.tip_t), w.numbers("tip_ux", s.tip_ux), w.numbers("tip_uy", s.tip_uy);
}

// `dofs`, `n`: this model's sizes (a checkpoint of another beam is refused naming the field).
LoopState load_loop(checkpoint::Reader& r, std::size_t dofs, std::size_t n) {
  LoopState s;
  auto vec = [&](const char* key, std::size_t count) {
    const auto v = r.numbers(key, count);
    return beam::Vec(Eigen::Map<const beam::Vec>(v.data(), Eigen::Index(v.size())));
  };
  s.beam.time_s = r.number("beam.time_s");
  s.beam.steps = long(r.integer("beam.steps"));
  s.beam.d = vec("beam.d", dofs), s.beam.v = vec("beam.v", dofs), s.beam.a = vec("beam.a", dofs);
  s.beam.f_ext = vec("beam.f_ext", dofs);
  s.output.frames = r.text("output.frames");
  s.output.csv_bytes = std::uint64_t(r.integer("output.csv_bytes"));
  s.output.next_frame_t = r.number("output.next_frame_t"), s.output.max_deflection = r.number("output.max_deflection");
  s.output.t_hist = r.numbers("output.t_hist");
  s.output.defl_hist = r.numbers("output.defl_hist", s.output.t_hist.size());
  s.b_prev = vec2s(r.numbers("b_prev", 2 * n)), s.u_start = vec2s(r.numbers("u_start", 2 * n));
  s.windows_done = r.integer("windows_done"), s.iterations_total = r.integer("iterations_total");
  s.iterations_max = r.integer("iterations_max"), s.newton_total = r.integer("newton_total");
  s.tip_t = r.numbers("tip_t");
  s.tip_ux = r.numbers("tip_ux", s.tip_t.size()), s.tip_uy = r.numbers("tip_uy", s.tip_t.size());
  r.finish();
  return s;
}
// The coupled beam in the phases of participant.hpp's skeleton; the members are what the phases
// share (the loop's state from one window to the next).
class CoupledBeam {
 public:
  // scene and restart: a checkpoint of another beam is refused (exit 2) before the coupling starts
  CoupledBeam(const BeamScene& sc, const std::filesystem::path& out_dir, const std::string& name,
              const std::string& scene_path, long restart_window)
      : sc_(sc), opt_(sc.coupling), run_(make_run(sc)), model_(*run_.model), solver_(*run_.solver),
        n_(model_.surface().size()), out_dir_(out_dir), name_(name), restart_window_(restart_window) {
    // checkpoints: the policy is the coupler's [coupling] checkpoint_every
    policy_ = checkpoint::read_policy(scene_path);
    scene_hash_ = policy_.enabled() || restart_window >= 0 ? checkpoint::scene_hash(scene_path) : 0;
    if (restart_window >= 0) {
      const auto w = std::uint64_t(restart_window);
      auto r = checkpoint::open(checkpoint::file_name(out_dir, name, w), name, scene_hash_, w);
      resumed_ = load_loop(r, std::size_t(solver_.state().d.size()), n_);
    }
    out_.emplace(sc, model_, out_dir, name, resumed_ ? &resumed_->output : nullptr);
    // The watch reported as `tip`: tip_watch, else the first watch, else the centreline tip.
    tip_ = {"tip", model_.reference_node(model_.elements())};
    for (const auto& w : sc.watches)
      if (w.name == opt_.tip_watch || (opt_.tip_watch.empty() && &w == &sc.watches.front())) tip_ = w;
    max_disp_ = opt_.max_displacement_m > 0 ? opt_.max_displacement_m : sc.geometry.length_m;
  }

  // the Hello: surface points and volumes in SI; the window must be N whole beam steps
  void initialize(fsi::Participant& p) {
    p.set_role(fsi::Role::Structure);
    p.set_units(fsi::UnitSystem::si());
    p.set_time_step(sc_.dt_s);
    p.set_depth_m(sc_.geometry.depth_m);
    std::vector<fsi::Vec2> points(n_);
    std::vector<double> volumes(n_);
    for (std::size_t k = 0; k < n_; ++k) {
      const beam::Vec2 x = model_.reference_surface_point(int(k));
      points[k] = {x.x(), x.y()};
      volumes[k] = model_.surface()[k].volume_m3;
    }
    p.set_mesh(points, volumes);
    p.initialize();
    if (resumed_) p.resume_at(unsigned(restart_window_));
    N_ = p.substeps();  // beam steps per window (the coupler counts them)
    window_s_ = p.window_length();
    if (std::abs(N_ * sc_.dt_s - window_s_) > 1e-9 * window_s_)
      throw fsi::CouplingError("the coupler's window " + std::to_string(window_s_) + " s is not " + std::to_string(N_) +
                               " steps of " + std::to_string(sc_.dt_s) + " s");
  }

  // the state the first window starts from: the checkpoint's, or the initial one
  void start(io::PartSummary& summary) {
    b_.assign(n_, beam::Vec2::Zero()), b_prev_.assign(n_, beam::Vec2::Zero()), body_.resize(n_), u_start_.resize(n_);
    if (resumed_) {
      solver_.restore_state(resumed_->beam);
      b_prev_ = resumed_->b_prev, u_start_ = resumed_->u_start;
      windows_done_ = resumed_->windows_done, iterations_total_ = resumed_->iterations_total;
      iterations_max_ = unsigned(resumed_->iterations_max), newton_total_ = resumed_->newton_total;
      tip_t_ = resumed_->tip_t, tip_ux_ = resumed_->tip_ux, tip_uy_ = resumed_->tip_uy;
      summary.data["restarted_from_window"] = restart_window_;
      std::cerr << name_ << ": resuming at window " << restart_window_ << " (t = " << solver_.state().time_s << " s)\n";
    } else {
      solver_.initialize_acceleration();
      out_->record(solver_, 0, true);
      model_.surface_displacements(solver_.state().d, u_start_);
    }
    iterate_ = solver_.save_state();
    wire_u_.resize(n_), wire_v_.resize(n_);
  }

  void run_windows(fsi::Participant& p) {
    io::Progress progress(name_ + ": ", window_s_ * p.windows());
    const auto t_coupled = Clock::now();
    while (ongoing(p)) {
      if (p.requires_writing_checkpoint()) iterate_ = solver_.save_state();
      if (step_in_window_ == 0) read_load(p);
      const double dt = std::min(sc_.dt_s, p.max_time_step());
      step(dt);
      const bool window_end = ++step_in_window_ == N_;
      if (window_end) write_motion(p);
      const unsigned iteration = p.iteration();
      advance(p, dt);
      if (!window_end) continue;
      step_in_window_ = 0;
      if (p.requires_reading_checkpoint()) {  // implicit: the window is repeated
        solver_.restore_state(iterate_);
        continue;
      }
      const auto t1 = Clock::now();
      accept_window(p, iteration);
      output_s_ += since(t1);
      progress.update(solver_.state().time_s, windows_done_);
    }
    coupled_wall_s_ = since(t_coupled);
    progress.finish(solver_.state().time_s, windows_done_);
    if (policy_.enabled() && p.window() < p.windows()) save_checkpoint(p.window());  // the coupler's checkpoint stop
  }

  void finish(fsi::Participant& p, io::PartSummary& summary);
  void fill_failed_summary(io::PartSummary& summary) {
    out_->fill_summary(summary, solver_);
    summary.data["windows_done"] = windows_done_;
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool ongoing(fsi::Participant& p) {  // the coupling calls' time is neither compute nor adapter work
    const auto t = Clock::now();
    const bool on = p.coupling_ongoing();
    coupling_calls_s_ += since(t);
    return on;
  }
  void advance(fsi::Participant& p, double dt) {
    const auto t = Clock::now();
    p.advance(dt);
    coupling_calls_s_ += since(t);
  }
  // Body-force density on the surface points (N/m³), already mapped and converted by the coupler.
  void read_load(fsi::Participant& p) {
    const auto in = p.read(fsi::fields::body_force_density);
    if (in.size() != n_)
      throw CouplingFailure("fsi-beam: read " + std::to_string(in.size()) + " body forces for " + std::to_string(n_) +
                            " surface points");
    for (std::size_t k = 0; k < n_; ++k) b_[k] = beam::Vec2(in[k].x, in[k].y);
    newton_window_ = 0;
  }
  // load_hold: the window's load, or linear from the previous window's to it over the N steps;
  // the scene's own body force (if any) adds to the interface load, as in python-plate
  void step(double dt) {
    const double ramp = opt_.linear_load ? double(step_in_window_ + 1) / double(N_) : 1.0;
    for (std::size_t k = 0; k < n_; ++k) body_[k] = b_prev_[k] + ramp * (b_[k] - b_prev_[k]) + sc_.body_force_N_m3;
    model_.set_surface_body_force(body_);
    const auto t0 = Clock::now();
    const auto rep = solver_.step(dt);
    compute_s_ += since(t0);
    newton_total_ += rep.newton_iterations;
    newton_window_ += rep.newton_iterations;
  }
  void write_motion(fsi::Participant& p) {
    model_.surface_displacements(solver_.state().d, u_);
    if (opt_.window_mean_velocity) {  // the velocity the markers move with over the window
      w_.resize(n_);
      for (std::size_t k = 0; k < n_; ++k) w_[k] = (u_[k] - u_start_[k]) / window_s_;
    } else {
      model_.surface_velocities(solver_.state().d, solver_.state().v, w_);
    }
    for (std::size_t k = 0; k < n_; ++k) wire_u_[k] = {u_[k].x(), u_[k].y()}, wire_v_[k] = {w_[k].x(), w_[k].y()};
    p.write(fsi::fields::displacements, wire_u_);
    p.write(fsi::fields::velocities, wire_v_);
  }
  void accept_window(fsi::Participant& p, unsigned iteration) {
    u_start_ = u_;
    if (opt_.linear_load) b_prev_ = b_;
    ++windows_done_;
    iterations_total_ += iteration + 1;
    iterations_max_ = std::max(iterations_max_, iteration + 1);
    double umax = 0;
    for (const auto& v : u_) umax = std::max(umax, v.norm());
    if (!(umax <= max_disp_))
      throw beam::NumericalError("the coupled solution diverged in window " + std::to_string(windows_done_) +
                                 " (t = " + std::to_string(solver_.state().time_s) + " s): interface displacement " +
                                 std::to_string(umax) + " m exceeds " + std::to_string(max_disp_) +
                                 " m ([structure.coupling] max_displacement_m); use an implicit scheme or more damping");
    const beam::Vec2 wt = watch_displacement(model_, solver_.state().d, tip_.point_m);
    tip_t_.push_back(solver_.state().time_s), tip_ux_.push_back(wt.x()), tip_uy_.push_back(wt.y());
    out_->record(solver_, newton_window_, false);
    if (policy_.due(p.window(), p.windows()) && p.coupling_ongoing()) save_checkpoint(p.window());
  }
  void save_checkpoint(unsigned window) {
    // save_state() also drops Newton's kept factorization, as a restarted solver starts without
    // one: the run that writes checkpoints and the restarted one take the same steps bit for bit
    checkpoint::Writer cw;
    save_loop(cw, {solver_.save_state(), out_->saved(), b_prev_, u_start_, windows_done_, iterations_total_, iterations_max_,
                   newton_total_, tip_t_, tip_ux_, tip_uy_});
    checkpoint::Header h;
    h.scene_hash = scene_hash_, h.window = window, h.time = solver_.state().time_s, h.name = name_;
    try {
      checkpoint::write(checkpoint::file_name(out_dir_, name_, window), h, cw);
      checkpoint::prune(out_dir_, name_);
    } catch (const checkpoint::CheckpointError& e) {  // a disk failure, not a bad checkpoint (exit 1)
      throw std::runtime_error(e.what());
    }
  }

  const BeamScene& sc_;
  const CouplingOptions& opt_;
  BeamRun run_;
  beam::BeamModel& model_;
  beam::BeamSolver& solver_;
  const std::size_t n_;
  std::filesystem::path out_dir_;
  std::string name_;
  long restart_window_;
  checkpoint::Policy policy_;
  std::uint64_t scene_hash_ = 0;
  std::optional<LoopState> resumed_;
  std::optional<BeamOutput> out_;
  Watch tip_;
  double max_disp_ = 0;
  unsigned N_ = 1;
  double window_s_ = 0;
  // b: this window's interface load (N/m³ per surface point), b_prev: the last accepted window's
  std::vector<beam::Vec2> b_, b_prev_, body_, u_, u_start_, w_;
  std::vector<fsi::Vec2> wire_u_, wire_v_;
  beam::State iterate_;  // the implicit iteration's checkpoint (the window's start)
  int newton_window_ = 0;
  unsigned step_in_window_ = 0;
  double compute_s_ = 0, output_s_ = 0, coupled_wall_s_ = 0, coupling_calls_s_ = 0;
  long windows_done_ = 0, iterations_total_ = 0, newton_total_ = 0;
  unsigned iterations_max_ = 0;
  std::vector<double> tip_t_, tip_ux_, tip_uy_;
};

void CoupledBeam::finish(fsi::Participant& p, io::PartSummary& summary) {
  p.finalize();
  out_->record(solver_, 0, true);
  out_->fill_summary(summary, solver_);
  // Resultant of the last interface load, N (what the fluid exerted on the beam).
  beam::Vec2 total = beam::Vec2::Zero();
  for (std::size_t k = 0; k < n_; ++k) total += b_[k] * model_.surface()[k].volume_m3;
  auto& h = summary.headline();
  h["interface_force_x_N"] = total.x();
  h["interface_force_y_N"] = total.y();
  if (!tip_t_.empty()) {  // the PD participant's `tip` headline, so that swapped runs compare key by key
    const double t_from = tip_t_.back() * (1.0 - opt_.stats_fraction);
    nlohmann::json j = series_json(tip_t_, tip_ux_, t_from);
    const nlohmann::json jy = series_json(tip_t_, tip_uy_, t_from);
    j["watch"] = tip_.name;
    j["point_m"] = {tip_.point_m.x(), tip_.point_m.y()};
    j["uy_final"] = jy["final"], j["uy_mean"] = jy["mean"];
    j["stats_from_s"] = t_from;
    j["units"] = "m (x displacement of the watch point), Hz";
    h["tip"] = j;
    summary.data["tip"] = j;
    // the watch point's benchmark figures (Turek & Hron 2006 §4): mean ± amplitude, frequency
    h["u_x"] = io::periodic_json(io::periodic_stats(tip_t_, tip_ux_, t_from), "m");
    h["u_y"] = io::periodic_json(io::periodic_stats(tip_t_, tip_uy_, t_from), "m");
    h["u_x"]["watch"] = h["u_y"]["watch"] = tip_.name;
  }
  auto& sd = summary.data;
  sd["coupled"] = true;
  sd["vocabulary"] = sc_.vocabulary;
  if (!sc_.ignored.empty()) sd["ignored_peridynamics_keys"] = sc_.ignored;
  sd["surface_points"] = n_;
  sd["dt_s"] = sc_.dt_s;
  sd["substeps"] = N_;
  sd["windows"] = windows_done_;
  sd["load_hold"] = opt_.linear_load ? "linear" : "constant";
  sd["velocity"] = opt_.window_mean_velocity ? "window_mean" : "instantaneous";
  sd["newton_iterations"] = newton_total_;
  sd["coupling_iterations_mean"] = windows_done_ > 0 ? double(iterations_total_) / double(windows_done_) : 0.0;
  sd["coupling_iterations_max"] = iterations_max_;
  sd["coupling_wait_s"] = p.wait_time_s();
  // adapter: what is neither the beam's steps, its output, nor the coupling calls
  const double adapter_s = std::max(0.0, coupled_wall_s_ - compute_s_ - output_s_ - coupling_calls_s_);
  sd["timing"] = {{"compute_s", compute_s_},
                  {"output_s", output_s_},
                  {"adapter_s", adapter_s},
                  {"wait_s", p.wait_time_s()},
                  {"coupled_wall_s", coupled_wall_s_}};
}
}  // namespace

int run_coupled(const BeamScene& sc, const std::filesystem::path& out_dir, const std::string& name,
                const std::string& endpoint, io::PartSummary& summary, const std::string& scene_path,
                long restart_window) {
  CoupledBeam beam(sc, out_dir, name, scene_path, restart_window);  // scene, restart
  try {
    fsi::Participant p(name, endpoint);
    beam.initialize(p);
    beam.start(summary);
    beam.run_windows(p);
    beam.finish(p, summary);
    return 0;
  } catch (const fsi::CouplingError& e) {
    beam.fill_failed_summary(summary);
    throw CouplingFailure(e.what());
  }
}

#else

int run_coupled(const BeamScene&, const std::filesystem::path&, const std::string&, const std::string&,
                io::PartSummary&, const std::string&, long) {
  throw CouplingFailure(
      "fsi-beam was built without protocol/participant (fsi::participant); rebuild the project with the backbone");
}

#endif

}  // namespace fsi::beam_app
