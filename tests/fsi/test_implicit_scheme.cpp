// The implicit-serial scheme against a fake exchange whose "solvers" form a linear fixed-point
// map that explicit coupling cannot solve: x̃ = −k x + c with k > 1 (the added-mass case). Checks the
// converged value, the iteration counts of the accelerations and the checkpoint protocol
// (Write on a window's first input, Read on every repeat, the end flag on the last window).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "core/scheme.hpp"

namespace fc = fsi::coupler;
using fsi::wire::Checkpoint;

namespace {

struct FakeExchange : fc::Exchange {
  Eigen::VectorXd given, out, c;
  double k = 1.5;
  std::vector<Checkpoint> to_fluid, to_structure;
  bool ended_fluid = false, ended_structure = false;
  explicit FakeExchange(Eigen::Index n) : given(Eigen::VectorXd::Zero(n)), out(Eigen::VectorXd::Zero(n)), c(n) {
    for (Eigen::Index i = 0; i < n; ++i) c[i] = 1.0 + 0.1 * double(i);
  }
  void receive(fc::Side side) override {
    if (side == fc::Side::Structure) out = -k * given + c;  // x̃ = H(x)
  }
  void send(fc::Side side, const fc::WindowControl& w) override {
    if (side == fc::Side::Fluid) given = out, to_fluid.push_back(w.checkpoint), ended_fluid |= w.end;
    else to_structure.push_back(w.checkpoint), ended_structure |= w.end;
  }
  Eigen::VectorXd structure_output() const override { return out; }
  void set_structure_output(const Eigen::VectorXd& x) override { out = x; }
};

fc::WindowReport run(const std::string& accel, FakeExchange& x, unsigned windows = 3) {
  fc::ImplicitOptions o;
  o.acceleration = accel;
  o.tolerance = 1e-8;
  o.max_iterations = 200;
  o.relaxation = 0.2;
  fc::ImplicitSerial s(o);
  s.start(x);
  fc::WindowReport last;
  for (unsigned w = 0; w < windows; ++w) last = s.run_window(w, w + 1 == windows, x);
  return last;
}

}  // namespace

class ImplicitSerialScheme : public ::testing::TestWithParam<std::string> {};

TEST_P(ImplicitSerialScheme, ConvergesToTheFixedPointExplicitCouplingCannotReach) {
  FakeExchange x(8);
  const auto rep = run(GetParam(), x);
  EXPECT_TRUE(rep.converged);
  const Eigen::VectorXd expect = x.c / (1.0 + x.k);  // x* = c / (1 + k)
  EXPECT_LT((x.out - expect).norm() / expect.norm(), 1e-6);
  if (GetParam() == "iqn-ils") EXPECT_LE(rep.iterations, 3u);  // a linear map: one secant step after the first
  // checkpoints: the first input of each window writes, every repeat reads
  ASSERT_FALSE(x.to_structure.empty());
  EXPECT_EQ(x.to_structure.front(), Checkpoint::Write);
  std::size_t writes = 0;
  for (auto c : x.to_structure) writes += c == Checkpoint::Write;
  EXPECT_EQ(writes, 3u);  // one per window
  EXPECT_EQ(x.to_fluid.front(), Checkpoint::Write);
  EXPECT_TRUE(x.ended_fluid);
  EXPECT_TRUE(x.ended_structure);
}

TEST(ImplicitSerialSchemeLimits, StopsAtMaxIterationsAndReportsUnconverged) {
  FakeExchange x(4);
  fc::ImplicitOptions o;
  o.acceleration = "constant";
  o.relaxation = 0.01;  // far too little relaxation to converge in 3 iterations
  o.tolerance = 1e-10;
  o.max_iterations = 3;
  fc::ImplicitSerial s(o);
  s.start(x);
  const auto rep = s.run_window(0, true, x);
  EXPECT_FALSE(rep.converged);
  EXPECT_EQ(rep.iterations, 3u);
  EXPECT_THROW(fc::make_scheme(fsi::SchemeKind::ImplicitParallel), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Accelerations, ImplicitSerialScheme, ::testing::Values("constant", "aitken", "iqn-ils"));
