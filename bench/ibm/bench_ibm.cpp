// IBM cost against the whole time step, Schäfer–Turek 2D-1 grid (issue 5: IBM share ≤ 20 % at D/h = 40).
//   BM_StepWithIbm/DH     one RK3 step of the flow solver with the cylinder (forcing inside)
//   BM_StepWithoutIbm/DH  the same step with no forcing
//   BM_IbmForcing/DH      the three substeps' forcing alone (interpolate, force, spread, N_s = 2)
// The share is BM_IbmForcing / BM_StepWithIbm (also printed as counter "ibm_share" by the first).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <string>

#include "fsi/fluid/run.hpp"
#include "ibm/factory.hpp"
#include "ibm/immersed_boundary.hpp"

using namespace fsi::fluid;

namespace {
std::string scene(int dh) {
  return "[fluid]\nre = 1000.0\n[fluid.domain]\nlx = 2.2\nly = 0.41\nnx = " + std::to_string(22 * dh) +
         "\nny = " + std::to_string(41 * dh / 10) +
         "\n[fluid.bc]\nwest = { kind = \"inflow\", profile = \"parabolic\", u_max = 0.3 }\n"
         "east = { kind = \"outflow\" }\nsouth = { kind = \"wall\" }\nnorth = { kind = \"wall\" }\n"
         "[fluid.time]\ncfl = 0.8\nend_time = 1.0\n[fluid.output]\nvtk = false\n"
         "[[fluid.body]]\nname = \"cylinder\"\nshape = \"circle\"\ndiameter = 0.1\ncenter = [0.2, 0.2]\n";
}

struct Case {
  std::unique_ptr<FluidRun> run;
  std::unique_ptr<ibm::ImmersedBoundary> ib;
  double dt = 0;
  explicit Case(int dh, bool with_ibm) {
    const auto sc = fsi::scene::Scene::parse(scene(dh), "bench.toml");
    const auto fluid = sc.root().sub("fluid");
    run = std::make_unique<FluidRun>(read_fluid_scene(fluid), "bench");
    ib = ibm::make_immersed_boundary(fluid, run->solver().grid());
    if (with_ibm) run->solver().set_forcing(ib.get());
    run->solver().initialize(true);
    dt = 0.5 * run->solver().stable_dt();
    for (int k = 0; k < 20; ++k) run->solver().step(dt);  // a developed start
  }
};

void BM_StepWithIbm(benchmark::State& state) {
  Case c(int(state.range(0)), true);
  for (auto _ : state) c.run->solver().step(c.dt);
  state.counters["cells"] = double(c.run->solver().grid().nx) * c.run->solver().grid().ny;
  state.counters["markers"] = double(c.ib->body(0).group.m.size());
}

void BM_StepWithoutIbm(benchmark::State& state) {
  Case c(int(state.range(0)), false);
  for (auto _ : state) c.run->solver().step(c.dt);
}

void BM_IbmForcing(benchmark::State& state) {
  Case c(int(state.range(0)), true);
  FlowSolver& S = c.run->solver();
  Field u = S.u(), v = S.v();
  const double dts[3] = {8.0 / 15.0 * c.dt, 2.0 / 15.0 * c.dt, 1.0 / 3.0 * c.dt};
  for (auto _ : state) {
    for (int k = 0; k < 3; ++k) c.ib->apply(u, v, dts[k], S.time() + dts[k], k + 1);
    benchmark::DoNotOptimize(u.data.data());
  }
  state.counters["markers"] = double(c.ib->body(0).group.m.size());
}
}  // namespace

BENCHMARK(BM_StepWithIbm)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StepWithoutIbm)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IbmForcing)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
