// Cost of the co-rotational beam: one implicit dynamic step (Newton + sparse LU) and one
// large-deflection static solve, against the number of elements.
#include <benchmark/benchmark.h>

#include "fsi/beam/beam.hpp"

using namespace fsi::beam;

namespace {
BeamModel flap(int elements) {  // the document's flap, plane strain (docs/beam.md)
  Geometry g;
  g.direction = {0.0, 1.0};
  g.length_m = 1e-2;
  g.thickness_m = 1e-3;
  Material m;
  m.youngs_modulus_Pa = 7340;
  m.density_kg_m3 = 2440;
  Damping d;
  d.c_d_N_s_m4 = 1e5;
  return BeamModel(g, m, elements, d);
}
}  // namespace

static void BM_BeamDynamicStep(benchmark::State& state) {
  BeamModel model = flap(int(state.range(0)));
  std::vector<Vec2> b(model.surface().size(), Vec2(100.0, 0.0));
  model.set_surface_body_force(b);
  BeamSolver s(model, Integrator::generalized_alpha(0.8));
  s.initialize_acceleration();
  long newton = 0;
  for (auto _ : state) newton += s.step(1e-3).newton_iterations;
  state.counters["newton_per_step"] = benchmark::Counter(double(newton) / double(state.iterations()));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BeamDynamicStep)->Arg(20)->Arg(80)->Arg(320)->Unit(benchmark::kMicrosecond);

static void BM_BeamElasticaStatic(benchmark::State& state) {
  for (auto _ : state) {
    BeamModel model = flap(int(state.range(0)));
    model.set_tip_force({2.0 * model.section().EI / 1e-4, 0.0});  // P L^2/EI = 2
    BeamSolver s(model);
    benchmark::DoNotOptimize(s.solve_static(10).newton_iterations);
  }
}
BENCHMARK(BM_BeamElasticaStatic)->Arg(40)->Arg(160)->Unit(benchmark::kMillisecond);
