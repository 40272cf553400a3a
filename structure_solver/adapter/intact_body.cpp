// The hooks of an intact body in the coupled peridynamics loop (body_hooks.hpp, docs/fsi.md §2-3):
// the window's load held or interpolated over its sub-steps (InterfaceLoad), the surface filter at
// the fluid's resolution, the fictitious mass and damping, the watch CSV and the tip statistics.
#include <io/periodic.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "body_hooks.hpp"
#include "fsi/structure/interface.hpp"
#include "setup.hpp"

namespace fsi::structure::adapter {

namespace {

using setup::fmt;

class IntactBody final : public BodyHooks {
 public:
  void read_options(const scene::Table& c) override {
    hold_ = load_hold_from_name(c.string_or("load_hold", "constant", {"constant", "linear"}));
    stats_from_fraction_ = c.number_or("stats_fraction", 0.5, scene::Range{0.0, 1.0, true, false});
    rho_a_ = c.number_or("fictitious_mass_kg_m3", 0.0, scene::Range::non_negative());
    c_a_ = c.number_or("fictitious_damping_kg_m3_s", 0.0, scene::Range::non_negative());
    filter_length_m_ = c.number_or("filter_length_m", 0.0, scene::Range::non_negative());
    // "nodes": the interface mesh is the surface nodes (dx/2 inside the body's faces); "body_surface":
    // each node pushed out by dx/2 along its face normal(s), onto the body's outline (a corner node
    // onto the corner), so the fluid sees the body's true size at every lattice spacing.
    body_surface_ = c.string_or("interface", "nodes", {"nodes", "body_surface"}) == "body_surface";
  }

  // Fictitious mass (Baek & Karniadakis 2012, eq. 9 in explicit form): the inertia carries
  // rho_s + rho_a, and rho_a times the previous window's acceleration is added back as a load,
  //   (rho_s + rho_a) u_tt = f_int + b - c_d u_t + rho_a (v_k - v_{k-1}) / dt_window,
  // which leaves every equilibrium and slow motion unchanged and damps the window-to-window
  // added-mass oscillation of explicit coupling.
  // Fictitious damping likewise: the damping carries c_d + c_a and c_a v_k (the velocity at the
  // window's start) is added back, so the term is -c_d u_t - c_a (u_t - v_k): changes of the
  // velocity within a window are damped, a steady motion is not.
  void adjust(const scene::Table&, RunConfig& cfg) override {
    gravity_N_m3_[0] = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[0];
    gravity_N_m3_[1] = cfg.pd.density_kg_m3 * cfg.gravity_m_s2[1];
    cfg.pd.density_kg_m3 += rho_a_;
    cfg.pd.damping_kg_m3_s += c_a_;
  }

  void set_up(const scene::Table& st, PdModel& m, std::span<const int> constrained) override {
    iface_ = ordered_interface(m, constrained);
    if (iface_.empty()) st.fail("geometry", "the body has no unconstrained surface node to couple");
  }

  // after the model's records: the load, the fictitious loads, the tip series, the CSV's length
  LoopRecord restore(checkpoint::Reader& r, PdModel& m) override {
    const std::size_t n_iface = iface_.size(), n_nodes = std::size_t(m.num_nodes());
    Resumed s;
    LoopRecord loop;
    s.load.prev = r.numbers("load.prev", 2 * n_iface), s.load.next = r.numbers("load.next", 2 * n_iface);
    s.load.bg_x = r.numbers("load.bg_x"), s.load.bg_y = r.numbers("load.bg_y");
    s.load.have_prev = r.integer("load.have_prev") != 0;
    s.v_prev_x = r.numbers("v_prev_x", n_nodes), s.v_prev_y = r.numbers("v_prev_y", n_nodes);
    s.bg_x = r.numbers("bg_x", n_nodes), s.bg_y = r.numbers("bg_y", n_nodes);
    loop.next_frame_t = r.number("next_frame_t");
    loop.windows_done = r.integer("windows_done"), loop.iterations_total = r.integer("iterations_total");
    loop.iterations_max = r.integer("iterations_max");
    tip_t_ = r.numbers("tip_t");
    tip_ux_ = r.numbers("tip_ux", tip_t_.size()), tip_uy_ = r.numbers("tip_uy", tip_t_.size());
    s.csv_bytes = r.integer("csv_bytes");
    loop.frames = r.text("frames");
    r.finish();
    resumed_ = std::move(s);
    return loop;
  }

  void save(checkpoint::Writer& w, const PdModel&, const LoopRecord& loop) const override {
    const auto l = load_->saved();
    w.numbers("load.prev", l.prev), w.numbers("load.next", l.next);
    w.numbers("load.bg_x", l.bg_x), w.numbers("load.bg_y", l.bg_y);
    w.integer("load.have_prev", l.have_prev);
    w.numbers("v_prev_x", v_prev_x_), w.numbers("v_prev_y", v_prev_y_), w.numbers("bg_x", bg_x_), w.numbers("bg_y", bg_y_);
    w.number("next_frame_t", loop.next_frame_t);
    w.integer("windows_done", loop.windows_done), w.integer("iterations_total", loop.iterations_total);
    w.integer("iterations_max", loop.iterations_max);
    w.numbers("tip_t", tip_t_), w.numbers("tip_ux", tip_ux_), w.numbers("tip_uy", tip_uy_);
    w.integer("csv_bytes", std::int64_t(csv_->bytes()));
    w.text("frames", loop.frames);
  }

  const std::vector<int>& interface() const override { return iface_; }
  bool body_surface() const override { return body_surface_; }

  void start(const PdModel& m, const LoopContext& lc) override {
    window_s_ = lc.window_s;
    check_every_ = lc.opt.check_every;
    max_stretch_ = lc.cfg.max_stretch;
    // the divergence guard; by default the body's largest extent
    max_disp_m_ = lc.opt.max_displacement_m > 0 ? lc.opt.max_displacement_m : setup::body_extent(m);
    std::vector<std::string> cols{"t_s", "window", "iterations"};
    const auto watch = setup::watch_points(m, lc.cfg, lc.opt.tip_watch, cols);  // the tip (point A) first
    watches_ = watch.specs, probes_ = watch.probes;
    for (const char* c : {"load_x_N", "load_y_N", "kinetic_energy_J", "max_displacement_m", "max_displacement_at_x_m",
                          "max_displacement_at_y_m"})
      cols.push_back(c);
    const auto path = lc.out / (lc.name + "_watch.csv");
    csv_.emplace(lc.resumed ? io::CsvWriter::resume(path, cols, std::uint64_t(resumed_->csv_bytes)) : io::CsvWriter(path, cols));
    row_.resize(cols.size());
    const std::size_t n = iface_.size();
    const int nn = m.num_nodes();
    load_.emplace(iface_, hold_);
    load_->set_uniform_load(gravity_N_m3_[0], gravity_N_m3_[1]);  // gravity: applied = fluid load + ρ_s g
    filter_.emplace(m, iface_, filter_length_m_);
    b_raw_.resize(2 * n), b_f_.resize(2 * n);
    all_nodes_.resize(nn);
    for (int k = 0; k < nn; ++k) all_nodes_[k] = k;
    v_prev_x_.assign(nn, 0.0), v_prev_y_.assign(nn, 0.0), v_now_x_.resize(nn), v_now_y_.resize(nn);
    bg_x_.assign(nn, 0.0), bg_y_.assign(nn, 0.0);
    if (fictitious()) load_->set_background(bg_x_, bg_y_);
    if (lc.resumed) {
      load_->restore(resumed_->load);
      v_prev_x_ = resumed_->v_prev_x, v_prev_y_ = resumed_->v_prev_y, bg_x_ = resumed_->bg_x, bg_y_ = resumed_->bg_y;
      if (fictitious()) load_->set_background(bg_x_, bg_y_);
    }
  }

  void read_load(const PdModel& m, std::span<const fsi::Vec2> b) override {
    std::copy_n(reinterpret_cast<const double*>(b.data()), 2 * b.size(), b_raw_.begin());
    filter_->spread_loads(m, iface_, b_raw_, b_f_);
    load_->set_window_load(b_f_);
  }

  void step(PdModel& m, double dt_s, double theta) override {
    load_->apply(m, theta);
    m.step(dt_s);  // seed eq. 2.10 with the damping of eq. 5.1
  }

  void smooth(std::span<const double> in_xy, std::span<double> out_xy) const override { filter_->smooth(in_xy, out_xy); }

  void after_window(PdModel& m, const AcceptedWindow& w) override {
    const auto F = load_->total_force_N(m);
    load_->accept_window();
    if (fictitious()) {  // the next window's fictitious loads: rho_a (v_k - v_{k-1}) / dt_window + c_a v_k
      m.velocity(all_nodes_, v_now_x_, v_now_y_);
      for (int k = 0; k < m.num_nodes(); ++k) {
        bg_x_[k] = rho_a_ * (v_now_x_[k] - v_prev_x_[k]) / window_s_ + c_a_ * v_now_x_[k];
        bg_y_[k] = rho_a_ * (v_now_y_[k] - v_prev_y_[k]) / window_s_ + c_a_ * v_now_y_[k];
      }
      std::swap(v_prev_x_, v_now_x_), std::swap(v_prev_y_, v_now_y_);
      load_->set_background(bg_x_, bg_y_);
    }
    double umax = 0;
    std::size_t kmax = 0;
    for (std::size_t k = 0; k < iface_.size(); ++k)
      if (const double u = std::hypot(w.ux_m[k], w.uy_m[k]); u > umax) umax = u, kmax = k;
    if (w.windows_done % check_every_ == 0 || !std::isfinite(umax)) m.check_finite(max_stretch_);
    if (umax > max_disp_m_)
      throw NumericalFailure("the coupled solution diverged in window " + std::to_string(w.window) + " (t = " +
                             fmt(m.time_s()) + " s): interface displacement " + fmt(umax) + " m exceeds " +
                             fmt(max_disp_m_) + " m ([structure.coupling] max_displacement_m). Explicit coupling is "
                             "unstable when the structure is light against the fluid it moves (added-mass effect): "
                             "use an implicit scheme, more damping, or a denser structure");
    std::size_t c = 0;
    row_[c++] = m.time_s();
    row_[c++] = w.window;
    row_[c++] = w.iterations;
    for (const auto& p : probes_) {
      const auto u = p.displacement_m(m);
      row_[c++] = u[0], row_[c++] = u[1];
    }
    row_[c++] = F[0];
    row_[c++] = F[1];
    row_[c++] = m.kinetic_energy_J();
    row_[c++] = umax;
    row_[c++] = m.ref_x(iface_[kmax]);
    row_[c++] = m.ref_y(iface_[kmax]);
    csv_->row(row_);
    if (!probes_.empty()) {  // the tip: u at the requested point (WatchProbe)
      const auto u = probes_[0].displacement_m(m);
      tip_t_.push_back(m.time_s());
      tip_ux_.push_back(u[0]);
      tip_uy_.push_back(u[1]);
    }
  }

  // the last frame, unless the last accepted window's has it
  bool final_frame_due(const io::PvdSeries& pvd, double t_s) const override {
    return pvd.frames() == 0 || tip_t_.empty() || tip_t_.back() != t_s;
  }

  void summarize(const PdModel& m, const RunConfig& cfg, nlohmann::json& sd, nlohmann::json& h) const override {
    sd["interface_nodes"] = iface_.size();
    sd["dt_stable_s"] = m.stable_dt();
    sd["dt_spectral_s"] = m.stable_dt_spectral();  // the integrator's limit (pd_stability.cpp)
    sd["damping_kg_m3_s"] = cfg.pd.damping_kg_m3_s - c_a_;
    sd["fictitious_damping_kg_m3_s"] = c_a_;
    sd["fictitious_mass_kg_m3"] = rho_a_;
    sd["density_kg_m3"] = cfg.pd.density_kg_m3 - rho_a_;
    sd["load_hold"] = hold_ == LoadHold::linear ? "linear" : "constant";
    if (tip_t_.empty()) return;
    const double t_from = tip_t_.back() * (1.0 - stats_from_fraction_);
    const SeriesStats sx = series_stats(tip_t_, tip_ux_, t_from), sy = series_stats(tip_t_, tip_uy_, t_from);
    nlohmann::json tip = {{"watch", watches_[0].name},
                          {"point_m", {probes_[0].point_m[0], probes_[0].point_m[1]}},  // the requested point
                          {"method", probes_[0].method_name()},  // least_squares, or nearest_node where the fit is ill-conditioned
                          {"fit_nodes", probes_[0].nodes.size()},
                          {"fit_radius_m", probes_[0].fit_radius_m},
                          {"node_m", {m.ref_x(probes_[0].nearest), m.ref_y(probes_[0].nearest)}},
                          {"final", sx.final},
                          {"mean", sx.mean},
                          {"amplitude", sx.amplitude},
                          {"frequency_hz", sx.frequency_hz > 0 ? nlohmann::json(sx.frequency_hz) : nlohmann::json()},  // null: no oscillation, or a ripple below the threshold
                          {"ripple_threshold", ripple_threshold}, {"frequency_threshold", "null (none) when the amplitude is below 0.5 % of |mean|"},
                          {"max", *std::max_element(tip_ux_.begin(), tip_ux_.end())},
                          {"min", *std::min_element(tip_ux_.begin(), tip_ux_.end())},
                          {"uy_final", sy.final},
                          {"uy_mean", sy.mean},
                          {"stats_from_s", t_from},
                          {"units", "m (x displacement of the watch point), Hz"}};
    h["tip"] = tip;
    sd["tip"] = tip;
    // the watch point's benchmark figures (Turek & Hron 2006 §4): mean ± amplitude, frequency
    h["u_x"] = io::periodic_json(io::periodic_stats(tip_t_, tip_ux_, t_from), "m");
    h["u_y"] = io::periodic_json(io::periodic_stats(tip_t_, tip_uy_, t_from), "m");
    h["u_x"]["watch"] = h["u_y"]["watch"] = watches_[0].name;
  }

 private:
  bool fictitious() const { return rho_a_ > 0 || c_a_ > 0; }
  struct Resumed {
    InterfaceLoad::Saved load;
    std::vector<double> v_prev_x, v_prev_y, bg_x, bg_y;
    std::int64_t csv_bytes = 0;
  };

  LoadHold hold_ = LoadHold::constant;
  double stats_from_fraction_ = 0.5;  // tip statistics over the last fraction of the run
  double rho_a_ = 0, c_a_ = 0;        // fictitious mass (kg/m^3) and damping (kg/(m^3 s)), Baek & Karniadakis 2012
  double filter_length_m_ = 0;        // SurfaceFilter length (the fluid's h); 0: none
  bool body_surface_ = false;
  double gravity_N_m3_[2] = {0, 0};   // b = ρ_s g with the body's own density (not the fictitious mass)
  std::vector<int> iface_;
  std::optional<Resumed> resumed_;
  std::optional<InterfaceLoad> load_;
  std::optional<SurfaceFilter> filter_;
  std::optional<io::CsvWriter> csv_;
  std::vector<double> row_, b_raw_, b_f_;
  std::vector<WatchSpec> watches_;
  std::vector<WatchProbe> probes_;  // the tip first
  std::vector<int> all_nodes_;
  std::vector<double> v_prev_x_, v_prev_y_, v_now_x_, v_now_y_, bg_x_, bg_y_;
  std::vector<double> tip_t_, tip_ux_, tip_uy_;
  double window_s_ = 0, max_disp_m_ = 0, max_stretch_ = 0;
  long check_every_ = 1;
};

}  // namespace

std::unique_ptr<BodyHooks> make_intact_body() { return std::make_unique<IntactBody>(); }

}  // namespace fsi::structure::adapter
