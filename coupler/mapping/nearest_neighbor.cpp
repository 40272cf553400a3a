// "nearest-neighbor": every target takes the value of its nearest source point.
// Consistent: reproduces constants (first order on smooth fields). Conservative (transpose):
// every source value goes whole to its nearest target, so the total force is conserved exactly;
// the moment is not (each force moves by up to half a spacing).
#include <vector>

#include "builtin.hpp"
#include "fsi/mapping/kdtree.hpp"

namespace fsi::mapping::detail {
namespace {

class NearestInterpolant final : public Interpolant {
 public:
  NearestInterpolant(std::vector<Eigen::Index> nearest, Eigen::Index n_source)
      : nearest_(std::move(nearest)), n_source_(n_source) {}
  void apply(ConstVec2Ref source, Vec2Ref target) const override {
    for (std::size_t t = 0; t < nearest_.size(); ++t) target.row(static_cast<Eigen::Index>(t)) = source.row(nearest_[t]);
  }
  void apply_transpose(ConstVec2Ref target, Vec2Ref source) const override {
    source.setZero();
    for (std::size_t t = 0; t < nearest_.size(); ++t) source.row(nearest_[t]) += target.row(static_cast<Eigen::Index>(t));
  }

 private:
  std::vector<Eigen::Index> nearest_;  // source index of each target
  Eigen::Index n_source_;
};

class NearestNeighbor final : public Mapping {
 public:
  using Mapping::Mapping;

 protected:
  std::unique_ptr<Interpolant> build(ConstVec2Ref source, const KdTree& tree, ConstVec2Ref target) const override {
    std::vector<Eigen::Index> nearest(static_cast<std::size_t>(target.rows()));
    for (Eigen::Index t = 0; t < target.rows(); ++t)
      nearest[static_cast<std::size_t>(t)] = tree.nearest(target(t, 0), target(t, 1));
    return std::make_unique<NearestInterpolant>(std::move(nearest), source.rows());
  }
};

}  // namespace

constinit const BuiltinMapping nearest_neighbor{"nearest-neighbor", make_style<NearestNeighbor>};

}  // namespace fsi::mapping::detail
