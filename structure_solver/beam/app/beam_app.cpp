#include "beam_app.hpp"

#include <cmath>

namespace fsi::beam_app {

using scene::Range;
using beam::Vec2;

beam::Integrator BeamScene::integrator() const {
  return scheme == "generalized-alpha" ? beam::Integrator::generalized_alpha(rho_inf)
                                       : beam::Integrator::newmark_average_acceleration();
}

namespace {
Vec2 vec2(const scene::Table& t, std::string_view key, Vec2 fallback) {
  auto v = t.numbers_opt(key, 2);
  return v ? Vec2((*v)[0], (*v)[1]) : fallback;
}
}  // namespace

BeamScene read_beam_scene(const scene::Table& st, bool coupled) {
  BeamScene sc;
  const std::string solver = st.string("solver", {"beam", "peridynamics", "python-plate"});
  if (solver != "beam")
    st.fail("solver", "fsi-beam runs only solver = \"beam\"; \"" + solver + "\" is another executable");
  sc.analysis = st.string_or("analysis", "dynamic", {"dynamic", "static"});
  if (coupled && sc.analysis != "dynamic") st.fail("analysis", "a coupled beam must be \"dynamic\"");
  sc.elements = int(st.integer_or("elements", 20, Range::between(1, 100000)));

  const auto g = st.sub("geometry");
  sc.geometry.root_m = vec2(g, "root_m", {0.0, 0.0});
  sc.geometry.direction = vec2(g, "direction", {0.0, 1.0});
  if (sc.geometry.direction.norm() == 0) g.fail("direction", "must be a non-zero vector, e.g. [0, 1]");
  sc.geometry.length_m = g.number("length_m", Range::positive());
  sc.geometry.thickness_m = g.number("thickness_m", Range::positive());
  sc.geometry.depth_m = g.number_or("depth_m", 1.0, Range::positive());
  if (sc.geometry.thickness_m >= sc.geometry.length_m)
    g.fail("thickness_m", "must be smaller than length_m for a beam model");
  g.finish();

  const auto m = st.sub("material");
  sc.material.youngs_modulus_Pa = m.number("youngs_modulus_Pa", Range::positive());
  sc.material.poisson_ratio = m.number_or("poisson_ratio", 0.25, {-1.0, 0.5, true, true});
  sc.material.density_kg_m3 = m.number("density_kg_m3", Range::positive());
  sc.material.plane_strain = m.boolean_or("plane_strain", true);
  sc.material.timoshenko = m.boolean_or("timoshenko", false);
  m.finish();

  if (auto t = st.sub_opt("time")) {
    sc.scheme = t->string_or("scheme", "newmark", {"newmark", "generalized-alpha"});
    sc.rho_inf = t->number_or("rho_inf", sc.scheme == "newmark" ? 1.0 : 0.8, Range::between(0.0, 1.0));
    if (sc.analysis == "dynamic") {
      sc.dt_s = t->number("dt_s", Range::positive());
      if (coupled) {
        t->finish({"end_time_s"});  // the coupler decides the windows
      } else {
        sc.end_time_s = t->number("end_time_s", Range::positive());
      }
    }
    t->finish();
  } else if (sc.analysis == "dynamic") {
    st.fail("time", "missing table [structure.time] with dt_s and end_time_s (required for analysis = \"dynamic\")");
  }
  if (auto s = st.sub_opt("static")) {
    sc.load_steps = int(s->integer_or("load_steps", 10, Range::between(1, 1000000)));
    s->finish();
  }
  if (auto d = st.sub_opt("damping")) {
    sc.damping.c_d_N_s_m4 = d->number_or("c_d_N_s_m4", 0.0, Range::non_negative());
    sc.damping.rayleigh_alpha_1_s = d->number_or("rayleigh_alpha_1_s", 0.0, Range::non_negative());
    sc.damping.rayleigh_beta_s = d->number_or("rayleigh_beta_s", 0.0, Range::non_negative());
    d->finish();
  }
  if (auto l = st.sub_opt("loads")) {
    sc.tip_force_N = vec2(*l, "tip_force_N", Vec2::Zero());
    sc.uniform_load_N_m = vec2(*l, "uniform_load_N_m", Vec2::Zero());
    sc.body_force_N_m3 = vec2(*l, "body_force_N_m3", Vec2::Zero());
    sc.release_time_s = l->number_or("release_time_s", sc.release_time_s, Range::non_negative());
    sc.initial_static = l->boolean_or("initial_static", false);
    l->finish();
  }
  if (auto o = st.sub_opt("output")) {
    sc.frame_interval_s = o->number_or("frame_interval_s", 0.0, Range::non_negative());
    sc.csv_every = int(o->integer_or("csv_every", 1, Range::between(1, 1e9)));
    sc.vtp = o->boolean_or("vtp", true);
    o->finish();
  }
  st.finish();
  return sc;
}

void apply_scene_loads(const BeamScene& sc, beam::BeamModel& model, double t_s) {
  set_scene_loads(sc, model, t_s < sc.release_time_s);
}

void set_scene_loads(const BeamScene& sc, beam::BeamModel& model, bool on) {
  model.set_tip_force(on ? sc.tip_force_N : Vec2::Zero());
  model.set_uniform_load(on ? sc.uniform_load_N_m : Vec2::Zero());
  if (sc.body_force_N_m3.squaredNorm() > 0) {
    std::vector<Vec2> b(model.surface().size(), on ? sc.body_force_N_m3 : Vec2::Zero());
    model.set_surface_body_force(b);
  }
}

BeamRun make_run(const BeamScene& sc) {
  BeamRun r;
  r.model = std::make_unique<beam::BeamModel>(sc.geometry, sc.material, sc.elements, sc.damping);
  r.solver = std::make_unique<beam::BeamSolver>(*r.model, sc.integrator());
  apply_scene_loads(sc, *r.model, 0.0);
  return r;
}

// ---------------------------------------------------------------------------------------------

BeamOutput::BeamOutput(const BeamScene& sc, const beam::BeamModel& model, const std::filesystem::path& out_dir,
                       const std::string& name)
    : sc_(sc), model_(model) {
  if (sc.vtp) pvd_ = io::PvdSeries(out_dir, name);
  csv_ = io::CsvWriter(out_dir / (name + "_tip.csv"),
                       {"t_s", "tip_ux_m", "tip_uy_m", "tip_rotation_rad", "tip_deflection_m", "kinetic_energy_J",
                        "strain_energy_J", "newton_iterations"});
  const int n = int(model.surface().size());
  for (int k = 0; k < n; ++k) {  // closed outline
    lines_.push_back(k);
    lines_.push_back((k + 1) % n);
  }
}

void BeamOutput::frame(const beam::BeamSolver& s) {
  if (!pvd_.enabled()) return;
  const auto& st = s.state();
  model_.surface_positions(st.d, x_);
  model_.surface_displacements(st.d, u_);
  model_.surface_velocities(st.d, st.v, w_);
  model_.surface_normals(st.d, n_);
  auto flat = [](const std::vector<Vec2>& v) {
    std::vector<double> f;
    f.reserve(2 * v.size());
    for (const auto& p : v) { f.push_back(p.x()); f.push_back(p.y()); }
    return f;
  };
  const auto xf = flat(x_), uf = flat(u_), wf = flat(w_), nf = flat(n_);
  std::vector<double> vol;
  for (const auto& p : model_.surface()) vol.push_back(p.volume_m3);
  const auto path = pvd_.next_frame(".vtp");
  io::write_vtp(path, xf,
                {{"displacement_m", 2, uf}, {"velocity_m_s", 2, wf}, {"normal", 2, nf}, {"volume_m3", 1, vol}},
                st.time_s, lines_);
  pvd_.add(path, st.time_s);
}

void BeamOutput::record(const beam::BeamSolver& s, int newton_iterations, bool force_frame) {
  const auto& st = s.state();
  const Vec2 tip = s.tip_displacement();
  const double defl = tip.dot(model_.normal0());
  max_deflection_ = std::max(max_deflection_, std::abs(defl));
  t_hist_.push_back(st.time_s);
  defl_hist_.push_back(defl);
  if (force_frame || st.steps % sc_.csv_every == 0)
    csv_.row({st.time_s, tip.x(), tip.y(), s.tip_rotation(), defl, model_.kinetic_energy(st.v), model_.strain_energy(st.d),
              double(newton_iterations)});
  if (force_frame || (sc_.frame_interval_s > 0 && st.time_s >= next_frame_t_ - 1e-12 * sc_.frame_interval_s)) {
    frame(s);
    if (sc_.frame_interval_s > 0)
      while (next_frame_t_ <= st.time_s + 1e-12 * sc_.frame_interval_s) next_frame_t_ += sc_.frame_interval_s;
  }
}

void BeamOutput::fill_summary(io::PartSummary& sum, const beam::BeamSolver& s) const {
  const Vec2 tip = s.tip_displacement();
  const auto& sec = model_.section();
  auto& h = sum.headline();
  h["tip_ux_m"] = tip.x();
  h["tip_uy_m"] = tip.y();
  h["tip_deflection_m"] = tip.dot(model_.normal0());  // along the reference normal of the "+" face
  h["tip_rotation_rad"] = s.tip_rotation();
  if (sc_.analysis == "dynamic") {
    h["tip_max_abs_deflection_m"] = max_deflection_;
    // Dominant tip frequency from upward crossings of the mean deflection (needs ≥ 2 full periods).
    double mean = 0;
    for (double y : defl_hist_) mean += y / double(defl_hist_.size());
    std::vector<double> up;
    for (std::size_t k = 1; k < defl_hist_.size(); ++k) {
      const double a = defl_hist_[k - 1] - mean, b = defl_hist_[k] - mean;
      if (a < 0 && b >= 0) up.push_back(t_hist_[k] - (t_hist_[k] - t_hist_[k - 1]) * b / (b - a));
    }
    if (up.size() >= 3) h["tip_frequency_hz"] = double(up.size() - 1) / (up.back() - up.front());
  }
  // Linear (small-deflection) cantilever reference for the scene's transverse loads:
  // P L³/(3 EI) + q L⁴/(8 EI) + b A L⁴/(8 EI) (Timoshenko & Gere; shear flexibility ignored).
  const Vec2 n0 = model_.normal0();
  const double L = sc_.geometry.length_m;
  const double A = sc_.geometry.thickness_m * sc_.geometry.depth_m;
  h["tip_deflection_linear_m"] = sc_.tip_force_N.dot(n0) * L * L * L / (3 * sec.EI) +
                                 (sc_.uniform_load_N_m.dot(n0) + sc_.body_force_N_m3.dot(n0) * A) *
                                     std::pow(L, 4) / (8 * sec.EI);
  if (model_.free_dofs() <= 1500) h["first_frequency_hz"] = model_.natural_frequencies_hz(1)[0];
  sum.data["solver"] = "beam";
  sum.data["steps"] = s.state().steps;
  sum.data["time_s"] = s.state().time_s;
  sum.data["elements"] = model_.elements();
  sum.data["modulus"] = sc_.material.plane_strain ? "plane strain: E' = E/(1-nu^2)" : "plane stress / beam: E";
  sum.data["bending_modulus_Pa"] = sc_.material.bending_modulus_Pa();
  sum.data["EI_N_m2"] = sec.EI;
  sum.data["theory"] = sc_.material.timoshenko ? "Timoshenko" : "Euler-Bernoulli";
  sum.data["scheme"] = sc_.analysis == "static" ? "static" : sc_.scheme;
}

int run_standalone(const BeamScene& sc, const std::filesystem::path& out_dir, const std::string& name,
                   io::PartSummary& summary) {
  auto run = make_run(sc);
  auto& solver = *run.solver;
  BeamOutput out(sc, *run.model, out_dir, name);
  if (sc.analysis == "static") {
    const auto rep = solver.solve_static(sc.load_steps);
    out.record(solver, rep.newton_iterations, true);
    out.fill_summary(summary, solver);
    summary.data["newton_iterations"] = rep.newton_iterations;
    return 0;
  }
  if (sc.initial_static) {  // equilibrium under the full scene loads, then the loads of t = 0
    set_scene_loads(sc, *run.model, true);
    solver.solve_static(sc.load_steps);
    apply_scene_loads(sc, *run.model, 0.0);
  }
  solver.initialize_acceleration();
  out.record(solver, 0, true);
  io::Progress progress("beam: ", sc.end_time_s);
  const long n_steps = std::lround(std::ceil(sc.end_time_s / sc.dt_s - 1e-9));
  long newton_total = 0;
  for (long n = 0; n < n_steps; ++n) {
    const double dt = std::min(sc.dt_s, sc.end_time_s - solver.state().time_s);
    apply_scene_loads(sc, *run.model, solver.state().time_s + dt);
    const auto rep = solver.step(dt);
    newton_total += rep.newton_iterations;
    out.record(solver, rep.newton_iterations, n + 1 == n_steps);
    progress.update(solver.state().time_s, solver.state().steps);
  }
  progress.finish(solver.state().time_s, solver.state().steps);
  out.fill_summary(summary, solver);
  summary.data["newton_iterations"] = newton_total;
  return 0;
}

}  // namespace fsi::beam_app
