// Property tests of the accelerations on fixed-point problems x = H(x): linear problems whose
// plain iteration diverges (spectral radius > 1), a mildly nonlinear one, and a sequence of
// slowly varying windows (reuse of history).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <random>

#include "fsi/acceleration/acceleration.hpp"

namespace fa = fsi::acceleration;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Map = std::function<VectorXd(const VectorXd&)>;

namespace {

// A = U diag(λ) Uᵀ, λ evenly spread in [lo, hi], U a random orthogonal matrix.
MatrixXd symmetric_with_spectrum(Eigen::Index n, double lo, double hi, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  MatrixXd g(n, n);
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = d(gen);
  const MatrixXd u = Eigen::HouseholderQR<MatrixXd>(g).householderQ();
  VectorXd lambda = VectorXd::LinSpaced(n, lo, hi);
  return u * lambda.asDiagonal() * u.transpose();
}

// A general (non-normal) matrix with real spectrum in [lo, hi]: S diag(λ) S⁻¹.
MatrixXd general_with_spectrum(Eigen::Index n, double lo, double hi, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-0.3, 0.3);
  MatrixXd s = MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i < s.size(); ++i) s.data()[i] += d(gen);
  VectorXd lambda = VectorXd::LinSpaced(n, lo, hi);
  return s * lambda.asDiagonal() * s.inverse();
}

VectorXd random_vector(Eigen::Index n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> d;
  VectorXd v(n);
  for (auto& x : v) x = d(gen);
  return v;
}

struct Outcome {
  bool converged = false;
  int iterations = 0;  // evaluations of H
  VectorXd x;
};

// The coupler's loop: evaluate H, test the relative residual, accelerate.
Outcome solve_window(fa::Acceleration& acc, const Map& h, VectorXd x, double tol, int max_iterations) {
  Outcome o;
  for (o.iterations = 1; o.iterations <= max_iterations; ++o.iterations) {
    const VectorXd x_tilde = h(x);
    if (fa::relative_residual(x, x_tilde) < tol) {
      o.converged = true;
      o.x = x_tilde;
      return o;
    }
    x = acc.iterate(x, x_tilde);
  }
  o.x = x;
  return o;
}

std::unique_ptr<fa::Acceleration> make(const std::string& name, fa::Options o, Eigen::Index n) {
  auto acc = fa::make(name, o);
  acc->initialize(n);
  return acc;
}

}  // namespace

TEST(Acceleration, RegistryAndOptionChecks) {
  const auto n = fa::names();
  EXPECT_EQ(n, (std::vector<std::string>{"aitken", "constant", "iqn-ils"}));
  EXPECT_THROW(fa::make("iqn-ilss"), std::invalid_argument);
  fa::Options bad;
  bad.relaxation = 0;
  EXPECT_THROW(fa::make("constant", bad), std::invalid_argument);
  bad = {};
  bad.max_columns = 0;
  EXPECT_THROW(fa::make("iqn-ils", bad), std::invalid_argument);
  EXPECT_EQ(fa::filter_from_string("qr1"), fa::Filter::qr1);
  EXPECT_THROW(fa::filter_from_string("QR9"), std::invalid_argument);
}

TEST(Acceleration, InputsAreChecked) {
  auto acc = fa::make("iqn-ils");
  EXPECT_THROW(acc->iterate(VectorXd::Zero(3), VectorXd::Zero(3)), std::logic_error);
  acc->initialize(3);
  EXPECT_THROW(acc->iterate(VectorXd::Zero(4), VectorXd::Zero(4)), std::invalid_argument);
  VectorXd bad = VectorXd::Zero(3);
  bad(1) = INFINITY;
  try {
    acc->iterate(VectorXd::Zero(3), bad);
    FAIL() << "Inf accepted";
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("x_tilde[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(acc->initialize(0), std::invalid_argument);
}

TEST(Acceleration, RelativeResidual) {
  EXPECT_DOUBLE_EQ(fa::relative_residual(VectorXd::Constant(4, 1.0), VectorXd::Constant(4, 2.0)), 0.5);
  EXPECT_DOUBLE_EQ(fa::relative_residual(VectorXd::Constant(4, 1.0), VectorXd::Zero(4)), 2.0);  // absolute
}

TEST(Acceleration, ConstantIsUnderRelaxation) {
  fa::Options o;
  o.relaxation = 0.3;
  auto acc = make("constant", o, 5);
  const VectorXd x = random_vector(5, 1), xt = random_vector(5, 2);
  EXPECT_LT((acc->iterate(x, xt) - (0.7 * x + 0.3 * xt)).norm(), 1e-15);
}

// On a scalar linear map Aitken's ω becomes the secant's 1/(1 − a) after two iterations: the
// third iterate is the fixed point, also where plain iteration diverges (a = −2).
TEST(Acceleration, AitkenIsExactOnScalarLinearMaps) {
  for (double a : {-2.0, 0.5, 3.0}) {
    fa::Options o;
    o.relaxation = 0.1;
    auto acc = make("aitken", o, 1);
    const Map h = [a](const VectorXd& x) { return VectorXd::Constant(1, a * x(0) + 1.0); };
    const Outcome r = solve_window(*acc, h, VectorXd::Zero(1), 1e-13, 10);
    EXPECT_TRUE(r.converged) << a;
    EXPECT_LE(r.iterations, 4) << a;
    EXPECT_NEAR(r.x(0), 1.0 / (1.0 - a), 1e-12);
  }
}

// x = A x + b with spectral radius 3: plain iteration diverges; IQN-ILS converges in at most
// n + 1 iterations (it is then equivalent to GMRES, Haelterman et al. 2009), Aitken converges.
// Counting: the (n+1)-th accelerated iterate is the fixed point; evaluating H there to see the
// residual vanish is evaluation n + 2.
TEST(Acceleration, LinearProblemWithSpectralRadiusAboveOne) {
  const Eigen::Index n = 20;
  const MatrixXd a_sym = symmetric_with_spectrum(n, -3.0, 0.5, 3);
  const MatrixXd a_gen = general_with_spectrum(n, -3.0, 0.9, 4);
  const VectorXd b = random_vector(n, 5);
  for (const MatrixXd* a : {&a_sym, &a_gen}) {
    const Map h = [&](const VectorXd& x) { VectorXd y = *a * x + b; return y; };
    const VectorXd exact = (MatrixXd::Identity(n, n) - *a).partialPivLu().solve(b);
    const double tol = 1e-10;

    auto plain = make("constant", [] { fa::Options o; o.relaxation = 1.0; return o; }(), n);
    EXPECT_FALSE(solve_window(*plain, h, VectorXd::Zero(n), tol, 200).converged) << "plain iteration converged?";

    for (fa::Filter f : {fa::Filter::none, fa::Filter::qr1, fa::Filter::qr2}) {
      fa::Options o;
      o.filter = f;
      o.filter_limit = 1e-10;
      auto iqn = make("iqn-ils", o, n);
      const Outcome r = solve_window(*iqn, h, VectorXd::Zero(n), tol, 200);
      EXPECT_TRUE(r.converged) << "IQN-ILS, filter " << fa::to_string(f);
      EXPECT_LE(r.iterations - 1, n + 1) << "IQN-ILS, filter " << fa::to_string(f);
      EXPECT_LT((r.x - exact).norm(), 1e-8 * exact.norm());
    }
    // The default filter (QR2, 1e-2) still converges, not necessarily within n + 1.
    auto iqn = make("iqn-ils", {}, n);
    EXPECT_TRUE(solve_window(*iqn, h, VectorXd::Zero(n), tol, 200).converged) << "IQN-ILS, default options";
  }
  // Aitken: a single relaxation factor only helps when all eigenvalues of A − I share a sign.
  const Map h = [&](const VectorXd& x) { VectorXd y = a_sym * x + b; return y; };
  auto aitken = make("aitken", {}, n);
  const Outcome r = solve_window(*aitken, h, VectorXd::Zero(n), 1e-10, 500);
  EXPECT_TRUE(r.converged) << "Aitken";
  const VectorXd exact = (MatrixXd::Identity(n, n) - a_sym).ldlt().solve(b);
  EXPECT_LT((r.x - exact).norm(), 1e-8 * exact.norm());
}

// x = A x + b + 0.2 sin(x): every method reaches the same fixed point.
TEST(Acceleration, MildlyNonlinearProblemAllConvergeToTheSameAnswer) {
  const Eigen::Index n = 30;
  const MatrixXd a = symmetric_with_spectrum(n, -1.4, 0.4, 7);
  const VectorXd b = random_vector(n, 8);
  const Map h = [&](const VectorXd& x) { VectorXd y = a * x + b + 0.2 * x.array().sin().matrix(); return y; };
  std::vector<VectorXd> answers;
  for (const std::string name : {"constant", "aitken", "iqn-ils"}) {
    fa::Options o;
    o.relaxation = 0.4;
    auto acc = make(name, o, n);
    const Outcome r = solve_window(*acc, h, VectorXd::Zero(n), 1e-12, 1000);
    ASSERT_TRUE(r.converged) << name << " after " << r.iterations;
    EXPECT_LT((h(r.x) - r.x).norm(), 1e-10 * r.x.norm()) << name;
    answers.push_back(r.x);
  }
  for (std::size_t k = 1; k < answers.size(); ++k)
    EXPECT_LT((answers[k] - answers[0]).norm(), 1e-10 * answers[0].norm());
}

// A sequence of slowly varying windows (A and b drift a little from window to window, each
// window starts from the last solution): reusing the columns of previous windows cuts the
// iteration count; and it never changes the answer.
TEST(Acceleration, ReuseOfPreviousWindowsReducesIterations) {
  const Eigen::Index n = 40;
  const MatrixXd a0 = general_with_spectrum(n, -2.0, 0.8, 11), a1 = general_with_spectrum(n, -0.5, 0.5, 12);
  const VectorXd b0 = random_vector(n, 13), b1 = random_vector(n, 14);
  auto run = [&](int reuse) {
    fa::Options o;
    o.reused_windows = reuse;
    auto acc = make("iqn-ils", o, n);
    VectorXd x = VectorXd::Zero(n);
    int total = 0;
    for (int window = 0; window < 30; ++window) {
      const double t = 0.01 * window;
      const MatrixXd a = a0 + t * a1;
      const VectorXd b = b0 + t * b1;
      const Map h = [&](const VectorXd& y) { VectorXd z = a * y + b; return z; };
      const Outcome r = solve_window(*acc, h, x, 1e-8, 200);
      EXPECT_TRUE(r.converged) << "window " << window << ", reuse " << reuse;
      EXPECT_LT((r.x - (MatrixXd::Identity(n, n) - a).partialPivLu().solve(b)).norm(), 1e-6 * r.x.norm());
      total += r.iterations;
      x = r.x;
      acc->end_window();
    }
    return total;
  };
  const int without = run(0), with = run(8);
  RecordProperty("iterations_reuse0", without);
  RecordProperty("iterations_reuse8", with);
  EXPECT_LT(with, 0.7 * without) << "reuse 8: " << with << " iterations, reuse 0: " << without;
}

// end_window() keeps the columns (reuse > 0) and starts a fresh difference (no column across
// the window boundary); reset() forgets them; columns never exceed max_columns.
TEST(Acceleration, WindowBookkeeping) {
  const Eigen::Index n = 50;
  const MatrixXd a = symmetric_with_spectrum(n, -2.0, 0.5, 21);
  const VectorXd b = random_vector(n, 22);
  const Map h = [&](const VectorXd& y) { VectorXd z = a * y + b; return z; };
  fa::Options o;
  o.reused_windows = 2;
  o.max_columns = 12;
  o.filter = fa::Filter::none;
  auto acc = make("iqn-ils", o, n);
  VectorXd x = VectorXd::Zero(n);
  for (int k = 0; k < 5; ++k) x = acc->iterate(x, h(x));
  EXPECT_EQ(acc->columns(), 4);  // 5 iterations, 4 differences
  acc->end_window();
  EXPECT_EQ(acc->columns(), 4);
  x = acc->iterate(x, h(x));  // first iteration of the next window: no new column
  EXPECT_EQ(acc->columns(), 4);
  for (int k = 0; k < 20; ++k) x = acc->iterate(x, h(x));
  EXPECT_EQ(acc->columns(), 12);  // capped
  acc->end_window();
  for (int w = 0; w < 3; ++w) {
    x = acc->iterate(x, h(x));
    x = acc->iterate(x, h(x));
    acc->end_window();
  }
  EXPECT_EQ(acc->columns(), 2);  // the last two windows had one column each
  acc->reset();
  EXPECT_EQ(acc->columns(), 0);
  fa::Options none;
  none.reused_windows = 0;
  auto fresh = make("iqn-ils", none, n);
  for (int k = 0; k < 3; ++k) x = fresh->iterate(x, h(x));
  fresh->end_window();
  EXPECT_EQ(fresh->columns(), 0);
}

// Weighted IQN-ILS / Aitken on H equal the unweighted methods on the rescaled map
// H̃(y) = D H(D⁻¹ y) (the weights act like a change of units of each unknown).
TEST(Acceleration, WeightsActLikeAChangeOfUnits) {
  const Eigen::Index n = 16;
  const MatrixXd a = general_with_spectrum(n, -2.0, 0.7, 31);
  const VectorXd b = random_vector(n, 32);
  VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) d(i) = i < n / 2 ? 1e-3 : 50.0;  // two "fields" of very different size
  const Map h = [&](const VectorXd& x) { VectorXd y = a * x + b; return y; };
  const Map h_scaled = [&](const VectorXd& y) { VectorXd x = y.cwiseQuotient(d); VectorXd z = d.cwiseProduct(h(x)); return z; };
  for (const std::string name : {"iqn-ils", "aitken"}) {
    auto weighted = make(name, {}, n), plain = make(name, {}, n);
    weighted->set_weights(d);
    VectorXd x = random_vector(n, 33), y = d.cwiseProduct(x);
    for (int k = 0; k < 8; ++k) {
      x = weighted->iterate(x, h(x));
      y = plain->iterate(y, h_scaled(y));
      EXPECT_LT((d.cwiseProduct(x) - y).norm(), 1e-9 * y.norm()) << name << ", iteration " << k;
    }
  }
  auto acc = make("iqn-ils", {}, n);
  EXPECT_THROW(acc->set_weights(VectorXd::Zero(n)), std::invalid_argument);
  EXPECT_THROW(acc->set_weights(VectorXd::Ones(n + 1)), std::invalid_argument);
}
