// Cost of one IQN-ILS coupling iteration (acceleration only, no solver) at 10², 10³, 10⁴
// interface points. Convention: Vec2 data, so the accelerated vector has 2 × points unknowns.
// Steady state of columns: windows of `iters` iterations (iters − 1 new columns each), the
// columns of the last 8 windows reused, so V and W hold 8 (iters − 1) … 9 (iters − 1) columns
// (counter `columns`: the mean over the timed iterations). end_window() is inside the timed loop.
// Reference: preCICE v3.4.1's IQN-ILS on this machine kind, from issue 6 (µs per iteration).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <random>
#include <vector>

#include "fsi/acceleration/acceleration.hpp"

namespace fa = fsi::acceleration;

namespace {
double precice_us(long points) { return points == 100 ? 41.0 : points == 1000 ? 743.0 : points == 10000 ? 8785.0 : 0.0; }

void BM_Acceleration(benchmark::State& state, const char* name, fa::Filter filter, int max_columns) {
  const long points = state.range(0);
  const int iters = static_cast<int>(state.range(1));
  const Eigen::Index n = 2 * points;
  // A pool of solver outputs x̃ (random: every difference column is independent).
  const int pool = 64;
  std::mt19937 gen(1);
  std::normal_distribution<double> d;
  Eigen::MatrixXd x_tilde(n, pool);
  for (Eigen::Index i = 0; i < x_tilde.size(); ++i) x_tilde.data()[i] = d(gen);

  fa::Options o;
  o.reused_windows = 8;
  o.max_columns = max_columns;
  o.filter = filter;
  auto acc = fa::make(name, o);
  acc->initialize(n);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), x_next(n);
  long k = 0;
  auto step = [&] {
    acc->iterate(x, x_tilde.col(k % pool), x_next);
    x.swap(x_next);
    if (++k % iters == 0) acc->end_window();
  };
  for (int warm = 0; warm < 12 * iters; ++warm) step();  // reach the steady state of columns
  double columns = 0;
  for (auto _ : state) {
    step();
    columns += static_cast<double>(acc->columns());
    benchmark::DoNotOptimize(x.data());
  }
  state.counters["unknowns"] = static_cast<double>(n);
  state.counters["columns"] = columns / static_cast<double>(state.iterations());
  if (std::string_view(name) == "iqn-ils") state.counters["preCICE_us"] = precice_us(points);
}

void args(benchmark::internal::Benchmark* b) {
  for (long points : {100, 1000, 10000})
    for (long iters : {3}) b->Args({points, iters});
  b->ArgNames({"points", "iters_per_window"})->Unit(benchmark::kMicrosecond);
}
void args_long_windows(benchmark::internal::Benchmark* b) {
  for (long points : {100, 1000, 10000}) b->Args({points, 6});
  b->ArgNames({"points", "iters_per_window"})->Unit(benchmark::kMicrosecond);
}
}  // namespace

// ~16-18 columns (3 iterations per window x 8 reused windows), QR2 filter: the headline figure.
BENCHMARK_CAPTURE(BM_Acceleration, iqn_ils_qr2, "iqn-ils", fa::Filter::qr2, 100)->Apply(args);
BENCHMARK_CAPTURE(BM_Acceleration, iqn_ils_qr1, "iqn-ils", fa::Filter::qr1, 100)->Apply(args);
// At most 20 columns with 6-iteration windows: the oldest column is dropped every iteration.
BENCHMARK_CAPTURE(BM_Acceleration, iqn_ils_qr2_cap20, "iqn-ils", fa::Filter::qr2, 20)->Apply(args_long_windows);
BENCHMARK_CAPTURE(BM_Acceleration, aitken, "aitken", fa::Filter::none, 100)->Apply(args);

BENCHMARK_MAIN();
