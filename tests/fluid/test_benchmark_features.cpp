// Scene features the field's benchmarks need (issue 15), checked where the answer is exact:
// the inflow ramp (linear and Turek & Hron's (1 − cos(πt/T))/2) as the solver applies it, the
// boundary clock that a coupled start-up hands on, bad ramp keys, and the composite body's drag
// and lift (the sum of its parts, in N/m) on a coarse Turek–Hron CFD1 scene.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <unistd.h>

#include "fsi/fluid/run.hpp"
#include "ibm/factory.hpp"

using namespace fsi::fluid;
namespace fs = std::filesystem;

namespace {
const std::string src = FSI_SOURCE_DIR;

std::string channel(const std::string& ramp) {
  return R"(
[fluid]
re = 100.0
domain = { lx = 2.0, ly = 1.0, nx = 16, ny = 8 }
bc.west = { kind = "inflow", profile = "parabolic", u_max = 1.5)" +
         (ramp.empty() ? std::string() : ", ramp = " + ramp) + R"( }
bc.east = { kind = "outflow" }
bc.south = { kind = "wall" }
bc.north = { kind = "wall" }
time = { dt = 0.01, end_time = 0.1 }
output = { vtk = false }
)";
}
FluidSetup parse(const std::string& text) {
  const auto scene = fsi::scene::Scene::parse(text, "ramp.toml");
  return read_fluid_scene(scene.root().sub("fluid"));
}
std::string refusal(const std::string& text) {
  try {
    parse(text);
  } catch (const fsi::scene::SceneError& e) {
    return e.what();
  }
  return "";
}
fs::path tmp(const std::string& name) {
  auto p = fs::temp_directory_path() / ("fsi_bench_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

// CSV written by io::CsvWriter: columns by name
std::map<std::string, std::vector<double>> read_csv(const fs::path& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    std::string c;
    while (std::getline(h, c, ',')) names.push_back(c);
  }
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(f, line)) {
    std::istringstream ls(line);
    std::string c;
    for (std::size_t k = 0; std::getline(ls, c, ',') && k < names.size(); ++k) cols[names[k]].push_back(std::stod(c));
  }
  return cols;
}
}  // namespace

TEST(InflowRamp, CosineLawIsTurekHronsAtEveryTime) {
  const auto s = parse(channel(R"({ law = "cosine", duration = 2.0 })"));
  const auto& w = s.flow.bc[Side::west];
  for (double t : {0.0, 0.25, 0.5, 1.0, 1.5, 1.999})  // Turek & Hron 2006: (1 − cos(πt/2))/2 for t < 2
    EXPECT_NEAR(w.ramp_factor(t), 0.5 * (1.0 - std::cos(std::numbers::pi * t / 2.0)), 1e-15) << t;
  EXPECT_DOUBLE_EQ(w.ramp_factor(1.0), 0.5);
  EXPECT_DOUBLE_EQ(w.ramp_factor(2.0), 1.0);
  EXPECT_DOUBLE_EQ(w.ramp_factor(7.0), 1.0);
  EXPECT_DOUBLE_EQ(w.ramp_factor(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(w.inflow_speed(0.5, 1.0), 0.75);  // u_max at mid-height, half-way up the ramp
}

TEST(InflowRamp, LinearLawAndTheOlderKeyStillRead) {
  const auto s = parse(channel(R"({ time = 1.0, start = 0.2 })"));
  const auto& w = s.flow.bc[Side::west];
  EXPECT_DOUBLE_EQ(w.ramp_factor(0.0), 0.2);
  EXPECT_DOUBLE_EQ(w.ramp_factor(0.5), 0.6);
  EXPECT_DOUBLE_EQ(w.ramp_factor(1.0), 1.0);
  const auto d = parse(channel(R"({ law = "linear", duration = 4.0 })"));
  EXPECT_DOUBLE_EQ(d.flow.bc[Side::west].ramp_factor(1.0), 0.25);
}

TEST(InflowRamp, BadKeysAreRefusedNamingTheKeyAndTheRange) {
  const std::string neg = refusal(channel(R"({ law = "cosine", duration = -2.0 })"));
  EXPECT_NE(neg.find("fluid.bc.west.ramp.duration"), std::string::npos) << neg;
  EXPECT_NE(neg.find("> 0"), std::string::npos) << neg;
  const std::string zero = refusal(channel(R"({ duration = 0.0 })"));
  EXPECT_NE(zero.find("ramp.duration"), std::string::npos) << zero;
  const std::string law = refusal(channel(R"({ law = "tanh", duration = 1.0 })"));
  EXPECT_NE(law.find("ramp.law"), std::string::npos) << law;
  EXPECT_NE(law.find("cosine"), std::string::npos) << law;
  EXPECT_NE(refusal(channel(R"({ duration = 1.0, time = 1.0 })")).find("ramp"), std::string::npos);
  EXPECT_NE(refusal(channel(R"({ law = "cosine" })")).find("duration"), std::string::npos);
  EXPECT_NE(refusal(channel(R"({ duration = 1.0, start = 1.5 })")).find("ramp.start"), std::string::npos);
}

// The solver imposes the ramped profile in the inflow ghosts at the step's time, and on the
// boundary clock: a run whose clock was set back to 0 after a start-up goes on up the ramp.
TEST(InflowRamp, TheSolverImposesTheRampedProfileOnTheBoundaryClock) {
  const auto s = parse(channel(R"({ law = "cosine", duration = 0.2 })"));
  FluidRun run(s);
  FlowSolver& S = run.solver();
  const auto& w = s.flow.bc[Side::west];
  const Grid& g = S.grid();
  for (int k = 0; k < 5; ++k) {
    S.step(0.01);
    for (int j = 0; j < g.ny; ++j)  // the west face u(-1, j) is the inflow (bc.hpp)
      EXPECT_NEAR(S.u()(-1, j), w.inflow_speed(g.yc(j)) * w.ramp_factor(S.time()), 1e-14) << k << ' ' << j;
  }
  const double reached = S.time();  // a start-up to t = 0.05, then the coupled clock restarts at 0
  S.set_time(0.0);
  S.set_boundary_clock_offset(reached);
  S.step(0.01);
  for (int j = 0; j < g.ny; ++j)
    EXPECT_NEAR(S.u()(-1, j), w.inflow_speed(g.yc(j)) * w.ramp_factor(reached + 0.01), 1e-14);
  EXPECT_GT(w.ramp_factor(reached + 0.01), w.ramp_factor(0.01) + 0.1);  // not back at the ramp's foot
}

// Every Turek–Hron fluid scene and Schäfer–Turek 2D-2 parse (the coupled ones through the same reader).
TEST(BenchmarkScenes, TheScenesParse) {
  for (const char* name : {"turek_hron/cfd1", "turek_hron/cfd2", "turek_hron/cfd3", "schafer_turek_2d2"}) {
    const auto scene = fsi::scene::Scene::load(src + "/configs/" + name + ".toml");
    const auto fluid = scene.root().sub("fluid");
    const auto s = read_fluid_scene(fluid);
    EXPECT_GT(s.flow.re, 0) << name;
  }
}

// CFD1 at D/h = 10 (250 x 41 cells) to t = 10 s: the composite body's drag and lift in the CSV are
// the sum of the two bodies' loads in N/m, row by row, the cylinder's in N/m matches its c_d, and the summary's
// steady drag and lift lie within a loose band of the published 14.29 / 1.119 N/m.
TEST(BenchmarkScenes, Cfd1CoarseCompositeDragIsTheSumOfItsParts) {
  std::ifstream in(src + "/configs/turek_hron/cfd1.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  auto set = [&](const std::string& key, const std::string& value) {
    const auto p = text.find("\n" + key + " = ");
    ASSERT_NE(p, std::string::npos) << key;
    const auto e = text.find('\n', p + 1);
    text.replace(p + 1, e - p - 1, key + " = " + value);
  };
  set("nx", "250");
  set("ny", "41");
  set("interval", "0.0");
  const auto scene = fsi::scene::Scene::parse(text, "cfd1_coarse.toml");
  const auto fluid = scene.root().sub("fluid");
  FluidRun run(read_fluid_scene(fluid), "fluid");
  run.set_forcing(ibm::make_from_scene(fluid, run.solver().grid()));
  const auto out = tmp("cfd1");
  ASSERT_EQ(run.run(out), 0);
  const auto c = read_csv(out / "fluid_bodies.csv");
  ASSERT_GT(c.at("t_s").size(), 50u);
  for (std::size_t k = 0; k < c.at("t_s").size(); ++k) {  // SI columns: the composite is the sum of its parts in N/m
    const double fx = c.at("cylinder_fx_N_m")[k] + c.at("flag_fx_N_m")[k], fy = c.at("cylinder_fy_N_m")[k] + c.at("flag_fy_N_m")[k];
    EXPECT_NEAR(c.at("drag_N_m")[k], fx, 1e-9 * std::max(1.0, std::abs(fx)));
    EXPECT_NEAR(c.at("lift_N_m")[k], fy, 1e-9 * std::max(1.0, std::abs(fy)));
    // and in N/m, not in the fluid's units: c_d = F_x / (1/2 rho_f U_mean^2 D), rho_f = 1000 kg/m^3,
    // U_mean = 0.2 m/s, D = 0.1 m (cfd1.toml's cylinder)
    const double q_N_m = 0.5 * 1000.0 * 0.2 * 0.2 * 0.1;
    EXPECT_NEAR(c.at("cylinder_fx_N_m")[k], q_N_m * c.at("cylinder_cd")[k], 1e-9 * std::max(1.0, std::abs(q_N_m * c.at("cylinder_cd")[k])));
  }
  std::ifstream sj(out / "fluid.summary.json");
  const auto s = nlohmann::json::parse(sj);
  const auto& drag = s["headline"]["drag"];
  const auto& lift = s["headline"]["lift"];
  EXPECT_EQ(drag["unit"], "N/m");
  std::printf("CFD1 at D/h = 10: drag %.4f N/m (published 14.29), lift %.4f N/m (1.119)\n", drag["mean"].get<double>(),
              lift["mean"].get<double>());
  EXPECT_TRUE(drag["frequency_hz"].is_null());  // steady: no frequency for a ripple below the threshold
  EXPECT_NEAR(drag["mean"].get<double>(), 14.29, 0.15 * 14.29);
  EXPECT_NEAR(lift["mean"].get<double>(), 1.119, 0.6 * 1.119);
  fs::remove_all(out);
}
