// "rbf": radial basis function interpolation with Wendland's compactly supported C2 kernel
//   φ(r) = (1 − r/ρ)⁴ (4 r/ρ + 1)  for r < ρ, 0 beyond      (Wendland 1995, ψ_{3,1}; positive
// definite in 2D, so the interpolation matrix Φ_ij = φ(|x_i − x_j|) is sparse and SPD),
// plus a linear polynomial p(x) = a0 + a1 x + a2 y fitted separately (preCICE's
// "polynomial = separate"):
//   a = P⁺ f                       least-squares fit of 1, x, y on the source points
//   Φ c = f − P a                  RBF on the remainder, one sparse LDLᵀ factorisation
//   f(y) = Σ_j c_j φ(|y − x_j|) + p(y)
// so H = Φ_TS Φ⁻¹ (I − P_S P⁺) + P_T P⁺ reproduces every linear field exactly (then c = 0).
// The transpose, for the conservative constraint, uses Φ = Φᵀ:
//   Hᵀ g = (I − P⁺ᵀ P_Sᵀ) Φ⁻¹ Φ_TSᵀ g + P⁺ᵀ P_Tᵀ g.
// If all source points are collinear, P has rank 2 and the field's gradient across the line is
// unknown: it is taken as zero (the pseudo-inverse's minimum-norm fit).
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "builtin.hpp"
#include "fsi/mapping/kdtree.hpp"

namespace fsi::mapping::detail {
namespace {

using Sparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
using Poly = Eigen::Matrix<double, Eigen::Dynamic, 3>;

// Wendland C2, r = distance / support radius in [0, 1).
inline double wendland_c2(double r) {
  const double s = 1.0 - r;
  return s * s * s * s * (4.0 * r + 1.0);
}

class RbfInterpolant final : public Interpolant {
 public:
  void apply(ConstVec2Ref f, Vec2Ref g) const override {
    if (polynomial_) {
      a_.noalias() = pinv_ * f;                 // a = P⁺ f
      res_ = f;
      res_.noalias() -= p_source_ * a_;          // f − P_S a
    } else {
      res_ = f;
    }
    coef_ = ldlt_.solve(res_);                  // Φ c = f − P_S a
    g.noalias() = phi_ts_ * coef_;
    if (polynomial_) g.noalias() += p_target_ * a_;
  }

  void apply_transpose(ConstVec2Ref g, Vec2Ref f) const override {
    res_.noalias() = phi_st_ * g;               // Φ_TSᵀ g
    coef_ = ldlt_.solve(res_);                  // Φ⁻¹ Φ_TSᵀ g
    f = coef_;
    if (polynomial_) {
      a_.noalias() = p_target_.transpose() * g;  // P_Tᵀ g
      a_.noalias() -= p_source_.transpose() * coef_;
      f.noalias() += pinv_.transpose() * a_;   // + P⁺ᵀ (P_Tᵀ g − P_Sᵀ z)
    }
  }

  bool polynomial_ = true;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  Sparse phi_ts_, phi_st_;           // Φ_TS (targets × sources) and its transpose
  Poly p_source_, p_target_;         // [1, x, y] in centred, scaled coordinates
  Eigen::Matrix<double, 3, Eigen::Dynamic> pinv_;
  mutable Eigen::Matrix<double, 3, 2> a_;
  mutable Eigen::MatrixX2d res_, coef_;
};

class Rbf final : public Mapping {
 public:
  using Mapping::Mapping;

 protected:
  std::unique_ptr<Interpolant> build(ConstVec2Ref source, const KdTree& tree, ConstVec2Ref target) const override {
    const Eigen::Index ns = source.rows(), nt = target.rows();

    // Support radius: given, or support_factor × the largest nearest-neighbour spacing.
    double h_max = 0.0;
    for (Eigen::Index i = 0; i < ns && ns > 1; ++i) {
      double d2 = 0;
      const Eigen::Index j = tree.nearest(source(i, 0), source(i, 1), i, &d2);
      if (d2 == 0.0)
        throw std::invalid_argument("mapping 'rbf': source points " + std::to_string(i) + " and " +
                                    std::to_string(j) + " coincide; remove duplicate interface points");
      h_max = std::max(h_max, std::sqrt(d2));
    }
    double radius = options().support_radius;
    if (radius <= 0) radius = options().support_factor * (ns > 1 ? h_max : 1.0);
    if (!(radius > 0) || !std::isfinite(radius))
      throw std::invalid_argument("mapping 'rbf': support radius " + std::to_string(radius) +
                                  " is not positive; set support_radius or support_factor > 0");

    auto rbi = std::make_unique<RbfInterpolant>();
    rbi->polynomial_ = options().polynomial;
    std::vector<std::pair<Eigen::Index, double>> near;
    std::vector<Eigen::Triplet<double>> trip;
    auto kernel_rows = [&](ConstVec2Ref pts, Eigen::Index rows) {
      trip.clear();
      for (Eigen::Index i = 0; i < rows; ++i) {
        near.clear();
        tree.within(pts(i, 0), pts(i, 1), radius, near);
        for (const auto& [j, d2] : near)
          trip.emplace_back(static_cast<int>(i), static_cast<int>(j), wendland_c2(std::sqrt(d2) / radius));
      }
    };

    // Φ_SS: sparse, SPD; one LDLᵀ factorisation per compute().
    kernel_rows(source, ns);
    Eigen::SparseMatrix<double> phi(ns, ns);
    phi.setFromTriplets(trip.begin(), trip.end());
    rbi->ldlt_.compute(phi);
    if (rbi->ldlt_.info() != Eigen::Success)
      throw std::runtime_error("mapping 'rbf': the RBF system (" + std::to_string(ns) +
                               " points, support radius " + std::to_string(radius) +
                               ") could not be factorised; use a smaller support_radius/support_factor");
    kernel_rows(target, nt);
    rbi->phi_ts_.resize(nt, ns);
    rbi->phi_ts_.setFromTriplets(trip.begin(), trip.end());
    rbi->phi_st_ = rbi->phi_ts_.transpose();

    if (options().polynomial) {
      // Centre and scale coordinates so [1, x, y] is well conditioned whatever the unit.
      const Eigen::RowVector2d lo = source.colwise().minCoeff(), hi = source.colwise().maxCoeff();
      const Eigen::RowVector2d centre = 0.5 * (lo + hi);
      const double scale = std::max({(hi - lo).maxCoeff(), radius, 1e-300});
      auto basis = [&](ConstVec2Ref pts) {
        Poly p(pts.rows(), 3);
        p.col(0).setOnes();
        p.rightCols(2) = (pts.rowwise() - centre) / scale;
        return p;
      };
      rbi->p_source_ = basis(source);
      rbi->p_target_ = basis(target);
      // P⁺ = V Σ⁺ Uᵀ, dropping singular values below 1e-10 σ_max (collinear sources: rank 2).
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(rbi->p_source_, Eigen::ComputeThinU | Eigen::ComputeThinV);
      Eigen::Vector3d inv_sigma = Eigen::Vector3d::Zero();
      const Eigen::VectorXd& sigma = svd.singularValues();
      for (int k = 0; k < sigma.size(); ++k)
        if (sigma(k) > 1e-10 * sigma(0)) inv_sigma(k) = 1.0 / sigma(k);
      rbi->pinv_ = svd.matrixV() * inv_sigma.head(sigma.size()).asDiagonal() * svd.matrixU().transpose();
    }
    rbi->res_.resize(ns, 2);
    rbi->coef_.resize(ns, 2);
    return rbi;
  }
};

}  // namespace

constinit const BuiltinMapping rbf{"rbf", make_style<Rbf>};

}  // namespace fsi::mapping::detail
