// Unit tests of the coupling interface of both participants (no messaging): markers resampled
// from the structure's surface, the ordered PD interface, the load hold over a window, the
// watch-point statistics and the start-up state file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <vector>
#include <unistd.h>

#include "fsi/fluid/added_mass.hpp"
#include "fsi/fluid/surface_markers.hpp"
#include "fsi/structure/interface.hpp"

#include "common/scratch.hpp"

namespace fa = fsi::fluid::adapter;
namespace sa = fsi::structure::adapter;
using fsi::structure::PdConfig;
using fsi::structure::PdModel;

namespace {

// The distance from (x, y) to the polyline through pts (open).
double distance_to_polyline(const std::vector<double>& pts, double x, double y, bool closed) {
  double best = 1e300;
  const std::size_t n = pts.size() / 2;
  for (std::size_t k = 0; k + 1 < n + (closed ? 1 : 0); ++k) {
    const std::size_t a = k, b = (k + 1) % n;
    const double ax = pts[2 * a], ay = pts[2 * a + 1], bx = pts[2 * b], by = pts[2 * b + 1];
    const double ex = bx - ax, ey = by - ay, L2 = ex * ex + ey * ey;
    const double t = L2 > 0 ? std::clamp(((x - ax) * ex + (y - ay) * ey) / L2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(x - ax - t * ex, y - ay - t * ey));
  }
  return best;
}

// A flap-like PD body: nx x ny nodes above y = 0 and a clamp layer of 3 rows below it.
PdModel flap_model(int nx, int ny, double dx) {
  PdConfig c;
  c.dimension = fsi::structure::Dimension::plane_strain;
  c.youngs_modulus_Pa = 7340;
  c.density_kg_m3 = 2440;
  c.thickness_m = 1.0;
  fsi::structure::Shape s;
  fsi::structure::Primitive r;
  r.min_m[0] = 0.0, r.min_m[1] = -3 * dx, r.max_m[0] = nx * dx, r.max_m[1] = ny * dx;
  s.primitives.push_back(r);
  c.lattice = fsi::structure::lattice_from_shape(s, dx, false);
  return PdModel(c);
}

std::vector<int> clamp_nodes(const PdModel& m) {
  const double lo[2] = {-1, -1}, hi[2] = {1, 0};
  return m.nodes_in_box(lo, hi);
}

}  // namespace

// ---- markers from the surface -------------------------------------------------------------------
TEST(SurfaceMarkers, OpenPolylineSpacingVolumeAndPlacement) {
  // An L-shaped open polyline sampled finely (like PD surface nodes), resampled at h.
  std::vector<double> pts;
  const double d = 0.005;
  for (int k = 0; k <= 200; ++k) pts.insert(pts.end(), {1.0, k * d});           // up 1.0
  for (int k = 1; k <= 20; ++k) pts.insert(pts.end(), {1.0 + k * d, 1.0});        // right 0.1
  const double h = 0.025, L = 1.1;
  const auto chains = fa::resample_surface(pts, h, h);
  ASSERT_EQ(chains.size(), 1u);
  const auto& c = chains[0];
  EXPECT_FALSE(c.closed);
  EXPECT_NEAR(c.length, L, 1e-12);
  EXPECT_EQ(c.dv.size(), std::size_t(std::lround(L / h)));
  double vol = 0;
  for (double v : c.dv) vol += v;
  EXPECT_NEAR(vol, L * h, 1e-12);  // Σ ΔV_l = L h (shell of thickness h)
  for (std::size_t l = 0; l < c.dv.size(); ++l)
    EXPECT_LT(distance_to_polyline(pts, c.xy[2 * l], c.xy[2 * l + 1], false), 1e-12) << "marker " << l;
  // spacing along the straight part is Δs = L/n; the first marker sits Δs/2 above the start
  const double ds = L / double(c.dv.size());
  EXPECT_NEAR(c.xy[1], 0.5 * ds, 1e-12);
  EXPECT_NEAR(c.xy[3] - c.xy[1], ds, 1e-12);
}

TEST(SurfaceMarkers, ClosedCircleAndChainBreaks) {
  // a circle of radius 0.5 sampled at 400 points, then a separate segment far away
  std::vector<double> pts;
  const int N = 400;
  for (int k = 0; k < N; ++k) {
    const double a = 2 * std::numbers::pi * k / N;
    pts.insert(pts.end(), {2 + 0.5 * std::cos(a), 2 + 0.5 * std::sin(a)});
  }
  for (int k = 0; k <= 100; ++k) pts.insert(pts.end(), {5.0, 1.0 + 0.01 * k});
  const double h = 0.05;
  const auto chains = fa::resample_surface(pts, h, h);
  ASSERT_EQ(chains.size(), 2u);
  EXPECT_TRUE(chains[0].closed);
  EXPECT_FALSE(chains[1].closed);
  const double perimeter = 2 * N * 0.5 * std::sin(std::numbers::pi / N);
  EXPECT_NEAR(chains[0].length, perimeter, 1e-12);
  EXPECT_EQ(chains[0].dv.size(), std::size_t(std::lround(perimeter / h)));
  for (std::size_t l = 0; l < chains[0].dv.size(); ++l) {
    const double r = std::hypot(chains[0].xy[2 * l] - 2, chains[0].xy[2 * l + 1] - 2);
    EXPECT_NEAR(r, 0.5, 1e-4);
  }
  EXPECT_NEAR(chains[1].length, 1.0, 1e-12);
}

// Retraction (Breugem 2012) of a solid's surface markers: into the body by r h, whichever way the
// chain runs; an open chain standing on a wall is closed through the wall; a membrane stays put.
TEST(SurfaceMarkers, RetractionMovesMarkersIntoTheBodyAndLeavesAMembrane) {
  std::vector<double> circle;
  const int N = 400;
  for (int k = 0; k < N; ++k) {
    const double a = 2 * std::numbers::pi * k / N;
    circle.insert(circle.end(), {2 + 0.5 * std::cos(a), 2 + 0.5 * std::sin(a)});
  }
  const double h = 0.05, r = 0.3 * h;
  for (bool reversed : {false, true}) {  // counter-clockwise and clockwise
    std::vector<double> pts = circle;
    if (reversed)
      for (int k = 0; k < N / 2; ++k) std::swap(pts[2 * k], pts[2 * (N - 1 - k)]), std::swap(pts[2 * k + 1], pts[2 * (N - 1 - k) + 1]);
    auto chains = fa::resample_surface(pts, h, h);
    ASSERT_TRUE(chains[0].closed);
    fa::retract_chain(chains[0], r);
    for (std::size_t l = 0; l < chains[0].dv.size(); ++l)
      EXPECT_NEAR(std::hypot(chains[0].xy[2 * l] - 2, chains[0].xy[2 * l + 1] - 2), 0.5 - r, 2e-4) << "reversed " << reversed;
  }
  // the flap's outline: up the upstream face x = 1, across the top y = 1, down x = 1.1 (open, on a wall)
  std::vector<double> flap;
  const double d = 0.005;
  for (int k = 0; k <= 200; ++k) flap.insert(flap.end(), {1.0, k * d});
  for (int k = 1; k <= 20; ++k) flap.insert(flap.end(), {1.0 + k * d, 1.0});
  for (int k = 199; k >= 0; --k) flap.insert(flap.end(), {1.1, k * d});
  auto chains = fa::resample_surface(flap, h, h);
  ASSERT_EQ(chains.size(), 1u);
  ASSERT_FALSE(chains[0].closed);
  const auto before = chains[0];
  fa::retract_chain(chains[0], r);
  for (std::size_t l = 0; l < before.dv.size(); ++l) {
    const double x0 = before.xy[2 * l], y0 = before.xy[2 * l + 1], x = chains[0].xy[2 * l], y = chains[0].xy[2 * l + 1];
    if (y0 < 0.9) { EXPECT_NEAR(std::fabs(x - x0), r, 1e-12) << l; }  // on a face: r across it, inward
    EXPECT_GT(x, 1.0) << l;
    EXPECT_LT(x, 1.1) << l;
    EXPECT_LT(y, 1.0) << l;
  }
  // a straight membrane encloses nothing: unchanged
  std::vector<double> line;
  for (int k = 0; k <= 100; ++k) line.insert(line.end(), {5.0, 1.0 + 0.01 * k});
  auto m = fa::resample_surface(line, h, h);
  const auto m0 = m[0];
  fa::retract_chain(m[0], r);
  EXPECT_EQ(m[0].xy, m0.xy);
}

TEST(SurfaceMarkers, RefusesBadInput) {
  EXPECT_THROW(fa::resample_surface(std::vector<double>{1.0, 2.0}, 0.1, 0.1), std::invalid_argument);
  EXPECT_THROW(fa::resample_surface(std::vector<double>{0, 0, NAN, 1}, 0.1, 0.1), std::invalid_argument);
  EXPECT_THROW(fa::resample_surface(std::vector<double>{0, 0, 1, 1}, 0.0, 0.1), std::invalid_argument);
}

// ---- the PD interface ------------------------------------------------------------------------------
TEST(StructureInterface, FlapSurfaceIsOneOrderedOpenChainWithoutTheClamp) {
  const double dx = 5e-5;
  const PdModel m = flap_model(20, 200, dx);
  const auto clamp = clamp_nodes(m);
  const auto iface = sa::ordered_interface(m, clamp);
  // the three wetted faces: 200 + 200 nodes on the sides, 18 between them on top
  EXPECT_EQ(iface.size(), 418u);
  for (int n : iface) EXPECT_GT(m.ref_y(n), 0.0) << "a constrained node in the interface";
  for (std::size_t k = 1; k < iface.size(); ++k)
    EXPECT_LE(std::hypot(m.ref_x(iface[k]) - m.ref_x(iface[k - 1]), m.ref_y(iface[k]) - m.ref_y(iface[k - 1])),
              std::sqrt(2.0) * dx * (1 + 1e-9))
        << "jump at " << k;
  // an open chain: starts and ends next to the wall, on opposite faces
  EXPECT_NEAR(m.ref_y(iface.front()), 0.5 * dx, 1e-12);
  EXPECT_NEAR(m.ref_y(iface.back()), 0.5 * dx, 1e-12);
  EXPECT_GT(std::abs(m.ref_x(iface.front()) - m.ref_x(iface.back())), 10 * dx);
  // and the fluid resamples it into one open chain of about 2 L / h markers
  std::vector<double> xy;
  for (int n : iface) xy.insert(xy.end(), {m.ref_x(n), m.ref_y(n)});
  const auto chains = fa::resample_surface(xy, 5 * dx, 5 * dx);
  ASSERT_EQ(chains.size(), 1u);
  EXPECT_FALSE(chains[0].closed);
  EXPECT_NEAR(double(chains[0].dv.size()), (2 * 200 * dx + 19 * dx) / (5 * dx), 1.0);
}

TEST(StructureInterface, BodySurfacePointsLieOnTheOutlineHalfASpacingOut) {
  for (const double dx : {2e-4, 1e-4, 5e-5}) {
    const int nx = int(std::lround(1e-3 / dx)), ny = int(std::lround(1e-2 / dx));
    const PdModel m = flap_model(nx, ny, dx);
    const auto iface = sa::ordered_interface(m, clamp_nodes(m));
    const auto nodes = sa::interface_points(m, iface, false);
    const auto body = sa::interface_points(m, iface, true);
    ASSERT_EQ(body.size(), 2 * iface.size());
    int corners = 0;
    for (std::size_t k = 0; k < iface.size(); ++k) {
      EXPECT_EQ(nodes[2 * k], m.ref_x(iface[k]));
      const double x = body[2 * k], y = body[2 * k + 1];
      // on the rectangle's outline x = 0 or nx dx (sides) or y = ny dx (top), never inside it
      const bool side = std::abs(x) < 1e-12 || std::abs(x - nx * dx) < 1e-12, top = std::abs(y - ny * dx) < 1e-12;
      EXPECT_TRUE(side || top) << "dx " << dx << ", point " << k << " at (" << x << ", " << y << ")";
      corners += side && top;
      const double d = std::hypot(x - nodes[2 * k], y - nodes[2 * k + 1]);
      EXPECT_TRUE(std::abs(d - 0.5 * dx) < 1e-12 || std::abs(d - std::sqrt(0.5) * dx) < 1e-12) << d / dx;
    }
    EXPECT_EQ(corners, 2) << "the two top corners";
  }
}

TEST(StructureInterface, ClosedBodyGivesAClosedChainOfAllSurfaceNodes) {
  const double dx = 1e-3;
  PdConfig c;
  c.dimension = fsi::structure::Dimension::plane_stress;
  c.youngs_modulus_Pa = 1e6;
  c.density_kg_m3 = 1000;
  fsi::structure::Shape s;
  fsi::structure::Primitive d;
  d.kind = fsi::structure::Primitive::Kind::disk;
  d.center_m[0] = d.center_m[1] = 0.0;
  d.radius_m = 0.02;
  s.primitives.push_back(d);
  c.lattice = fsi::structure::lattice_from_shape(s, dx, false);
  const PdModel m(c);
  const auto iface = sa::ordered_interface(m, {});
  EXPECT_EQ(iface.size(), m.surface_nodes().nodes.size());
  std::vector<double> xy;
  for (int n : iface) xy.insert(xy.end(), {m.ref_x(n), m.ref_y(n)});
  const auto chains = fa::resample_surface(xy, 2 * dx, 2 * dx);
  ASSERT_EQ(chains.size(), 1u);
  EXPECT_TRUE(chains[0].closed);
}

// ---- loads over the window ---------------------------------------------------------------------------
TEST(InterfaceLoad, ConstantAndLinearHoldAndTotalForce) {
  PdModel m = flap_model(4, 10, 1e-3);
  const auto iface = sa::ordered_interface(m, clamp_nodes(m));
  const std::size_t n = iface.size();
  for (auto hold : {sa::LoadHold::constant, sa::LoadHold::linear}) {
    sa::InterfaceLoad load(iface, hold);
    std::vector<double> b0(2 * n, 0.0), b1(2 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) b0[2 * i] = 10.0, b1[2 * i] = 30.0, b1[2 * i + 1] = -4.0;
    load.set_window_load(b0);
    load.apply(m, 1.0);
    load.accept_window();
    load.set_window_load(b1);
    const auto F = load.total_force_N(m);  // Σ b_i ΔV_i of the new window
    EXPECT_NEAR(F[0], 30.0 * n * m.node_volume_m3(0), 1e-15);
    EXPECT_NEAR(F[1], -4.0 * n * m.node_volume_m3(0), 1e-15);
    // internal force is zero at rest, so the acceleration after one tiny step shows b
    load.apply(m, 0.25);
    PdModel probe = m;
    probe.step(1e-9);
    const double expect_bx = hold == sa::LoadHold::linear ? 10.0 + 0.25 * 20.0 : 30.0;
    const int node = iface[n / 2];
    EXPECT_NEAR(probe.vx(node) / 1e-9 * m.config().density_kg_m3, expect_bx, 1e-3 * expect_bx);
  }
  sa::InterfaceLoad load(iface, sa::LoadHold::constant);
  EXPECT_THROW(load.set_window_load(std::vector<double>(3, 0.0)), std::invalid_argument);
  EXPECT_THROW(sa::load_hold_from_name("cubic"), std::invalid_argument);
}

// Gravity in a coupled run (issue 15): the applied load is the coupler's load plus ρ_s g on every node,
// so the total force the model carries is the fluid load plus ρ_s g V exactly, in both holds and with
// a fictitious-mass background; the exchanged force (total_force_N) stays the fluid's alone.
TEST(InterfaceLoad, GravityAddsRhoGVToTheFluidLoad) {
  PdModel m = flap_model(4, 10, 1e-3);
  const auto iface = sa::ordered_interface(m, clamp_nodes(m));
  const std::size_t n = iface.size();
  const double rho = m.config().density_kg_m3, g[2] = {0.3, -2.0};
  double V = 0;
  for (int k = 0; k < m.num_nodes(); ++k) V += m.node_volume_m3(k);
  for (const bool background : {false, true})
    for (auto hold : {sa::LoadHold::constant, sa::LoadHold::linear}) {
      sa::InterfaceLoad load(iface, hold);
      load.set_uniform_load(rho * g[0], rho * g[1]);
      std::vector<double> bg_x(m.num_nodes(), 0.0), bg_y(m.num_nodes(), 0.0);
      if (background) {
        for (int k = 0; k < m.num_nodes(); ++k) bg_x[k] = 0.5 * k, bg_y[k] = -0.25 * k;
        load.set_background(bg_x, bg_y);
      }
      std::vector<double> b(2 * n);
      for (std::size_t i = 0; i < n; ++i) b[2 * i] = 7.0 + i, b[2 * i + 1] = -3.0 * i;
      load.set_window_load(b);
      load.apply(m, 1.0);
      const auto fluid = load.total_force_N(m);
      double bgx = 0, bgy = 0;
      for (int k = 0; k < m.num_nodes(); ++k) bgx += bg_x[k] * m.node_volume_m3(k), bgy += bg_y[k] * m.node_volume_m3(k);
      const auto applied = sa::InterfaceLoad::applied_total_force_N(m);
      const double scale = std::abs(fluid[0]) + std::abs(fluid[1]) + rho * 2.0 * V + std::abs(bgx) + std::abs(bgy);
      EXPECT_NEAR(applied[0], fluid[0] + rho * g[0] * V + bgx, 1e-14 * scale);
      EXPECT_NEAR(applied[1], fluid[1] + rho * g[1] * V + bgy, 1e-14 * scale);
      // every node off the interface carries exactly ρ_s g (plus its background)
      std::vector<char> on(m.num_nodes(), 0);
      for (int i : iface) on[i] = 1;
      for (int k = 0; k < m.num_nodes(); ++k)
        if (!on[k]) {
          EXPECT_EQ(m.body_force_x(k), rho * g[0] + bg_x[k]);
          EXPECT_EQ(m.body_force_y(k), rho * g[1] + bg_y[k]);
        }
      // the fluid's own total is unchanged by gravity
      double fx = 0;
      for (std::size_t i = 0; i < n; ++i) fx += b[2 * i] * m.node_volume_m3(iface[i]);
      EXPECT_NEAR(fluid[0], fx, 1e-15 * std::abs(fx));
    }
}

// ---- the surface filter ---------------------------------------------------------------------------------
TEST(SurfaceFilter, KeepsConstantsAndTotalsAndSmoothsASpike) {
  const double dx = 5e-5;
  const PdModel m = flap_model(20, 200, dx);
  const auto iface = sa::ordered_interface(m, clamp_nodes(m));
  const std::size_t n = iface.size();
  const sa::SurfaceFilter f(m, iface, 5 * dx);
  ASSERT_FALSE(f.identity());
  std::vector<double> c(2 * n), out(2 * n);
  for (std::size_t i = 0; i < n; ++i) c[2 * i] = 3e-4, c[2 * i + 1] = -1e-4;
  f.smooth(c, out);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(out[2 * i], 3e-4, 1e-18);
    EXPECT_NEAR(out[2 * i + 1], -1e-4, 1e-18);
  }
  std::vector<double> b(2 * n, 0.0), bf(2 * n);
  b[2 * 100] = 1e5, b[2 * 101 + 1] = -3e4;  // two spikes
  f.spread_loads(m, iface, b, bf);
  double sx = 0, sy = 0, peak = 0;
  for (std::size_t i = 0; i < n; ++i) sx += bf[2 * i], sy += bf[2 * i + 1], peak = std::max(peak, bf[2 * i]);
  EXPECT_NEAR(sx, 1e5, 1e-9);  // equal node volumes: Σ b is Σ F / ΔV
  EXPECT_NEAR(sy, -3e4, 1e-9);
  EXPECT_LT(peak, 0.25 * 1e5);  // spread over ~2 × 5 nodes
  const sa::SurfaceFilter none(m, iface, 0.0);
  EXPECT_TRUE(none.identity());
}

// ---- watch-point statistics ---------------------------------------------------------------------------
TEST(SeriesStats, SineMeanAmplitudeFrequencyAndSteady) {
  std::vector<double> t, x, c;
  const double f = 2.75, dt = 1.5e-3;
  for (int k = 0; k < 6667; ++k) {
    t.push_back(k * dt);
    x.push_back(1e-3 + 2e-4 * std::sin(2 * std::numbers::pi * f * k * dt));
    c.push_back(3e-3 * (1 - std::exp(-k * dt)));
  }
  const auto s = sa::series_stats(t, x, 5.0);
  EXPECT_NEAR(s.mean, 1e-3, 2e-4 / (std::numbers::pi * 13.75));  // 13.75 periods: the partial one biases the mean
  EXPECT_NEAR(s.amplitude, 2e-4, 1e-6);
  EXPECT_NEAR(s.frequency_hz, f, 0.02 * f);
  EXPECT_DOUBLE_EQ(s.final, x.back());
  // a ripple below the threshold (0.5 % of the mean) gets no frequency: 3.4 um on 3.5 mm, as the demo's tip
  std::vector<double> r;
  for (int k = 0; k < 6667; ++k) r.push_back(3.5e-3 + 3.4e-6 * std::sin(2 * std::numbers::pi * f * k * dt));
  const auto rs = sa::series_stats(t, r, 5.0);
  EXPECT_EQ(rs.frequency_hz, 0.0);
  EXPECT_NEAR(rs.amplitude, 3.4e-6, 1e-8);
  EXPECT_NEAR(sa::series_stats(t, r, 5.0, 0.0).frequency_hz, f, 0.02 * f);  // without the threshold it has one
  const auto q = sa::series_stats(t, c, 5.0);  // monotone: no oscillation, no frequency
  EXPECT_EQ(q.frequency_hz, 0.0);
  EXPECT_NEAR(q.final, c.back(), 0.0);
}

// ---- start-up state file --------------------------------------------------------------------------------
TEST(StartupState, RoundTripAndRefusals) {
  const auto dir = fsi::testing::scratch_dir("fsi-startup");
  fsi::fluid::FlowState s;
  for (int k = 0; k < 50; ++k) s.u.push_back(0.1 * k), s.v.push_back(-0.2 * k), s.p.push_back(k * k);
  s.t = 12.5;
  s.steps = 4167;
  const auto fp = fa::fingerprint("scene A");
  EXPECT_NE(fp, fa::fingerprint("scene B"));
  fa::save_flow_state(dir / "s.state", s, fp);
  fsi::fluid::FlowState r;
  std::string why;
  ASSERT_TRUE(fa::load_flow_state(dir / "s.state", fp, 50, r, why)) << why;
  EXPECT_EQ(r.u, s.u);
  EXPECT_EQ(r.v, s.v);
  EXPECT_EQ(r.p, s.p);
  EXPECT_EQ(r.t, s.t);
  EXPECT_EQ(r.steps, s.steps);
  EXPECT_FALSE(fa::load_flow_state(dir / "s.state", fa::fingerprint("scene B"), 50, r, why));
  EXPECT_NE(why.find("fingerprint"), std::string::npos);
  EXPECT_FALSE(fa::load_flow_state(dir / "s.state", fp, 51, r, why));
  EXPECT_FALSE(fa::load_flow_state(dir / "missing.state", fp, 50, r, why));
  std::filesystem::resize_file(dir / "s.state", 100);
  EXPECT_FALSE(fa::load_flow_state(dir / "s.state", fp, 50, r, why));
  std::filesystem::remove_all(dir);
}

// ---- the added-mass signature (fluid_solver/adapter/include/fsi/fluid/added_mass.hpp) ---------
TEST(AddedMassSignature, GrowingSwingsAreAddedMassOtherHistoriesAreNot) {
  using fsi::fluid::added_mass_signature;
  // |F_k - F_{k-1}| of configs/flap_coarse_test_explicit.toml, windows 6..12 (its
  // fluid_interface.csv, 2026-12-23): the run the fluid stops with a CFL blow-up in window 13
  const std::vector<double> flap{128.9, 86.5, 304.0, 394.6, 434.2, 906.9};
  EXPECT_TRUE(added_mass_signature(flap));
  const std::vector<double> longer{1, 2, 1, 3, 128.9, 86.5, 304.0, 394.6, 434.2, 906.9};  // only the last six count
  EXPECT_TRUE(added_mass_signature(longer));
  // not added mass: a force ramp (constant changes), a force settling (shrinking changes), one
  // jump then calm, too few windows, no change at all
  EXPECT_FALSE(added_mass_signature(std::vector<double>{5, 5, 5, 5, 5, 5}));
  EXPECT_FALSE(added_mass_signature(std::vector<double>{906.9, 434.2, 394.6, 304.0, 86.5, 128.9}));
  EXPECT_FALSE(added_mass_signature(std::vector<double>{1, 1, 1, 1, 1, 500}));  // c >= 2a but b = a
  EXPECT_FALSE(added_mass_signature(std::vector<double>{128.9, 86.5, 304.0, 394.6, 434.2}));
  EXPECT_FALSE(added_mass_signature(std::vector<double>(6, 0.0)));
  // slow growth (x1.2 per pair) is not called divergence either
  EXPECT_FALSE(added_mass_signature(std::vector<double>{10, 9, 12, 11, 14.4, 13}));
}
