#include "fsi/beam/beam_app.hpp"

#include <algorithm>
#include <cmath>

namespace fsi::beam_app {

using scene::Range;
using beam::Vec2;

beam::Integrator BeamScene::integrator() const {
  return scheme == "generalized-alpha" ? beam::Integrator::generalized_alpha(rho_inf)
                                       : beam::Integrator::newmark_average_acceleration();
}

namespace {
void check_tip_watch(const scene::Table& st, const BeamScene& sc) {
  if (sc.coupling.tip_watch.empty()) return;
  for (const auto& w : sc.watches)
    if (w.name == sc.coupling.tip_watch) return;
  st.sub("coupling").fail("tip_watch", "'" + sc.coupling.tip_watch + "' names no [[structure.watch]]");
}
Vec2 point2(const scene::Table& t, std::string_view key) {
  const auto v = t.numbers(key, 2);
  return Vec2(v[0], v[1]);
}
Vec2 vec2(const scene::Table& t, std::string_view key, Vec2 fallback) {
  auto v = t.numbers_opt(key, 2);
  return v ? Vec2((*v)[0], (*v)[1]) : fallback;
}
}  // namespace

// [structure] gravity_m_s2 = [gx, gy]: the body force ρ_s g joins the scene's (and, coupled, the
// coupler's) load on every surface point, as the peridynamic participant does.
void add_gravity(const scene::Table& st, BeamScene& sc) {
  if (!st.has("gravity_m_s2")) return;
  std::vector<double> g;
  try {
    g = st.numbers("gravity_m_s2", 2);
  } catch (const scene::SceneError&) {
    st.fail("gravity_m_s2", "must be two numbers [gx, gy] in m/s^2, e.g. [0.0, -9.81]");
  }
  if (!std::isfinite(g[0]) || !std::isfinite(g[1])) st.fail("gravity_m_s2", "must be two finite numbers [gx, gy] in m/s^2");
  sc.gravity_m_s2 = Vec2(g[0], g[1]);
  sc.body_force_N_m3 += sc.material.density_kg_m3 * sc.gravity_m_s2;
}

BeamScene read_beam_scene(const scene::Table& st, bool coupled) {
  if (st.has("spacing_m")) return read_peridynamics_scene(st, coupled);
  BeamScene sc;
  const std::string solver = st.string("solver", {"beam", "peridynamics", "python-plate"});
  if (solver != "beam")
    st.fail("solver", "fsi-beam runs only solver = \"beam\"; \"" + solver + "\" is another executable");
  sc.coupling = read_coupling_options(st);
  if (auto ws = st.tables("watch"); !ws.empty())
    for (auto& w : ws) {
      sc.watches.push_back({w.string("name"), point2(w, "point_m")});
      w.finish();
    }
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
    // Coupled, the default is generalised-α with ρ∞ = 0 (docs/beam.md "Stability at ρ_s/ρ_f = 1"):
    // on Turek–Hron FSI3 (D/h 10) a window-by-window mode of the tip grew ×14 per 0.1 s at ρ∞ = 1
    // (Newmark), about ×10 at 0.5, ×4–7 per 0.2 s at 0.2, and not at 0.
    sc.scheme = t->string_or("scheme", coupled ? "generalized-alpha" : "newmark", {"newmark", "generalized-alpha"});
    sc.rho_inf = t->number_or("rho_inf", sc.scheme == "newmark" ? 1.0 : (coupled ? kCoupledRhoInf : 0.8),
                              Range::between(0.0, 1.0));
    if (sc.analysis == "dynamic") {
      sc.dt_s = t->number("dt_s", Range::positive());
      if (!coupled) sc.end_time_s = t->number("end_time_s", Range::positive());
    }
    if (coupled) {
      t->finish({"end_time_s"});  // the coupler decides the windows; end_time_s is accepted and unused
    } else {
      t->finish();
    }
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
  if (sc.coupling.frame_interval_s >= 0) sc.frame_interval_s = sc.coupling.frame_interval_s;
  add_gravity(st, sc);
  check_tip_watch(st, sc);
  st.finish();
  return sc;
}

CouplingOptions read_coupling_options(const scene::Table& st) {
  CouplingOptions o;
  auto c = st.sub_opt("coupling");
  if (!c) return o;
  o.linear_load = c->string_or("load_hold", "constant", {"constant", "linear"}) == "linear";
  o.window_mean_velocity = c->string_or("velocity", "window_mean", {"window_mean", "instantaneous"}) == "window_mean";
  o.tip_watch = c->string_or("tip_watch", "");
  o.stats_fraction = c->number_or("stats_fraction", 0.5, Range{0.0, 1.0, true, false});
  o.max_displacement_m = c->number_or("max_displacement_m", 0.0, Range::non_negative());
  (void)c->integer_or("check_every", 1, Range::at_least(1));  // the beam checks every step
  // explicit-coupling stabilisations of the PD participant (docs/fsi.md §3): not implemented here
  for (const char* k : {"fictitious_mass_kg_m3", "fictitious_damping_kg_m3_s", "filter_length_m"})
    if (c->number_or(k, 0.0, Range::non_negative()) != 0.0)
      c->fail(k, "fsi-beam does not implement this stabilisation of fsi-structure; remove the key (or set it to 0) or "
                 "use solver = \"peridynamics\"");
  if (auto f = c->number_or("frame_interval_s", -1.0); f >= 0) o.frame_interval_s = f;
  c->finish();
  return o;
}

namespace {
// The rectangle of a PD scene and its clamp box -> the beam's centreline (see beam_app.hpp).
void centreline_from_clamped_rectangle(const scene::Table& shape, const scene::Table& clamp, const double r[4],
                                       const double c[4], beam::Geometry& g) {
  // r, c: {xmin, ymin, xmax, ymax}. A clamp covers an end when it spans the rectangle across
  // (the other axis) and cuts it along this axis strictly inside.
  int found = 0;
  for (int axis = 0; axis < 2; ++axis) {
    const int other = 1 - axis;
    const bool across = c[other] <= r[other] && c[other + 2] >= r[other + 2];
    if (!across) continue;
    const double lo = r[axis], hi = r[axis + 2], w = r[other + 2] - r[other];
    Vec2 root, dir;
    if (c[axis] <= lo && c[axis + 2] > lo && c[axis + 2] < hi) {  // clamped at the low end
      root[axis] = c[axis + 2], dir[axis] = 1.0;
      g.length_m = hi - c[axis + 2];
    } else if (c[axis + 2] >= hi && c[axis] < hi && c[axis] > lo) {  // clamped at the high end
      root[axis] = c[axis], dir[axis] = -1.0;
      g.length_m = c[axis] - lo;
    } else {
      continue;
    }
    root[other] = 0.5 * (r[other] + r[other + 2]), dir[other] = 0.0;
    g.root_m = root, g.direction = dir, g.thickness_m = w;
    ++found;
  }
  if (found != 1)
    clamp.fail("min_m", "fsi-beam needs the clamp to cover one end of the rectangle " + shape.path() +
                            " across its whole width (and not the whole rectangle), e.g. the layer below a wall; "
                            "use solver = \"peridynamics\" for other supports");
  if (!(g.thickness_m < g.length_m))
    shape.fail("max_m", "the free part of the rectangle is " + std::to_string(g.length_m) + " m long and " +
                            std::to_string(g.thickness_m) + " m thick: too stubby for a beam model");
}
}  // namespace

BeamScene read_peridynamics_scene(const scene::Table& st, bool coupled) {
  BeamScene sc;
  sc.vocabulary = "peridynamics";
  st.string("solver", {"beam"});
  if (!coupled)
    st.fail("spacing_m", "fsi-beam reads a peridynamics [structure] only in a coupled scene; for a standalone run "
                         "write the beam's own keys (docs/beam.md)");
  sc.analysis = "dynamic";
  sc.scheme = "generalized-alpha";  // damps the modes the coupling window cannot resolve (as read_beam_scene)
  sc.rho_inf = kCoupledRhoInf;
  const std::string dim = st.string("dimension", {"1d", "plane_stress", "plane_strain"});
  if (dim == "1d") st.fail("dimension", "a 1d chain has no bending; use solver = \"peridynamics\"");
  // Bond-based PD fixes Poisson's ratio (seed eq. 2.9): 1/4 in plane strain, 1/3 in plane stress;
  // model = "lps" takes the scene's poisson_ratio (docs/structure.md).
  sc.material.plane_strain = dim == "plane_strain";
  sc.material.poisson_ratio = sc.material.plane_strain ? 0.25 : 1.0 / 3.0;
  if (st.string_or("model", "pmb", {"pmb", "lps"}) == "lps") {
    sc.material.poisson_ratio = st.number("poisson_ratio", {-1.0, 0.5, true, true});
  } else if (st.has("poisson_ratio") && std::abs(st.number("poisson_ratio") - sc.material.poisson_ratio) > 1e-9) {
    st.fail("poisson_ratio", "model = \"pmb\" (bond-based) represents only nu = " +
                                 std::string(sc.material.plane_strain ? "1/4 in plane strain" : "1/3 in plane stress") +
                                 "; use model = \"lps\" (accepted -1 < nu < 0.5)");
  }
  sc.geometry.depth_m = st.number("thickness_m", Range::positive());  // out of plane
  (void)st.number("spacing_m", Range::positive());
  (void)st.number_or("horizon_factor", 3.0, Range::at_least(1.0));
  (void)st.string_or("integrator", "verlet", {"verlet", "rk3"});
  (void)st.boolean_or("surface_correction", true);
  (void)st.integer_or("threads", 0, Range::at_least(0));
  sc.ignored = {"spacing_m", "horizon_factor", "integrator", "surface_correction", "threads"};
  sc.material.youngs_modulus_Pa = st.number("youngs_modulus_Pa", Range::positive());
  sc.material.density_kg_m3 = st.number("density_kg_m3", Range::positive());
  sc.damping.c_d_N_s_m4 = st.number_or("damping_kg_m3_s", 0.0, Range::non_negative());

  const auto g = st.sub("geometry");
  if (g.has("points_file"))
    g.fail("points_file", "fsi-beam derives its centreline from one rectangle; a body from a point file needs "
                          "solver = \"peridynamics\"");
  auto shapes = g.tables("shapes");
  if (shapes.size() != 1) g.fail("shapes", "fsi-beam needs exactly one rectangle (found " + std::to_string(shapes.size()) + " shapes)");
  auto& shape = shapes.front();
  (void)shape.string("kind", {"rectangle"});
  (void)shape.string_or("op", "add", {"add"});
  const auto lo = shape.numbers("min_m", 2), hi = shape.numbers("max_m", 2);
  if (hi[0] <= lo[0] || hi[1] <= lo[1]) shape.fail("max_m", "must exceed min_m in each direction");
  shape.finish();
  g.finish();

  auto bcs = st.tables("boundary");
  if (bcs.size() != 1)
    st.fail("boundary", "fsi-beam needs exactly one [[structure.boundary]] of type \"clamp\" (found " +
                            std::to_string(bcs.size()) + ")");
  auto& bc = bcs.front();
  (void)bc.string("type", {"clamp"});
  const auto cmin = bc.numbers("min_m", 2), cmax = bc.numbers("max_m", 2);
  bc.finish();
  const double r[4] = {lo[0], lo[1], hi[0], hi[1]}, c[4] = {cmin[0], cmin[1], cmax[0], cmax[1]};
  centreline_from_clamped_rectangle(shape, bc, r, c, sc.geometry);
  sc.elements = std::clamp(int(std::ceil(4.0 * sc.geometry.length_m / sc.geometry.thickness_m - 1e-9)), 20, 2000);

  if (auto f = st.sub_opt("fracture")) {
    if (f->boolean_or("enabled", true))
      f->fail("enabled", "the beam does not fracture; use solver = \"peridynamics\" or set enabled = false");
    (void)f->number_or("critical_stretch", 0.0), (void)f->number_or("fracture_energy_J_m2", 0.0);
    f->finish();
  }
  if (st.has("static")) st.fail("static", "a coupled structure runs in time; remove [structure.static]");
  if (!st.tables("load").empty()) st.fail("load", "a coupled structure gets its loads from the coupler; remove [[structure.load]]");
  if (st.has("initial")) st.fail("initial", "fsi-beam starts at rest in the reference configuration; remove [structure.initial]");
  if (st.has("check")) st.fail("check", "[structure.check] is a peridynamics verification; remove it");

  const auto t = st.sub("time");
  sc.dt_s = t.number_or("dt_s", 0.0, Range::non_negative());
  if (!(sc.dt_s > 0))
    t.fail("dt_s", "fsi-beam needs an explicit time step dt_s > 0 (the coupler's substeps count its steps)");
  (void)t.number_or("dt_safety", 0.5), (void)t.boolean_or("force_dt", false);
  (void)t.number_or("end_time_s", 0.0), (void)t.integer_or("steps", 0);
  t.finish();

  for (auto& w : st.tables("watch")) {
    sc.watches.push_back({w.string("name"), point2(w, "point_m")});
    w.finish();
  }
  if (auto o = st.sub_opt("output")) {
    (void)o->integer_or("frames", 10, Range::at_least(0));
    sc.csv_every = int(o->integer_or("csv_every", 1, Range::at_least(1)));
    (void)o->number_or("max_stretch", 1.0), (void)o->integer_or("check_every", 100);
    o->finish();
  }
  sc.coupling = read_coupling_options(st);
  if (sc.coupling.frame_interval_s >= 0) sc.frame_interval_s = sc.coupling.frame_interval_s;
  add_gravity(st, sc);
  check_tip_watch(st, sc);
  st.finish();
  return sc;
}

beam::Vec2 watch_displacement(const beam::BeamModel& model, const beam::Vec& d, const beam::Vec2& X) {
  const auto& g = model.geometry();
  const Vec2 dir = g.direction.normalized();
  const double s = std::clamp((X - g.root_m).dot(dir), 0.0, g.length_m);
  const int i = int(std::lround(s / g.length_m * model.elements()));
  const Vec2 r0 = X - model.reference_node(i);  // arm in the reference section, rotates with θ_i
  const double th = d[3 * i + 2], co = std::cos(th), si = std::sin(th);
  const Vec2 r(co * r0.x() - si * r0.y(), si * r0.x() + co * r0.y());
  return Vec2(d[3 * i], d[3 * i + 1]) + r - r0;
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
                       const std::string& name, const Saved* resume)
    : sc_(sc), model_(model) {
  if (sc.vtp) pvd_ = io::PvdSeries(out_dir, name);
  const std::vector<std::string> columns{"t_s", "tip_ux_m", "tip_uy_m", "tip_rotation_rad", "tip_deflection_m",
                                         "kinetic_energy_J", "strain_energy_J", "newton_iterations"};
  if (resume) {  // a restart: the rows and frames up to the checkpoint stay, later ones go
    if (pvd_.enabled()) pvd_.resume(resume->frames);
    csv_ = io::CsvWriter::resume(out_dir / (name + "_tip.csv"), columns, resume->csv_bytes);
    next_frame_t_ = resume->next_frame_t, max_deflection_ = resume->max_deflection;
    t_hist_ = resume->t_hist, defl_hist_ = resume->defl_hist;
  } else {
    csv_ = io::CsvWriter(out_dir / (name + "_tip.csv"), columns);
  }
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

BeamOutput::Saved BeamOutput::saved() const {
  return {pvd_.enabled() ? pvd_.entries_text() : std::string(), csv_.bytes(), next_frame_t_, max_deflection_, t_hist_, defl_hist_};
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
    h["tip_frequency_hz"] = up.size() >= 3 ? nlohmann::json(double(up.size() - 1) / (up.back() - up.front())) : nlohmann::json();  // null: < 2 periods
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
  if (sc_.analysis != "static" && sc_.scheme == "generalized-alpha") sum.data["rho_inf"] = sc_.rho_inf;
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
