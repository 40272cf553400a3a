// The coupler's second thread for large passes (coupler/core/pass_pool.hpp): both tasks run and
// finish before run2 returns, many times over, and a split conversion pass equals the one-thread
// pass bit for bit (outputs, maximum, finiteness flag).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/pass_pool.hpp"
#include "core/units.hpp"

using namespace fsi;
using namespace fsi::coupler;

TEST(PassPool, BothTasksRunBeforeReturnEveryTime) {
  PassPool pool;
  std::vector<int> a(1000, 0), b(1000, 0);
  for (int round = 1; round <= 2000; ++round) {
    auto ta = [&] { for (int& x : a) x = round; };
    auto tb = [&] { for (int& x : b) x = -round; };
    pool.run2(ta, tb);
    ASSERT_EQ(a.front(), round);
    ASSERT_EQ(a.back(), round);
    ASSERT_EQ(b.back(), -round);
  }
}

TEST(PassPool, SplitForcePassEqualsTheSinglePassBitForBit) {
  PassPool pool;
  const std::size_t n = PassPool::kMinPoints + 123;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec2> f(n);
  std::vector<double> vol(n);
  for (std::size_t i = 0; i < n; ++i) f[i] = {u(rng), u(rng)}, vol[i] = 1e-9 * (1.5 + u(rng));
  f[n - 7].y = std::numeric_limits<double>::quiet_NaN();  // in the second half: the flag must say so
  const auto fluid = UnitSystem::nondimensional(1e-2, 2e-2, 1000), solid = UnitSystem::si();
  std::vector<Vec2> one(n), two(n);
  const auto r = units::reaction_body_force_density(fluid, 1.0, solid, 1.0, f, vol, one);
  units::PassResult r1, r2;
  const std::size_t h = n / 2;
  auto lo = [&] {
    r1 = units::reaction_body_force_density(fluid, 1.0, solid, 1.0, std::span<const Vec2>(f).subspan(0, h),
                                            std::span<const double>(vol).subspan(0, h), std::span<Vec2>(two).subspan(0, h));
  };
  auto hi = [&] {
    r2 = units::reaction_body_force_density(fluid, 1.0, solid, 1.0, std::span<const Vec2>(f).subspan(h),
                                            std::span<const double>(vol).subspan(h), std::span<Vec2>(two).subspan(h));
  };
  pool.run2(hi, lo);
  EXPECT_FALSE(r.output_finite);
  EXPECT_EQ(r1.output_finite && r2.output_finite, r.output_finite);
  EXPECT_EQ(std::max(r1.max_norm, r2.max_norm), r.max_norm);
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(one[i].y)) {
      ASSERT_TRUE(std::isnan(two[i].y)) << i;
      continue;
    }
    ASSERT_EQ(one[i].x, two[i].x) << i;
    ASSERT_EQ(one[i].y, two[i].y) << i;
  }
}
