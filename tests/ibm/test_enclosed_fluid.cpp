// The fluid a closed deformable surface encloses (ibm/enclosed_fluid.hpp): the faces fill the
// body's outline, the momentum is partitioned among the markers without loss, and the surface's
// load gains exactly the enclosed momentum's rate of change (Uhlmann 2005, eq. 24).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <array>

#include "ibm/enclosed_fluid.hpp"
#include "ibm/immersed_boundary.hpp"
#include "ibm/markers.hpp"

using namespace fsi::fluid;
using namespace fsi::fluid::ibm;

namespace {

constexpr double kPi = std::numbers::pi;

// A circle of radius R about (xc, yc), markers retracted r_d h into it (seed eq. 3.7).
MarkerSet circle(double R, double xc, double yc, double h, double rd) {
  const MarkerShape s = circle_markers(R, h, rd);
  MarkerSet m;
  m.resize(s.x.size());
  for (std::size_t l = 0; l < s.x.size(); ++l) m.x[l] = xc + s.x[l], m.y[l] = yc + s.y[l], m.dv[l] = s.dv[l];
  m.closed = true;
  return m;
}

}  // namespace

TEST(EnclosedFluid, FacesFillTheOutlineNotTheRetractedChain) {
  const Grid g(128, 128, 1.0, 1.0);
  const double h = g.dx, R = 0.2, rd = 0.3;
  const MarkerSet m = circle(R, 0.5, 0.47, h, rd);
  EnclosedFluid e;
  e.build(g, m, rd * h);  // the retraction undone: the outline r = R
  const double area = kPi * R * R;
  EXPECT_NEAR(e.area_u() / area, 1.0, 0.01);
  EXPECT_NEAR(e.area_v() / area, 1.0, 0.01);
  e.build(g, m, 0.0);  // the chain itself: r = R − r_d h
  const double inner = kPi * (R - rd * h) * (R - rd * h);
  EXPECT_NEAR(e.area_u() / inner, 1.0, 0.01);
  EXPECT_LT(e.area_u(), area * (1 - rd * h / R));  // smaller than the outline by ≈ 2 r_d h / R
}

TEST(EnclosedFluid, MomentumOfAUniformFlowIsAreaTimesVelocityShared) {
  const Grid g(96, 80, 1.2, 1.0);
  const MarkerSet m = circle(0.15, 0.6, 0.5, g.dx, 0.3);
  EnclosedFluid e;
  e.build(g, m, 0.3 * g.dx);
  Field u(g, 0.7), v(g, -0.4);
  std::vector<double> p;
  e.momentum(u, v, p);
  ASSERT_EQ(p.size(), 2 * m.size());
  double px = 0, py = 0;
  int empty = 0;
  for (std::size_t l = 0; l < m.size(); ++l) {
    px += p[2 * l], py += p[2 * l + 1];
    if (p[2 * l] == 0) ++empty;
  }
  EXPECT_NEAR(px, 0.7 * e.area_u(), 1e-13);  // nothing lost or counted twice in the partition
  EXPECT_NEAR(py, -0.4 * e.area_v(), 1e-13);
  EXPECT_LT(empty, int(m.size()) / 10);  // markers ~h apart: nearly every one owns some fluid
}

TEST(EnclosedFluid, RigidRotationCarriesNoNetMomentumAndOppositeMarkersCancel) {
  const Grid g(100, 100, 1.0, 1.0);
  const double xc = 0.5, yc = 0.5;  // the centre on a cell corner: the face set is symmetric
  const MarkerSet m = circle(0.25, xc, yc, g.dx, 0.3);
  EnclosedFluid e;
  e.build(g, m, 0.3 * g.dx);
  Field u(g), v(g);
  for (int j = -1; j <= g.ny; ++j)
    for (int i = -1; i <= g.nx; ++i) u(i, j) = -(g.yc(j) - yc), v(i, j) = g.xc(i) - xc;  // ω = 1
  std::vector<double> p;
  e.momentum(u, v, p);
  double px = 0, py = 0, scale = 0;
  for (std::size_t l = 0; l < m.size(); ++l) px += p[2 * l], py += p[2 * l + 1], scale += std::fabs(p[2 * l]);
  EXPECT_LT(std::fabs(px), 1e-12 * scale);
  EXPECT_LT(std::fabs(py), 1e-12 * scale);
  // the markers' shares follow the rotation: the top markers carry −x momentum, the bottom +x
  for (std::size_t l = 0; l < m.size(); ++l) {
    if (m.y[l] - yc > 0.15) { EXPECT_LT(p[2 * l], 0.0) << l; }
    if (m.y[l] - yc < -0.15) { EXPECT_GT(p[2 * l], 0.0) << l; }
  }
}

TEST(EnclosedFluid, TheLoadGainsTheEnclosedMomentumsRateOfChange) {
  const Grid g(64, 64, 1.0, 1.0);
  const MarkerSet m = circle(0.2, 0.5, 0.5, g.dx, 0.3);
  std::vector<double> xy;
  for (std::size_t l = 0; l < m.size(); ++l) xy.insert(xy.end(), {m.x[l], m.y[l]});
  ImmersedBoundary ib(g);
  auto& s = ib.add_surface(std::make_unique<DeformableSurface>("disk", xy, m.dv, true, 2));
  s.measure_enclosed_fluid(0.3 * g.dx);
  EnclosedFluid e;
  e.build(g, m, 0.3 * g.dx);
  // The enclosed fluid goes from rest to u = (0.5, 0.25) over dt = 0.1 while the markers move
  // with it: the IBM force is whatever the forcing applied; the load differs from its reaction
  // by exactly −A a.
  Field u0(g), v0(g), p(g), u1(g, 0.5), v1(g, 0.25);
  ib.begin_step(u0, v0);
  std::vector<double> vel(xy.size());
  for (std::size_t l = 0; l < m.size(); ++l) vel[2 * l] = 0.5, vel[2 * l + 1] = 0.25;
  s.set_markers(xy, vel);
  Field us = u1, vs = v1;
  ib.apply(us, vs, 0.1, 0.1, 1);
  ib.end_step({g, u1, v1, p, 0.1, 0.1, 1});
  const auto F = s.total_force_on_fluid_nd(), I = s.total_interface_force_nd();
  EXPECT_NEAR(F[0] - I[0], 0.5 * e.area_u() / 0.1, 1e-12);
  EXPECT_NEAR(F[1] - I[1], 0.25 * e.area_v() / 0.1, 1e-12);
  const auto load = ib.composite_load_nd();
  EXPECT_DOUBLE_EQ(load[0], -I[0]);
  EXPECT_DOUBLE_EQ(load[1], -I[1]);
  // a step with no begin_step (the rate is unknown) adds nothing
  ib.apply(us, vs, 0.1, 0.2, 1);
  ib.end_step({g, u1, v1, p, 0.2, 0.1, 2});
  const auto F2 = s.total_force_on_fluid_nd(), I2 = s.total_interface_force_nd();
  EXPECT_EQ(F2[0], I2[0]);
  EXPECT_EQ(F2[1], I2[1]);
}

TEST(EnclosedFluid, AnOpenChainOnAWallClosesThroughItsEnds) {
  // A flap standing on the wall y = 0: its outline's three free sides as an open chain (the
  // coupled fluid's chain for a clamped solid), 0.3 h retracted. Closed through its ends it
  // encloses the flap, 0.1 x 0.4.
  const Grid g(100, 100, 1.0, 1.0);
  const double h = g.dx, rd = 0.3, x0 = 0.45, x1 = 0.55, top = 0.4, d = rd * h;
  MarkerSet m;
  std::vector<std::array<double, 2>> pts;
  for (double y = 0.0; y < top - d; y += 0.5 * h) pts.push_back({x0 + d, y});
  for (double x = x0 + d; x < x1 - d; x += 0.5 * h) pts.push_back({x, top - d});
  for (double y = top - d; y > 0.0; y -= 0.5 * h) pts.push_back({x1 - d, y});
  m.resize(pts.size());
  for (std::size_t l = 0; l < pts.size(); ++l) m.x[l] = pts[l][0], m.y[l] = pts[l][1], m.dv[l] = 0.5 * h * h;
  m.closed = false;
  EnclosedFluid e;
  e.build(g, m, d);
  EXPECT_NEAR(e.area_u() / (0.1 * 0.4), 1.0, 0.03);
  EXPECT_NEAR(e.area_v() / (0.1 * 0.4), 1.0, 0.03);
}

TEST(EnclosedFluid, TooFewMarkersEncloseNothingAndSaySo) {
  const Grid g(40, 40, 1.0, 1.0);
  ImmersedBoundary ib(g);
  std::vector<double> xy{0.5, 0.3, 0.5, 0.34}, vol(2, g.dx * g.dx);
  auto& s = ib.add_surface(std::make_unique<DeformableSurface>("two", xy, vol, false, 2));
  try {
    s.measure_enclosed_fluid(0.0);
    FAIL() << "two markers were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("enclosed_fluid"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(s.measures_enclosed_fluid());
}
