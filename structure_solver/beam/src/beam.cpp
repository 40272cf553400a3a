#include "fsi/beam/beam.hpp"

#include <io/io.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace fsi::beam {

namespace {

// Angle wrapped to (−π, π].
double wrap_angle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The section rotation R(θ) applied to a.
Vec2 rotate(double theta, const Vec2& a) {
  const double c = std::cos(theta), s = std::sin(theta);
  return {c * a.x() - s * a.y(), s * a.x() + c * a.y()};
}

Vec2 perp(const Vec2& a) { return {-a.y(), a.x()}; }  // e_z × a

using io::fmt;  // 6 significant digits, for messages

}  // namespace

Integrator Integrator::generalized_alpha(double rho_inf) {
  if (!(rho_inf >= 0.0 && rho_inf <= 1.0))
    throw std::invalid_argument("generalised-alpha: rho_inf = " + fmt(rho_inf) + " is outside [0, 1]");
  // Chung & Hulbert 1993, eqs. 25 and 17: second order, unconditionally stable, ρ∞ at ωΔt → ∞.
  Integrator g;
  g.alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
  g.alpha_f = rho_inf / (rho_inf + 1.0);
  g.gamma = 0.5 - g.alpha_m + g.alpha_f;
  g.beta = 0.25 * (1.0 - g.alpha_m + g.alpha_f) * (1.0 - g.alpha_m + g.alpha_f);
  return g;
}

// ---------------------------------------------------------------------------------------------
// Model
// ---------------------------------------------------------------------------------------------

BeamModel::BeamModel(const Geometry& g, const Material& m, int elements, const Damping& damping)
    : geo_(g), mat_(m), damp_(damping), n_el_(elements) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("beam: " + what);
  };
  need(elements >= 1, "elements = " + std::to_string(elements) + " must be at least 1");
  need(g.length_m > 0 && g.thickness_m > 0 && g.depth_m > 0,
       "length, thickness and depth must be positive (got " + fmt(g.length_m) + ", " + fmt(g.thickness_m) + ", " +
           fmt(g.depth_m) + " m)");
  need(g.direction.norm() > 0, "direction must be a non-zero vector");
  need(m.youngs_modulus_Pa > 0 && m.density_kg_m3 > 0, "Young's modulus and density must be positive");
  need(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5, "Poisson's ratio must lie in (−1, 0.5)");
  need(damping.c_d_N_s_m4 >= 0 && damping.rayleigh_alpha_1_s >= 0 && damping.rayleigh_beta_s >= 0,
       "damping coefficients must be non-negative");

  dir_ = g.direction.normalized();
  beta0_ = std::atan2(dir_.y(), dir_.x());
  L0_ = g.length_m / elements;

  const double A = g.depth_m * g.thickness_m;
  const double I = g.depth_m * std::pow(g.thickness_m, 3) / 12.0;
  const double E = m.bending_modulus_Pa();
  sec_.EA = E * A;
  sec_.EI = E * I;
  sec_.GA_s = m.timoshenko ? (5.0 / 6.0) * m.shear_modulus_Pa() * A : std::numeric_limits<double>::infinity();
  sec_.rhoA = m.density_kg_m3 * A;
  sec_.rhoI = m.density_kg_m3 * I;

  // Clamped root: node 0 fixed in u_x, u_y, θ.
  free_index_.assign(dofs(), -1);
  n_free_ = 0;
  for (int k = 3; k < dofs(); ++k) free_index_[k] = n_free_++;

  // Constant element mass, linear interpolation: ρA L0/6 [2 1; 1 2] per translation, ρI L0/6 [2 1; 1 2]
  // for the rotation. Frame-invariant (isotropic in translation), so constant under large rotation.
  std::vector<Eigen::Triplet<double>> tm;
  for (int e = 0; e < n_el_; ++e) {
    const double mt = sec_.rhoA * L0_ / 6.0, mr = sec_.rhoI * L0_ / 6.0;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double w = (a == b) ? 2.0 : 1.0;
        for (int k = 0; k < 3; ++k) tm.emplace_back(3 * (e + a) + k, 3 * (e + b) + k, w * (k < 2 ? mt : mr));
      }
  }
  mass_.resize(dofs(), dofs());
  mass_.setFromTriplets(tm.begin(), tm.end());
  std::vector<Eigen::Triplet<double>> tf;
  for (int k = 0; k < mass_.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(mass_, k); it; ++it)
      if (free_index_[it.row()] >= 0 && free_index_[it.col()] >= 0)
        tf.emplace_back(free_index_[it.row()], free_index_[it.col()], it.value());
  mass_free_.resize(n_free_, n_free_);
  mass_free_.setFromTriplets(tf.begin(), tf.end());

  // Surface: face +n0 root → tip, the tip face (cap) from +n0 to −n0, then face −n0 tip → root: the
  // body's outline, sampled no coarser than the element length everywhere (a fluid places its
  // markers along it). The cap points ride on the tip node's section (offset along n0); the tip
  // node's tributary volume 0.5 L0 t depth is shared equally by its 2 + m points, so the volumes
  // still sum to the beam's volume.
  const double half_t = 0.5 * g.thickness_m;
  const int cap = std::max(0, int(std::ceil(g.thickness_m / L0_ - 1e-9)) - 1);  // interior cap points
  auto face_volume = [&](int i) {
    if (i == n_el_) return 0.5 * L0_ * g.thickness_m * g.depth_m / double(2 + cap);
    return (i == 0 ? 0.5 * L0_ : L0_) * half_t * g.depth_m;
  };
  for (int i = 0; i <= n_el_; ++i) surface_.push_back({i, +half_t, face_volume(i)});
  for (int j = 1; j <= cap; ++j)
    surface_.push_back({n_el_, half_t - g.thickness_m * double(j) / double(cap + 1), face_volume(n_el_)});
  for (int i = n_el_; i >= 0; --i) surface_.push_back({i, -half_t, face_volume(i)});
}

Vec2 BeamModel::reference_node(int i) const { return geo_.root_m + (i * L0_) * dir_; }

Vec2 BeamModel::reference_surface_point(int k) const {
  const auto& p = surface_[k];
  return reference_node(p.node) + p.offset_m * normal0();
}

double BeamModel::mass_coef_damping() const {
  return damp_.c_d_N_s_m4 / mat_.density_kg_m3 + damp_.rayleigh_alpha_1_s;
}

Eigen::Matrix3d BeamModel::local_stiffness(double L0) const {
  // Local stiffness in (u_l, θ̄1, θ̄2): EA/L0 axially; bending EI/(L0(1+φ)) [4+φ 2−φ; 2−φ 4+φ] with
  // φ = 12 EI/(κGA L0²) (φ = 0: Euler–Bernoulli; Przemieniecki 1968, §5.6).
  const double phi = std::isfinite(sec_.GA_s) ? 12.0 * sec_.EI / (sec_.GA_s * L0 * L0) : 0.0;
  const double kb = sec_.EI / (L0 * (1.0 + phi));
  Eigen::Matrix3d K = Eigen::Matrix3d::Zero();
  K(0, 0) = sec_.EA / L0;
  K(1, 1) = K(2, 2) = kb * (4.0 + phi);
  K(1, 2) = K(2, 1) = kb * (2.0 - phi);
  return K;
}

BeamModel::ElementKinematics BeamModel::kinematics(const Vec& d, int e) const {
  ElementKinematics k;
  const int i = 3 * e, j = 3 * (e + 1);
  k.L0 = L0_;
  // Current chord x21 = X21 + u2 − u1 (Crisfield eq. 7.36).
  const Vec2 x21 = L0_ * dir_ + Vec2(d[j] - d[i], d[j + 1] - d[i + 1]);
  k.Ln = x21.norm();
  if (!(k.Ln > 1e-12 * L0_))
    throw NumericalError("beam: element " + std::to_string(e) + " has collapsed (current length " + fmt(k.Ln) +
                         " m); the load or the time step is too large");
  k.c = x21.x() / k.Ln;
  k.s = x21.y() / k.Ln;
  const double beta = std::atan2(k.s, k.c);
  // Local deformations: stretch and the end rotations relative to the rotated chord (eq. 7.37).
  k.dl[0] = (k.Ln * k.Ln - L0_ * L0_) / (k.Ln + L0_);
  k.dl[1] = wrap_angle(d[i + 2] + beta0_ - beta);
  k.dl[2] = wrap_angle(d[j + 2] + beta0_ - beta);
  // B: δ(u_l, θ̄1, θ̄2) = B δ(u1, w1, θ1, u2, w2, θ2) (eq. 7.39).
  const double c = k.c, s = k.s, L = k.Ln;
  k.B << -c, -s, 0, c, s, 0,
         -s / L, c / L, 1, s / L, -c / L, 0,
         -s / L, c / L, 0, s / L, -c / L, 1;
  return k;
}

void BeamModel::internal_force(const Vec& d, Vec& f) const {
  f.setZero(dofs());
  const Eigen::Matrix3d Kl = local_stiffness(L0_);
  for (int e = 0; e < n_el_; ++e) {
    const auto k = kinematics(d, e);
    const Eigen::Vector3d q = Kl * k.dl;  // (N, M1, M2)
    f.segment<6>(3 * e) += k.B.transpose() * q;  // f_e = Bᵀ q (eq. 7.40)
  }
}

void BeamModel::damping_force(const Vec& d, const Vec& v, Vec& f) const {
  // Mass-proportional part: (c_d/ρ + α_R) M v; stiffness part β_R Bᵀ K_l B v (local rates only).
  f.noalias() = mass_ * v;
  f *= mass_coef_damping();
  if (damp_.rayleigh_beta_s > 0) {
    const Eigen::Matrix3d Kl = local_stiffness(L0_);
    for (int e = 0; e < n_el_; ++e) {
      const auto k = kinematics(d, e);
      f.segment<6>(3 * e) += damp_.rayleigh_beta_s * (k.B.transpose() * (Kl * (k.B * v.segment<6>(3 * e))));
    }
  }
}

double BeamModel::strain_energy(const Vec& d) const {
  const Eigen::Matrix3d Kl = local_stiffness(L0_);
  double U = 0;
  for (int e = 0; e < n_el_; ++e) {
    const auto k = kinematics(d, e);
    U += 0.5 * k.dl.dot(Kl * k.dl);
  }
  return U;
}

void BeamModel::set_surface_body_force(std::span<const Vec2> b_N_m3) {
  if (b_N_m3.empty()) { surface_force_N_.clear(); return; }
  if (b_N_m3.size() != surface_.size())
    throw std::invalid_argument("beam: " + std::to_string(b_N_m3.size()) + " surface body forces given for " +
                                std::to_string(surface_.size()) + " surface points");
  surface_force_N_.resize(surface_.size());
  for (std::size_t k = 0; k < surface_.size(); ++k) surface_force_N_[k] = b_N_m3[k] * surface_[k].volume_m3;
}

void BeamModel::set_surface_force(std::span<const Vec2> f_N) {
  if (f_N.empty()) { surface_force_N_.clear(); return; }
  if (f_N.size() != surface_.size())
    throw std::invalid_argument("beam: " + std::to_string(f_N.size()) + " surface forces given for " +
                                std::to_string(surface_.size()) + " surface points");
  surface_force_N_.assign(f_N.begin(), f_N.end());
}

void BeamModel::external_force(const Vec& d, Vec& f) const {
  f.setZero(dofs());
  // Tip force on the last node.
  f[dofs() - 3] += tip_force_.x();
  f[dofs() - 2] += tip_force_.y();
  // Uniform dead load q per reference length: q L0/2 per node, end moments ± q⊥ L0²/12 with q⊥ the
  // component normal to the current chord (consistent loads of the local cubic element).
  if (uniform_load_.squaredNorm() > 0) {
    for (int e = 0; e < n_el_; ++e) {
      const int i = 3 * e, j = 3 * (e + 1);
      const Vec2 x21 = L0_ * dir_ + Vec2(d[j] - d[i], d[j + 1] - d[i + 1]);
      const Vec2 t = x21.normalized();
      const double q_perp = perp(t).dot(uniform_load_);
      for (int k = 0; k < 2; ++k) {
        f[i + k] += 0.5 * L0_ * uniform_load_[k];
        f[j + k] += 0.5 * L0_ * uniform_load_[k];
      }
      f[i + 2] += q_perp * L0_ * L0_ / 12.0;
      f[j + 2] -= q_perp * L0_ * L0_ / 12.0;
    }
  }
  // Surface point forces: force on the node, moment r × F with r rotating with the section.
  for (std::size_t k = 0; k < surface_force_N_.size(); ++k) {
    const auto& p = surface_[k];
    const int n = 3 * p.node;
    const Vec2& F = surface_force_N_[k];
    const Vec2 r = rotate(d[n + 2], p.offset_m * normal0());
    f[n] += F.x();
    f[n + 1] += F.y();
    f[n + 2] += r.x() * F.y() - r.y() * F.x();
  }
}

Eigen::SparseMatrix<double> BeamModel::make_free_pattern() const {
  std::vector<Eigen::Triplet<double>> t;
  for (int e = 0; e < n_el_; ++e)
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b) {
        const int fa = free_index_[3 * e + a], fb = free_index_[3 * e + b];
        if (fa >= 0 && fb >= 0) t.emplace_back(fa, fb, 0.0);
      }
  Eigen::SparseMatrix<double> K(n_free_, n_free_);
  K.setFromTriplets(t.begin(), t.end());
  K.makeCompressed();
  return K;
}

void BeamModel::tangent(const Vec& d, const Coefficients& c, Eigen::SparseMatrix<double>& K) const {
  K.coeffs().setZero();
  const Eigen::Matrix3d Kl = local_stiffness(L0_);
  const double cm = c.mass + c.damping * mass_coef_damping();
  for (int e = 0; e < n_el_; ++e) {
    const auto k = kinematics(d, e);
    const Eigen::Vector3d q = Kl * k.dl;
    const double c_ = k.c, s_ = k.s;
    Eigen::Matrix<double, 6, 1> r, z;
    r << -c_, -s_, 0, c_, s_, 0;
    z << s_, -c_, 0, -s_, c_, 0;
    // Co-rotational tangent (Crisfield eq. 7.41): Bᵀ K_l B + N z zᵀ/Ln + (M1 + M2)(r zᵀ + z rᵀ)/Ln².
    Eigen::Matrix<double, 6, 6> Ke = k.B.transpose() * Kl * k.B;
    Ke += (q[0] / k.Ln) * (z * z.transpose());
    Ke += ((q[1] + q[2]) / (k.Ln * k.Ln)) * (r * z.transpose() + z * r.transpose());
    Ke *= c.stiffness;
    if (damp_.rayleigh_beta_s > 0 && c.damping != 0)
      Ke += (c.damping * damp_.rayleigh_beta_s) * (k.B.transpose() * Kl * k.B);
    for (int a = 0; a < 6; ++a) {
      const int fa = free_index_[3 * e + a];
      if (fa < 0) continue;
      for (int b = 0; b < 6; ++b) {
        const int fb = free_index_[3 * e + b];
        if (fb >= 0) K.coeffRef(fa, fb) += Ke(a, b);
      }
    }
  }
  if (cm != 0) {
    for (int k = 0; k < mass_free_.outerSize(); ++k)
      for (Eigen::SparseMatrix<double>::InnerIterator it(mass_free_, k); it; ++it)
        K.coeffRef(it.row(), it.col()) += cm * it.value();
  }
  // Load stiffness of the surface moments: −∂(r × F)/∂θ = r·F (r rotates with the section).
  if (c.load != 0) {
    for (std::size_t k = 0; k < surface_force_N_.size(); ++k) {
      const auto& p = surface_[k];
      const int fi = free_index_[3 * p.node + 2];
      if (fi < 0) continue;
      const Vec2 r = rotate(d[3 * p.node + 2], p.offset_m * normal0());
      K.coeffRef(fi, fi) += c.load * r.dot(surface_force_N_[k]);
    }
  }
}

void BeamModel::free_part(const Vec& full, Vec& out) const {
  out.resize(n_free_);
  for (int k = 0; k < dofs(); ++k)
    if (free_index_[k] >= 0) out[free_index_[k]] = full[k];
}

Vec BeamModel::free_part(const Vec& full) const {
  Vec out;
  free_part(full, out);
  return out;
}

void BeamModel::add_free(const Vec& dx_free, Vec& full, double scale) const {
  for (int k = 0; k < dofs(); ++k)
    if (free_index_[k] >= 0) full[k] += scale * dx_free[free_index_[k]];
}

Eigen::MatrixXd BeamModel::linear_stiffness_free() const {
  Eigen::SparseMatrix<double> K = make_free_pattern();
  tangent(Vec::Zero(dofs()), {1.0, 0.0, 0.0, 0.0}, K);
  return Eigen::MatrixXd(K);
}

Eigen::MatrixXd BeamModel::mass_free() const { return Eigen::MatrixXd(mass_free_); }

std::vector<double> BeamModel::natural_frequencies_hz(int count) const {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(linear_stiffness_free(), mass_free());
  if (es.info() != Eigen::Success) throw NumericalError("beam: modal analysis failed");
  std::vector<double> f;
  for (int k = 0; k < std::min<int>(count, n_free_); ++k)
    f.push_back(std::sqrt(std::max(0.0, es.eigenvalues()[k])) / (2.0 * std::numbers::pi));
  return f;
}

void BeamModel::surface_positions(const Vec& d, std::vector<Vec2>& x) const {
  x.resize(surface_.size());
  for (std::size_t k = 0; k < surface_.size(); ++k) {
    const auto& p = surface_[k];
    const int n = 3 * p.node;
    // Rigid cross-section: x = X_node + u_node + R(θ) (offset n0).
    x[k] = reference_node(p.node) + Vec2(d[n], d[n + 1]) + rotate(d[n + 2], p.offset_m * normal0());
  }
}

void BeamModel::surface_displacements(const Vec& d, std::vector<Vec2>& u) const {
  surface_positions(d, u);
  for (std::size_t k = 0; k < surface_.size(); ++k) u[k] -= reference_surface_point(int(k));
}

void BeamModel::surface_velocities(const Vec& d, const Vec& v, std::vector<Vec2>& w) const {
  w.resize(surface_.size());
  for (std::size_t k = 0; k < surface_.size(); ++k) {
    const auto& p = surface_[k];
    const int n = 3 * p.node;
    // ẋ = u̇_node + θ̇ e_z × R(θ)(offset n0).
    w[k] = Vec2(v[n], v[n + 1]) + v[n + 2] * perp(rotate(d[n + 2], p.offset_m * normal0()));
  }
}

void BeamModel::surface_normals(const Vec& d, std::vector<Vec2>& nrm) const {
  nrm.resize(surface_.size());
  for (std::size_t k = 0; k < surface_.size(); ++k) {
    const auto& p = surface_[k];
    nrm[k] = rotate(d[3 * p.node + 2], (p.offset_m > 0 ? 1.0 : -1.0) * normal0());
  }
}

// ---------------------------------------------------------------------------------------------
// Solver
// ---------------------------------------------------------------------------------------------

BeamSolver::BeamSolver(BeamModel& model, Integrator integ, NewtonOptions newton)
    : model_(model), integ_(integ), newton_(newton) {
  const int n = model_.dofs();
  state_.d = Vec::Zero(n);
  state_.v = Vec::Zero(n);
  state_.a = Vec::Zero(n);
  state_.f_ext = Vec::Zero(n);
  r_ = f_int_ = f_ext_ = f_damp_ = a1_ = v1_ = d1_ = rhs0_ = Vec::Zero(n);
  K_ = model_.make_free_pattern();
}

void BeamSolver::check_finite(const Vec& x, const char* what) const {
  for (int k = 0; k < x.size(); ++k)
    if (!std::isfinite(x[k]))
      throw NumericalError("beam: non-finite " + std::string(what) + " at node " + std::to_string(k / 3) +
                           " dof " + std::to_string(k % 3) + ", step " + std::to_string(state_.steps) +
                           ", t = " + fmt(state_.time_s) + " s");
}

void BeamSolver::set_initial(const Vec& d0, const Vec& v0) {
  state_.d = d0;
  state_.v = v0;
  initialize_acceleration();
}

void BeamSolver::initialize_acceleration() {
  // M a0 = f_ext(d0) − f_int(d0) − C v0 on the free dofs.
  model_.internal_force(state_.d, f_int_);
  model_.external_force(state_.d, f_ext_);
  model_.damping_force(state_.d, state_.v, f_damp_);
  const Vec rhs = model_.free_part(f_ext_ - f_int_ - f_damp_);
  Eigen::SparseMatrix<double> Mf = model_.make_free_pattern();
  model_.tangent(state_.d, {0.0, 1.0, 0.0, 0.0}, Mf);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(Mf);
  const Vec af = solver.solve(rhs);
  state_.a.setZero();
  model_.add_free(af, state_.a);
  state_.f_ext = f_ext_;
  check_finite(state_.a, "initial acceleration");
}

bool BeamSolver::newton(Vec& d, const std::function<void(const Vec&, Vec&)>& residual,
                        const BeamModel::Coefficients& c, StepReport& rep, double force_scale, bool reuse) {
  const double L = model_.geometry().length_m;
  double scale = force_scale, previous = std::numeric_limits<double>::infinity();
  const bool same_coefficients = factored_ && c.stiffness == factored_c_.stiffness && c.mass == factored_c_.mass &&
                                 c.damping == factored_c_.damping && c.load == factored_c_.load;
  if (!reuse || !same_coefficients) factored_ = false;
  for (int it = 0; it < newton_.max_iterations; ++it) {
    residual(d, r_);
    model_.free_part(r_, rhs_free_);
    const double rn = rhs_free_.norm();
    if (!std::isfinite(rn)) return false;
    if (it == 0) scale = std::max(scale, 1e-300);
    rep.residual_norm = rn;
    rep.newton_iterations = it;
    if (rn <= newton_.residual_tolerance * scale) return true;
    // Modified Newton (reuse): keep the factorization of an earlier tangent while it contracts the
    // residual at least by half per iteration; refactor at the current iterate otherwise. In a
    // dynamic step the tangent is dominated by M/(βΔt²), so an old one is nearly exact.
    if (!reuse || !factored_ || rn > 0.5 * previous) {
      model_.tangent(d, c, K_);
      if (!analysed_) {
        lu_.analyzePattern(K_);
        analysed_ = true;
      }
      lu_.factorize(K_);
      if (lu_.info() != Eigen::Success) return false;
      factored_ = true;
      factored_c_ = c;
      ++rep.factorizations;
    }
    previous = rn;
    dx_ = lu_.solve(rhs_free_);
    model_.add_free(dx_, d, -1.0);
    if (!dx_.allFinite()) return false;
    if (dx_.lpNorm<Eigen::Infinity>() <= newton_.increment_tolerance * L) {
      residual(d, r_);
      model_.free_part(r_, rhs_free_);
      rep.residual_norm = rhs_free_.norm();
      rep.newton_iterations = it + 1;
      return true;
    }
  }
  return false;
}

StepReport BeamSolver::step(double dt) {
  if (!(dt > 0)) throw std::invalid_argument("beam: time step " + fmt(dt) + " s must be positive");
  const auto& g = integ_;
  const Vec& d0 = state_.d;
  const Vec& v0 = state_.v;
  const Vec& a0 = state_.a;
  const auto& M = model_.mass();
  // The t_n part of the residual (generalised-α with interpolated forces, Chung & Hulbert eq. 2):
  //   rhs0 = α_m M a0 + α_f [f_int(d0) + f_damp(d0, v0) − f_ext(t_n)].
  model_.internal_force(d0, f_int_);
  model_.damping_force(d0, v0, f_damp_);
  model_.external_force(d0, f_ext_);  // the loads now set (those of t_{n+1})
  rhs0_.noalias() = M * a0;
  // Newton's force scale: the largest of the loads, the internal and the inertial forces.
  const double force_scale = std::max({state_.f_ext.norm(), f_ext_.norm(), f_int_.norm(), rhs0_.norm(),
                                       1e-12 * model_.section().EI / std::pow(model_.geometry().length_m, 2)});
  rhs0_ *= g.alpha_m;
  rhs0_ += g.alpha_f * (f_int_ + f_damp_ - state_.f_ext);

  // Newmark relations (Chung & Hulbert eqs. 3–4):
  //   a1 = (d1 − d0 − Δt v0)/(β Δt²) − (1/(2β) − 1) a0,   v1 = v0 + Δt((1 − γ) a0 + γ a1).
  auto kinematics = [&](const Vec& d1) {
    a1_ = (d1 - d0 - dt * v0) / (g.beta * dt * dt) - (0.5 / g.beta - 1.0) * a0;
    v1_ = v0 + dt * ((1.0 - g.gamma) * a0 + g.gamma * a1_);
  };
  // R(d1) = (1−α_m) M a1 + (1−α_f)[f_int + f_damp − f_ext](t_{n+1}) + rhs0.
  auto residual = [&](const Vec& d1, Vec& R) {
    kinematics(d1);
    model_.internal_force(d1, f_int_);
    model_.damping_force(d1, v1_, f_damp_);
    model_.external_force(d1, f_ext_);
    R.noalias() = M * a1_;
    R *= (1.0 - g.alpha_m);
    R += (1.0 - g.alpha_f) * (f_int_ + f_damp_ - f_ext_) + rhs0_;
  };
  const BeamModel::Coefficients c{1.0 - g.alpha_f, (1.0 - g.alpha_m) / (g.beta * dt * dt),
                                  (1.0 - g.alpha_f) * g.gamma / (g.beta * dt), 1.0 - g.alpha_f};

  // Predictor d1 = d0: the explicit predictor d0 + Δt v0 + Δt²/2 a0 carries the stiff axial
  // accelerations and was seen to send Newton to a spurious root at large amplitude.
  d1_ = d0;
  StepReport rep;
  if (!newton(d1_, residual, c, rep, force_scale, newton_.reuse_factorization)) {
    check_finite(d1_, "displacement");
    throw NumericalError("beam: Newton did not converge in step " + std::to_string(state_.steps + 1) + " (t = " +
                         fmt(state_.time_s + dt) + " s, residual " + fmt(rep.residual_norm) + " N after " +
                         std::to_string(newton_.max_iterations) +
                         " iterations); reduce [structure.time] dt or the load");
  }
  kinematics(d1_);
  state_.d = d1_;
  state_.a = a1_;
  state_.v = v1_;
  model_.external_force(state_.d, state_.f_ext);
  state_.time_s += dt;
  state_.steps += 1;
  check_finite(state_.d, "displacement");
  check_finite(state_.v, "velocity");
  return rep;
}

StepReport BeamSolver::solve_static(int load_steps) {
  if (load_steps < 1) throw std::invalid_argument("beam: load_steps must be at least 1");
  // Load stepping λ: 0 → 1 with Newton on R = f_int(d) − λ f_ext(d); the increment halves on failure.
  Vec d = state_.d;
  double lambda = 0.0, dl = 1.0 / load_steps;
  StepReport rep, total;
  while (lambda < 1.0 - 1e-14) {
    const double target = std::min(1.0, lambda + dl);
    auto residual = [&](const Vec& x, Vec& R) {
      model_.internal_force(x, f_int_);
      model_.external_force(x, f_ext_);
      R = f_int_ - target * f_ext_;
    };
    model_.external_force(d, f_ext_);
    const double scale = std::max(target * f_ext_.norm(), 1e-12 * model_.section().EI /
                                                              std::pow(model_.geometry().length_m, 2));
    Vec trial = d;
    if (newton(trial, residual, {1.0, 0.0, 0.0, target}, rep, scale)) {
      d = trial;
      lambda = target;
      total.newton_iterations += rep.newton_iterations;
      total.residual_norm = rep.residual_norm;
    } else {
      dl *= 0.5;
      if (dl < 1e-6)
        throw NumericalError("beam: static load stepping stalled at load factor " + fmt(lambda) +
                             " (Newton fails even for an increment of 1e-6); the load may exceed a limit point");
    }
  }
  check_finite(d, "static displacement");
  state_.d = d;
  state_.v.setZero();
  state_.a.setZero();
  model_.external_force(d, state_.f_ext);
  return total;
}

Vec2 BeamSolver::tip_displacement() const {
  const int n = model_.dofs() - 3;
  return {state_.d[n], state_.d[n + 1]};
}

}  // namespace fsi::beam
