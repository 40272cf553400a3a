// An interpolation operator stored as a sparse matrix H (targets × sources), row-major so each
// target row lists its few source weights.
#pragma once
#include <Eigen/SparseCore>

#include "fsi/mapping/mapping.hpp"

namespace fsi::mapping::detail {

class SparseInterpolant final : public Interpolant {
 public:
  explicit SparseInterpolant(Eigen::SparseMatrix<double, Eigen::RowMajor> h) : h_(std::move(h)) {
    ht_ = h_.transpose();
  }
  void apply(ConstVec2Ref source, Vec2Ref target) const override { target.noalias() = h_ * source; }
  void apply_transpose(ConstVec2Ref target, Vec2Ref source) const override {
    source.noalias() = ht_ * target;
  }
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& matrix() const { return h_; }

 private:
  Eigen::SparseMatrix<double, Eigen::RowMajor> h_, ht_;  // Hᵀ stored row-major too: a gather, no scatter
};

}  // namespace fsi::mapping::detail
