#include "fsi/fracture/validation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "fsi/fracture/precrack.hpp"
#include "fsi/fracture/quasi_static.hpp"
#include "fsi/structure/pd_model.hpp"

namespace fsi::fracture {

namespace {
constexpr double pi = std::numbers::pi;
using structure::PdConfig;
using structure::PdModel;

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct PlateGeometry {
  double dx, a, b, h;
  int nb, nh;
};

PlateGeometry geometry_of(const CentreCrackPlate& p) {
  if (p.crack_cells < 1) throw std::invalid_argument("centre-crack plate: crack_cells (n_a) must be >= 1");
  PlateGeometry g{};
  g.dx = p.dx();
  g.a = (p.crack_cells + 0.5) * g.dx;
  const double nb = (p.crack_cells + 0.5) * p.b_over_a - 0.5;
  g.nb = int(std::lround(nb));
  if (std::abs(nb - g.nb) > 1e-9 || g.nb <= p.crack_cells)
    throw std::invalid_argument("centre-crack plate: (n_a + 1/2) b/a - 1/2 = " + std::to_string(nb) +
                                " must be an integer above n_a (pick b/a, e.g. 3 or 7, to make it one)");
  g.b = (g.nb + 0.5) * g.dx;
  g.nh = std::max(1, int(std::lround(p.h_over_b * g.b / g.dx)));
  g.h = g.nh * g.dx;
  return g;
}

PdConfig config_of(const CentreCrackPlate& p, const PlateGeometry& g, bool fracture) {
  structure::Shape shape;
  structure::Primitive r;
  r.min_m[0] = -g.b; r.min_m[1] = -g.h;
  r.max_m[0] = g.b; r.max_m[1] = g.h;
  shape.primitives.push_back(r);
  PdConfig c;
  c.dimension = structure::Dimension::plane_stress;
  c.lattice = structure::lattice_from_shape(shape, g.dx, false);
  c.horizon_factor = p.horizon_factor;
  c.youngs_modulus_Pa = p.youngs_modulus_Pa;
  c.density_kg_m3 = p.density_kg_m3;
  c.thickness_m = p.thickness_m;
  c.fracture = fracture;
  c.fracture_energy_J_m2 = p.fracture_energy_J_m2;
  c.threads = p.threads;
  return c;
}

// Bonds that cross y = 0 exactly at a tip (x = ±a lies on half-integer multiples of Δx, where
// many bonds cross) would be cut or not by round-off, differently at the two tips: the segment
// stops 1e-6 Δx short of ±a so that they stay intact at both (the crack is the open interval;
// cutting them instead lengthens the crack by a fraction of Δx: docs/fracture.md).
CrackSegment centre_crack(const PlateGeometry& g) {
  CrackSegment c;
  c.from_m[0] = -g.a + 1e-6 * g.dx; c.to_m[0] = g.a - 1e-6 * g.dx;
  return c;
}

void hold_centre_column_in_x(PdModel& m, const PlateGeometry& g) {
  const double lo[2]{-0.25 * g.dx, -2 * g.h}, hi[2]{0.25 * g.dx, 2 * g.h};
  const auto column = m.nodes_in_box(lo, hi);
  m.prescribe_displacement(column, true, false, 0.0, 0.0);
}

// The top and bottom node rows (the grips).
struct Grips {
  std::vector<int> top, bottom;
};
Grips grips_of(const PdModel& m, const PlateGeometry& g) {
  Grips gr;
  const double lo_t[2]{-2 * g.b, g.h - g.dx}, hi_t[2]{2 * g.b, 2 * g.h};
  const double lo_b[2]{-2 * g.b, -2 * g.h}, hi_b[2]{2 * g.b, -g.h + g.dx};
  gr.top = m.nodes_in_box(lo_t, hi_t);
  gr.bottom = m.nodes_in_box(lo_b, hi_b);
  return gr;
}

// Furthest |x| of a bond broken beyond the pre-crack (the pre-cut bonds end within |x| ≤ a).
double crack_tip(const PdModel& m, double a) {
  double tip = a;
  m.for_each_bond([&](int i, int j, bool intact) {
    if (!intact) tip = std::max(tip, 0.5 * std::abs(m.ref_x(i) + m.ref_x(j)));
  });
  return tip;
}

void scale_displacement(PdModel& m, double factor) {
  std::vector<double> ux, uy;
  nodal_displacement(m, ux, uy);
  for (auto& v : ux) v *= factor;
  for (auto& v : uy) v *= factor;
  set_nodal_displacement(m, ux, uy);
}

std::string fmt(double v, int prec = 5) {
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}
}  // namespace

double griffith_infinite_plate_Pa(double E, double G0, double a) { return std::sqrt(E * G0 / (pi * a)); }
double feddersen_factor(double r) { return std::sqrt(1.0 / std::cos(0.5 * pi * r)); }
double tada_factor(double r) { return (1.0 - 0.025 * r * r + 0.06 * std::pow(r, 4)) * feddersen_factor(r); }

double sneddon_opening_m(double p, double E, double a, double x) {
  return std::abs(x) < a ? 4.0 * p / E * std::sqrt(a * a - x * x) : 0.0;
}
double tada_opening_factor(double r) {
  return -0.071 - 0.535 * r + 0.169 * r * r + 0.020 * r * r * r - 1.071 * std::log(1.0 - r) / r;
}

GriffithResult run_griffith(const CentreCrackPlate& plate, const GriffithOptions& opt) {
  const double t0 = now_s();
  auto log = [&](const std::string& s) { if (opt.log) opt.log(s); };
  GriffithResult res;
  res.plate = plate;
  const PlateGeometry g = geometry_of(plate);
  res.dx_m = g.dx; res.a_m = g.a; res.b_m = g.b; res.h_m = g.h;
  const double E = plate.youngs_modulus_Pa, G0 = plate.fracture_energy_J_m2;
  res.lefm_feddersen_Pa = griffith_infinite_plate_Pa(E, G0, g.a) / feddersen_factor(g.a / g.b);
  res.lefm_tada_Pa = griffith_infinite_plate_Pa(E, G0, g.a) / tada_factor(g.a / g.b);
  const CrackSegment crack = centre_crack(g);
  const double area = 2.0 * g.b * plate.thickness_m;  // of the remote section

  // Grips: the top and bottom rows moved apart by ±U (y only); the remote stress is the grip
  // reaction over the section, σ = Σ_top (−f_int,y ΔV) / (2b t).
  auto grip = [&](PdModel& m, const Grips& gr, double U) {
    m.prescribe_displacement(gr.top, false, true, 0.0, U);
    m.prescribe_displacement(gr.bottom, false, true, 0.0, -U);
  };
  // Size of the grip reactions at U (N/m³ over the grip nodes, uncracked estimate σ = E U/h):
  // the scale of the displacement-loaded relaxation's absolute residual.
  const double nodes_x = 2.0 * g.b / g.dx;
  auto reaction_scale = [&](double U) { return E * U / g.h / g.dx * std::sqrt(2.0 * nodes_x); };
  auto remote_stress = [&](PdModel& m, const Grips& gr) {
    std::vector<double> fx, fy;
    m.internal_force(fx, fy);
    double R = 0;
    for (int i : gr.top) R -= fy[i] * m.node_volume_m3(i);
    return R / area;
  };

  // 1. The linear solution at U = 1 m (no bond breaking): stress per unit grip displacement and
  //    the grip displacement at which the first bond breaks.
  std::vector<double> u1x, u1y;
  double sigma_per_U = 0, U_first = 0;
  {
    PdModel el(config_of(plate, g, false));
    cut_bonds_crossing(el, std::span(&crack, 1), plate.crack_faces_corrected);
    hold_centre_column_in_x(el, g);
    const Grips gr = grips_of(el, g);
    const double U_ref = 1e-6 * g.h;  // a strain of 1e-6: linear (PMB is geometrically nonlinear)
    grip(el, gr, U_ref);
    const auto r = relax_to_equilibrium(el, 0.1 * opt.tolerance, 20 * opt.max_iterations, reaction_scale(U_ref));
    log("linear solution: " + std::to_string(r.iterations) + " iterations, residual " + fmt(r.residual, 3));
    res.total_iterations += r.iterations;
    nodal_displacement(el, u1x, u1y);
    for (auto* v : {&u1x, &u1y}) for (auto& x : *v) x /= U_ref;
    sigma_per_U = remote_stress(el, gr) / U_ref;
    PdModel probe(config_of(plate, g, true));
    U_first = probe.critical_stretch() / (max_bond_stretch(el) / U_ref);
    res.first_break_Pa = sigma_per_U * U_first;
  }

  // 2. Displacement stepping on the breaking model from the scaled linear solution.
  PdModel m(config_of(plate, g, true));
  res.nodes = m.num_nodes();
  res.bonds = m.num_bonds();
  res.horizon_m = m.horizon_m();
  res.critical_stretch = m.critical_stretch();
  res.precrack_bonds = cut_bonds_crossing(m, std::span(&crack, 1), plate.crack_faces_corrected);
  hold_centre_column_in_x(m, g);
  const Grips grips = grips_of(m, g);
  const double tip_failed = g.a + opt.failure_extension * (g.b - g.a);

  // One level: relax at grip displacement U from the current state (already scaled to U).
  // Failed once the crack ran, or while it kept growing without reaching equilibrium.
  auto level = [&](double U) {
    LoadLevel L;
    grip(m, grips, U);
    m.reset_relaxation();
    const long long broken_start = m.num_broken_bonds();
    long long broken_seen = broken_start;
    const double scale = reaction_scale(U);
    for (L.iterations = 0; L.iterations < opt.max_iterations;) {
      L.residual = m.relax_step() / scale;
      ++L.iterations;
      if (!std::isfinite(L.residual)) throw structure::NumericalFailure("griffith: non-finite residual at U = " + fmt(U) + " m");
      if (L.iterations > 1 && L.residual < opt.tolerance) { L.converged = true; break; }
      if (L.iterations % 200 == 0) {
        const long long b = m.num_broken_bonds();
        if (b != broken_seen) {
          broken_seen = b;
          if (crack_tip(m, g.a) > tip_failed) break;
        }
      }
    }
    L.stress_Pa = remote_stress(m, grips);
    L.broken = m.num_broken_bonds() - res.precrack_bonds;
    L.tip_x_m = crack_tip(m, g.a);
    L.failed = L.tip_x_m > tip_failed || (!L.converged && m.num_broken_bonds() > broken_start);
    res.total_iterations += L.iterations;
    res.levels.push_back(L);
    log("  U " + fmt(U) + " m, sigma " + fmt(L.stress_Pa) + " Pa (" + fmt(L.stress_Pa / res.lefm_tada_Pa, 4) +
        " LEFM): " + std::to_string(L.iterations) + " it, res " + fmt(L.residual, 2) + ", broken " +
        std::to_string(L.broken) + ", tip " + fmt(L.tip_x_m / g.a, 4) + " a" + (L.failed ? "  FAILED" : ""));
    return L;
  };

  for (std::size_t i = 0; i < u1x.size(); ++i) { u1x[i] *= U_first; u1y[i] *= U_first; }
  set_nodal_displacement(m, u1x, u1y);
  double U = U_first, U_stable = 0, U_failed = 0, peak = 0;
  structure::PdState stable_state = m.save_state();
  for (int k = 0; k < 200; ++k) {
    const LoadLevel L = level(U);
    if (L.failed) { U_failed = U; break; }
    U_stable = U;
    peak = std::max(peak, L.stress_Pa);
    stable_state = m.save_state();
    scale_displacement(m, opt.step_ratio);
    U *= opt.step_ratio;
  }
  if (U_failed == 0) throw std::runtime_error("griffith: the plate did not fail within 200 load levels");
  if (U_stable == 0) {  // failed at the first break already: start the bracket from the linear state
    U_stable = U_failed / opt.step_ratio;
    m.restore_state(stable_state);
    scale_displacement(m, 1.0 / opt.step_ratio);
    stable_state = m.save_state();
  }
  for (int k = 0; k < opt.bisections; ++k) {
    const double mid = 0.5 * (U_stable + U_failed);
    m.restore_state(stable_state);
    scale_displacement(m, mid / U_stable);
    const LoadLevel L = level(mid);
    if (L.failed) U_failed = mid;
    else { U_stable = mid; peak = std::max(peak, L.stress_Pa); stable_state = m.save_state(); }
  }
  // The failure stress: the largest remote stress of an equilibrium state; the bracket's upper
  // end is the linear-elastic stress at the first grip displacement that failed.
  res.failure_Pa = peak;
  res.bracket_lo_Pa = peak;
  res.bracket_hi_Pa = std::max(peak, sigma_per_U * U_failed);
  res.wall_s = now_s() - t0;
  return res;
}

SneddonResult run_sneddon(const CentreCrackPlate& plate, double p, double tolerance, long max_iterations) {
  const double t0 = now_s();
  SneddonResult res;
  res.plate = plate;
  res.pressure_Pa = p;
  const PlateGeometry g = geometry_of(plate);
  res.dx_m = g.dx; res.a_m = g.a; res.b_m = g.b; res.h_m = g.h;
  PdModel m(config_of(plate, g, false));
  res.nodes = m.num_nodes();
  const CrackSegment crack = centre_crack(g);
  cut_bonds_crossing(m, std::span(&crack, 1), plate.crack_faces_corrected);
  hold_centre_column_in_x(m, g);
  // Face nodes: the rows next to the crack line, |x| < a; pressure p as ±p/Δx (force p Δx t per node).
  const double lo_u[2]{-g.a, 0.0}, hi_u[2]{g.a, g.dx}, lo_l[2]{-g.a, -g.dx}, hi_l[2]{g.a, 0.0};
  const auto upper = m.nodes_in_box(lo_u, hi_u), lower = m.nodes_in_box(lo_l, hi_l);
  if (upper.size() != lower.size() || upper.size() != std::size_t(2 * plate.crack_cells + 1))
    throw std::logic_error("sneddon: unexpected crack face rows");
  m.add_body_force(upper, 0.0, p / g.dx);
  m.add_body_force(lower, 0.0, -p / g.dx);
  const auto r = relax_to_equilibrium(m, tolerance, max_iterations);
  res.iterations = r.iterations;
  res.residual = r.residual;
  for (std::size_t k = 0; k < upper.size(); ++k) {  // rows are ordered by x
    res.x_m.push_back(m.ref_x(upper[k]));
    res.opening_m.push_back(m.uy(upper[k]) - m.uy(lower[k]));
    if (std::abs(m.ref_x(upper[k])) < 0.25 * g.dx) res.opening_mid_m = res.opening_m.back();
  }
  const double E = plate.youngs_modulus_Pa;
  res.sneddon_mid_m = sneddon_opening_m(p, E, g.a, 0.0);
  res.tada_mid_m = res.sneddon_mid_m * tada_opening_factor(g.a / g.b);
  res.wall_s = now_s() - t0;
  return res;
}

}  // namespace fsi::fracture
