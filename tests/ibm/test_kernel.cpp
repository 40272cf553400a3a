// Roma kernel (seed eq. 3.13) and marker generators (seed eq. 3.6–3.8).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "ibm/kernel.hpp"
#include "ibm/markers.hpp"

using namespace fsi::fluid::ibm;

TEST(RomaKernel, DiscreteMomentsHoldForRandomOffsets) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> off(-3.0, 3.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const double r = off(rng);
    double s0 = 0, s1 = 0, s2 = 0;
    for (int i = -6; i <= 6; ++i) {
      const double p = roma_phi(r - i);
      s0 += p;
      s1 += (r - i) * p;
      s2 += p * p;
    }
    EXPECT_NEAR(s0, 1.0, 1e-14) << "Σφ at r = " << r;
    EXPECT_NEAR(s1, 0.0, 1e-14) << "Σ(r−i)φ at r = " << r;
    EXPECT_NEAR(s2, 0.5, 1e-14) << "Σφ² at r = " << r;
  }
}

TEST(RomaKernel, ContinuousCompactSymmetric) {
  for (double r : {0.5, 1.5}) EXPECT_NEAR(roma_phi(r - 1e-12), roma_phi(r + 1e-12), 1e-6);
  EXPECT_EQ(roma_phi(1.5000001), 0.0);
  EXPECT_EQ(roma_phi(-2.0), 0.0);
  for (double r = 0; r < 2; r += 0.01) EXPECT_DOUBLE_EQ(roma_phi(r), roma_phi(-r));
  EXPECT_NEAR(roma_phi(0.0), 2.0 / 3.0, 1e-15);
}

TEST(Markers, CircleSpacingAndVolumeFollowTheRetractedRadius) {
  const double R = 0.05, h = 0.1 / 40;
  for (double rd : {0.0, 0.3}) {
    const MarkerShape s = circle_markers(R, h, rd);
    const double rm = R - rd * h;
    EXPECT_EQ(int(s.x.size()), int(std::ceil(2 * std::numbers::pi * rm / h)));
    double vol = 0;
    for (std::size_t l = 0; l < s.x.size(); ++l) {
      EXPECT_NEAR(std::hypot(s.x[l], s.y[l]), rm, 1e-14);
      vol += s.dv[l];
    }
    EXPECT_NEAR(vol, 2 * std::numbers::pi * rm * h, 1e-14);  // a shell one cell thick
    const double ds = std::hypot(s.x[1] - s.x[0], s.y[1] - s.y[0]);
    EXPECT_LE(ds, h);
    EXPECT_GT(ds, 0.9 * h);
  }
  EXPECT_THROW(circle_markers(0.001, 0.01, 0.3), std::invalid_argument);
}

TEST(Markers, RectangleAndPolygonRetractInwardByRdH) {
  const double h = 0.01, rd = 0.3;
  const MarkerShape r = rectangle_markers(0.2, 0.1, h, rd);
  double xmax = 0, ymax = 0, vol = 0;
  for (std::size_t l = 0; l < r.x.size(); ++l) xmax = std::max(xmax, r.x[l]), ymax = std::max(ymax, r.y[l]), vol += r.dv[l];
  EXPECT_NEAR(xmax, 0.1 - rd * h, 1e-14);
  EXPECT_NEAR(ymax, 0.05 - rd * h, 1e-14);
  EXPECT_NEAR(vol, 2 * ((0.2 - 2 * rd * h) + (0.1 - 2 * rd * h)) * h, 1e-12);  // perimeter × h (seed eq. 3.8)
  // Clockwise and counter-clockwise polygons retract inward alike.
  for (bool ccw : {true, false}) {
    std::vector<double> sq = ccw ? std::vector<double>{0, 0, 1, 0, 1, 1, 0, 1} : std::vector<double>{0, 0, 0, 1, 1, 1, 1, 0};
    const MarkerShape p = polyline_markers(sq, true, 0.1, 0.5);
    for (std::size_t l = 0; l < p.x.size(); ++l) {
      EXPECT_GE(p.x[l], 0.05 - 1e-12);
      EXPECT_LE(p.x[l], 0.95 + 1e-12);
      const bool on_edge = std::fabs(p.x[l] - 0.05) < 1e-12 || std::fabs(p.x[l] - 0.95) < 1e-12 ||
                           std::fabs(p.y[l] - 0.05) < 1e-12 || std::fabs(p.y[l] - 0.95) < 1e-12;
      EXPECT_TRUE(on_edge) << l;
    }
  }
}

TEST(Markers, OpenPolylineSpacingAtMostH) {
  const double h = 0.013;
  const MarkerShape p = polyline_markers({0, 0, 0.1, 0, 0.1, 0.37}, false, h, 0.0);
  EXPECT_FALSE(p.closed);
  double len = 0;
  for (std::size_t l = 0; l + 1 < p.x.size(); ++l) {
    const double ds = std::hypot(p.x[l + 1] - p.x[l], p.y[l + 1] - p.y[l]);
    EXPECT_LE(ds, h + 1e-14);
    len += ds;
  }
  double vol = 0;
  for (double d : p.dv) vol += d;
  EXPECT_NEAR(len, 0.47, 1e-12);
  EXPECT_NEAR(vol, 0.47 * h, 1e-12);
  EXPECT_THROW(polyline_markers({0, 0, 1, 0}, false, h, 0.3), std::invalid_argument);
}

TEST(Markers, PolygonMomentsOfARectangle) {
  const PolygonMoments m = polygon_moments({1, 1, 3, 1, 3, 2, 1, 2});
  EXPECT_NEAR(m.area, 2.0, 1e-14);
  EXPECT_NEAR(m.cx, 2.0, 1e-14);
  EXPECT_NEAR(m.cy, 1.5, 1e-14);
  EXPECT_NEAR(m.polar, 2.0 * (4.0 + 1.0) / 12.0, 1e-13);
}
