// A static 2D k-d tree for neighbour search in mappings: O(N log N) build, O(log N) nearest
// query, radius queries in O(log N + k). Built once per compute(); holds its own copy of the points.
#pragma once
#include <Eigen/Core>

#include <limits>
#include <utility>
#include <vector>

#include "fsi/mapping/mapping.hpp"

namespace fsi::mapping {

class KdTree {
 public:
  explicit KdTree(ConstVec2Ref points);

  Eigen::Index size() const { return points_.rows(); }

  // Index of the point nearest to (x, y), skipping `exclude` (-1: none); -1 if there is none.
  // `dist2` receives the squared distance.
  Eigen::Index nearest(double x, double y, Eigen::Index exclude = -1, double* dist2 = nullptr) const;

  // All points with |p − (x, y)| < radius, appended to `out` as (index, squared distance).
  void within(double x, double y, double radius,
              std::vector<std::pair<Eigen::Index, double>>& out) const;

 private:
  struct Node {
    int lo, hi;          // range in order_
    int left, right;     // children, -1 for a leaf
    double xmin, xmax, ymin, ymax;  // bounding box of the node's points
    // squared distance from (x, y) to the box (0 inside). Pruning on boxes rather than on the
    // split plane keeps queries O(log N) when many points share a coordinate (straight edges).
    double box_distance2(double x, double y) const {
      const double dx = x < xmin ? xmin - x : (x > xmax ? x - xmax : 0.0);
      const double dy = y < ymin ? ymin - y : (y > ymax ? y - ymax : 0.0);
      return dx * dx + dy * dy;
    }
  };
  int build(int lo, int hi);
  void nearest_in(int node, double x, double y, Eigen::Index exclude, Eigen::Index& best,
                  double& best_d2) const;
  void within_in(int node, double x, double y, double r2,
                 std::vector<std::pair<Eigen::Index, double>>& out) const;

  Vec2Array points_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  static constexpr int leaf_size = 8;
};

}  // namespace fsi::mapping
