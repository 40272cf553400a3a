// bench_fluid: Poisson solve, its bare FFTW transforms, the momentum RHS and a full RK3 step
// (3 substeps, 3 Poisson solves) on a lid-driven box (walls: REDFT10/01 in x, Thomas in y) at
// 128², 512², 2048² cells, 1 and 2 OpenMP threads. Counter ns_per_cell = wall time per cell per call.
// Grids below omp_min_cells (operators.hpp) run serially whatever the thread count.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <random>

#include "fsi/fluid/flow_solver.hpp"
#include "fsi/fluid/operators.hpp"

using namespace fsi::fluid;

namespace {

FlowConfig cavity(int n, int threads) {
  FlowConfig c;
  c.nx = c.ny = n;
  c.lx = c.ly = 1;
  c.re = 1000;
  for (Side s : all_sides) c.bc[s].kind = BcKind::wall;
  c.bc[Side::north].wall_speed = 1;
  c.threads = threads;
  return c;
}

void randomise(FlowSolver& S) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> d(-0.5, 0.5);
  const Grid& g = S.grid();
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) S.u()(i, j) = d(rng), S.v()(i, j) = d(rng);
  S.initialize(true);
}

void per_cell(benchmark::State& st, int n) {
  st.counters["ns_per_cell"] = benchmark::Counter(double(n) * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                                           benchmark::Counter::kInvert);
}

void BM_PoissonSolve(benchmark::State& st) {
  const int n = int(st.range(0)), t = int(st.range(1));
  omp_set_num_threads(t);
  const Grid g(n, n, 1, 1);
  PoissonSolver P(g, {}, false, t);
  Field f(g), phi(g);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> d(-1, 1);
  for (auto& x : f.data) x = d(rng);
  for (auto _ : st) {
    P.solve(f, phi);
    benchmark::DoNotOptimize(phi.data.data());
  }
  per_cell(st, n);
}

// Doubly periodic box (Taylor–Green): R2HC in x and in y (strided columns), division by λ.
void BM_PoissonSolvePeriodic(benchmark::State& st) {
  const int n = int(st.range(0)), t = int(st.range(1));
  omp_set_num_threads(t);
  const Grid g(n, n, 1, 1);
  using B = PoissonBc;
  PoissonSolver P(g, {B::periodic, B::periodic, B::periodic, B::periodic}, st.range(2) != 0, t);
  Field f(g), phi(g);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> d(-1, 1);
  for (auto& x : f.data) x = d(rng);
  for (auto _ : st) {
    P.solve(f, phi);
    benchmark::DoNotOptimize(phi.data.data());
  }
  per_cell(st, n);
}

// The transforms solve() calls (forward + backward x transforms), alone, in the same run.
void BM_PoissonBareTransforms(benchmark::State& st) {
  const int n = int(st.range(0)), t = int(st.range(1));
  omp_set_num_threads(t);
  const Grid g(n, n, 1, 1);
  PoissonSolver P(g, {}, false, t);
  std::fill(P.work().begin(), P.work().end(), 1.0);
  for (auto _ : st) {
    P.forward_transforms();
    P.backward_transforms();
    benchmark::DoNotOptimize(P.work().data());
  }
  per_cell(st, n);
}

void BM_MomentumRhs(benchmark::State& st) {
  const int n = int(st.range(0)), t = int(st.range(1));
  omp_set_num_threads(t);
  FlowSolver S(cavity(n, t));
  randomise(S);
  for (auto _ : st) S.evaluate_rhs();
  per_cell(st, n);
}

void BM_Rk3Step(benchmark::State& st) {
  const int n = int(st.range(0)), t = int(st.range(1));
  omp_set_num_threads(t);
  FlowSolver S(cavity(n, t));
  randomise(S);
  const double dt = 0.5 * S.stable_dt();
  for (auto _ : st) S.step(dt);
  per_cell(st, n);
}

void sizes(benchmark::internal::Benchmark* b) {
  for (int n : {128, 512, 2048})
    for (int t : {1, 2}) b->Args({n, t});
  b->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->MinTime(0.3)->UseRealTime();
}

BENCHMARK(BM_PoissonSolve)->Apply(sizes);
BENCHMARK(BM_PoissonBareTransforms)->Apply(sizes);
BENCHMARK(BM_PoissonSolvePeriodic)->Apply([](benchmark::internal::Benchmark* b) {
  for (int n : {128, 512, 2048})
    for (int t : {1, 2}) b->Args({n, t, 0});
  b->Args({512, 1, 1});  // measure:1 forces FFTW_MEASURE; measure:0 is the default policy (poisson.cpp:
                         // measured anyway for periodic y up to 1024² cells, ESTIMATE above)
  b->ArgNames({"n", "threads", "measure"})->Unit(benchmark::kMillisecond)->MinTime(0.3)->UseRealTime();
});
BENCHMARK(BM_MomentumRhs)->Apply(sizes);
BENCHMARK(BM_Rk3Step)->Apply(sizes);

}  // namespace

BENCHMARK_MAIN();
