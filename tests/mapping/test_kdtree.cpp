// k-d tree queries agree with brute force on random and on curve-like (degenerate) point sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fsi/mapping/kdtree.hpp"

using fsi::mapping::KdTree;
using fsi::mapping::Vec2Array;

namespace {
Vec2Array random_points(int n, unsigned seed, bool on_line) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec2Array p(n, 2);
  for (int i = 0; i < n; ++i) {
    p(i, 0) = u(gen);
    p(i, 1) = on_line ? 0.5 : u(gen);  // all on one horizontal line: every split on x
  }
  return p;
}
}  // namespace

TEST(KdTree, NearestMatchesBruteForce) {
  for (bool line : {false, true}) {
    const Vec2Array p = random_points(1000, 7, line);
    const Vec2Array q = random_points(300, 8, false);
    const KdTree tree(p);
    for (int k = 0; k < q.rows(); ++k) {
      Eigen::Index best = 0;
      (p.rowwise() - q.row(k)).rowwise().squaredNorm().minCoeff(&best);
      double d2 = -1;
      const Eigen::Index got = tree.nearest(q(k, 0), q(k, 1), -1, &d2);
      EXPECT_DOUBLE_EQ(d2, (p.row(got) - q.row(k)).squaredNorm());
      EXPECT_DOUBLE_EQ(d2, (p.row(best) - q.row(k)).squaredNorm()) << "query " << k;
    }
  }
}

TEST(KdTree, NearestExcludingSelf) {
  const Vec2Array p = random_points(500, 3, false);
  const KdTree tree(p);
  for (int i = 0; i < p.rows(); ++i) {
    double best = INFINITY;
    for (int j = 0; j < p.rows(); ++j)
      if (j != i) best = std::min(best, (p.row(j) - p.row(i)).squaredNorm());
    double d2 = -1;
    EXPECT_NE(tree.nearest(p(i, 0), p(i, 1), i, &d2), i);
    EXPECT_DOUBLE_EQ(d2, best);
  }
}

TEST(KdTree, WithinMatchesBruteForce) {
  for (bool line : {false, true}) {
    const Vec2Array p = random_points(2000, 11, line);
    const KdTree tree(p);
    std::vector<std::pair<Eigen::Index, double>> out;
    for (double r : {0.01, 0.1, 0.5}) {
      for (int k = 0; k < 50; ++k) {
        out.clear();
        tree.within(p(k, 0), p(k, 1) + 0.01, r, out);
        std::vector<Eigen::Index> got, want;
        for (auto& [i, d2] : out) got.push_back(i);
        for (int i = 0; i < p.rows(); ++i)
          if ((p.row(i) - Eigen::RowVector2d(p(k, 0), p(k, 1) + 0.01)).norm() < r) want.push_back(i);
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want) << "r = " << r << ", query " << k;
      }
    }
  }
}

TEST(KdTree, EmptyTreeFindsNothing) {
  const KdTree tree(Vec2Array(0, 2));
  EXPECT_EQ(tree.nearest(0, 0), -1);
  std::vector<std::pair<Eigen::Index, double>> out;
  tree.within(0, 0, 1.0, out);
  EXPECT_TRUE(out.empty());
}
