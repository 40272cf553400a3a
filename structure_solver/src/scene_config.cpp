// [structure] (solver = "peridynamics") → RunConfig. Every key is documented in docs/structure.md.
#include <cmath>

#include "fsi/structure/structure_run.hpp"

namespace fsi::structure {

using scene::Range;
using scene::Table;

namespace {

Region read_region(const Table& t) {
  Region r;
  if (t.has("min_m") || t.has("max_m")) {
    r.kind = Region::Kind::box;
    auto lo = t.numbers("min_m", 2), hi = t.numbers("max_m", 2);
    for (int d = 0; d < 2; ++d) { r.lo[d] = lo[d]; r.hi[d] = hi[d]; }
    if (hi[0] < lo[0] || hi[1] < lo[1]) t.fail("max_m", "must be >= min_m component-wise");
  } else if (t.has("center_m")) {
    r.kind = Region::Kind::disk;
    auto c = t.numbers("center_m", 2);
    r.center[0] = c[0]; r.center[1] = c[1];
    r.radius = t.number("radius_m", Range::positive());
  }
  return r;
}

void read_components(const Table& t, bool& fx, bool& fy) {
  const auto c = t.string_or("components", "xy", {"xy", "x", "y"});
  fx = c.find('x') != std::string::npos;
  fy = c.find('y') != std::string::npos;
}

}  // namespace

RunConfig read_run_config(const Table& s, const std::filesystem::path& scene_dir) {
  RunConfig cfg;
  PdConfig& pd = cfg.pd;
  s.string("solver", {"peridynamics"});
  pd.dimension = dimension_from_name(s.string("dimension", {"1d", "plane_stress", "plane_strain"}));
  const bool one_d = pd.dimension == Dimension::chain_1d;
  if (one_d) pd.area_m2 = s.number("area_m2", Range::positive());
  else pd.thickness_m = s.number("thickness_m", Range::positive());
  const double dx = s.number("spacing_m", Range::positive());
  pd.horizon_factor = s.number_or("horizon_factor", 3.0, Range::at_least(1.0));
  pd.youngs_modulus_Pa = s.number("youngs_modulus_Pa", Range::positive());
  // The constitutive model (docs/structure.md): bond-based PMB, whose Poisson ratio the lattice
  // fixes, or the linear peridynamic solid, which takes any -1 < ν < 0.5.
  pd.model = material_model_from_name(s.string_or("model", "pmb", {"pmb", "lps"}));
  if (pd.model == MaterialModel::lps) {
    if (one_d) s.fail("model", "\"lps\" is a 2D model (plane_strain or plane_stress); a 1D chain uses model = \"pmb\"");
    pd.poisson_ratio = s.number("poisson_ratio", Range{-1.0, 0.5, true, true});
    if (s.has("surface_correction_method"))
      s.fail("surface_correction_method", "model = \"lps\" corrects surfaces by its weighted volume on the actual family; remove the key");
  } else if (s.has("poisson_ratio")) {
    const double nu = s.number("poisson_ratio");
    if (one_d) s.fail("poisson_ratio", "a 1D chain has no Poisson ratio; remove the key");
    const bool strain = pd.dimension == Dimension::plane_strain;
    const double native = strain ? 0.25 : 1.0 / 3.0;
    if (std::abs(nu - native) > 1e-9)
      s.fail("poisson_ratio", "model = \"pmb\" (bond-based) represents only nu = " + std::string(strain ? "1/4 in plane strain" : "1/3 in plane stress") +
                                  ", not " + std::to_string(nu) + "; use model = \"lps\" (accepted -1 < nu < 0.5)");
  }
  pd.density_kg_m3 = s.number("density_kg_m3", Range::positive());
  pd.damping_kg_m3_s = s.number_or("damping_kg_m3_s", 0.0, Range::non_negative());
  pd.integrator = integrator_from_name(s.string_or("integrator", "verlet", integrator_names()));
  pd.surface_correction = s.boolean_or("surface_correction", true);
  pd.surface_correction_method = surface_correction_method_from_name(
      s.string_or("surface_correction_method", "energy", {"energy", "tensor"}));
  pd.threads = int(s.integer_or("threads", 0, Range::at_least(0)));

  // Geometry: a point file, or shapes combined left to right.
  {
    auto g = s.sub("geometry");
    if (g.has("points_file")) {
      std::filesystem::path p = g.string("points_file");
      if (p.is_relative()) p = scene_dir / p;
      try { pd.lattice = lattice_from_points(p.string(), dx); }
      catch (const std::invalid_argument& e) { g.fail("points_file", e.what()); }
    } else {
      Shape shape;
      auto shapes = g.tables("shapes");
      if (shapes.empty()) g.fail("shapes", "missing: give [[structure.geometry.shapes]] (rectangle/disk) or points_file");
      for (auto& t : shapes) {
        Primitive p;
        const auto kind = t.string("kind", {"rectangle", "disk"});
        p.subtract = t.string_or("op", "add", {"add", "subtract"}) == "subtract";
        if (kind == "rectangle") {
          auto lo = t.numbers("min_m", 2), hi = t.numbers("max_m", 2);
          if (hi[0] <= lo[0] || (!one_d && hi[1] <= lo[1])) t.fail("max_m", "must exceed min_m in each direction");
          p.min_m[0] = lo[0]; p.min_m[1] = lo[1]; p.max_m[0] = hi[0]; p.max_m[1] = hi[1];
        } else {
          p.kind = Primitive::Kind::disk;
          auto c = t.numbers("center_m", 2);
          p.center_m[0] = c[0]; p.center_m[1] = c[1];
          p.radius_m = t.number("radius_m", Range::positive());
        }
        t.finish();
        shape.primitives.push_back(p);
      }
      if (shape.primitives.front().subtract) shapes.front().fail("op", "the first shape must be added, not subtracted");
      try { pd.lattice = lattice_from_shape(shape, dx, one_d); }
      catch (const std::invalid_argument& e) { g.fail("shapes", e.what()); }
    }
    g.finish();
  }

  if (auto f = s.sub_opt("fracture")) {
    pd.fracture = f->boolean_or("enabled", true);
    pd.critical_stretch = f->number_or("critical_stretch", 0.0, Range::non_negative());
    pd.fracture_energy_J_m2 = f->number_or("fracture_energy_J_m2", 0.0, Range::non_negative());
    if (pd.fracture && pd.critical_stretch <= 0 && pd.fracture_energy_J_m2 <= 0)
      f->fail("critical_stretch", "fracture needs critical_stretch > 0 or fracture_energy_J_m2 > 0 (or enabled = false)");
    if (pd.fracture && pd.model == MaterialModel::lps && pd.critical_stretch <= 0)
      f->fail("critical_stretch", "model = \"lps\" needs critical_stretch > 0 (the fracture_energy_J_m2 calibration is PMB's)");
    f->finish();
  }

  if (auto st = s.sub_opt("static")) {
    cfg.static_solve = true;
    cfg.static_tolerance = st->number_or("tolerance", 1e-6, Range::positive());
    cfg.static_max_iterations = st->integer_or("max_iterations", 200000, Range::at_least(1));
    cfg.static_linear = st->string_or("method", "adr", {"adr", "linear"}) == "linear";
    if (cfg.static_linear && (one_d || pd.fracture))
      st->fail("method", "\"linear\" solves 2D plates without fracture only; use \"adr\"");
    if (cfg.static_linear && pd.model == MaterialModel::lps)
      st->fail("method", "\"linear\" has PMB's stiffness only; use \"adr\" with model = \"lps\"");
    st->finish();
  }
  if (auto t = s.sub_opt("time")) {
    cfg.dt_s = t->number_or("dt_s", 0.0, Range::non_negative());
    cfg.dt_where = t->location("dt_s");
    cfg.dt_safety_given = t->has("dt_safety");
    cfg.dt_safety = t->number_or("dt_safety", 0.5, Range{0.0, 1.0, true, false});
    cfg.force_dt = t->boolean_or("force_dt", false);
    cfg.end_time_s = t->number_or("end_time_s", 0.0, Range::non_negative());
    cfg.max_steps = t->integer_or("steps", 0, Range::at_least(0));
    if (!cfg.static_solve && cfg.end_time_s <= 0 && cfg.max_steps <= 0)
      t->fail("end_time_s", "give end_time_s > 0 or steps > 0");
    t->finish();
  } else if (!cfg.static_solve) {
    s.fail("time", "missing [structure.time] (end_time_s or steps) or [structure.static]");
  }

  for (auto& b : s.tables("boundary")) {
    BoundarySpec bc;
    const auto type = b.string("type", {"clamp", "displacement", "velocity"});
    bc.type = type == "clamp" ? BoundarySpec::Type::clamp
              : type == "displacement" ? BoundarySpec::Type::displacement : BoundarySpec::Type::velocity;
    bc.region = read_region(b);
    if (bc.region.kind == Region::Kind::all) b.fail("min_m", "a boundary needs a region: min_m/max_m or center_m/radius_m");
    if (bc.type == BoundarySpec::Type::clamp && b.has("antisymmetric_about_x_m")) {
      bc.antisymmetric = true;
      bc.plane_x_m = b.number("antisymmetric_about_x_m");
    }
    if (bc.type != BoundarySpec::Type::clamp) {
      read_components(b, bc.fix_x, bc.fix_y);
      auto v = b.numbers("value", 2);
      bc.value[0] = v[0]; bc.value[1] = v[1];
    }
    b.finish();
    cfg.boundaries.push_back(bc);
  }
  for (auto& l : s.tables("load")) {
    LoadSpec ld;
    ld.region = read_region(l);
    if (l.has("total_force_N")) {
      auto f = l.numbers("total_force_N", 2);
      ld.total = true; ld.body_force_N_m3[0] = f[0]; ld.body_force_N_m3[1] = f[1];
    } else {
      auto f = l.numbers("body_force_N_m3", 2);
      ld.body_force_N_m3[0] = f[0]; ld.body_force_N_m3[1] = f[1];
    }
    l.finish();
    cfg.loads.push_back(ld);
  }
  if (auto i = s.sub_opt("initial")) {
    auto rd = [&](const char* key, double* out, std::size_t n) {
      if (auto v = i->numbers_opt(key, n)) for (std::size_t k = 0; k < n; ++k) out[k] = (*v)[k];
    };
    rd("displacement_m", cfg.initial.u0, 2);
    rd("displacement_gradient", cfg.initial.grad_u, 4);
    rd("velocity_m_s", cfg.initial.v0, 2);
    rd("velocity_gradient", cfg.initial.grad_v, 4);
    i->finish();
  }
  // Gravity on the structure: b = ρ_s g on every node (N/m³), standalone and coupled.
  if (s.has("gravity_m_s2")) {
    std::vector<double> g;
    try {
      g = s.numbers("gravity_m_s2", 2);
    } catch (const scene::SceneError&) {
      s.fail("gravity_m_s2", "must be two numbers [gx, gy] in m/s^2, e.g. [0.0, -9.81]");
    }
    cfg.gravity_m_s2[0] = g[0]; cfg.gravity_m_s2[1] = g[1];
    if (!std::isfinite(g[0]) || !std::isfinite(g[1])) s.fail("gravity_m_s2", "must be two finite numbers [gx, gy] in m/s^2");
  }
  for (auto& w : s.tables("watch")) {
    WatchSpec ws;
    ws.name = w.string("name");
    auto p = w.numbers("point_m", 2);
    ws.point_m[0] = p[0]; ws.point_m[1] = p[1];
    ws.linear_fit = w.string_or("fit", "linear", {"linear", "nearest"}) == "linear";  // WatchProbe
    w.finish();
    cfg.watches.push_back(ws);
  }
  if (auto o = s.sub_opt("output")) {
    cfg.frames = int(o->integer_or("frames", 10, Range::at_least(0)));
    cfg.csv_every = o->integer_or("csv_every", 1, Range::at_least(1));
    cfg.max_stretch = o->number_or("max_stretch", 1.0, Range::positive());
    cfg.check_every = o->integer_or("check_every", 100, Range::at_least(1));
    cfg.statistics_from_s = o->number_or("statistics_from_s", -1.0, Range::any());
    o->finish();
  }
  if (auto c = s.sub_opt("check")) {
    if (auto b = c->sub_opt("bar")) {
      cfg.bar.enabled = true;
      cfg.bar.strain = b->number("strain");
      cfg.bar.length_m = b->number("length_m", Range::positive());
      cfg.bar.x_m = b->number("x_m");
      b->finish();
    }
    if (auto b = c->sub_opt("cantilever")) {
      auto& k = cfg.cantilever;
      k.enabled = true;
      k.length_m = b->number("length_m", Range::positive());
      k.height_m = b->number("height_m", Range::positive());
      auto tip = b->numbers("tip_m", 2);
      k.tip_point_m[0] = tip[0]; k.tip_point_m[1] = tip[1];
      if (b->has("end_load_N")) k.load_N = b->number("end_load_N");
      else { k.uniform = true; k.load_N = b->number("uniform_load_N_m"); }
      k.continuum_reference = b->boolean_or("continuum_reference", false);
      if (k.continuum_reference && k.uniform)
        b->fail("continuum_reference", "the continuum reference is solved for an end load only; remove the key or use end_load_N");
      b->finish();
    }
    c->finish();
  }
  s.finish();
  return cfg;
}

void read_coupling_window(const Table& root, RunConfig& cfg) {
  cfg.coupling_window_s = 0, cfg.coupling_substeps = 0;
  if (auto c = root.sub_opt("coupling"); c && c->has("substeps")) {
    cfg.coupling_substeps = unsigned(c->integer("substeps", Range::at_least(1)));
    cfg.substeps_where = c->location("substeps");
  }
  const auto fluid = root.sub_opt("fluid");
  if (!fluid) return;
  const auto time = fluid->sub_opt("time"), ref = fluid->sub_opt("reference");
  if (!time || !ref || !time->has("dt") || !ref->has("length_m") || !ref->has("velocity_m_s")) return;
  // the coupler's window: the fluid step in s (coupler/core/handshake.cpp, units::time_to_si)
  cfg.coupling_window_s = time->number("dt", Range::positive()) * ref->number("length_m", Range::positive()) /
                          ref->number("velocity_m_s", Range::positive());
}

double coupled_time_step(const RunConfig& cfg, double stable_s, unsigned& substeps) {
  substeps = 0;
  if (cfg.dt_s > 0) return cfg.dt_s;
  const double safety = cfg.dt_safety_given ? cfg.dt_safety : coupled_dt_safety;
  const double window = cfg.coupling_window_s;
  if (!(window > 0)) return cfg.dt_safety * stable_s;
  // the fewest whole steps per window that keep dt <= safety x stable (1e-9: a ratio that is whole up to round-off)
  substeps = cfg.coupling_substeps > 0 ? cfg.coupling_substeps
                                       : unsigned(std::max(1.0, std::ceil(window / (safety * stable_s) - 1e-9)));
  return window / double(substeps);
}

std::vector<int> select_nodes(const PdModel& model, const Region& r) {
  switch (r.kind) {
    case Region::Kind::box: return model.nodes_in_box(r.lo, r.hi);
    case Region::Kind::disk: return model.nodes_in_disk(r.center, r.radius);
    default: {
      std::vector<int> all(model.num_nodes());
      for (int n = 0; n < model.num_nodes(); ++n) all[n] = n;
      return all;
    }
  }
}

void apply_setup(PdModel& model, const RunConfig& cfg, bool with_gravity) {
  model.set_stretch_limit(cfg.max_stretch);  // the per-step blow-up check (PdModel::step)
  const auto& ini = cfg.initial;
  model.set_displacement([&](double x, double y, double& ux, double& uy) {
    ux = ini.u0[0] + ini.grad_u[0] * x + ini.grad_u[1] * y;
    uy = ini.u0[1] + ini.grad_u[2] * x + ini.grad_u[3] * y;
  });
  model.set_velocity([&](double x, double y, double& vx, double& vy) {
    vx = ini.v0[0] + ini.grad_v[0] * x + ini.grad_v[1] * y;
    vy = ini.v0[1] + ini.grad_v[2] * x + ini.grad_v[3] * y;
  });
  for (std::size_t i = 0; i < cfg.boundaries.size(); ++i) {
    const auto& bc = cfg.boundaries[i];
    const auto nodes = select_nodes(model, bc.region);
    if (nodes.empty())
      throw std::invalid_argument("structure.boundary[" + std::to_string(i) + "]: the region holds no node; widen it (spacing " +
                                  std::to_string(model.dx_m()) + " m)");
    switch (bc.type) {
      case BoundarySpec::Type::clamp:
        if (bc.antisymmetric) model.clamp_antisymmetric(nodes, bc.plane_x_m);
        else model.clamp(nodes);
        break;
      case BoundarySpec::Type::displacement: model.prescribe_displacement(nodes, bc.fix_x, bc.fix_y, bc.value[0], bc.value[1]); break;
      case BoundarySpec::Type::velocity: model.prescribe_velocity(nodes, bc.fix_x, bc.fix_y, bc.value[0], bc.value[1]); break;
    }
  }
  if (with_gravity && (cfg.gravity_m_s2[0] != 0 || cfg.gravity_m_s2[1] != 0)) {  // b = ρ_s g on every node
    const auto all = select_nodes(model, Region{});
    model.add_body_force(all, cfg.pd.density_kg_m3 * cfg.gravity_m_s2[0], cfg.pd.density_kg_m3 * cfg.gravity_m_s2[1]);
  }
  for (std::size_t i = 0; i < cfg.loads.size(); ++i) {
    const auto& ld = cfg.loads[i];
    const auto nodes = select_nodes(model, ld.region);
    if (nodes.empty())
      throw std::invalid_argument("structure.load[" + std::to_string(i) + "]: the region holds no node; widen it");
    double bx = ld.body_force_N_m3[0], by = ld.body_force_N_m3[1];
    if (ld.total) {  // spread a total force F over the nodes: b = F / Σ ΔV
      double vol = 0;
      for (int n : nodes) vol += model.node_volume_m3(n);
      bx /= vol; by /= vol;
    }
    model.add_body_force(nodes, bx, by);
  }
}

}  // namespace fsi::structure
