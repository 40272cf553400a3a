// Structure core: property tests of the PMB model, the integrators and the structure-only run.
#include <gtest/gtest.h>

#include <array>
#include <limits>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "fsi/structure/analytic.hpp"
#include "fsi/structure/structure_run.hpp"

#include "common/scratch.hpp"

using namespace fsi::structure;
namespace fs = std::filesystem;

namespace {

Shape rectangle(double x0, double y0, double x1, double y1) {
  Primitive p;
  p.min_m[0] = x0; p.min_m[1] = y0; p.max_m[0] = x1; p.max_m[1] = y1;
  return Shape{{p}};
}

PdConfig plate_config(double dx, int nx, int ny, Dimension d = Dimension::plane_stress) {
  PdConfig c;
  c.dimension = d;
  c.lattice = lattice_from_shape(rectangle(0, 0, nx * dx, ny * dx), dx, false);
  c.youngs_modulus_Pa = 70e9;
  c.density_kg_m3 = 2700;
  c.thickness_m = 1e-3;
  return c;
}

// A bar fixed at x = 0 (three clamped nodes behind it), u = εx, at rest.
PdModel bar_model(int n, Integrator integ, double damping = 0) {
  const double L = 1.0, dx = L / n;
  PdConfig c;
  c.dimension = Dimension::chain_1d;
  c.lattice = lattice_from_shape(rectangle(-3 * dx, 0, L, dx), dx, true);
  c.youngs_modulus_Pa = 200e9;
  c.density_kg_m3 = 7840;
  c.area_m2 = 1e-6;
  c.integrator = integ;
  c.damping_kg_m3_s = damping;
  PdModel m(c);
  m.set_displacement([](double x, double, double& ux, double& uy) { ux = 1e-3 * x; uy = 0; });
  const double lo[2] = {-1, -1}, hi[2] = {0, 1};
  m.clamp(m.nodes_in_box(lo, hi));
  return m;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

fs::path temp_dir(const std::string& name) {
  return fsi::testing::scratch_dir("fsi_structure_test_" + name);
}

}  // namespace

// ---- bonds, forces, symmetry ------------------------------------------------------------------

TEST(PdModel, BondsStoredOnceAndFamilyMatchesHorizon) {
  auto m = PdModel(plate_config(1e-3, 30, 20));
  // Interior family at m = 3 with β > 0: lattice points with |ξ| ≤ 3.5 Δx (excluding 0).
  int fam = 0;
  for (int a = -4; a <= 4; ++a)
    for (int b = -4; b <= 4; ++b)
      if ((a || b) && std::hypot(a, b) <= 3.5) ++fam;
  EXPECT_EQ(fam, 36);
  EXPECT_GT(m.num_bonds(), 0);
  EXPECT_LT(m.num_bonds(), 600LL * fam / 2);  // surfaces have smaller families, each bond once
  EXPECT_LE(double(m.bytes_held()) / m.num_bonds(), 40.0);
}

TEST(PdModel, NewtonsThirdLawToRoundOff) {
  PdConfig c = plate_config(1e-3, 40, 25);
  Primitive hole;
  hole.kind = Primitive::Kind::disk;
  hole.subtract = true;
  hole.center_m[0] = 0.02; hole.center_m[1] = 0.012; hole.radius_m = 0.006;
  Shape s = rectangle(0, 0, 0.04, 0.025);
  s.primitives.push_back(hole);
  c.lattice = lattice_from_shape(s, 1e-3, false);
  PdModel m(c);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1e-5, 1e-5);
  m.set_displacement([&](double, double, double& ux, double& uy) { ux = U(rng); uy = U(rng); });
  std::vector<double> fx, fy;
  m.internal_force(fx, fy);
  double sx = 0, sy = 0, scale = 0;
  for (int n = 0; n < m.num_nodes(); ++n) {
    sx += fx[n] * m.node_volume_m3(n); sy += fy[n] * m.node_volume_m3(n);
    scale += (std::abs(fx[n]) + std::abs(fy[n])) * m.node_volume_m3(n);
  }
  ASSERT_GT(scale, 0);
  EXPECT_LT(std::abs(sx) / scale, 1e-13);
  EXPECT_LT(std::abs(sy) / scale, 1e-13);
  // Moment too (central bond forces): Σ (x+u) × f = 0.
  double mz = 0;
  for (int n = 0; n < m.num_nodes(); ++n)
    mz += ((m.ref_x(n) + m.ux(n)) * fy[n] - (m.ref_y(n) + m.uy(n)) * fx[n]) * m.node_volume_m3(n);
  EXPECT_LT(std::abs(mz) / (scale * 0.04), 1e-12);
}

// A body taller than wide is stored with y as the fast index (fewer swept pairs wrap around a row
// end): its forces must be those of the same body reflected across the diagonal x = y (stored x
// fastest), reflected back, and its PdState must keep the x-fastest site order of the node ids.
TEST(PdModel, TallLatticeStoredAlongItsLengthMatchesTheReflectedWideOne) {
  const double dx = 1e-3;
  auto body = [&](bool tall) {
    Shape s = tall ? rectangle(0, 0, 12 * dx, 30 * dx) : rectangle(0, 0, 30 * dx, 12 * dx);
    Primitive hole;
    hole.kind = Primitive::Kind::disk;
    hole.subtract = true;
    hole.center_m[0] = (tall ? 5 : 11) * dx; hole.center_m[1] = (tall ? 11 : 5) * dx; hole.radius_m = 3 * dx;
    s.primitives.push_back(hole);
    PdConfig c = plate_config(dx, 1, 1, Dimension::plane_strain);
    c.lattice = lattice_from_shape(s, dx, false);
    return c;
  };
  PdModel wide(body(false)), tall(body(true));
  ASSERT_EQ(wide.num_nodes(), tall.num_nodes());
  ASSERT_EQ(wide.num_bonds(), tall.num_bonds());
  auto f = [](double x, double y) { return 1e-4 * x + 3e-3 * x * y - 2e-5 * y; };
  auto g = [](double x, double y) { return -4e-5 * y + 2e-3 * x * x + 1e-5 * x; };
  wide.set_displacement([&](double x, double y, double& ux, double& uy) { ux = f(x, y); uy = g(x, y); });
  tall.set_displacement([&](double x, double y, double& ux, double& uy) { ux = g(y, x); uy = f(y, x); });
  std::vector<double> wfx, wfy, tfx, tfy;
  wide.internal_force(wfx, wfy);
  tall.internal_force(tfx, tfy);
  const double scale = std::max(max_abs(wfx), max_abs(wfy));
  ASSERT_GT(scale, 0);
  double err = 0;
  for (int n = 0; n < tall.num_nodes(); ++n) {
    const int w = wide.nearest_node(tall.ref_y(n), tall.ref_x(n));  // the reflected node
    ASSERT_NEAR(wide.ref_x(w), tall.ref_y(n), 1e-9 * dx);
    ASSERT_NEAR(wide.ref_y(w), tall.ref_x(n), 1e-9 * dx);
    err = std::max({err, std::abs(tfx[n] - wfy[w]), std::abs(tfy[n] - wfx[w])});
  }
  EXPECT_LT(err / scale, 1e-12);
  // PdState in node order (the full rectangle: node n is public site n), and a restore into a
  // fresh model continues the trajectory bitwise.
  PdConfig c = plate_config(dx, 8, 40);
  PdModel a(c);
  a.set_displacement([&](double x, double y, double& ux, double& uy) { ux = f(x, y); uy = g(x, y); });
  const double dt = 0.5 * a.stable_dt();
  for (int k = 0; k < 20; ++k) a.step(dt);
  const PdState s = a.save_state();
  ASSERT_EQ(int(s.ux.size()), a.num_nodes());
  for (int n = 0; n < a.num_nodes(); ++n) {
    ASSERT_EQ(s.ux[n], a.ux(n));
    ASSERT_EQ(s.vy[n], a.vy(n));
  }
  for (int k = 0; k < 10; ++k) a.step(dt);
  PdModel b(c);
  b.restore_state(s);
  for (int k = 0; k < 10; ++k) b.step(dt);
  for (int n = 0; n < a.num_nodes(); ++n) {
    ASSERT_EQ(a.ux(n), b.ux(n)) << n;
    ASSERT_EQ(a.vy(n), b.vy(n)) << n;
  }
}

// The force loop split over two threads (each with its own force and j-side arrays) gives the one
// thread's forces and trajectory to round-off (the sums' order differs), step after step.
TEST(PdModel, TwoThreadsGiveTheOneThreadForcesAndSteps) {
  PdConfig c = plate_config(1e-3, 60, 45);
  std::vector<double> f1x, f1y, f2x, f2y;
  auto field = [](double x, double y, double& ux, double& uy) { ux = 1e-4 * x + 2e-3 * x * y; uy = -3e-5 * y + 1e-3 * x * x; };
  c.threads = 1;
  PdModel one(c);
  c.threads = 2;
  PdModel two(c);
  one.set_displacement(field);
  two.set_displacement(field);
  const double dt = 0.5 * one.stable_dt();
  for (int k = 0; k < 5; ++k) { one.step(dt); two.step(dt); }
  one.internal_force(f1x, f1y);
  two.internal_force(f2x, f2y);
  const double scale = std::max(max_abs(f1x), max_abs(f1y));
  ASSERT_GT(scale, 0);
  double err = 0, du = 0, u = 0;
  for (int n = 0; n < one.num_nodes(); ++n) {
    err = std::max({err, std::abs(f1x[n] - f2x[n]), std::abs(f1y[n] - f2y[n])});
    du = std::max({du, std::abs(one.ux(n) - two.ux(n)), std::abs(one.uy(n) - two.uy(n))});
    u = std::max({u, std::abs(one.ux(n)), std::abs(one.uy(n))});
  }
  EXPECT_LT(err / scale, 1e-12);
  EXPECT_LT(du / u, 1e-12);
}

// check_finite's stretch test (its vectorised pre-pass included) finds one over-stretched bond,
// names its node, and passes the same state under a looser limit.
TEST(PdModel, CheckFiniteFindsTheOneExplodingBond) {
  for (bool tall : {false, true}) {
    PdModel m(tall ? plate_config(1e-3, 9, 31) : plate_config(1e-3, 31, 9));
    const double x0 = tall ? 0.0045 : 0.0155, y0 = tall ? 0.0155 : 0.0045;
    const int moved = m.nearest_node(x0, y0);
    m.set_displacement([&](double x, double y, double& ux, double& uy) {
      const bool here = std::abs(x - m.ref_x(moved)) < 1e-9 && std::abs(y - m.ref_y(moved)) < 1e-9;
      ux = here ? 2.5e-3 : 1e-6 * x;  // the moved node's bonds to its neighbours: s up to 2.5
      uy = 0;
    });
    EXPECT_NO_THROW(m.check_finite(10.0));
    try {
      m.check_finite(1.0);
      FAIL() << "no exploding bond found";
    } catch (const NumericalFailure& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("exploding bond stretch"), std::string::npos) << msg;
      EXPECT_NE(msg.find("node"), std::string::npos) << msg;
    }
  }
}

TEST(PdModel, RigidTranslationAndFiniteRotationGiveNoInternalForce) {
  PdModel m(plate_config(1e-3, 30, 20));
  std::vector<double> fx, fy;
  // Reference force scale: a uniform 1e-3 strain, boundary nodes feel c·s·(…).
  m.set_displacement([](double x, double, double& ux, double& uy) { ux = 1e-3 * x; uy = 0; });
  m.internal_force(fx, fy);
  const double scale = max_abs(fx);
  ASSERT_GT(scale, 0);
  m.set_displacement([](double, double, double& ux, double& uy) { ux = 0.37; uy = -1.2; });
  m.internal_force(fx, fy);
  EXPECT_LT(max_abs(fx) / scale, 1e-9);
  EXPECT_LT(max_abs(fy) / scale, 1e-9);
  const double th = 0.7;  // 40 degrees about (0.01, 0.02), plus a translation
  m.set_displacement([&](double x, double y, double& ux, double& uy) {
    const double X = x - 0.01, Y = y - 0.02;
    ux = std::cos(th) * X - std::sin(th) * Y - X + 0.3;
    uy = std::sin(th) * X + std::cos(th) * Y - Y - 0.1;
  });
  m.internal_force(fx, fy);
  EXPECT_LT(max_abs(fx) / scale, 1e-9);
  EXPECT_LT(max_abs(fy) / scale, 1e-9);
}

TEST(PdModel, SurfaceCorrectionRestoresBulkEnergyUnderUniformStrain) {
  // Under u = εx every node's energy density should be the continuum value; with the correction
  // the total strain energy matches W∞ V to within the y-extension cross-term (bonds inclined).
  for (bool corr : {false, true}) {
    PdConfig c = plate_config(1e-3, 40, 40);
    c.surface_correction = corr;
    PdModel m(c);
    const double eps = 1e-6;
    m.set_displacement([&](double x, double, double& ux, double& uy) { ux = eps * x; uy = 0; });
    const double nu = 1.0 / 3.0, E = c.youngs_modulus_Pa;
    const double W = 0.5 * E / (1 - nu * nu) * eps * eps * 0.04 * 0.04 * 1e-3;  // uniaxial strain
    const double ratio = m.strain_energy_J() / W;
    if (corr) { EXPECT_NEAR(ratio, 1.0, 0.02) << "corrected"; }
    else EXPECT_LT(ratio, 0.98) << "uncorrected surfaces are soft";
  }
}

// Tensor surface correction: each node's discrete elasticity tensor equals the continuum's, so the
// total energy under ANY uniform strain is exact (not only under the two calibration extensions),
// the bulk is isotropic with the nominal ν, and a plate with a hole (inclined surfaces) still
// obeys Newton's third law and feels no force under a finite rigid rotation.
TEST(PdModel, TensorSurfaceCorrectionIsExactUnderEveryUniformStrain) {
  for (auto d : {Dimension::plane_stress, Dimension::plane_strain}) {
    PdConfig c = plate_config(1e-3, 30, 20, d);
    c.surface_correction_method = SurfaceCorrectionMethod::tensor;
    PdModel m(c);
    const double nu = d == Dimension::plane_stress ? 1.0 / 3.0 : 0.25;
    EXPECT_DOUBLE_EQ(m.poisson_ratio(), nu);
    EXPECT_LE(m.surface_scalar_nodes(), 4) << "only the corners may lack the bonds for five moments";
    // Plane stress C = E/(1−ν²) [1 ν 0; ν 1 0; 0 0 (1−ν)/2]; plane strain with E/(1−ν²), ν/(1−ν).
    const double E = c.youngs_modulus_Pa;
    const double Ep = d == Dimension::plane_stress ? E : E / (1 - nu * nu), np = d == Dimension::plane_stress ? nu : nu / (1 - nu);
    const double V = 0.03 * 0.02 * c.thickness_m, e = 1e-6;
    struct Strain { double xx, yy, xy; };  // engineering shear γ = 2ε_xy
    for (const Strain st : {Strain{e, 0, 0}, Strain{0, e, 0}, Strain{e, -np * e, 0}, Strain{0, 0, e}, Strain{0.3 * e, -0.7 * e, 0.5 * e}}) {
      m.set_displacement([&](double x, double y, double& ux, double& uy) { ux = st.xx * x + 0.5 * st.xy * y; uy = 0.5 * st.xy * x + st.yy * y; });
      const double W = 0.5 * Ep / (1 - np * np) * (st.xx * st.xx + st.yy * st.yy + 2 * np * st.xx * st.yy + 0.5 * (1 - np) * st.xy * st.xy) * V;
      EXPECT_NEAR(m.strain_energy_J() / W, 1.0, 1e-6) << name_of(d) << " strain " << st.xx << " " << st.yy << " " << st.xy;
    }
  }
  // The energy method misses the cross term: uniaxial stress at the surfaces is too stiff.
  PdConfig c = plate_config(1e-3, 30, 20);
  PdModel m(c);
  const double nu = m.poisson_ratio(), e = 1e-6;
  m.set_displacement([&](double x, double y, double& ux, double& uy) { ux = e * x; uy = -nu * e * y; });
  EXPECT_GT(m.strain_energy_J() / (0.5 * c.youngs_modulus_Pa * e * e * 0.03 * 0.02 * c.thickness_m), 1.005);
}

TEST(PdModel, TensorSurfaceCorrectionKeepsNewtonsThirdLawAndRigidRotations) {
  PdConfig c = plate_config(1e-3, 1, 1);
  c.surface_correction_method = SurfaceCorrectionMethod::tensor;
  Primitive hole;
  hole.kind = Primitive::Kind::disk;
  hole.subtract = true;
  hole.center_m[0] = 0.02; hole.center_m[1] = 0.012; hole.radius_m = 0.006;
  Shape s = rectangle(0, 0, 0.04, 0.025);
  s.primitives.push_back(hole);
  c.lattice = lattice_from_shape(s, 1e-3, false);
  PdModel m(c);
  std::vector<double> fx, fy;
  m.set_displacement([](double x, double, double& ux, double& uy) { ux = 1e-3 * x; uy = 0; });
  m.internal_force(fx, fy);
  const double scale = max_abs(fx);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1e-5, 1e-5);
  m.set_displacement([&](double, double, double& ux, double& uy) { ux = U(rng); uy = U(rng); });
  m.internal_force(fx, fy);
  double sx = 0, sy = 0, sum = 0;
  for (int n = 0; n < m.num_nodes(); ++n) { sx += fx[n]; sy += fy[n]; sum += std::abs(fx[n]) + std::abs(fy[n]); }
  EXPECT_LT(std::abs(sx) / sum, 1e-13);
  EXPECT_LT(std::abs(sy) / sum, 1e-13);
  const double th = 0.7;
  m.set_displacement([&](double x, double y, double& ux, double& uy) {
    ux = std::cos(th) * x - std::sin(th) * y - x + 0.3;
    uy = std::sin(th) * x + std::cos(th) * y - y - 0.1;
  });
  m.internal_force(fx, fy);
  EXPECT_LT(max_abs(fx) / scale, 1e-9);
  EXPECT_LT(max_abs(fy) / scale, 1e-9);
  // Bond factors stay positive: the stable step exists and is below the uncorrected bulk's by < 2×.
  PdConfig plain = c;
  plain.surface_correction = false;
  EXPECT_GT(m.stable_dt_silling_askari(), 0.5 * PdModel(plain).stable_dt_silling_askari());
}

TEST(PdModel, SurfaceNodesOutlineAndNormals) {
  PdModel m(plate_config(1e-3, 12, 5));
  const auto s = m.surface_nodes();
  EXPECT_EQ(int(s.nodes.size()), 2 * (12 + 5) - 4);
  ASSERT_EQ(s.outline.size(), s.nodes.size());
  for (std::size_t i = 0; i < s.nodes.size(); ++i) {
    const int n = s.nodes[i];
    EXPECT_NEAR(std::hypot(s.normal_x[i], s.normal_y[i]), 1.0, 1e-12);
    // Outward: points away from the centre.
    EXPECT_GT((m.ref_x(n) - 0.006) * s.normal_x[i] + (m.ref_y(n) - 0.0025) * s.normal_y[i], 0);
  }
  for (std::size_t i = 0; i + 1 < s.outline.size(); ++i) {  // consecutive outline nodes are lattice neighbours
    const int a = s.outline[i], b = s.outline[i + 1];
    EXPECT_NEAR(std::hypot(m.ref_x(a) - m.ref_x(b), m.ref_y(a) - m.ref_y(b)), 1e-3, 1e-12);
  }
}

TEST(PdModel, NodeVolumesAndBodyForceReachTheAcceleration) {
  PdConfig c = plate_config(2e-3, 5, 5);
  c.thickness_m = 3e-3;
  PdModel m(c);
  EXPECT_DOUBLE_EQ(m.node_volume_m3(0), 2e-3 * 2e-3 * 3e-3);
  // A free body under a uniform body force b accelerates as a whole at b/ρ (internal forces cancel).
  std::vector<int> all(m.num_nodes());
  for (int n = 0; n < m.num_nodes(); ++n) all[n] = n;
  m.add_body_force(all, 0, -2700 * 9.81);
  const double dt = 0.5 * m.stable_dt();
  for (int k = 0; k < 100; ++k) m.step(dt);
  const double t = 100 * dt;
  for (int n = 0; n < m.num_nodes(); ++n) {
    EXPECT_NEAR(m.uy(n), -0.5 * 9.81 * t * t, 1e-8 * 9.81 * t * t);  // round-off of 100 steps
    EXPECT_NEAR(m.vy(n), -9.81 * t, 1e-8 * 9.81 * t);
  }
}

// ---- the 1D bar (seed §3, eq. 4.16) ---------------------------------------------------------

TEST(Bar, MidpointFollowsSeriesSolutionForTwoPeriods) {
  for (Integrator integ : {Integrator::velocity_verlet, Integrator::rk3_low_storage}) {
    const int n = 400;
    PdModel m = bar_model(n, integ);
    const double c = std::sqrt(200e9 / 7840), T = bar_period_s(1.0, c);
    const double dt = 0.95 * m.stable_dt();
    const int mid = m.nearest_node(0.5, m.ref_y(0));
    BarSeriesAt exact(m.ref_x(mid), 1e-3, 1.0, c);
    double err = 0, prev = m.ux(mid), tprev = 0;
    std::vector<double> down;
    while (m.time_s() < 2 * T) {
      m.step(dt);
      const double u = m.ux(mid);
      err = std::max(err, std::abs(u - exact(m.time_s())));
      if (prev > 0 && u <= 0) down.push_back(tprev + (m.time_s() - tprev) * prev / (prev - u));
      prev = u; tprev = m.time_s();
    }
    EXPECT_LT(err / 1e-3, 0.02) << name_of(integ);
    ASSERT_EQ(down.size(), 2u) << name_of(integ);
    EXPECT_LT(std::abs((down[1] - down[0]) - T) / T, 0.005) << name_of(integ);
  }
}

TEST(Bar, VerletConservesEnergyOverTenPeriods) {
  PdModel m = bar_model(200, Integrator::velocity_verlet);
  const double c = std::sqrt(200e9 / 7840), T = bar_period_s(1.0, c);
  const double dt = 0.9 * m.stable_dt();
  const double E0 = m.kinetic_energy_J() + m.strain_energy_J();
  ASSERT_GT(E0, 0);
  double drift = 0;
  while (m.time_s() < 10 * T) {
    m.step(dt);
    if (m.steps() % 5 == 0) drift = std::max(drift, std::abs(m.kinetic_energy_J() + m.strain_energy_J() - E0) / E0);
  }
  EXPECT_LT(drift, 1e-3);
}

TEST(Bar, DampingOpposesMotionAndDissipates) {
  // −c_d u̇ (seed eq. 5.1) removes energy: after two periods the damped bar holds a fraction of
  // its energy while the undamped one keeps it; with the sign wrong the energy would grow.
  PdModel damped = bar_model(100, Integrator::velocity_verlet, 5e6);
  PdModel free = bar_model(100, Integrator::velocity_verlet, 0);
  const double dt = 0.9 * damped.stable_dt();
  const double E0 = damped.kinetic_energy_J() + damped.strain_energy_J();
  const double T = bar_period_s(1.0, std::sqrt(200e9 / 7840));
  double prev_window = E0;
  for (int w = 0; w < 8; ++w) {  // energy sampled every quarter period decreases
    while (damped.time_s() < (w + 1) * T / 4) { damped.step(dt); free.step(dt); }
    const double e = damped.kinetic_energy_J() + damped.strain_energy_J();
    EXPECT_LT(e, prev_window) << "quarter period " << w;
    prev_window = e;
  }
  EXPECT_LT(prev_window, 0.5 * E0);
  EXPECT_NEAR(free.kinetic_energy_J() + free.strain_energy_J(), E0, 5e-3 * E0);
}

TEST(Bar, SaveRestoreReproducesTheTrajectory) {
  for (Integrator integ : {Integrator::velocity_verlet, Integrator::rk3_low_storage}) {
    PdModel m = bar_model(100, integ);
    const double dt = 0.5 * m.stable_dt();
    for (int k = 0; k < 50; ++k) m.step(dt);
    const PdState s = m.save_state();
    for (int k = 0; k < 30; ++k) m.step(dt);
    const double u1 = m.ux(60), v1 = m.vx(60);
    m.restore_state(s);
    EXPECT_EQ(m.steps(), 50);
    for (int k = 0; k < 30; ++k) m.step(dt);
    EXPECT_EQ(m.ux(60), u1);
    EXPECT_EQ(m.vx(60), v1);
  }
}

// ---- cantilever, static solve (ADR) ----------------------------------------------------------

namespace {
// L = 0.1 m, h = 0.01 m, h/Δx nodes through the height, end load P = −0.1 N on the last column
// (tip deflection 0.4 mm: linear range); clamp layer one horizon deep behind x = 0.
struct CantileverCase {
  std::unique_ptr<PdModel> model;
  std::vector<int> tip;
  double arm_m = 0, load_N = -0.1;
  double tip_deflection() const {
    double w = 0;
    for (int k : tip) w += model->uy(k) / tip.size();  // mean over the tip section
    return w;
  }
};
CantileverCase cantilever(int h_over_dx, SurfaceCorrectionMethod corr, double m_factor = 3, bool antisymmetric = false) {
  const double L = 0.1, h = 0.01, dx = h / h_over_dx;
  PdConfig c = plate_config(dx, 1, 1);
  c.youngs_modulus_Pa = 1e9;
  c.density_kg_m3 = 1000;
  c.horizon_factor = m_factor;
  c.surface_correction_method = corr;
  c.lattice = lattice_from_shape(rectangle(-m_factor * dx, 0, L, h), dx, false);
  CantileverCase k;
  k.model = std::make_unique<PdModel>(c);
  auto& m = *k.model;
  const double clo[2] = {-1, -1}, chi[2] = {0, 1}, llo[2] = {L - dx, -1}, lhi[2] = {1, 1};
  if (antisymmetric) m.clamp_antisymmetric(m.nodes_in_box(clo, chi), 0.0);
  else m.clamp(m.nodes_in_box(clo, chi));
  k.tip = m.nodes_in_box(llo, lhi);
  m.add_body_force(k.tip, 0, k.load_N / (k.tip.size() * m.node_volume_m3(0)));
  k.arm_m = m.ref_x(k.tip.front());  // the load acts at x = L − Δx/2 (cell centres)
  return k;
}
// The plane problem the plate converges to as δ → 0 (Q9 elasticity, the model's ν).
double continuum_tip(const CantileverCase& k) {
  const double dx = k.model->dx_m();
  CantileverFe fe{0.1, 0.01, 1e-3, 1e9, k.model->poisson_ratio()};
  fe.load_N = k.load_N;
  fe.strip_width_m = dx;
  fe.read_x_m = k.arm_m;
  fe.elements_x = int(std::lround(0.1 / dx));
  fe.elements_y = 20;
  return elastic_cantilever_tip_deflection(fe);
}
}  // namespace

TEST(Cantilever, StaticTipDeflectionMatchesTimoshenko) {
  auto k = cantilever(10, SurfaceCorrectionMethod::energy);
  auto& m = *k.model;
  double res = 1;
  for (int it = 0; it < 200000 && !(it > 10 && res < 1e-8); ++it) res = m.relax_step();
  ASSERT_LT(res, 1e-8);
  const double w = k.tip_deflection();
  const auto& c = m.config();
  const double ref = timoshenko_tip_deflection_end_load({k.arm_m, 0.01, c.thickness_m, c.youngs_modulus_Pa, m.poisson_ratio()}, k.load_N);
  EXPECT_LT(std::abs(w - ref) / std::abs(ref), 0.03) << "PD " << w << " Timoshenko " << ref;
  // The linear static solve (sparse LDLᵀ of the tangent stiffness) reaches the same deflection.
  m.solve_linear_static();
  EXPECT_NEAR(k.tip_deflection() / w, 1.0, 2e-4);
}

// δ-convergence (Δx and δ = 3Δx shrink together), docs/structure-study.md. With the tensor
// correction the error against the 2D continuum shrinks monotonically (+9.7 %, +3.3 %, +1.2 %,
// +0.5 % at h/Δx = 10, 20, 40, 80); the energy correction stays within 3 % at every spacing by a
// cancellation of two first-order errors (surface layer too stiff, clamp too soft).
TEST(Cantilever, TipDeflectionConvergesAsTheHorizonShrinks) {
  double err[2][2];
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 2; ++r) {
      auto k = cantilever(r == 0 ? 10 : 20, c == 0 ? SurfaceCorrectionMethod::energy : SurfaceCorrectionMethod::tensor);
      k.model->solve_linear_static();
      err[c][r] = (std::abs(k.tip_deflection()) - std::abs(continuum_tip(k))) / std::abs(continuum_tip(k));
    }
  EXPECT_LT(std::abs(err[0][0]), 0.03) << "energy, h/Δx = 10";
  EXPECT_LT(std::abs(err[0][1]), 0.03) << "energy, h/Δx = 20";
  EXPECT_GT(err[1][0], 0) << "tensor: PD softer (nonlocal bending)";
  EXPECT_GT(err[1][1], 0);
  EXPECT_LT(err[1][1], err[1][0] / 2.5) << "tensor: the error shrinks with δ";
  EXPECT_LT(err[1][1], 0.04);
}

// The antisymmetric clamp (u(−x) = −u(x) in the clamp layer) removes the clamp's first-order
// softness; with the tensor correction the error then shrinks faster than 3× per halving of Δx
// (+7.3 %, +2.2 %, +0.7 %, +0.2 % at h/Δx = 10, 20, 40, 80, docs/structure-study.md) and ADR reaches the
// same static state as the (non-symmetric, LU) linear solve.
TEST(Cantilever, AntisymmetricClampWithTheTensorCorrectionConverges) {
  double err[2];
  for (int r = 0; r < 2; ++r) {
    auto k = cantilever(r == 0 ? 10 : 20, SurfaceCorrectionMethod::tensor, 3, true);
    k.model->solve_linear_static();
    err[r] = (std::abs(k.tip_deflection()) - std::abs(continuum_tip(k))) / std::abs(continuum_tip(k));
    if (r == 0) {
      const double w_linear = k.tip_deflection();
      auto a = cantilever(10, SurfaceCorrectionMethod::tensor, 3, true);
      double res = 1;
      for (int it = 0; it < 200000 && !(it > 10 && res < 1e-8); ++it) res = a.model->relax_step();
      ASSERT_LT(res, 1e-8);
      EXPECT_NEAR(a.tip_deflection() / w_linear, 1.0, 2e-4);
      // the ghost layer mirrors the body: u(−x, y) = −u(x, y)
      const int ghost = a.model->nearest_node(-0.5e-3, 0.5e-3), mirror = a.model->nearest_node(0.5e-3, 0.5e-3);
      EXPECT_DOUBLE_EQ(a.model->uy(ghost), -a.model->uy(mirror));
      EXPECT_DOUBLE_EQ(a.model->ux(ghost), -a.model->ux(mirror));
    }
  }
  EXPECT_GT(err[1], 0);
  EXPECT_LT(err[1], 0.03) << "within 3 % at 20 nodes through the height";
  EXPECT_LT(err[1], err[0] / 3) << "the error shrinks faster than first order";
  // A plane that is not a cell face between the layer and the body is refused.
  auto bad = cantilever(10, SurfaceCorrectionMethod::energy);
  const double lo[2] = {-1, -1}, hi[2] = {0, 1};
  EXPECT_THROW(bad.model->clamp_antisymmetric(bad.model->nodes_in_box(lo, hi), 0.25e-3), std::invalid_argument);
}

// The continuum reference the cantilever check uses (Q9 elasticity): converged in the mesh, and
// it tends to beam theory as the beam gets slender (the clamp's restraint fades like (h/L)²).
TEST(ElasticFe, CantileverConvergesInTheMeshAndTendsToTimoshenkoWhenSlender) {
  auto tip = [](double L, int nx, int ny) {
    CantileverFe c{L, 0.01, 1e-3, 1e9, 0.3};
    c.load_N = -0.1;
    c.strip_width_m = 1e-3;  // the load on the last millimetre, read at its middle
    c.read_x_m = L - 0.5 * c.strip_width_m;
    c.elements_x = nx;
    c.elements_y = ny;
    return elastic_cantilever_tip_deflection(c);
  };
  const double coarse = tip(0.1, 100, 10), fine = tip(0.1, 200, 20);
  EXPECT_LT(std::abs(coarse - fine) / std::abs(fine), 2e-3) << coarse << " vs " << fine;
  double previous_gap = 1;
  for (double L : {0.05, 0.1, 0.2}) {
    const int nx = int(std::lround(L / 5e-4));
    const double w = tip(L, nx, 10);
    const double arm = L - 5e-4;
    const double beam = timoshenko_tip_deflection_end_load({arm, 0.01, 1e-3, 1e9, 0.3}, -0.1);
    const double gap = std::abs(w - beam) / std::abs(beam);
    EXPECT_LT(gap, previous_gap) << "L = " << L;
    previous_gap = gap;
  }
  EXPECT_LT(previous_gap, 0.01);
  // Linear in the load, and the deflection follows its sign.
  CantileverFe c{0.1, 0.01, 1e-3, 1e9, 0.3, false, 0.2, 1e-3, 0.1 - 5e-4, 100, 10};
  const double w2 = elastic_cantilever_tip_deflection(c);
  EXPECT_GT(w2, 0);
  EXPECT_NEAR(w2, -2 * coarse, 1e-12 * std::abs(w2));
}

// ---- fracture -----------------------------------------------------------------------------------

TEST(Fracture, NoBondBreaksInCompressionAllBreakInTension) {
  PdConfig c = plate_config(1e-3, 20, 20);
  c.fracture = true;
  c.critical_stretch = 1e-3;
  for (double eps : {-5e-3, -0.2, 1.5e-3}) {
    PdModel m(c);
    m.set_displacement([&](double x, double y, double& ux, double& uy) { ux = eps * x; uy = eps * y; });
    std::vector<double> fx, fy;
    m.internal_force(fx, fy);  // every bond has s = ε
    if (eps < 0) { EXPECT_EQ(m.num_broken_bonds(), 0) << "compression ε = " << eps; }
    else EXPECT_EQ(m.num_broken_bonds(), m.num_bonds());
    m.set_displacement([](double, double, double& ux, double& uy) { ux = uy = 0; });
    m.internal_force(fx, fy);
    if (eps > 0) {
      EXPECT_EQ(m.num_broken_bonds(), m.num_bonds()) << "breaking is irreversible";
      EXPECT_EQ(max_abs(fx), 0.0);
    }
  }
}

TEST(Fracture, CriticalStretchFromFractureEnergy) {
  PdConfig c = plate_config(1e-3, 10, 10);
  c.fracture = true;
  c.fracture_energy_J_m2 = 100;
  const double d = 3e-3, E = c.youngs_modulus_Pa;
  EXPECT_NEAR(PdModel(c).critical_stretch(), std::sqrt(4 * std::numbers::pi * 100 / (9 * E * d)), 1e-15);
  c.dimension = Dimension::plane_strain;
  EXPECT_NEAR(PdModel(c).critical_stretch(), std::sqrt(5 * std::numbers::pi * 100 / (12 * E * d)), 1e-15);
}

TEST(Fracture, PlatePulledApartBreaksAcross) {
  PdConfig c = plate_config(1e-3, 40, 10);
  c.fracture = true;
  c.critical_stretch = 2e-3;
  PdModel m(c);
  const double llo[2] = {-1, -1}, lhi[2] = {0.003, 1}, rlo[2] = {0.037, -1}, rhi[2] = {1, 1};
  const double v = 2.0;  // m/s, the two ends pulled apart
  m.prescribe_velocity(m.nodes_in_box(llo, lhi), true, false, -v, 0);
  m.prescribe_velocity(m.nodes_in_box(rlo, rhi), true, false, v, 0);
  const double dt = 0.5 * m.stable_dt();
  const double t_end = 4 * 2e-3 * 0.04 / (2 * v);  // end-to-end strain 4 s0
  while (m.time_s() < t_end) m.step(dt);
  m.check_finite();
  EXPECT_GT(m.num_broken_bonds(), 0);
  // Every row across the plate is cut: along each row the damage rises from ~0 to a peak.
  const auto d = m.damage();
  double dmax = 0;
  for (double x : d) dmax = std::max(dmax, x);
  EXPECT_GE(dmax, 0.5);
  for (int row = 0; row < 10; ++row) {
    double rmax = 0, rmin = 1;
    for (int col = 4; col < 36; ++col) {
      const int n = m.nearest_node((col + 0.5) * 1e-3, (row + 0.5) * 1e-3);
      rmax = std::max(rmax, d[n]);
      rmin = std::min(rmin, d[n]);
    }
    EXPECT_GE(rmax, 0.35) << "row " << row << " is not cut";
    EXPECT_LE(rmin, 0.05) << "row " << row;
  }
  // The pieces separate: no intact bond spans the crack, the two halves move apart rigidly.
  const int a = m.nearest_node(0.008, 0.005), b = m.nearest_node(0.032, 0.005);
  EXPECT_LT(m.ux(a), 0);
  EXPECT_GT(m.ux(b), 0);
}

// ---- watch points: u at the requested point (WatchProbe) ----------------------------------------

namespace {
// The Turek–Hron flag as the FSI3 scene lays it (0.2425 ≤ x ≤ 0.6, 0.19 ≤ y ≤ 0.21): the nodes
// sit at the cell centres, so point A = (0.6, 0.2) on the tip face lies half a spacing beyond
// the last node column.
PdConfig flag_config(double dx, MaterialModel model, double x0 = 0.2425) {
  PdConfig c;
  c.dimension = Dimension::plane_strain;
  c.model = model;
  c.poisson_ratio = model == MaterialModel::lps ? 0.4 : 0.25;
  c.lattice = lattice_from_shape(rectangle(x0, 0.19, 0.6, 0.21), dx, false);
  c.youngs_modulus_Pa = 5.6e6;
  c.density_kg_m3 = 1000;
  return c;
}
WatchSpec watch_at(double x, double y, bool linear_fit = true) {
  WatchSpec w;
  w.name = "P";
  w.point_m[0] = x, w.point_m[1] = y;
  w.linear_fit = linear_fit;
  return w;
}
}  // namespace

// An affine field u = u0 + G X (and v = v0 + H X) is reproduced exactly at off-lattice points:
// point A on the tip face, the tip's corners, an interior point between nodes, for PMB and LPS.
TEST(WatchProbe, AffineFieldIsExactAtOffLatticeEdgeCornerAndInteriorPoints) {
  const double u0[2] = {1.3e-3, -2.1e-3}, G[4] = {0.011, -0.027, 0.019, 0.006};
  const double v0[2] = {-0.4, 0.25}, H[4] = {1.5, -0.7, 2.2, 0.3};
  for (const auto model : {MaterialModel::pmb, MaterialModel::lps}) {
    PdModel m(flag_config(2.5e-3, model));
    m.set_displacement([&](double x, double y, double& ux, double& uy) { ux = u0[0] + G[0] * x + G[1] * y, uy = u0[1] + G[2] * x + G[3] * y; });
    m.set_velocity([&](double x, double y, double& vx, double& vy) { vx = v0[0] + H[0] * x + H[1] * y, vy = v0[1] + H[2] * x + H[3] * y; });
    for (const auto& X : {std::array{0.6, 0.2}, std::array{0.6, 0.21}, std::array{0.2425, 0.19}, std::array{0.40137, 0.19771}}) {
      const auto p = make_watch_probe(m, watch_at(X[0], X[1]));
      ASSERT_EQ(p.method, WatchProbe::Method::least_squares) << X[0] << ", " << X[1];
      EXPECT_GE(p.nodes.size(), 3u);
      EXPECT_EQ(p.point_m[0], X[0]);
      EXPECT_EQ(p.point_m[1], X[1]);
      const auto u = p.displacement_m(m), v = p.velocity_m_s(m);
      const double ue[2] = {u0[0] + G[0] * X[0] + G[1] * X[1], u0[1] + G[2] * X[0] + G[3] * X[1]};
      const double ve[2] = {v0[0] + H[0] * X[0] + H[1] * X[1], v0[1] + H[2] * X[0] + H[3] * X[1]};
      for (int k = 0; k < 2; ++k) {
        EXPECT_NEAR(u[k], ue[k], 1e-13) << "u at " << X[0] << ", " << X[1] << " (" << name_of(model) << ")";
        EXPECT_NEAR(v[k], ve[k], 1e-12) << "v at " << X[0] << ", " << X[1] << " (" << name_of(model) << ")";
      }
    }
  }
}

// A rigid rotation by θ about the cylinder's centre, u = (R(θ) − I)(X − X_c), is affine in X, so the
// fit reproduces it to rounding at any θ (its error is below the O(θ²) bound). The nearest node,
// half a spacing inside the tip, misses A's u_y by about sin θ · Δx/2 (the bias this probe removes).
TEST(WatchProbe, RigidRotationIsReproducedAtPointAWhereTheNearestNodeIsOffByHalfASpacing) {
  const double dx = 2.5e-3, xc = 0.2, yc = 0.2, A[2] = {0.6, 0.2};
  PdModel m(flag_config(dx, MaterialModel::pmb));
  for (const double th : {0.03, 0.1, 0.3}) {
    const double c = std::cos(th), s = std::sin(th);
    auto rot = [&](double x, double y, double& ux, double& uy) {
      ux = (c - 1) * (x - xc) - s * (y - yc), uy = s * (x - xc) + (c - 1) * (y - yc);
    };
    m.set_displacement(rot);
    double ue[2];
    rot(A[0], A[1], ue[0], ue[1]);
    const auto u = make_watch_probe(m, watch_at(A[0], A[1])).displacement_m(m);
    const double tol = 1e-12 * std::hypot(ue[0], ue[1]);
    EXPECT_NEAR(u[0], ue[0], tol) << th;
    EXPECT_NEAR(u[1], ue[1], tol) << th;
    // the nearest node (x = 0.6 − Δx/2, y = 0.2 ± Δx/2): u_y off by −sin θ Δx/2 ± (cos θ − 1) Δx/2
    const auto un = make_watch_probe(m, watch_at(A[0], A[1], false));
    ASSERT_EQ(un.method, WatchProbe::Method::nearest_node);
    EXPECT_NEAR(un.displacement_m(m)[1] - ue[1], -s * dx / 2, (1 - c) * dx / 2 + 1e-12) << th;
  }
}

// A bending field (Euler–Bernoulli kinematics, curvature κ: u_y = κ s²/2, u_x = −κ s (y − y_c))
// is not affine: the fit's error at A falls with Δx² (the lattice is self-similar about the tip
// face, so the ratio is 4), the nearest node's with Δx.
TEST(WatchProbe, FitErrorOnABendingFieldIsSecondOrderInTheSpacing) {
  const double kappa = 2.0, x0 = 0.55, yc = 0.2, A[2] = {0.6, 0.2};
  auto bend = [&](double x, double y, double& ux, double& uy) { ux = -kappa * (x - x0) * (y - yc), uy = 0.5 * kappa * (x - x0) * (x - x0); };
  double ue[2];
  bend(A[0], A[1], ue[0], ue[1]);
  std::vector<double> fit_err, node_err;
  for (const double dx : {2.5e-3, 1.25e-3, 0.625e-3}) {
    PdModel m(flag_config(dx, MaterialModel::pmb, x0));
    m.set_displacement(bend);
    fit_err.push_back(std::abs(make_watch_probe(m, watch_at(A[0], A[1])).displacement_m(m)[1] - ue[1]));
    node_err.push_back(std::abs(make_watch_probe(m, watch_at(A[0], A[1], false)).displacement_m(m)[1] - ue[1]));
  }
  for (std::size_t k = 1; k < fit_err.size(); ++k) {
    EXPECT_NEAR(fit_err[k - 1] / fit_err[k], 4.0, 0.05) << k;
    EXPECT_NEAR(node_err[k - 1] / node_err[k], 2.0, 0.1) << k;
    EXPECT_LT(fit_err[k], 0.2 * node_err[k]) << k;
  }
}

// Where the fit is ill-conditioned (a one-row bar: every node on a line; a point far off the
// body: no node within 2Δx) the probe keeps the nearest node's value and says so.
TEST(WatchProbe, IllConditionedFitFallsBackToTheNearestNode) {
  PdConfig c = plate_config(1e-3, 40, 1);
  PdModel bar(c);
  bar.set_displacement([](double x, double y, double& ux, double& uy) { ux = 1e-3 * x + 1e-4, uy = 2e-3 * x * x - y; });
  for (const auto& X : {std::array{0.0201, 0.0005}, std::array{0.5, 0.5}}) {
    const auto p = make_watch_probe(bar, watch_at(X[0], X[1]));
    EXPECT_EQ(p.method, WatchProbe::Method::nearest_node);
    EXPECT_EQ(std::string(p.method_name()), "nearest_node");
    ASSERT_EQ(p.nodes.size(), 1u);
    EXPECT_EQ(p.nodes[0], bar.nearest_node(X[0], X[1]));
    EXPECT_EQ(p.displacement_m(bar)[0], bar.ux(p.nearest));
    EXPECT_EQ(p.displacement_m(bar)[1], bar.uy(p.nearest));
    const auto j = p.describe(bar);
    EXPECT_EQ(j["point_m"][0].get<double>(), X[0]);  // the requested point, not the node's
    EXPECT_EQ(j["method"], "nearest_node");
  }
}

// ---- the run: scene → model → output ----------------------------------------------------------

TEST(StructureRun, ShippedBarSceneMeetsTheIssueTargets) {
  auto scene = fsi::scene::Scene::load(FSI_SOURCE_DIR "/configs/pd_bar.toml");
  auto cfg = read_run_config(scene.root().sub("structure"), FSI_SOURCE_DIR "/configs");
  cfg.frames = 2;
  const auto out = temp_dir("bar");
  StructureRun run(cfg, out);
  run.run();
  const auto& s = run.summary();
  EXPECT_LT(s["headline"]["midpoint_error"].get<double>(), 0.02);
  EXPECT_LT(s["headline"]["period_error"].get<double>(), 0.005);
  EXPECT_EQ(s["steps"].get<long>(), 8140);
  EXPECT_GT(s["ns_per_bond_step"].get<double>(), 0);
  // the one-row bar cannot take the plane fit: its watch keeps the nearest node and says so
  EXPECT_EQ(s["watch"]["mid"]["method"], "nearest_node");
  EXPECT_EQ(s["watch"]["mid"]["point_m"][0].get<double>(), 0.5);
  EXPECT_TRUE(fs::exists(out / "structure.pvd"));
  EXPECT_TRUE(fs::exists(out / "structure_watch.csv"));
  fs::remove_all(out);
}

TEST(StructureRun, RefusesTooLargeTimeStepNamingBothBounds) {
  auto scene = fsi::scene::Scene::load(FSI_SOURCE_DIR "/configs/pd_bar.toml");
  auto cfg = read_run_config(scene.root().sub("structure"), FSI_SOURCE_DIR "/configs");
  cfg.dt_s = 5e-7;
  try {
    StructureRun run(cfg, temp_dir("refuse"));
    FAIL() << "accepted dt beyond the stable bound";
  } catch (const TimeStepRefused& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("Silling-Askari"), std::string::npos) << m;
    EXPECT_NE(m.find("sqrt(E/rho)"), std::string::npos) << m;
    EXPECT_NE(m.find("force_dt"), std::string::npos) << m;
  }
  // Forced, the run blows up and the failure names step, node and field.
  cfg.force_dt = true;
  cfg.dt_s = 3 * 1.98e-7;
  cfg.end_time_s = 1e-3;
  cfg.check_every = 10;
  cfg.frames = 0;
  StructureRun run(cfg, temp_dir("explode"));
  try {
    run.run();
    FAIL() << "an unstable run finished";
  } catch (const NumericalFailure& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("step"), std::string::npos) << m;
    EXPECT_NE(m.find("node"), std::string::npos) << m;
  }
}

// The continuum reference is solved for an end load only: with a uniform load it is refused,
// naming the file and the key.
TEST(StructureRun, ContinuumReferenceWithAUniformLoadIsRefused) {
  auto scene = fsi::scene::Scene::parse(
      "[structure]\nsolver='peridynamics'\ndimension='plane_stress'\nthickness_m=1e-3\nspacing_m=1e-3\n"
      "youngs_modulus_Pa=1e9\ndensity_kg_m3=1000\n[structure.geometry]\n"
      "shapes=[{kind='rectangle',min_m=[0,0],max_m=[0.01,0.001]}]\n[structure.time]\nsteps=10\n"
      "[structure.check.cantilever]\nlength_m=0.01\nheight_m=0.001\ntip_m=[0.01,0.0005]\n"
      "uniform_load_N_m=-1\ncontinuum_reference=true\n",
      "uniform.toml");
  try {
    read_run_config(scene.root().sub("structure"), ".");
    FAIL() << "continuum_reference with a uniform load was accepted";
  } catch (const fsi::scene::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("continuum_reference"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("uniform.toml"), std::string::npos) << e.what();
  }
}

TEST(StructureRun, SceneTyposAreRefusedWithFileAndKey) {
  auto scene = fsi::scene::Scene::parse(
      "[structure]\nsolver='peridynamics'\ndimension='plane_stress'\nthickness_m=1e-3\nspacing_m=1e-3\n"
      "youngs_modulus_Pa=1e9\ndensity_kg_m3=1000\nhorizn_factor=3\n[structure.geometry]\n"
      "shapes=[{kind='rectangle',min_m=[0,0],max_m=[0.01,0.01]}]\n[structure.time]\nsteps=10\n",
      "typo.toml");
  try {
    read_run_config(scene.root().sub("structure"), ".");
    FAIL();
  } catch (const fsi::scene::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("horizn_factor"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("typo.toml"), std::string::npos) << e.what();
  }
}

// Issue 20 item 6: a coupled structure's step derived from the stability bound when the scene
// fixes neither [structure.time] dt_s nor [coupling] substeps. The shipped demo
// (configs/flap_re125_c1e5.toml) fixes both, 34 steps of 1.5e-3 s / 34 (0.895 of the lattice's
// own Verlet limit, pd_stability.cpp); without them the derived step keeps the conservative
// Silling–Askari / wave-speed bound (the fewest steps within 0.9 of it: 58), a given substeps is
// kept, and a given dt_s wins.
namespace {
std::string demo_without(const std::vector<std::string>& keys) {
  std::ifstream in(FSI_SOURCE_DIR "/configs/flap_re125_c1e5.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& k : keys) {  // drop the line "k = ..." (one occurrence)
    const auto p = text.find("\n" + k + " = ");
    EXPECT_NE(p, std::string::npos) << k;
    text.erase(p + 1, text.find('\n', p + 1) - p);
  }
  // [structure.coupling] belongs to the coupled adapter's reader (read_options), not read_run_config
  const auto a = text.find("\n[structure.coupling]"), b = text.find("\n[", a + 1);
  EXPECT_NE(a, std::string::npos);
  text.erase(a, b == std::string::npos ? std::string::npos : b - a);
  return text;
}
struct Derived {
  double dt_s, stable_s;
  unsigned substeps;
};
Derived derive(const std::string& text) {
  auto scene = fsi::scene::Scene::parse(text, "flap.toml");
  auto cfg = read_run_config(scene.root().sub("structure"), FSI_SOURCE_DIR "/configs");
  read_coupling_window(scene.root(), cfg);
  EXPECT_NEAR(cfg.coupling_window_s, 1.5e-3, 1e-15);  // [fluid.time] dt 3e-3 x T0 0.5 s
  PdModel m(cfg.pd);
  Derived d{0, m.stable_dt(), 0};
  d.dt_s = coupled_time_step(cfg, d.stable_s, d.substeps);
  return d;
}
}  // namespace

TEST(CoupledTimeStep, OmittedDtAndSubstepsAreDerivedFromTheConservativeBound) {
  const Derived d = derive(demo_without({"dt_s", "substeps"}));
  std::printf("demo flap: stable step %.6g s, derived %u substeps, dt_s %.10g s (%.3f of the limit)\n", d.stable_s, d.substeps,
              d.dt_s, d.dt_s / d.stable_s);
  EXPECT_EQ(d.substeps, 58u);
  EXPECT_NEAR(d.dt_s, 1.5e-3 / 58, 1e-12 * 2.6e-5);
  EXPECT_LE(d.dt_s, coupled_dt_safety * d.stable_s);             // within 0.9 of the limit ...
  EXPECT_GT(1.5e-3 / (d.substeps - 1), coupled_dt_safety * d.stable_s);  // ... with the fewest steps
  EXPECT_NEAR(1.5e-3 / d.dt_s, 58.0, 1e-12 * 58);  // the coupler's ratio check: a whole number
}

TEST(CoupledTimeStep, AGivenSubstepsOrDtIsKept) {
  const Derived s = derive(demo_without({"dt_s"}));  // substeps = 34 given
  EXPECT_EQ(s.substeps, 34u);
  EXPECT_NEAR(s.dt_s, 1.5e-3 / 34, 1e-18);
  std::string text = demo_without({"dt_s"});
  text.replace(text.find("substeps = 34"), 13, "substeps = 75");
  const Derived s75 = derive(text);
  EXPECT_EQ(s75.substeps, 75u);
  EXPECT_NEAR(s75.dt_s, 1.5e-3 / 75, 1e-18);
  const Derived given = derive(demo_without({"substeps"}));  // dt_s given: used as written
  EXPECT_EQ(given.substeps, 0u);
  EXPECT_EQ(given.dt_s, 4.411764705882353e-05);
  // the shipped step is above the conservative bound but below the lattice's own limit
  auto scene = fsi::scene::Scene::parse(demo_without({}), "flap.toml");
  PdModel m(read_run_config(scene.root().sub("structure"), FSI_SOURCE_DIR "/configs").pd);
  EXPECT_GT(given.dt_s, m.stable_dt());
  EXPECT_LT(given.dt_s, 0.9 * m.stable_dt_spectral());
}

// ---- the explicit step's stability limit (pd_stability.cpp) -----------------------------------

namespace {
// Free vibration of a plate clamped along x = 0 from a rough initial field (every mode excited):
// the largest |u| after `steps` steps of dt relative to the initial one.
double growth(PdConfig c, double fraction, int steps) {
  PdModel m(c);
  std::vector<int> clamp;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.ref_x(n) < 3.5e-3) clamp.push_back(n);
  m.clamp(clamp);
  m.set_stretch_limit(0);
  m.set_displacement([](double x, double y, double& ux, double& uy) {
    ux = 1e-9 * std::sin(1e5 * x + 3e4 * y), uy = 1e-9 * std::cos(7e4 * x - 2e4 * y);
  });
  const double dt = fraction * m.stable_dt_spectral();
  auto max_u = [&] {
    double u = 0;
    for (int n = 0; n < m.num_nodes(); ++n) u = std::max({u, std::fabs(m.ux(n)), std::fabs(m.uy(n))});
    return u;
  };
  const double u0 = max_u();
  try {
    for (int k = 0; k < steps; ++k) m.step(dt);
  } catch (const std::exception&) {  // the blow-up check: the motion turned non-finite
    return std::numeric_limits<double>::infinity();
  }
  return max_u() / u0;
}
}  // namespace

TEST(Stability, SpectralLimitSeparatesBoundedFromGrowingMotion) {
  // Just below the limit every mode stays bounded; just above, the highest one grows (×10³
  // within 2000 steps): the limit is the integrator's, not a bound. For both integrators, PMB
  // with the surface correction and the linear peridynamic solid.
  for (Integrator integ : {Integrator::velocity_verlet, Integrator::rk3_low_storage}) {
    for (bool lps : {false, true}) {
      PdConfig c = plate_config(1e-3, 24, 8, Dimension::plane_strain);
      c.integrator = integ;
      if (lps) c.model = MaterialModel::lps, c.poisson_ratio = 0.3;
      const std::string what = std::string(name_of(integ)) + (lps ? " lps" : " pmb");
      EXPECT_LT(growth(c, 0.97, 3000), 20.0) << what;
      EXPECT_GT(growth(c, 1.05, 2000), 1e3) << what;
      // and it is well above the Silling–Askari / wave-speed bound the step used to be held to
      EXPECT_GT(PdModel(c).stable_dt_spectral(), 1.3 * PdModel(c).stable_dt()) << what;
    }
  }
}

TEST(Stability, SpectralLimitLeavesTheModelUntouchedAndIsCached) {
  PdModel m(plate_config(1e-3, 10, 6));
  m.set_displacement([](double x, double, double& ux, double& uy) { ux = 1e-6 * x, uy = 0; });
  const PdState before = m.save_state();
  const double dt1 = m.stable_dt_spectral(), dt2 = m.stable_dt_spectral();
  EXPECT_EQ(dt1, dt2);
  const PdState after = m.save_state();
  EXPECT_EQ(before.ux, after.ux);
  EXPECT_EQ(before.vx, after.vx);
  EXPECT_EQ(before.intact, after.intact);
}
