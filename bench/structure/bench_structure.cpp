// PMB force evaluation and a full velocity-Verlet step at 10⁴, 10⁵, 10⁶ nodes (m = 3, square
// plate, surface correction on), 1 and 2 threads. Counters: ns per bond per step and bytes per
// bond held by the model (all its arrays divided by the bonds).
#include <benchmark/benchmark.h>

#include <cmath>

#include "fsi/structure/pd_model.hpp"

using namespace fsi::structure;

namespace {
PdModel make(long nodes, int threads) {
  const int n = int(std::lround(std::sqrt(double(nodes))));
  const double dx = 1e-3;
  Primitive p;
  p.max_m[0] = n * dx; p.max_m[1] = n * dx;
  PdConfig c;
  c.dimension = Dimension::plane_stress;
  c.lattice = lattice_from_shape(Shape{{p}}, dx, false);
  c.youngs_modulus_Pa = 70e9;
  c.density_kg_m3 = 2700;
  c.thickness_m = 1e-3;
  c.threads = threads;
  PdModel m(c);
  m.set_displacement([](double x, double y, double& ux, double& uy) { ux = 1e-4 * x + 1e-5 * y; uy = 2e-5 * x * y; });
  return m;
}

void report(benchmark::State& st, const PdModel& m) {
  st.counters["ns_per_bond_step"] = benchmark::Counter(double(m.num_bonds()) * 1e-9,
                                                       benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  st.counters["bytes_per_bond"] = double(m.bytes_held()) / double(m.num_bonds());
  st.counters["bonds"] = double(m.num_bonds());
}

void BM_ForceEvaluation(benchmark::State& st) {
  PdModel m = make(st.range(0), int(st.range(1)));
  std::vector<double> fx, fy;
  for (auto _ : st) {
    m.internal_force(fx, fy);
    benchmark::DoNotOptimize(fx.data());
  }
  report(st, m);
}

void BM_VerletStep(benchmark::State& st) {
  PdModel m = make(st.range(0), int(st.range(1)));
  const double dt = 0.5 * m.stable_dt();
  for (auto _ : st) m.step(dt);
  report(st, m);
}
}  // namespace

// One thread: rates from this thread's CPU time (the shared machine's wall clock is noisy);
// two threads: from wall time (OpenMP worker time is not in the main thread's CPU time).
BENCHMARK(BM_ForceEvaluation)->ArgsProduct({{10000, 100000, 1000000}, {1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ForceEvaluation)->ArgsProduct({{10000, 100000, 1000000}, {2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VerletStep)->ArgsProduct({{10000, 100000, 1000000}, {1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VerletStep)->ArgsProduct({{10000, 100000, 1000000}, {2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
