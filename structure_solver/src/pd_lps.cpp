// The linear peridynamic solid on PdModel's lattice: see pd_lps.hpp for the equations.
#include "fsi/structure/pd_lps.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fsi/structure/pd_model.hpp"
#include "pd_bond.hpp"

namespace fsi::structure {

namespace {
// cos 4φ of the bond direction n = (cos φ, sin φ): 8 n_x⁴ − 8 n_x² + 1.
double cos4phi(double nx) { return 8 * nx * nx * nx * nx - 8 * nx * nx + 1; }
}  // namespace

LpsKernel::LpsKernel(const PdModel& M) {
  const auto& c = M.cfg_;
  if (c.dimension == Dimension::chain_1d)
    throw std::invalid_argument("model = \"lps\" is a 2D model (plane_strain or plane_stress); a 1D chain uses model = \"pmb\"");
  const double E = c.youngs_modulus_Pa, nu = c.poisson_ratio;
  if (!(nu > -1.0 && nu < 0.5))
    throw std::invalid_argument("poisson_ratio = " + std::to_string(nu) + " is out of range for model = \"lps\": accepted -1 < nu < 0.5");
  if (c.fracture && !(c.critical_stretch > 0))
    throw std::invalid_argument("model = \"lps\" breaks bonds at critical_stretch: give critical_stretch > 0 "
                                "(the fracture_energy_J_m2 calibration is PMB's)");
  // 2D moduli (Le, Silling & Bobaru 2014, eqs. 14, 20).
  mu_ = E / (2 * (1 + nu));
  kappa_ = c.dimension == Dimension::plane_strain ? E / (2 * (1 + nu) * (1 - 2 * nu)) : E / (2 * (1 - nu));
  // Lattice quadrature: γ so that Σ ω|ξ|²β cos 4φ = 0 over the bulk family (pd_lps.hpp).
  double s1 = 0, s2 = 0;
  for (const auto& o : M.off_) {
    const double w = o.beta * o.length * o.length, q = cos4phi(o.xi_x / o.length);
    s1 += w * q;
    s2 += w * q * q;
  }
  gamma_ = s2 > 0 ? -s1 / s2 : 0.0;
  for (const auto& o : M.off_) omega_.push_back(1.0 + gamma_ * cos4phi(o.xi_x / o.length));
  const int ns = M.ns_;
  for (auto* v : {&m_, &theta_, &P_, &Q_, &S_, &k11_, &k12_, &k22_, &a11_, &a12_, &a21_, &a22_, &g11_, &g12_, &g21_, &g22_}) v->assign(ns, 0.0);
  actual_family_ = c.surface_correction;
  weighted_volume(M, m_bulk_);
  if (!actual_family_) {  // the uncorrected model: every node gets the bulk family's m
    double m_max = 0;
    for (double v : m_bulk_) m_max = std::max(m_max, v);
    std::fill(m_bulk_.begin(), m_bulk_.end(), m_max);
  }
}

void LpsKernel::weighted_volume(const PdModel& M, std::vector<double>& m) const {
  m.assign(M.ns_, 0.0);
  for (std::size_t k = 0; k < M.off_.size(); ++k) {
    const auto& o = M.off_[k];
    const double w = omega_[k] * o.beta * M.dV_ * o.length * o.length;
    const auto& mask = M.intact_[k];
    for (int g = 0; g < M.ns_; ++g)
      if (mask[g]) { m[g] += w; m[g + o.shift] += w; }
  }
}

long LpsKernel::forces(PdModel& M) { return M.cfg_.fracture ? forces_impl<true>(M) : forces_impl<false>(M); }

// Pass 1 of the kernel and of the energy: per site the family sums over the intact bonds,
//   S = Σ ω|ξ| e βΔV,  m = Σ ω|ξ|² βΔV,  K = Σ ω ξ⊗ξ βΔV,  A = Σ ω (ξ+η)⊗ξ βΔV,
// and from them θ = det F − 1 with F = A K⁻¹ (pd_lps.hpp). Bonds beyond s0 break here (Fracture).
template <bool Fracture>
long LpsKernel::family_sums(PdModel& M) {
  const int ns = M.ns_;
  const double dV = M.dV_;
  const double* ux = M.ux_.data();
  const double* uy = M.uy_.data();
  for (auto* v : {&S_, &m_, &k11_, &k12_, &k22_, &a11_, &a12_, &a21_, &a22_}) std::fill(v->begin(), v->end(), 0.0);
  long flags = 0;
  for (std::size_t k = 0; k < M.off_.size(); ++k) {
    const auto& o = M.off_[k];
    std::uint8_t* mask = M.intact_[k].data();
    const double w = omega_[k] * o.beta * dV, L = o.length, X = o.xi_x, Y = o.xi_y;
    const long g_lo = std::max(0L, -o.shift), g_hi = std::min(long(ns), long(ns) - o.shift);
    constexpr long chunk = 1024;
    double v[9][chunk];
    double* acc[9] = {S_.data(), m_.data(), k11_.data(), k12_.data(), k22_.data(), a11_.data(), a12_.data(), a21_.data(), a22_.data()};
    const double* uxj = ux + o.shift;
    const double* uyj = uy + o.shift;
    for (long s0 = g_lo; s0 < g_hi; s0 += chunk) {
      const long s1 = std::min(g_hi, s0 + chunk);
      double r2_max = 0, r2_min = L * L;
#pragma omp simd reduction(max : r2_max) reduction(min : r2_min)
      for (long g = s0; g < s1; ++g) {
        const double ex = X + uxj[g] - ux[g], ey = Y + uyj[g] - uy[g];
        const double r2 = ex * ex + ey * ey;
        const double mu_b = bond_survives_and_track<Fracture>(mask[g], r2, o.crit_r2, L * L, r2_max, r2_min);
        const double b = mu_b * w, e = std::sqrt(r2) - L;
        // (ξ+η)⊗ξ and ξ⊗ξ are even in the bond's direction: the same on both ends
        const long i = g - s0;
        v[0][i] = b * L * e; v[1][i] = b * L * L; v[2][i] = b * X * X; v[3][i] = b * X * Y; v[4][i] = b * Y * Y;
        v[5][i] = b * ex * X; v[6][i] = b * ex * Y; v[7][i] = b * ey * X; v[8][i] = b * ey * Y;
      }
      for (int q = 0; q < 9; ++q) {
        double* ai = acc[q];
        double* aj = acc[q] + o.shift;
        const double* vq = v[q];
#pragma omp simd
        for (long g = s0; g < s1; ++g) ai[g] += vq[g - s0];
#pragma omp simd
        for (long g = s0; g < s1; ++g) aj[g] += vq[g - s0];
      }
      flags += long(!(r2_max <= o.over_r2) | (r2_min < o.under_r2));
    }
  }
  if (!actual_family_) std::copy(m_bulk_.begin(), m_bulk_.end(), m_.begin());
  // Per node: θ, the ordinary coefficients Q = α = 8μ/m, P = −Qθ/2 (t_ij = ω (Q_i e + |ξ| P_i)), and
  // the dilatation's vector coefficient G = C cof(F) K⁻¹ with C = ∂W/∂θ = κ'θ − (α/2)(S − θ m/2).
  for (int g = 0; g < ns; ++g) {
    const double m = m_[g];
    if (!(m > 0)) { theta_[g] = P_[g] = Q_[g] = g11_[g] = g12_[g] = g21_[g] = g22_[g] = 0; continue; }
    const double K11 = k11_[g], K12 = k12_[g], K22 = k22_[g], detK = K11 * K22 - K12 * K12;
    const double alpha = 8 * mu_ / m;
    if (!(detK > 1e-10 * 0.25 * m * m)) {  // a family on one line: the ordinary LPS dilatation
      theta_[g] = 2 * S_[g] / m;
      Q_[g] = alpha; P_[g] = (2 * kappa_ - 4 * mu_) * theta_[g] / m;  // Σ ω e^d |ξ| = 0 here
      g11_[g] = g12_[g] = g21_[g] = g22_[g] = 0;
      continue;
    }
    const double i11 = K22 / detK, i12 = -K12 / detK, i22 = K11 / detK;  // K⁻¹
    const double F11 = a11_[g] * i11 + a12_[g] * i12, F12 = a11_[g] * i12 + a12_[g] * i22;
    const double F21 = a21_[g] * i11 + a22_[g] * i12, F22 = a21_[g] * i12 + a22_[g] * i22;
    const double theta = F11 * F22 - F12 * F21 - 1.0;
    const double C = kappa_ * theta - 0.5 * alpha * (S_[g] - 0.5 * theta * m);
    // cof(F) = J F⁻ᵀ = [[F22, −F21], [−F12, F11]]
    const double c11 = F22, c12 = -F21, c21 = -F12, c22 = F11;
    g11_[g] = C * (c11 * i11 + c12 * i12); g12_[g] = C * (c11 * i12 + c12 * i22);
    g21_[g] = C * (c21 * i11 + c22 * i12); g22_[g] = C * (c21 * i12 + c22 * i22);
    theta_[g] = theta;
    Q_[g] = alpha;
    P_[g] = -0.5 * alpha * theta;
  }
  return flags;
}

template <bool Fracture>
long LpsKernel::forces_impl(PdModel& M) {
  const long flags = family_sums<Fracture>(M);
  const int ns = M.ns_;
  const double dV = M.dV_;
  const double* ux = M.ux_.data();
  const double* uy = M.uy_.data();
  double* fx = M.fx_.data();
  double* fy = M.fy_.data();
  std::fill(M.fx_.begin(), M.fx_.end(), 0.0);
  std::fill(M.fy_.begin(), M.fy_.end(), 0.0);
  const double *P = P_.data(), *Q = Q_.data(), *G11 = g11_.data(), *G12 = g12_.data(), *G21 = g21_.data(), *G22 = g22_.data();
  constexpr long chunk = 4096;
  double ta[chunk], tb[chunk];
  // Pass 2: on i, ωβΔV [ (t_ij + t_ji) (ξ+η)/|ξ+η| + (G_i + G_j) ξ ]; the opposite on j.
  for (std::size_t k = 0; k < M.off_.size(); ++k) {
    const auto& o = M.off_[k];
    const std::uint8_t* mask = M.intact_[k].data();
    const double w = omega_[k] * o.beta * dV, L = o.length, X = o.xi_x, Y = o.xi_y;
    const long sh = o.shift;
    const long g_lo = std::max(0L, -sh), g_hi = std::min(long(ns), long(ns) - sh);
    const double* uxj = ux + sh;
    const double* uyj = uy + sh;
    double* fxj = fx + sh;
    double* fyj = fy + sh;
    for (long s0 = g_lo; s0 < g_hi; s0 += chunk) {
      const long s1 = std::min(g_hi, s0 + chunk);
#pragma omp simd
      for (long g = s0; g < s1; ++g) {
        const double ex = X + uxj[g] - ux[g], ey = Y + uyj[g] - uy[g];
        const double r = std::sqrt(ex * ex + ey * ey);
        const double b = double(mask[g]) * w;
        const double t = b * (L * (P[g] + P[g + sh]) + (Q[g] + Q[g + sh]) * (r - L)) / r;
        const double gx = b * ((G11[g] + G11[g + sh]) * X + (G12[g] + G12[g + sh]) * Y);
        const double gy = b * ((G21[g] + G21[g + sh]) * X + (G22[g] + G22[g + sh]) * Y);
        ta[g - s0] = t * ex + gx;
        tb[g - s0] = t * ey + gy;
        fx[g] += ta[g - s0];
        fy[g] += tb[g - s0];
      }
#pragma omp simd
      for (long g = s0; g < s1; ++g) {
        fxj[g] -= ta[g - s0];
        fyj[g] -= tb[g - s0];
      }
    }
  }
  return flags;
}

template <class F>
void LpsKernel::for_each_intact_bond(const PdModel& M, F&& f) const {
  for (std::size_t k = 0; k < M.off_.size(); ++k) {
    const auto& o = M.off_[k];
    const double b = omega_[k] * o.beta * M.dV_;
    for (int g = 0; g < M.ns_; ++g)
      if (M.intact_[k][g]) f(o, b, g, long(g + o.shift));
  }
}

std::vector<double> LpsKernel::strain_energy_density_J_m3(const PdModel& M) const {
  auto& self = const_cast<LpsKernel&>(*this);   // scratch arrays only; no bond breaks (fracture off here)
  auto& model = const_cast<PdModel&>(M);
  self.family_sums<false>(model);
  const int ns = M.ns_;
  std::vector<double> dev(ns, 0.0);
  for_each_intact_bond(M, [&](const auto& o, double w, int g, long h) {
    const double ex = o.xi_x + M.ux_[h] - M.ux_[g], ey = o.xi_y + M.uy_[h] - M.uy_[g];
    const double e = std::sqrt(ex * ex + ey * ey) - o.length;
    const double eg = e - 0.5 * theta_[g] * o.length, eh = e - 0.5 * theta_[h] * o.length;  // e^d at each end
    dev[g] += w * eg * eg, dev[h] += w * eh * eh;
  });
  std::vector<double> W(M.num_nodes(), 0.0);
  for (int n = 0; n < M.num_nodes(); ++n) {
    const int g = M.site_of_[n];
    W[n] = 0.5 * kappa_ * theta_[g] * theta_[g] + (m_[g] > 0 ? 0.5 * (8 * mu_ / m_[g]) * dev[g] : 0.0);
  }
  return W;
}

double LpsKernel::strain_energy_J(const PdModel& M) const {
  double e = 0;
  for (double w : strain_energy_density_J_m3(M)) e += w * M.dV_;
  return e;
}

// Linearised about the reference (e ≈ n·(u_j − u_i)); b_ij = ω β ΔV, S_i = Σ_j b_ij |ξ|,
// p_i = (2κ' − 4μ)/m_i. Row sums of the 2×2 blocks' norms:
//   deviatoric  2 Σ_j b_ij (Q_i + Q_j);  dilatation |p_i| S_i · 4S_i/m_i + Σ_j b_ij |ξ| |p_j| 4S_j/m_j.
double LpsKernel::max_row_stiffness(const PdModel& M) const {
  const int ns = M.ns_;
  std::vector<double> m, S(ns, 0.0), row(ns, 0.0);
  weighted_volume(M, m);
  if (!actual_family_) m = m_bulk_;
  for_each_intact_bond(M, [&](const auto& o, double b, int g, long h) { S[g] += b * o.length, S[h] += b * o.length; });
  const double kd = 2 * kappa_ + 4 * mu_;  // dilatation through det F (and its e^d coupling): |∂C/∂θ| ≤ κ' + 2μ
  auto p = [&](long g) { return m[g] > 0 ? kd / m[g] : 0.0; };
  auto Qs = [&](long g) { return m[g] > 0 ? 8 * mu_ / m[g] : 0.0; };
  for (int g = 0; g < ns; ++g)
    if (m[g] > 0) row[g] += p(g) * 4 * S[g] * S[g] / m[g];
  for_each_intact_bond(M, [&](const auto& o, double b, int g, long h) {
    const double dev = 2 * b * (Qs(g) + Qs(h));
    row[g] += dev + b * o.length * p(h) * 4 * S[h] / m[h];
    row[h] += dev + b * o.length * p(g) * 4 * S[g] / m[g];
  });
  return 0.5 * *std::max_element(row.begin(), row.end());
}

}  // namespace fsi::structure
