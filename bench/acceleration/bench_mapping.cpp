// Cost of the mappings: compute() (neighbour search, RBF assembly and factorisation) and map()
// at 10³ and 10⁴ structure points on the flap outline, fluid markers 5x coarser.
//   consistent:   structure -> fluid (displacements)
//   conservative: fluid -> structure (forces)
#include <benchmark/benchmark.h>

#include <cmath>

#include "fsi/mapping/mapping.hpp"

namespace fm = fsi::mapping;

namespace {
// Perimeter of a 1 x 0.1 rectangle sampled with n points, starting `phase` of a spacing along.
fm::Vec2Array outline(long n, double phase) {
  const double w = 0.1, h = 1.0, perim = 2 * (w + h);
  fm::Vec2Array p(n, 2);
  for (long k = 0; k < n; ++k) {
    double s = std::fmod((static_cast<double>(k) + phase) * perim / static_cast<double>(n), perim);
    if (s < w) p.row(k) << s, 0;
    else if ((s -= w) < h) p.row(k) << w, s;
    else if ((s -= h) < w) p.row(k) << w - s, h;
    else p.row(k) << 0, h - (s - w);
  }
  return p;
}

struct Meshes {
  fm::Vec2Array structure, fluid;
  explicit Meshes(long n) : structure(outline(n, 0.0)), fluid(outline(n / 5, 0.37)) {}
};

void BM_Compute(benchmark::State& state, const char* name, fm::Constraint c) {
  const Meshes m(state.range(0));
  fm::Options o;
  o.constraint = c;
  auto map = fm::make(name, o);
  for (auto _ : state) {
    if (c == fm::Constraint::consistent) map->compute(m.structure, m.fluid);
    else map->compute(m.fluid, m.structure);
  }
  state.counters["structure_points"] = static_cast<double>(m.structure.rows());
  state.counters["fluid_points"] = static_cast<double>(m.fluid.rows());
}

void BM_Map(benchmark::State& state, const char* name, fm::Constraint c) {
  const Meshes m(state.range(0));
  fm::Options o;
  o.constraint = c;
  auto map = fm::make(name, o);
  const bool cons = c == fm::Constraint::consistent;
  if (cons) map->compute(m.structure, m.fluid);
  else map->compute(m.fluid, m.structure);
  const fm::Vec2Array in = fm::Vec2Array::Random(cons ? m.structure.rows() : m.fluid.rows(), 2);
  fm::Vec2Array out(cons ? m.fluid.rows() : m.structure.rows(), 2);
  for (auto _ : state) {
    map->map(in, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["structure_points"] = static_cast<double>(m.structure.rows());
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Arg(1000)->Arg(10000)->ArgName("structure_points")->Unit(benchmark::kMicrosecond);
}
}  // namespace

#define FSI_MAPPING_BENCH(tag, name)                                                          \
  BENCHMARK_CAPTURE(BM_Compute, tag##_consistent, name, fm::Constraint::consistent)->Apply(sizes); \
  BENCHMARK_CAPTURE(BM_Compute, tag##_conservative, name, fm::Constraint::conservative)->Apply(sizes); \
  BENCHMARK_CAPTURE(BM_Map, tag##_consistent, name, fm::Constraint::consistent)->Apply(sizes);     \
  BENCHMARK_CAPTURE(BM_Map, tag##_conservative, name, fm::Constraint::conservative)->Apply(sizes)

FSI_MAPPING_BENCH(nearest_neighbor, "nearest-neighbor");
FSI_MAPPING_BENCH(nearest_projection, "nearest-projection");
FSI_MAPPING_BENCH(rbf, "rbf");

BENCHMARK_MAIN();
