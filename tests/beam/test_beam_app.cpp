// fsi-beam as a program: scene validation (typos refused with file:line:key) and standalone runs
// that write the part summary the launcher lifts (docs/conventions.md).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "beam_app.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kBase = R"(
[structure]
solver = "beam"
analysis = "static"
elements = 10
[structure.geometry]
direction = [1.0, 0.0]
length_m = 1.0
thickness_m = 0.01
depth_m = 0.02
[structure.material]
youngs_modulus_Pa = 2.0e11
density_kg_m3 = 7800.0
plane_strain = false
[structure.loads]
tip_force_N = [0.0, -0.1]
)";

std::string scene_error(const std::string& text) {
  try {
    const auto s = fsi::scene::Scene::parse(text, "t.toml");
    fsi::beam_app::read_beam_scene(s.root().sub("structure"), false);
  } catch (const fsi::scene::SceneError& e) {
    return e.what();
  }
  return "";
}

int run(const std::string& args) { return WEXITSTATUS(std::system((std::string(FSI_BEAM_EXE) + " " + args).c_str())); }

fs::path write_scene(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("fsi_beam_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / name) << text;
  return dir / name;
}
}  // namespace

TEST(BeamScene, ReadsTheSectionAndRefusesTypos) {
  EXPECT_EQ(scene_error(kBase), "");
  const std::string typo = scene_error(kBase + "[structure.damping]\nc_d = 1.0\n");
  EXPECT_NE(typo.find("structure.damping.c_d"), std::string::npos) << typo;
  const std::string other = scene_error("[structure]\nsolver = \"peridynamics\"\n");
  EXPECT_NE(other.find("structure.solver"), std::string::npos) << other;
  const std::string neg = scene_error(kBase + "[structure.static]\nload_steps = 0\n");
  EXPECT_NE(neg.find("t.toml:"), std::string::npos) << neg;
}

TEST(BeamApp, CheckAcceptsGoodScenesAndRefusesBadOnesWithExitCode2) {
  EXPECT_EQ(run("--check --scene " + write_scene("good.toml", kBase).string()), 0);
  EXPECT_EQ(run("--check --scene " + write_scene("bad.toml", kBase + "[structure.output]\nevery = 3\n").string() +
                " 2>/dev/null"),
            2);
}

TEST(BeamApp, StandaloneStaticRunWritesSummaryMatchingLinearTheory) {
  const fs::path scene = write_scene("static.toml", kBase);
  const fs::path out = scene.parent_path() / "out_static";
  ASSERT_EQ(run("--scene " + scene.string() + " --out " + out.string() + " --name beam"), 0);
  nlohmann::json j;
  std::ifstream(out / "beam.summary.json") >> j;
  EXPECT_EQ(j["status"], "ok");
  const double tip = j["headline"]["tip_deflection_m"], lin = j["headline"]["tip_deflection_linear_m"];
  EXPECT_LT(std::abs(tip - lin), 5e-3 * std::abs(lin));
  EXPECT_TRUE(fs::exists(out / "beam.pvd"));
  EXPECT_TRUE(fs::exists(out / "beam_tip.csv"));
}

TEST(BeamApp, StandaloneDynamicRunReportsTheFirstFrequency) {
  const std::string dyn = R"(
[structure]
solver = "beam"
elements = 10
[structure.geometry]
direction = [1.0, 0.0]
length_m = 1.0
thickness_m = 0.01
depth_m = 0.02
[structure.material]
youngs_modulus_Pa = 2.0e11
density_kg_m3 = 7800.0
plane_strain = false
[structure.time]
dt_s = 1.0e-3
end_time_s = 0.5
[structure.loads]
tip_force_N = [0.0, -1.0]
initial_static = true
release_time_s = 0.0
[structure.output]
vtp = false
)";
  const fs::path scene = write_scene("dyn.toml", dyn);
  const fs::path out = scene.parent_path() / "out_dyn";
  ASSERT_EQ(run("--scene " + scene.string() + " --out " + out.string() + " 2>/dev/null"), 0);
  nlohmann::json j;
  std::ifstream(out / "structure.summary.json") >> j;
  const double f_measured = j["headline"]["tip_frequency_hz"], f_modal = j["headline"]["first_frequency_hz"];
  EXPECT_LT(std::abs(f_measured - f_modal), 1e-2 * f_modal);
}

TEST(BeamApp, CoupledSceneWithoutEndpointIsRefused) {
  const fs::path scene = write_scene("coupled.toml", kBase + "[coupling]\nscheme = \"explicit-serial\"\n");
  EXPECT_EQ(run("--scene " + scene.string() + " --out /tmp/x 2>/dev/null"), 2);
}
