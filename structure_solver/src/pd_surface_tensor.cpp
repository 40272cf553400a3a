// Tensor surface correction for the 2D plate (PdConfig::surface_correction_method = tensor).
//
// Under a uniform strain ε a PMB bond has s = n·ε·n, so node i's strain energy density is
// W_i = ½ C^i : ε : ε with the discrete, fully symmetric elasticity tensor
//   C^i_abcd = ½ c ΔV Σ_j G_ij β_j |ξ_j| n_a n_b n_c n_d          (half of each bond's energy to i)
// and the continuum (the horizon disk, seed eq. 2.9's calibration) has
//   C_abcd = ½ c ∫_H |ξ| n_a n_b n_c n_d dA,  i.e.  ∫_H |ξ| (nx⁴, nx³ny, nx²ny², nx ny³, ny⁴) dA = (πδ³/4)(1, 0, ⅓, 0, 1).
// The energy method (Madenci & Oterkus 2014) matches two of these five moments (C1111, C2222) and
// leaves C1122 = C1212 at the lattice's value: the bulk's Cauchy ratio is 0.317 at m = 3 instead of
// ⅓, and a surface node's cross moment is off by more, which makes the layer within δ of a free
// surface too stiff in uniaxial stress (first order in δ/h: a strip's bending stiffness +2.0 % at
// h = 20Δx, +0.95 % at 80Δx; tests/structure/study_strip_stiffness.cpp).
//
// Here every node gets its own bond factor, a quartic form in the bond direction,
//   f_i(n) = Σ_p a_ip m_p(n),  m = (nx⁴, nx³ny, nx²ny², nx ny³, ny⁴),
// with the five a_ip chosen so that all five moments of node i equal the continuum's:
//   Σ_q S^i_{p+q} a_iq = T_p,   S^i_k = Σ_j β_j |ξ_j| nx^(8−k) ny^k / Δx² (a Hankel system, 5×5).
// The bond factor is the mean of the two ends, G_ij = ½ (f_i(n) + f_j(n)), symmetric (Newton's
// third law). Because a bond's energy under a uniform strain depends only on its direction, the
// body's total energy under ANY uniform strain is then exact: Σ_bonds ½(f_i + f_j) e = Σ_i Σ_j ½ f_i e.
// This is a bond-based analogue of the position-aware linear solid (PALS; Mitchell, Silling &
// Littlewood, J. Mech. Mater. Struct. 10(5):539, 2015), whose two influence functions vary over
// the body so that points near a free surface respond to uniform deformations as the bulk does. In the bulk f is the same everywhere and the lattice becomes exactly
// isotropic with the nominal ν (⅓ plane stress, ¼ plane strain).
//
// Guard: a node whose exact quartic would make one of its bonds soft (f ≤ ¼ of the bulk factor;
// a corner's quarter family cannot have C1112 = 0 with positive factors) or that has too few
// bonds matches the three even moments only (C1111, C1122, C2222), and failing that takes a
// scalar factor, f_i = (T_0 + T_4)/(S^i_0 + S^i_8) (matching C1111 + C2222).
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "fsi/structure/pd_model.hpp"

namespace fsi::structure {

namespace {
// Solves the symmetric system H a = t, H_pq = S[e_p + e_q] over the monomial exponents e (of ny)
// by Cholesky; false if not positive definite to a relative pivot of 1e-10.
template <int N>
bool solve_moments(const double* S, const int (&e)[N], const double* t, double* a) {
  double L[N][N] = {};
  const double scale = S[0] + S[8] + 1e-300;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) {
      double v = S[e[i] + e[j]];
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
      if (i == j) {
        if (!(v > 1e-10 * scale)) return false;
        L[i][i] = std::sqrt(v);
      } else {
        L[i][j] = v / L[j][j];
      }
    }
  double y[N];
  for (int i = 0; i < N; ++i) {
    double v = t[i];
    for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
    y[i] = v / L[i][i];
  }
  for (int i = N - 1; i >= 0; --i) {
    double v = y[i];
    for (int k = i + 1; k < N; ++k) v -= L[k][i] * a[k];
    a[i] = v / L[i][i];
  }
  return true;
}

std::array<double, 5> quartic_monomials(double nx, double ny) {
  return {nx * nx * nx * nx, nx * nx * nx * ny, nx * nx * ny * ny, nx * ny * ny * ny, ny * ny * ny * ny};
}
}  // namespace

void PdModel::build_surface_correction_tensor() {
  const double dx = lat_.dx_m;
  // Moments S^i_k of every site's intact bonds (both ends of each stored bond), in units of Δx³.
  std::vector<std::array<double, 9>> S(ns_, std::array<double, 9>{});
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    const double nx = o.xi_x / o.length, ny = o.xi_y / o.length, w = o.beta * o.length / dx;
    std::array<double, 9> mk;
    for (int q = 0; q <= 8; ++q) mk[q] = w * std::pow(nx, 8 - q) * std::pow(ny, q);
    for (int g = 0; g < ns_; ++g)
      if (intact_[k][g])
        for (int q = 0; q <= 8; ++q) { S[g][q] += mk[q]; S[g + o.shift][q] += mk[q]; }
  }
  const double m3 = std::pow(delta_ / dx, 3), pi = std::numbers::pi;
  const double T[5] = {pi * m3 / 4, 0.0, pi * m3 / 12, 0.0, pi * m3 / 4};
  // The bulk factor (a full family), the reference for the softness guard.
  double bulk_f = 0;
  {
    std::array<double, 9> Sb{};
    for (const auto& o : off_) {  // the full family is the half family and its mirror −ξ
      const double nx = o.xi_x / o.length, ny = o.xi_y / o.length, w = o.beta * o.length / dx;
      for (int q = 0; q <= 8; ++q) Sb[q] += 2 * w * std::pow(nx, 8 - q) * std::pow(ny, q);
    }
    bulk_f = (T[0] + T[4]) / (Sb[0] + Sb[8]);
  }
  // Stage 0: all five moments. Stage 1 (a node whose exact tensor needs a soft or negative bond:
  // a corner's quarter family cannot have C1112 = 0 with positive factors): the three even
  // moments C1111, C1122, C2222 only. Stage 2: the scalar factor.
  std::vector<std::array<double, 5>> a(ns_, std::array<double, 5>{});
  std::vector<std::uint8_t> stage(ns_, 0);
  auto fit = [&](int g) {
    a[g] = {};
    if (stage[g] == 0) {
      static constexpr int e5[5] = {0, 1, 2, 3, 4};
      if (solve_moments(S[g].data(), e5, T, a[g].data())) return;
      stage[g] = 1;
    }
    if (stage[g] == 1) {
      static constexpr int e3[3] = {0, 2, 4};
      const double t3[3] = {T[0], T[2], T[4]};
      double a3[3];
      if (solve_moments(S[g].data(), e3, t3, a3)) { a[g] = {a3[0], 0.0, a3[1], 0.0, a3[2]}; return; }
      stage[g] = 2;
    }
    const double f = (T[0] + T[4]) / (S[g][0] + S[g][8]);
    a[g] = {f, 0.0, 2 * f, 0.0, f};  // f (nx² + ny²)² = f
  };
  for (int g = 0; g < ns_; ++g)
    if (present_[g] && S[g][0] + S[g][8] > 0) fit(g);
  // Softness guard over each node's bonds: step down a stage and refit until every bond is stiff.
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t k = 0; k < off_.size(); ++k) {
      const auto& o = off_[k];
      const auto mq = quartic_monomials(o.xi_x / o.length, o.xi_y / o.length);
      for (int g = 0; g < ns_; ++g) {
        if (!intact_[k][g]) continue;
        for (const long s : {long(g), g + o.shift}) {
          if (stage[s] == 2) continue;
          double f = 0;
          for (int p = 0; p < 5; ++p) f += a[s][p] * mq[p];
          if (!(f > 0.25 * bulk_f)) { ++stage[s]; fit(int(s)); changed = true; }
        }
      }
    }
  }
  long n_scalar = 0;
  for (int g = 0; g < ns_; ++g) n_scalar += stage[g] > 0;
  surface_scalar_nodes_ = n_scalar;
  corr_.assign(off_.size(), std::vector<float>(ns_, 0.0f));
  for (std::size_t k = 0; k < off_.size(); ++k) {
    const auto& o = off_[k];
    const auto mq = quartic_monomials(o.xi_x / o.length, o.xi_y / o.length);
    for (int g = 0; g < ns_; ++g) {
      if (!intact_[k][g]) continue;
      const long h = g + o.shift;
      double fi = 0, fj = 0;
      for (int p = 0; p < 5; ++p) { fi += a[g][p] * mq[p]; fj += a[h][p] * mq[p]; }
      corr_[k][g] = float(0.5 * (fi + fj));
    }
  }
}

}  // namespace fsi::structure
