// "nearest-projection": linear interpolation along the source curve. The interface meshes carry
// no connectivity, so the segment is inferred: a target is projected onto the line through its
// two nearest source points p, q; if the foot lies on [p, q] it gets the barycentric weights
// (1 − t, t), else the value of p (nearest neighbour). On a curve sampled finer than its
// curvature radius the two nearest points are the neighbours that bracket the target, so this
// is preCICE's nearest-projection on an edge mesh: second order along the curve, exact for
// linear fields at targets that lie on the source polyline (then the conservative transpose
// conserves the moment too; for targets off the polyline the moment error is O(offset)).
#include <Eigen/SparseCore>
#include <vector>

#include "builtin.hpp"
#include "fsi/mapping/kdtree.hpp"
#include "sparse_interpolant.hpp"

namespace fsi::mapping::detail {
namespace {

class NearestProjection final : public Mapping {
 public:
  using Mapping::Mapping;

 protected:
  std::unique_ptr<Interpolant> build(ConstVec2Ref source, const KdTree& tree, ConstVec2Ref target) const override {
    std::vector<Eigen::Triplet<double>> w;
    w.reserve(static_cast<std::size_t>(2 * target.rows()));
    for (Eigen::Index i = 0; i < target.rows(); ++i) {
      const Eigen::RowVector2d x = target.row(i);
      const Eigen::Index p = tree.nearest(x(0), x(1));
      const Eigen::Index q = source.rows() > 1 ? tree.nearest(x(0), x(1), p) : -1;
      double t = -1.0;
      if (q >= 0) {
        const Eigen::RowVector2d e = source.row(q) - source.row(p);
        const double len2 = e.squaredNorm();
        if (len2 > 0) t = (x - source.row(p)).dot(e) / len2;  // foot of the perpendicular
      }
      if (t > 0.0 && t <= 1.0) {
        w.emplace_back(static_cast<int>(i), static_cast<int>(p), 1.0 - t);
        w.emplace_back(static_cast<int>(i), static_cast<int>(q), t);
      } else {
        w.emplace_back(static_cast<int>(i), static_cast<int>(p), 1.0);
      }
    }
    Eigen::SparseMatrix<double, Eigen::RowMajor> h(target.rows(), source.rows());
    h.setFromTriplets(w.begin(), w.end());
    return std::make_unique<SparseInterpolant>(std::move(h));
  }
};

}  // namespace

constinit const BuiltinMapping nearest_projection{"nearest-projection", make_style<NearestProjection>};

}  // namespace fsi::mapping::detail
