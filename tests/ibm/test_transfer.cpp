// Interpolation (seed eq. 3.9) and spreading (seed eq. 3.10) on the staggered grid.
#include <gtest/gtest.h>

#include <random>

#include "ibm/transfer.hpp"

using namespace fsi::fluid;
using namespace fsi::fluid::ibm;

namespace {
struct MarkerCloud {
  Grid g{48, 40, 1.2, 1.0};
  std::vector<double> x, y, F, dv;
  explicit MarkerCloud(int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(0.1, 1.1), uy(0.1, 0.9), uf(-1, 1), uv(0.5, 1.5);
    for (int l = 0; l < n; ++l) {
      x.push_back(ux(rng)); y.push_back(uy(rng)); F.push_back(uf(rng)); dv.push_back(uv(rng) * g.dx * g.dy);
    }
  }
};
}  // namespace

TEST(Transfer, InterpolationAndSpreadingAreAdjoint) {
  MarkerCloud s(57, 3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uf(-1, 1);
  for (Stagger st : {Stagger::u_face, Stagger::v_face, Stagger::centre}) {
    Field u(s.g), f(s.g);
    for (double& d : u.data) d = uf(rng);
    std::vector<Stencil> sten;
    make_stencils(s.g, st, s.x, s.y, sten);
    std::vector<double> U(s.x.size());
    interpolate_all(u, sten, U);
    spread_all(f, sten, s.F, s.dv);
    double lhs = 0, rhs = 0, scale = 0;
    for (std::size_t l = 0; l < U.size(); ++l) lhs += U[l] * s.F[l] * s.dv[l], scale += std::fabs(U[l] * s.F[l] * s.dv[l]);
    for (std::size_t k = 0; k < u.data.size(); ++k) rhs += u.data[k] * f.data[k] * s.g.dx * s.g.dy;
    EXPECT_NEAR(lhs, rhs, 1e-14 * scale) << "⟨I u, F⟩ vs ⟨u, S F⟩, stagger " << int(st);
  }
}

TEST(Transfer, InterpolationIsExactForLinearFields) {
  MarkerCloud s(40, 5);
  for (Stagger st : {Stagger::u_face, Stagger::v_face}) {
    Field u(s.g);
    for (int j = -1; j <= s.g.ny; ++j)
      for (int i = -1; i <= s.g.nx; ++i) u(i, j) = 0.3 + 2.0 * x_of(s.g, st, i) - 1.5 * y_of(s.g, st, j);
    for (std::size_t l = 0; l < s.x.size(); ++l)
      EXPECT_NEAR(interpolate(u, make_stencil(s.g, st, s.x[l], s.y[l])), 0.3 + 2.0 * s.x[l] - 1.5 * s.y[l], 1e-13);
  }
}

TEST(Transfer, SpreadingConservesForceAndMoment) {
  MarkerCloud s(30, 9);
  for (Stagger st : {Stagger::u_face, Stagger::v_face}) {
    Field f(s.g);
    std::vector<Stencil> sten;
    make_stencils(s.g, st, s.x, s.y, sten);
    spread_all(f, sten, s.F, s.dv);
    double total_l = 0, moment_l = 0, total_e = 0, moment_e = 0;
    for (std::size_t l = 0; l < s.x.size(); ++l) total_l += s.F[l] * s.dv[l], moment_l += s.F[l] * s.dv[l] * s.y[l];
    for (int j = -1; j <= s.g.ny; ++j)
      for (int i = -1; i <= s.g.nx; ++i)
        total_e += f(i, j) * s.g.dx * s.g.dy, moment_e += f(i, j) * s.g.dx * s.g.dy * y_of(s.g, st, j);
    EXPECT_NEAR(total_e, total_l, 1e-14);
    EXPECT_NEAR(moment_e, moment_l, 1e-14);  // from Σ(r−i)φ = 0: a torque is spread without error
  }
}

TEST(Transfer, StencilStaysInsideStorageNearTheBoundary) {
  Grid g(10, 10, 1.0, 1.0);
  for (double x : {0.0, 0.01, 0.99, 1.0}) {
    const Stencil st = make_stencil(g, Stagger::u_face, x, 0.5);
    EXPECT_GE(st.i0, -1);
    EXPECT_LE(st.i0 + 2, g.nx);
  }
}
