// One fused conversion pass of the coupler (displacements, 16 bytes in and out per point) on one
// thread and split over the coupler's PassPool (coupler/core/pass_pool.hpp), at sizes around and
// above PassPool::kMinPoints. Six buffers are cycled so that a pass does not find its data in
// cache, as in a coupling window. docs/bench-transport.md, "two threads for the conversion passes".
//   build/bin/bench_conversion --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "core/pass_pool.hpp"
#include "core/units.hpp"

using namespace fsi;
using namespace fsi::coupler;

namespace {
void BM_DisplacementPass(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  const bool split = state.range(1) == 2;
  constexpr int kBuffers = 6;
  std::vector<std::vector<Vec2>> in(kBuffers, std::vector<Vec2>(n, {1e-4, -2e-5})), out(kBuffers, std::vector<Vec2>(n));
  const auto from = UnitSystem::si(), to = UnitSystem::nondimensional(1e-2, 2e-2, 1000);
  PassPool pool;
  if (split && !pool.parallel()) {
    state.SkipWithError("one CPU only (affinity or OMP_NUM_THREADS=1): no second thread");
    return;
  }
  int k = 0;
  for (auto _ : state) {
    auto& i = in[k % kBuffers];
    auto& o = out[k % kBuffers];
    ++k;
    if (!split) {
      benchmark::DoNotOptimize(units::displacements_between(from, to, i, o));
      continue;
    }
    const std::size_t h = n / 2;
    units::PassResult r1, r2;
    auto lo = [&] { r1 = units::displacements_between(from, to, std::span<const Vec2>(i).subspan(0, h), std::span<Vec2>(o).subspan(0, h)); };
    auto hi = [&] { r2 = units::displacements_between(from, to, std::span<const Vec2>(i).subspan(h), std::span<Vec2>(o).subspan(h)); };
    pool.run2(hi, lo);
    benchmark::DoNotOptimize(r1);
    benchmark::DoNotOptimize(r2);
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(n) * 32);
  state.counters["points"] = double(n);
}
}  // namespace

BENCHMARK(BM_DisplacementPass)
    ->ArgNames({"points", "threads"})
    ->ArgsProduct({{1 << 16, 1 << 17, 1 << 18, 1000000}, {1, 2}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
