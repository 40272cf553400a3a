// The settling disk of configs/settling_disk.toml (Glowinski et al. 2001 / Wang, Fan & Luo 2008
// §3.1: channel 2 × 6 cm, d = 0.25 cm released at rest at (1, 4) cm, ρ_p/ρ_f = 1.25, ν = 0.1 cm²/s,
// g = 980 cm/s²) through the real flow solver with the free-body update (Newton–Euler with the
// internal-fluid term, seed eq. 3.16–3.17), at the coarse D/h = 8 (under a second of CPU).
// The quoted (source unchecked) maximum Reynolds number 17.27 is ρ_p U d/μ (particle density; docs/ibm-study.md,
// settling section, gives the evidence); tolerance from the study: D/h 8 gives 17.27 (+0.0 %),
// D/h 16 +0.8 %, D/h 32 +0.95 %, D/h 64 +0.98 % (scripts/study_ibm.py fall): 2 % holds at every resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "fsi/fluid/run.hpp"
#include "ibm/factory.hpp"

#include "common/scratch.hpp"

namespace fs = std::filesystem;
using namespace fsi::fluid;

namespace {
constexpr double d = 0.25, nu = 0.1, rho_r = 1.25, re_max_published = 17.27;

std::string scene_text(int d_over_h, double end_time) {
  return R"([fluid]
re = 10.0
[fluid.domain]
lx = 2.0
ly = 6.0
nx = )" + std::to_string(8 * d_over_h) + "\nny = " + std::to_string(24 * d_over_h) + R"(
[fluid.bc]
west = { kind = "wall" }
east = { kind = "wall" }
south = { kind = "wall" }
north = { kind = "wall" }
[fluid.time]
cfl = 0.8
end_time = )" + std::to_string(end_time) + R"(
[fluid.output]
vtk = false
monitor_every = 1000000
[[fluid.body]]
name = "disk"
shape = "circle"
diameter = 0.25
center = [1.0, 4.0]
motion = "free"
density_ratio = 1.25
gravity = [0.0, -980.0]
reference_length = 0.25
)";
}

// Columns of fluid_bodies.csv by name.
std::map<std::string, std::vector<double>> read_csv(const fs::path& path) {
  std::ifstream in(path);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream hs(line); std::getline(hs, cell, ',');) names.push_back(cell);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    for (std::size_t k = 0; k < names.size() && std::getline(ls, cell, ','); ++k) cols[names[k]].push_back(std::stod(cell));
  }
  return cols;
}
}  // namespace

// A consistency check, not a validation: the value 17.27 is Glowinski et al.'s as quoted, and
// no page, table or figure of theirs could be read to confirm it (docs/ibm-study.md; issue 18's
// searches of Glowinski et al. 2001, Wan & Turek, Tofighi et al. 2015 found only openings).
TEST(SettlingDisk, ConsistencyCheckReMaxAgainstTheQuoted17_27AtDOverH8) {
  const auto scene = fsi::scene::Scene::parse(scene_text(8, 0.65), "settling_dh8.toml");
  const auto fluid = scene.root().sub("fluid");
  FluidRun run(read_fluid_scene(fluid), "fluid");
  run.set_forcing(ibm::make_from_scene(fluid, run.solver().grid()));
  const fs::path out = fsi::testing::scratch_dir("fsi_test_ibm_settling");
  ASSERT_EQ(run.run(out), 0);
  auto c = read_csv(out / "fluid_bodies.csv");
  // the scene has no [fluid.reference]: the CSV's SI columns hold its numbers as computed (L0 = 1 m, U0 = 1 m/s)
  const auto &t = c["t_s"], &v = c["disk_v_m_s"], &x = c["disk_x_m"], &y = c["disk_y_m"];
  ASSERT_GT(t.size(), 100u);
  std::size_t k = 0;
  for (std::size_t j = 0; j < v.size(); ++j)
    if (-v[j] > -v[k]) k = j;
  const double u_max = -v[k];
  const double re_particle = rho_r * u_max * d / nu, re_fluid = u_max * d / nu;
  std::printf("D/h = 8: u_max = %.4f cm/s at t = %.3f s (y = %.3f): Re = rho_p U d/mu = %.3f (%+.2f%% from %.2f), U d/nu = %.3f\n",
              u_max, t[k], y[k], re_particle, 100 * (re_particle / re_max_published - 1), re_max_published, re_fluid);
  EXPECT_NEAR(re_particle, re_max_published, 0.02 * re_max_published);
  // The maximum is the terminal plateau (well before the bottom wall), not a transient peak:
  // the speed rose by less than 0.5 % over the 0.05 s before it and the disk is > 3 d above the wall.
  std::size_t j = k;
  while (j > 0 && t[j] > t[k] - 0.05) --j;
  EXPECT_LT(u_max / -v[j] - 1, 0.005);
  EXPECT_GT(y[k] - 0.5 * d, 3 * d);
  // The fall is symmetric about the channel axis: no lateral drift, no rotation.
  for (double xi : x) EXPECT_NEAR(xi, 1.0, 0.01 * d);
  fs::remove_all(out);
}
