// The explicit step's stability limit from the lattice's own highest frequency.
//
// Velocity Verlet is stable for ω_max Δt < 2 and the low-storage RK3 for ω_max Δt < √3, where
// ω_max² is the largest eigenvalue of the linearised equations of motion ρ ü = −K u (seed eq.
// 2.10; damping c_d/ρ ≪ ω_max does not move it). The Silling–Askari bound (2005, eq. 8) replaces
// ω_max² by 2 max_i Σ_j C_ij/ρ (Gershgorin), which on a δ = 3Δx family is 1.7–2.8× too small in
// Δt (docs/structure.md, "Stability"). Here ω_max² comes from power iteration on u ↦ −f(u)/ρ at
// a small displacement about the reference state, with the scene's constraints homogeneous
// (clamped components fixed at 0, an antisymmetric clamp following its mirror), on a copy of the
// model so the caller's state is untouched.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fsi/structure/pd_model.hpp"

namespace fsi::structure {

double PdModel::max_eigenvalue_per_density() const {
  if (spectral_lambda_ > 0) return spectral_lambda_;
  PdModel m(*this);  // a scratch copy: the kernels write forces (and would break bonds)
  m.set_stretch_limit(0);
  const int ns = m.ns_;
  std::vector<double> wx(ns, 0.0), wy(ns, 0.0);
  std::vector<std::uint8_t> free_x(ns, 0), free_y(ns, 0);
  for (int g : m.site_of_) free_x[g] = free_y[g] = 1;
  for (std::size_t c = 0; c < m.c_site_.size(); ++c) {
    if (m.c_fix_x_[c]) free_x[m.c_site_[c]] = 0;
    if (m.c_fix_y_[c]) free_y[m.c_site_[c]] = 0;
  }
  for (int g : m.mirror_site_) free_x[g] = free_y[g] = 0;
  // A fixed pseudo-random start (a 64-bit LCG: the same on every platform), no component zero.
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return 0.5 + double(state >> 11) * 0x1.0p-53;  // (0.5, 1.5)
  };
  for (int g : m.site_of_) {
    wx[g] = free_x[g] ? (next() - 1.0 + (g % 2 ? 0.3 : -0.3)) : 0.0;
    wy[g] = free_y[g] ? (next() - 1.0 + (g % 3 ? 0.3 : -0.3)) : 0.0;
  }
  const double amplitude = 1e-6 * m.lat_.dx_m;  // the largest displacement: linear to round-off
  const double rho = cfg_.density_kg_m3;
  double lambda = 0, previous = 0;
  constexpr int max_iterations = 4000, check_every = 25;
  for (int it = 1; it <= max_iterations; ++it) {
    double ww = 0;
    for (int g : m.site_of_) ww += wx[g] * wx[g] + wy[g] * wy[g];
    if (!(ww > 0)) break;
    const double unit = 1.0 / std::sqrt(ww);  // |w| = 1
    double wmax = 0;
    for (int g : m.site_of_) wx[g] *= unit, wy[g] *= unit, wmax = std::max({wmax, std::fabs(wx[g]), std::fabs(wy[g])});
    ww = 1.0;
    const double s = amplitude / wmax;
    for (int g = 0; g < ns; ++g) m.ux_[g] = s * wx[g], m.uy_[g] = s * wy[g], m.vx_[g] = m.vy_[g] = 0;
    for (std::size_t c = 0; c < m.mirror_site_.size(); ++c)
      m.ux_[m.mirror_site_[c]] = -m.ux_[m.mirror_of_[c]], m.uy_[m.mirror_site_[c]] = -m.uy_[m.mirror_of_[c]];
    m.force_kernel();
    // w ← A w, A = −K/ρ on the free components; the Rayleigh quotient wᵀAw/wᵀw → λ_max
    double wAw = 0;
    for (int g : m.site_of_) {
      const double ax = free_x[g] ? -m.fx_[g] / (s * rho) : 0.0, ay = free_y[g] ? -m.fy_[g] / (s * rho) : 0.0;
      wAw += ax * wx[g] + ay * wy[g];
      wx[g] = ax, wy[g] = ay;
    }
    lambda = wAw / ww;
    if (it % check_every == 0) {
      if (it >= 100 && std::fabs(lambda - previous) <= 1e-7 * lambda) break;
      previous = lambda;
    }
  }
  // The Rayleigh quotient approaches λ_max from below; 1 % on top keeps an unconverged tail safe.
  spectral_lambda_ = 1.01 * lambda;
  return spectral_lambda_;
}

double PdModel::stable_dt_spectral() const {
  const double lambda = max_eigenvalue_per_density();
  if (!(lambda > 0)) return stable_dt();
  const double bound = cfg_.integrator == Integrator::rk3_low_storage ? std::sqrt(3.0) : 2.0;
  return bound / std::sqrt(lambda);
}

}  // namespace fsi::structure
