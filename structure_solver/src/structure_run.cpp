#include "fsi/structure/structure_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "io/periodic.hpp"
#include "fsi/structure/analytic.hpp"

namespace fsi::structure {

namespace {
using io::fmt;

// Watch statistics over the periodic state (Turek & Hron 2006): mean ± amplitude = (max + min)/2 ±
// (max − min)/2, frequency from the upward crossings of the mean (linearly interpolated); none (JSON
// null) with fewer than two crossings or for a ripple below io::default_ripple_threshold of the magnitude.
struct SeriesStats {
  double mean = 0, amplitude = 0, frequency_Hz = 0;
  int crossings = 0;
};
SeriesStats series_stats(const std::vector<double>& t, const std::vector<double>& u, double t_from) {
  SeriesStats r;
  double lo = 1e300, hi = -1e300;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t_from) lo = std::min(lo, u[k]), hi = std::max(hi, u[k]);
  if (lo > hi) return r;
  r.mean = 0.5 * (hi + lo);
  r.amplitude = 0.5 * (hi - lo);
  double first = 0, last = 0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (t[k - 1] < t_from) continue;
    if (u[k - 1] < r.mean && u[k] >= r.mean) {
      const double tc = t[k - 1] + (t[k] - t[k - 1]) * (r.mean - u[k - 1]) / (u[k] - u[k - 1]);
      if (r.crossings == 0) first = tc;
      last = tc;
      ++r.crossings;
    }
  }
  const bool ripple = r.amplitude < io::default_ripple_threshold * std::max(std::abs(hi), std::abs(lo));
  if (r.crossings >= 2 && !ripple) r.frequency_Hz = (r.crossings - 1) / (last - first);
  return r;
}
nlohmann::json frequency_json(const SeriesStats& s) {
  return s.frequency_Hz > 0 ? nlohmann::json(s.frequency_Hz) : nlohmann::json();
}
}  // namespace

WatchProbe make_watch_probe(const PdModel& m, const WatchSpec& w) {
  WatchProbe p;
  p.point_m[0] = w.point_m[0], p.point_m[1] = w.point_m[1];
  p.nearest = m.nearest_node(w.point_m[0], w.point_m[1]);
  auto nearest_only = [&] {
    p.method = WatchProbe::Method::nearest_node;
    p.nodes = {p.nearest}, p.weight = {1.0}, p.fit_radius_m = 0;
    return p;
  };
  if (!w.linear_fit) return nearest_only();
  // u(X_p) = a of the least-squares fit u ≈ a + b ξ + c η over the nodes within r = 2Δx, with the
  // offsets scaled by r, (ξ, η) = (X − X_p)/r: the normal equations N (a, b, c) = Σ_k φ_k u_k,
  // φ_k = (1, ξ_k, η_k), N = Σ_k φ_k φ_kᵀ, so w_k = e₁ᵀ N⁻¹ φ_k.
  const double r = 2.0 * m.dx_m();
  p.nodes = m.nodes_in_disk(w.point_m, r);
  auto phi = [&](int n) { return std::array<double, 3>{1.0, (m.ref_x(n) - w.point_m[0]) / r, (m.ref_y(n) - w.point_m[1]) / r}; };
  double N[3][3] = {};
  for (int n : p.nodes) {
    const auto v = phi(n);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) N[i][j] += v[i] * v[j];
  }
  const double det = N[0][0] * (N[1][1] * N[2][2] - N[1][2] * N[2][1]) - N[0][1] * (N[1][0] * N[2][2] - N[1][2] * N[2][0]) +
                     N[0][2] * (N[1][0] * N[2][1] - N[1][1] * N[2][0]);
  // ill-conditioned: fewer than three nodes, or all on a line (det N = 0 up to rounding; N's
  // entries are at most the node count, so det N / count³ is scale-free)
  const double count = double(p.nodes.size());
  if (p.nodes.size() < 3 || !(std::abs(det) > 1e-10 * count * count * count)) return nearest_only();
  const double row0[3] = {(N[1][1] * N[2][2] - N[1][2] * N[2][1]) / det, -(N[0][1] * N[2][2] - N[0][2] * N[2][1]) / det,
                          (N[0][1] * N[1][2] - N[0][2] * N[1][1]) / det};  // e₁ᵀ N⁻¹ (cofactors; N is symmetric)
  for (int n : p.nodes) {
    const auto v = phi(n);
    p.weight.push_back(row0[0] * v[0] + row0[1] * v[1] + row0[2] * v[2]);
  }
  p.method = WatchProbe::Method::least_squares;
  p.fit_radius_m = r;
  return p;
}

std::array<double, 2> WatchProbe::displacement_m(const PdModel& m) const {
  std::array<double, 2> u{0, 0};
  for (std::size_t k = 0; k < nodes.size(); ++k) u[0] += weight[k] * m.ux(nodes[k]), u[1] += weight[k] * m.uy(nodes[k]);
  return u;
}

std::array<double, 2> WatchProbe::velocity_m_s(const PdModel& m) const {
  std::array<double, 2> v{0, 0};
  for (std::size_t k = 0; k < nodes.size(); ++k) v[0] += weight[k] * m.vx(nodes[k]), v[1] += weight[k] * m.vy(nodes[k]);
  return v;
}

nlohmann::json WatchProbe::describe(const PdModel& m) const {
  return {{"point_m", {point_m[0], point_m[1]}}, {"method", method_name()}, {"fit_nodes", nodes.size()},
          {"fit_radius_m", fit_radius_m}, {"node", nearest}, {"node_m", {m.ref_x(nearest), m.ref_y(nearest)}}};
}

StructureRun::StructureRun(RunConfig cfg, std::filesystem::path out_dir, std::string name)
    : cfg_(std::move(cfg)), out_(std::move(out_dir)), name_(std::move(name)) {
  model_ = std::make_unique<PdModel>(cfg_.pd);
  apply_setup(*model_, cfg_);
  auto& m = *model_;

  // Time step: the scene's, or a safety fraction of the stable bound; refuse one beyond the bound.
  // (the default step keeps the conservative bound; a given dt_s may go up to the integrator's own
  // limit 2/ω_max, pd_stability.cpp, computed only when dt_s is above the bound)
  const double stable = m.stable_dt();
  dt_ = cfg_.dt_s > 0 ? cfg_.dt_s : cfg_.dt_safety * stable;
  if (!cfg_.static_solve && dt_ > stable && !cfg_.force_dt && dt_ > m.stable_dt_spectral())
    throw TimeStepRefused("structure.time.dt_s = " + fmt(dt_) + " s exceeds the stable time step " + fmt(m.stable_dt_spectral()) +
                          " s (2/ω_max of the lattice; the Silling-Askari bound is " + fmt(m.stable_dt_silling_askari()) +
                          " s, |xi|_min/sqrt(E/rho) = " + fmt(m.stable_dt_simple()) + " s): lower dt_s or set force_dt = true");

  std::filesystem::create_directories(out_);
  if (cfg_.frames > 0) pvd_ = io::PvdSeries(out_, name_);
  std::vector<std::string> cols{"t_s"};
  for (const auto& w : cfg_.watches) {
    probes_.push_back(make_watch_probe(m, w));
    for (const char* c : {"_ux_m", "_uy_m", "_vx_m_s", "_vy_m_s"}) cols.push_back(w.name + c);
  }
  cols.push_back("kinetic_energy_J");
  cols.push_back("strain_energy_J");
  cols.push_back("broken_bonds");
  csv_ = io::CsvWriter(out_ / (name_ + "_watch.csv"), cols);
  row_.resize(cols.size());
  if (cfg_.bar.enabled) {
    bar_node_ = m.nearest_node(cfg_.bar.x_m, m.ref_y(0));
    bar_prev_u_ = m.ux(bar_node_);
    bar_series_ = std::make_unique<BarSeriesAt>(m.ref_x(bar_node_), cfg_.bar.strain, cfg_.bar.length_m,
                                                std::sqrt(cfg_.pd.youngs_modulus_Pa / cfg_.pd.density_kg_m3));
  }
  auto& s = summary_.data;
  s["solver"] = "peridynamics";
  s["model"] = name_of(cfg_.pd.model);
  if (cfg_.pd.model == MaterialModel::lps) s["poisson_ratio"] = cfg_.pd.poisson_ratio;
  if (cfg_.gravity_m_s2[0] != 0 || cfg_.gravity_m_s2[1] != 0) s["gravity_m_s2"] = {cfg_.gravity_m_s2[0], cfg_.gravity_m_s2[1]};
  s["dimension"] = name_of(cfg_.pd.dimension);
  s["integrator"] = !cfg_.static_solve ? name_of(cfg_.pd.integrator)
                    : cfg_.static_linear ? "linear_static" : "adaptive_dynamic_relaxation";
  s["nodes"] = m.num_nodes();
  s["bonds"] = m.num_bonds();
  s["spacing_m"] = m.dx_m();
  s["horizon_m"] = m.horizon_m();
  s["dt_stable_s"] = stable;
  s["dt_silling_askari_s"] = m.stable_dt_silling_askari();
  if (dt_ > m.stable_dt()) s["dt_spectral_s"] = m.stable_dt_spectral();
  s["dt_simple_s"] = m.stable_dt_simple();
  s["dt_used_s"] = cfg_.static_solve ? 0.0 : dt_;
  s["bytes_per_bond"] = double(m.bytes_held()) / std::max<long long>(1, m.num_bonds());
  if (cfg_.pd.fracture) s["critical_stretch"] = m.critical_stretch();
  summary_.headline() = nlohmann::json::object();
}

void StructureRun::write_frame() {
  if (!pvd_.enabled()) return;
  auto& m = *model_;
  const int n = m.num_nodes();
  std::vector<double> xy(2 * n), u(2 * n), v(2 * n);
  for (int i = 0; i < n; ++i) {
    u[2 * i] = m.ux(i); u[2 * i + 1] = m.uy(i);  // points in the deformed configuration (as the fluid's markers)
    xy[2 * i] = m.ref_x(i) + u[2 * i]; xy[2 * i + 1] = m.ref_y(i) + u[2 * i + 1];
    v[2 * i] = m.vx(i); v[2 * i + 1] = m.vy(i);
  }
  const auto d = m.damage();
  const auto path = pvd_.next_frame(".vtp");
  io::write_vtp(path, xy, {{"displacement_m", 2, u}, {"velocity_m_s", 2, v}, {"damage", 1, d}}, m.time_s());
  pvd_.add(path, m.time_s());
}

void StructureRun::record_watch() {
  auto& m = *model_;
  std::size_t c = 0;
  row_[c++] = m.time_s();
  if (watch_t_.size() != probes_.size()) watch_t_.resize(probes_.size()), watch_ux_ = watch_t_, watch_uy_ = watch_t_;
  for (std::size_t i = 0; i < probes_.size(); ++i) {
    const auto u = probes_[i].displacement_m(m), v = probes_[i].velocity_m_s(m);
    row_[c++] = u[0], row_[c++] = u[1], row_[c++] = v[0], row_[c++] = v[1];
    watch_t_[i].push_back(m.time_s()); watch_ux_[i].push_back(u[0]); watch_uy_[i].push_back(u[1]);
  }
  row_[c++] = m.kinetic_energy_J();
  row_[c++] = m.strain_energy_J();
  row_[c++] = double(m.num_broken_bonds());
  csv_.row(row_);
}

void StructureRun::run() {
  auto& m = *model_;
  auto& s = summary_.data;
  const double E0 = m.kinetic_energy_J() + m.strain_energy_J();
  double force_seconds = 0;
  long timed_steps = 0;
  write_frame();
  record_watch();

  if (cfg_.static_solve && cfg_.static_linear) {
    // One sparse direct solve of the linearised problem (small displacements).
    const auto t0 = std::chrono::steady_clock::now();
    m.solve_linear_static();
    force_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    timed_steps = 1;
    m.check_finite(cfg_.max_stretch);
    s["linear_solve_s"] = force_seconds;
    record_watch();
    write_frame();
  } else if (cfg_.static_solve) {
    // Adaptive dynamic relaxation to the static solution (Kilic & Madenci 2010).
    io::Progress progress(name_ + " relaxation: ", 0);
    double res = 1;
    long it = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (; it < cfg_.static_max_iterations; ++it) {
      res = m.relax_step();
      if (it % cfg_.check_every == 0) m.check_finite(cfg_.max_stretch);
      if (it > 10 && res < cfg_.static_tolerance) break;
      if (it % 1000 == 0) progress.update(0, it);
    }
    force_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    timed_steps = it + 1;
    m.check_finite(cfg_.max_stretch);
    s["relaxation_iterations"] = it + 1;
    s["relaxation_residual"] = res;
    s["converged"] = res < cfg_.static_tolerance;
    if (res >= cfg_.static_tolerance)
      throw NumericalFailure("dynamic relaxation did not converge: residual " + fmt(res) + " > tolerance " +
                             fmt(cfg_.static_tolerance) + " after " + std::to_string(it) +
                             " iterations; raise structure.static.max_iterations");
    record_watch();
    write_frame();
  } else {
    const long nsteps = cfg_.max_steps > 0 ? cfg_.max_steps : long(std::ceil(cfg_.end_time_s / dt_ - 1e-9));
    const double t_end = nsteps * dt_;
    const long frame_every = cfg_.frames > 0 ? std::max<long>(1, nsteps / cfg_.frames) : 0;
    io::Progress progress(name_ + ": ", t_end);
    const auto t0 = std::chrono::steady_clock::now();
    for (long n = 1; n <= nsteps; ++n) {
      m.step(dt_);
      if (!std::isfinite(m.ux(0)) || n % cfg_.check_every == 0) m.check_finite(cfg_.max_stretch);
      if (bar_node_ >= 0) {  // seed eq. 4.16 at the watch point, every step
        const double u = m.ux(bar_node_), t = m.time_s();
        const double ue = (*bar_series_)(t);
        bar_max_err_ = std::max(bar_max_err_, std::abs(u - ue));
        if (bar_prev_u_ > 0 && u <= 0)  // downward zero crossing, linearly interpolated
          bar_down_crossings_.push_back(bar_prev_t_ + (t - bar_prev_t_) * bar_prev_u_ / (bar_prev_u_ - u));
        bar_prev_u_ = u; bar_prev_t_ = t;
      }
      if (n % cfg_.csv_every == 0 || n == nsteps) record_watch();
      if (frame_every && (n % frame_every == 0 || n == nsteps)) write_frame();
      progress.update(m.time_s(), n);
    }
    force_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    timed_steps = nsteps;
    m.check_finite(cfg_.max_stretch);
    progress.finish(m.time_s(), nsteps);
    const double E1 = m.kinetic_energy_J() + m.strain_energy_J();
    s["energy_initial_J"] = E0;
    s["energy_final_J"] = E1;
  }

  s["steps"] = m.steps();
  s["time_s"] = m.time_s();
  s["broken_bonds"] = m.num_broken_bonds();
  // Whole-step wall time per bond (includes output and checks, so an upper bound on the kernel).
  const double evals = cfg_.static_solve || cfg_.pd.integrator == Integrator::velocity_verlet ? 1.0 : 3.0;
  s["ns_per_bond_step"] = 1e9 * force_seconds / (double(timed_steps) * std::max<long long>(1, m.num_bonds()));
  s["force_evaluations_per_step"] = evals;
  auto& w = s["watch"] = nlohmann::json::object();
  auto& h = summary_.headline();
  for (std::size_t i = 0; i < probes_.size(); ++i) {
    const auto& p = probes_[i];
    const auto& name = cfg_.watches[i].name;
    const auto u = p.displacement_m(m), v = p.velocity_m_s(m);
    w[name] = p.describe(m);  // u and v at the requested point itself (least_squares) or at the nearest node
    w[name]["x_m"] = p.point_m[0], w[name]["y_m"] = p.point_m[1];
    w[name]["ux_m"] = u[0], w[name]["uy_m"] = u[1], w[name]["vx_m_s"] = v[0], w[name]["vy_m_s"] = v[1];
    const bool at_point = p.method == WatchProbe::Method::least_squares;  // headline figures only for the point itself
    if (cfg_.static_solve) {
      if (!at_point) continue;
      h[name + "_ux_m"] = w[name]["ux_m"];
      h[name + "_uy_m"] = w[name]["uy_m"];
    } else {
      const double t_from = cfg_.statistics_from_s >= 0 ? cfg_.statistics_from_s : 0.5 * m.time_s();
      w[name]["statistics_from_s"] = t_from;
      for (const auto& [comp, series] : {std::pair{"ux", &watch_ux_[i]}, std::pair{"uy", &watch_uy_[i]}}) {
        const auto st = series_stats(watch_t_[i], *series, t_from);
        const std::string key = std::string(comp);
        w[name][key + "_mean_m"] = st.mean;
        w[name][key + "_amplitude_m"] = st.amplitude;
        w[name][key + "_frequency_Hz"] = frequency_json(st);
        w[name][key + "_ripple_threshold"] = io::default_ripple_threshold;
        w[name][key + "_periods"] = std::max(0, st.crossings - 1);
        if (at_point) {
          h[name + "_" + key + "_mean_m"] = st.mean;
          h[name + "_" + key + "_amplitude_m"] = st.amplitude;
          h[name + "_" + key + "_frequency_Hz"] = frequency_json(st);
        }
      }
    }
  }
  const auto dmg = m.damage();
  h["max_damage"] = dmg.empty() ? 0.0 : *std::max_element(dmg.begin(), dmg.end());
  if (cfg_.bar.enabled) {
    const double c_wave = std::sqrt(cfg_.pd.youngs_modulus_Pa / cfg_.pd.density_kg_m3);
    h["midpoint_error"] = bar_max_err_ / (std::abs(cfg_.bar.strain) * cfg_.bar.length_m);
    if (bar_down_crossings_.size() >= 2) {
      const double T = (bar_down_crossings_.back() - bar_down_crossings_.front()) / double(bar_down_crossings_.size() - 1);
      const double Te = bar_period_s(cfg_.bar.length_m, c_wave);
      s["period_s"] = T;
      s["period_exact_s"] = Te;
      h["period_error"] = std::abs(T - Te) / Te;
    }
  }
  if (cfg_.cantilever.enabled) {
    const auto& k = cfg_.cantilever;
    const int tip = m.nearest_node(k.tip_point_m[0], k.tip_point_m[1]);
    // An end load sits on the last node column, whose nodes are cell centres Δx/2 inside the
    // body's end: beam theory is evaluated at that arm (clamp face = tip point − length), else the
    // check itself carries a first-order error of −(3/2)Δx/L.
    const double clamp_face_x = k.tip_point_m[0] - k.length_m;
    const double arm_m = k.uniform ? k.length_m : m.ref_x(tip) - clamp_face_x;
    BeamSection sec{arm_m, k.height_m, cfg_.pd.thickness_m, cfg_.pd.youngs_modulus_Pa, m.poisson_ratio(),
                    cfg_.pd.dimension == Dimension::plane_strain};
    const double ref = k.uniform ? timoshenko_tip_deflection_uniform(sec, k.load_N) : timoshenko_tip_deflection_end_load(sec, k.load_N);
    s["load_arm_m"] = arm_m;
    s["tip_deflection_m"] = m.uy(tip);
    s["tip_deflection_timoshenko_m"] = ref;
    h["tip_deflection_error"] = std::abs(m.uy(tip) - ref) / std::abs(ref);
    if (k.continuum_reference) {
      // The plane problem the PD plate converges to as δ → 0: same clamp face, the load spread
      // over the last node column's strip, read at the tip node. Q9 elements ≤ h/20, dividing the strip.
      CantileverFe fe{k.length_m, k.height_m, cfg_.pd.thickness_m, cfg_.pd.youngs_modulus_Pa, m.poisson_ratio(),
                      cfg_.pd.dimension == Dimension::plane_strain};
      fe.load_N = k.load_N;
      fe.strip_width_m = 2 * (k.length_m - arm_m);
      fe.read_x_m = arm_m;
      const double ex = fe.strip_width_m / std::ceil(fe.strip_width_m / (k.height_m / 20) - 1e-9);
      fe.elements_x = int(std::lround(k.length_m / ex));
      fe.elements_y = 20;
      const double w_fe = elastic_cantilever_tip_deflection(fe);
      s["tip_deflection_continuum_m"] = w_fe;
      h["tip_deflection_error_continuum"] = std::abs(m.uy(tip) - w_fe) / std::abs(w_fe);
    }
  }
}

}  // namespace fsi::structure
