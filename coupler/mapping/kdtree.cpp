#include "fsi/mapping/kdtree.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fsi::mapping {

KdTree::KdTree(ConstVec2Ref points) : points_(points) {
  if (points_.rows() > std::numeric_limits<int>::max() / 2)
    throw std::invalid_argument("KdTree: too many points (" + std::to_string(points_.rows()) + ")");
  order_.resize(static_cast<std::size_t>(points_.rows()));
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  if (!order_.empty()) {
    nodes_.reserve(2 * order_.size() / leaf_size + 2);
    build(0, static_cast<int>(order_.size()));
  }
}

// Splits [lo, hi) at the median of the wider bounding-box axis.
int KdTree::build(int lo, int hi) {
  const int id = static_cast<int>(nodes_.size());
  double xmin = points_(order_[lo], 0), xmax = xmin, ymin = points_(order_[lo], 1), ymax = ymin;
  for (int i = lo + 1; i < hi; ++i) {
    const double x = points_(order_[i], 0), y = points_(order_[i], 1);
    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
    ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  nodes_.push_back({lo, hi, -1, -1, xmin, xmax, ymin, ymax});
  if (hi - lo <= leaf_size) return id;
  const int axis = (xmax - xmin >= ymax - ymin) ? 0 : 1;
  const int mid = lo + (hi - lo) / 2;
  std::nth_element(order_.begin() + lo, order_.begin() + mid, order_.begin() + hi,
                   [&](int a, int b) { return points_(a, axis) < points_(b, axis); });
  const int left = build(lo, mid);
  const int right = build(mid, hi);
  nodes_[id].left = left, nodes_[id].right = right;
  return id;
}

Eigen::Index KdTree::nearest(double x, double y, Eigen::Index exclude, double* dist2) const {
  Eigen::Index best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  if (!nodes_.empty()) nearest_in(0, x, y, exclude, best, best_d2);
  if (dist2) *dist2 = best_d2;
  return best;
}

void KdTree::nearest_in(int id, double x, double y, Eigen::Index exclude, Eigen::Index& best,
                        double& best_d2) const {
  const Node& n = nodes_[static_cast<std::size_t>(id)];
  if (n.left < 0) {
    for (int i = n.lo; i < n.hi; ++i) {
      const int p = order_[i];
      if (p == exclude) continue;
      const double dx = points_(p, 0) - x, dy = points_(p, 1) - y, d2 = dx * dx + dy * dy;
      if (d2 < best_d2 || (d2 == best_d2 && p < best)) best_d2 = d2, best = p;  // ties: lowest index
    }
    return;
  }
  const double dl = nodes_[static_cast<std::size_t>(n.left)].box_distance2(x, y);
  const double dr = nodes_[static_cast<std::size_t>(n.right)].box_distance2(x, y);
  const bool left_first = dl <= dr;
  const int first = left_first ? n.left : n.right, second = left_first ? n.right : n.left;
  const double d_second = left_first ? dr : dl;
  if ((left_first ? dl : dr) <= best_d2) nearest_in(first, x, y, exclude, best, best_d2);
  if (d_second <= best_d2) nearest_in(second, x, y, exclude, best, best_d2);
}

void KdTree::within(double x, double y, double radius,
                    std::vector<std::pair<Eigen::Index, double>>& out) const {
  if (!nodes_.empty()) within_in(0, x, y, radius * radius, out);
}

void KdTree::within_in(int id, double x, double y, double r2,
                       std::vector<std::pair<Eigen::Index, double>>& out) const {
  const Node& n = nodes_[static_cast<std::size_t>(id)];
  if (n.left < 0) {
    for (int i = n.lo; i < n.hi; ++i) {
      const int p = order_[i];
      const double dx = points_(p, 0) - x, dy = points_(p, 1) - y, d2 = dx * dx + dy * dy;
      if (d2 < r2) out.emplace_back(p, d2);
    }
    return;
  }
  if (nodes_[static_cast<std::size_t>(n.left)].box_distance2(x, y) < r2) within_in(n.left, x, y, r2, out);
  if (nodes_[static_cast<std::size_t>(n.right)].box_distance2(x, y) < r2) within_in(n.right, x, y, r2, out);
}

}  // namespace fsi::mapping
