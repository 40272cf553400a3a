// Properties of the direct Poisson solver for every boundary-pair combination (poisson.hpp):
// it is the exact inverse of the discrete operator, symmetric, and handles the singular mode.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fsi/fluid/poisson.hpp"

using namespace fsi::fluid;

namespace {

using B = PoissonBc;
struct Pair { B lo, hi; const char* name; };
const Pair pairs[] = {{B::periodic, B::periodic, "P"}, {B::neumann, B::neumann, "NN"}, {B::dirichlet, B::dirichlet, "DD"},
                      {B::neumann, B::dirichlet, "ND"}, {B::dirichlet, B::neumann, "DN"}};

double dot(const Grid& g, const Field& a, const Field& b) {
  double s = 0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) s += a(i, j) * b(i, j);
  return s;
}
double mean(const Grid& g, const Field& a) { return dot(g, a, Field(g, 1.0)) / (g.nx * g.ny); }
void randomise(const Grid& g, Field& f, std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-1, 1);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) f(i, j) = d(rng);
}
double max_abs_diff(const Grid& g, const Field& a, const Field& b, double shift = 0) {
  double m = 0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) m = std::max(m, std::abs(a(i, j) - b(i, j) - shift));
  return m;
}

class PoissonPairs : public ::testing::TestWithParam<std::tuple<int, int>> {};

// Odd/even sizes and Δx ≠ Δy so that no symmetry hides an indexing error.
TEST_P(PoissonPairs, IsTheExactInverseOfTheDiscreteOperator) {
  const auto [px, py] = GetParam();
  const Grid g(13, 10, 1.3, 0.7);
  PoissonSolver solver(g, {pairs[px].lo, pairs[px].hi, pairs[py].lo, pairs[py].hi});
  std::mt19937 rng(42 + px * 5 + py);
  Field phi(g), f(g), back(g);
  randomise(g, phi, rng);
  solver.apply(phi, f);
  solver.solve(f, back);
  EXPECT_LT(std::abs(solver.removed_mean()), 1e-12) << "L φ is compatible by construction";
  // Singular problems determine φ up to a constant.
  const double shift = solver.singular() ? mean(g, back) - mean(g, phi) : 0.0;
  EXPECT_LT(max_abs_diff(g, back, phi, shift), 1e-11) << pairs[px].name << " × " << pairs[py].name;
}

TEST_P(PoissonPairs, SolutionSatisfiesTheEquationAndIsSymmetric) {
  const auto [px, py] = GetParam();
  const Grid g(16, 9, 2.0, 0.9);
  PoissonSolver solver(g, {pairs[px].lo, pairs[px].hi, pairs[py].lo, pairs[py].hi});
  std::mt19937 rng(7 + px * 5 + py);
  Field f(g), h(g), phi(g), psi(g), lphi(g);
  randomise(g, f, rng);
  randomise(g, h, rng);
  solver.solve(f, phi);
  const double removed = solver.removed_mean();
  solver.apply(phi, lphi);
  double res = 0, fmax = 0;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      res = std::max(res, std::abs(lphi(i, j) - (f(i, j) - removed)));
      fmax = std::max(fmax, std::abs(f(i, j)));
    }
  EXPECT_LT(res, 1e-10 * fmax);
  if (solver.singular()) {
    EXPECT_NEAR(removed, mean(g, f), 1e-15);
  }
  // Adjointness: ⟨L⁻¹f, h⟩ = ⟨f, L⁻¹h⟩ on mean-free data (L is symmetric with uniform weights).
  if (solver.singular()) {
    const double mf = mean(g, f), mh = mean(g, h);
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) f(i, j) -= mf, h(i, j) -= mh;
    solver.solve(f, phi);
  }
  solver.solve(h, psi);
  const double a = dot(g, phi, h), b = dot(g, f, psi);
  EXPECT_NEAR(a, b, 1e-12 * (std::abs(a) + std::abs(b)) + 1e-14);
}

INSTANTIATE_TEST_SUITE_P(AllPairs, PoissonPairs, ::testing::Combine(::testing::Range(0, 5), ::testing::Range(0, 5)),
                         [](const auto& info) {
                           return std::string(pairs[std::get<0>(info.param)].name) + "_x_" + pairs[std::get<1>(info.param)].name;
                         });

TEST(Poisson, SingularOnlyWithoutDirichletSides) {
  const Grid g(8, 8, 1, 1);
  EXPECT_TRUE(PoissonSolver(g, {B::neumann, B::neumann, B::periodic, B::periodic}).singular());
  EXPECT_FALSE(PoissonSolver(g, {B::neumann, B::dirichlet, B::periodic, B::periodic}).singular());
  EXPECT_THROW(PoissonSolver(g, {B::periodic, B::neumann, B::neumann, B::neumann}), std::invalid_argument);
}

TEST(Poisson, TwoThreadBlocksGiveTheSameAnswer) {
  const Grid g(64, 48, 1.0, 0.75);
  for (auto bc : {PoissonBcs{B::neumann, B::neumann, B::neumann, B::neumann},
                  PoissonBcs{B::periodic, B::periodic, B::periodic, B::periodic}}) {
    PoissonSolver one(g, bc, false, 1), two(g, bc, false, 2);
    std::mt19937 rng(3);
    Field f(g), a(g), b(g);
    randomise(g, f, rng);
    one.solve(f, a);
    two.solve(f, b);
    EXPECT_LT(max_abs_diff(g, a, b), 1e-13);
  }
}

}  // namespace

namespace {
TEST(Poisson, MeasuredPlansGiveTheSameAnswer) {
  const Grid g(24, 20, 1.0, 0.8);
  const PoissonBcs bc{B::periodic, B::periodic, B::neumann, B::dirichlet};
  PoissonSolver est(g, bc, false, 1), meas(g, bc, true, 1);
  std::mt19937 rng(5);
  Field f(g), a(g), b(g);
  randomise(g, f, rng);
  est.solve(f, a);
  meas.solve(f, b);
  EXPECT_LT(max_abs_diff(g, a, b), 1e-13);
}
}  // namespace
