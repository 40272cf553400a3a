#include "core/units.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace fsi::coupler::units {

static bool si(const UnitSystem& u) { return u.kind == UnitSystem::Kind::SI; }

double length_scale_m(const UnitSystem& u) { return si(u) ? 1.0 : u.length_m; }
double velocity_scale_m_s(const UnitSystem& u) { return si(u) ? 1.0 : u.velocity_m_s; }
double time_scale_s(const UnitSystem& u) { return length_scale_m(u) / velocity_scale_m_s(u); }

double force_scale_N(const UnitSystem& fluid, double depth_m) {
  if (si(fluid)) return depth_m;                       // N/m per unit depth * depth
  const double U = fluid.velocity_m_s, L = fluid.length_m;
  return fluid.density_kg_m3 * U * U * L * depth_m;    // seed §4: f* = rho U0^2 / L0, times the area L0^2
}

double volume_scale_m3(const UnitSystem& u, double depth_m) {
  if (si(u)) return 1.0;
  return u.length_m * u.length_m * depth_m;
}

double force_density_scale_N_m3(const UnitSystem& u) {
  if (si(u)) return 1.0;
  return u.density_kg_m3 * u.velocity_m_s * u.velocity_m_s / u.length_m;  // seed §4: f* = rho U0^2 / L0
}

double time_to_si(const UnitSystem& u, double t) { return t * time_scale_s(u); }
double time_from_si(const UnitSystem& u, double t_s) { return t_s / time_scale_s(u); }

static void scale(std::span<const Vec2> in, std::span<Vec2> out, double s) {
  assert(in.size() == out.size());
  for (std::size_t i = 0; i < in.size(); ++i) out[i] = {in[i].x * s, in[i].y * s};
}

void convert_points(const UnitSystem& from, const UnitSystem& to, std::span<const Vec2> in, std::span<Vec2> out) {
  scale(in, out, length_scale_m(from) / length_scale_m(to));
}

void convert_volumes(const UnitSystem& from, double from_depth_m, const UnitSystem& to, double to_depth_m,
                     std::span<const double> in, std::span<double> out) {
  const double s = volume_scale_m3(from, from_depth_m) / volume_scale_m3(to, to_depth_m);
  for (std::size_t i = 0; i < in.size(); ++i) out[i] = in[i] * s;
}

void reaction_forces_N(const UnitSystem& fluid, double depth_m, std::span<const Vec2> marker_forces,
                       std::span<Vec2> forces_N) {
  // the IBM force acts ON THE FLUID; the structure feels its reaction (seed §4)
  scale(marker_forces, forces_N, -force_scale_N(fluid, depth_m));
}

void body_force_density(const UnitSystem& structure, double structure_depth_m, std::span<const Vec2> forces_N,
                        std::span<const double> node_volumes, std::span<Vec2> b) {
  assert(forces_N.size() == node_volumes.size() && b.size() == forces_N.size());
  const double vol_m3 = volume_scale_m3(structure, structure_depth_m);
  const double to_own = 1.0 / force_density_scale_N_m3(structure);
  for (std::size_t i = 0; i < forces_N.size(); ++i) {
    const double inv_dV = to_own / (node_volumes[i] * vol_m3);  // seed §4: b_i = F_l dV_l / dV_i
    b[i] = {forces_N[i].x * inv_dV, forces_N[i].y * inv_dV};
  }
}

void displacements_to_si(const UnitSystem& u, std::span<const Vec2> in, std::span<Vec2> out_m) {
  scale(in, out_m, length_scale_m(u));
}
void displacements_from_si(const UnitSystem& u, std::span<const Vec2> in_m, std::span<Vec2> out) {
  scale(in_m, out, 1.0 / length_scale_m(u));  // seed §4: dX_l = u_i / L0
}
void velocities_to_si(const UnitSystem& u, std::span<const Vec2> in, std::span<Vec2> out_m_s) {
  scale(in, out_m_s, velocity_scale_m_s(u));
}
void velocities_from_si(const UnitSystem& u, std::span<const Vec2> in_m_s, std::span<Vec2> out) {
  scale(in_m_s, out, 1.0 / velocity_scale_m_s(u));
}

// --- fused passes: the same floating-point operations as the composed routines above ---
using proto::not_finite;

bool all_finite(std::span<const Vec2> v) {
  std::uint64_t bad = 0;
  for (const Vec2& x : v) bad |= not_finite(x.x) | not_finite(x.y);
  return bad == 0;
}

// One fused pass: F_i = si(i) (read before out_i is written: in and out may alias), out_i =
// own(i, F_i); the largest |F_i| and whether every out_i is finite.
template <class Si, class Own>
PassResult pass_with_max(std::size_t n, Si si, Own own, std::span<Vec2> out) {
  double max2 = 0.0;
  std::uint64_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 F = si(i);
    max2 = std::max(max2, F.x * F.x + F.y * F.y);
    out[i] = own(i, F);
    bad |= not_finite(out[i].x) | not_finite(out[i].y);
  }
  return {std::sqrt(max2), bad == 0};
}

PassResult reaction_body_force_density(const UnitSystem& fluid, double fluid_depth_m, const UnitSystem& structure,
                                       double structure_depth_m, std::span<const Vec2> marker_forces,
                                       std::span<const double> node_volumes, std::span<Vec2> b) {
  assert(marker_forces.size() == node_volumes.size() && b.size() == marker_forces.size());
  const double s = -force_scale_N(fluid, fluid_depth_m);  // reaction (seed §4)
  const double vol_m3 = volume_scale_m3(structure, structure_depth_m);
  const double to_own = 1.0 / force_density_scale_N_m3(structure);
  return pass_with_max(
      marker_forces.size(), [&](std::size_t i) { return Vec2{marker_forces[i].x * s, marker_forces[i].y * s}; },
      [&](std::size_t i, Vec2 F) {
        const double inv_dV = to_own / (node_volumes[i] * vol_m3);  // seed §4: b_i = F_l dV_l / dV_i
        return Vec2{F.x * inv_dV, F.y * inv_dV};
      },
      b);
}

PassResult body_force_density_max(const UnitSystem& structure, double structure_depth_m, std::span<const Vec2> forces_N,
                                  std::span<const double> node_volumes, std::span<Vec2> b) {
  assert(forces_N.size() == node_volumes.size() && b.size() == forces_N.size());
  const double vol_m3 = volume_scale_m3(structure, structure_depth_m);
  const double to_own = 1.0 / force_density_scale_N_m3(structure);
  return pass_with_max(
      forces_N.size(), [&](std::size_t i) { return forces_N[i]; },  // b may alias forces_N: read before writing
      [&](std::size_t i, Vec2 F) {
        const double inv_dV = to_own / (node_volumes[i] * vol_m3);
        return Vec2{F.x * inv_dV, F.y * inv_dV};
      },
      b);
}

PassResult displacements_between(const UnitSystem& from, const UnitSystem& to, std::span<const Vec2> in, std::span<Vec2> out) {
  assert(in.size() == out.size());
  const double to_m = length_scale_m(from), from_m = 1.0 / length_scale_m(to);  // seed §4: dX_l = u_i / L0
  return pass_with_max(
      in.size(), [&](std::size_t i) { return Vec2{in[i].x * to_m, in[i].y * to_m}; },
      [&](std::size_t, Vec2 u) { return Vec2{u.x * from_m, u.y * from_m}; }, out);
}

PassResult velocities_between(const UnitSystem& from, const UnitSystem& to, std::span<const Vec2> in, std::span<Vec2> out) {
  assert(in.size() == out.size());
  const double to_m_s = velocity_scale_m_s(from), from_m_s = 1.0 / velocity_scale_m_s(to);  // seed §4: U_l = v_i / U0
  std::uint64_t bad = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Vec2 v = in[i];
    out[i] = {v.x * to_m_s * from_m_s, v.y * to_m_s * from_m_s};
    bad |= not_finite(out[i].x) | not_finite(out[i].y);
  }
  return {0.0, bad == 0};
}

}  // namespace fsi::coupler::units
