// fsi-beam as a program: scene validation (typos refused with file:line:key) and standalone runs
// that write the part summary the launcher lifts (docs/conventions.md).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "fsi/beam/beam_app.hpp"

#include "common/scratch.hpp"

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

std::string scene_error(const std::string& text, bool coupled = false) {
  try {
    const auto s = fsi::scene::Scene::parse(text, "t.toml");
    fsi::beam_app::read_beam_scene(s.root().sub("structure"), coupled);
  } catch (const fsi::scene::SceneError& e) {
    return e.what();
  }
  return "";
}

int run(const std::string& args) { return WEXITSTATUS(std::system((std::string(FSI_BEAM_EXE) + " " + args).c_str())); }

fs::path write_scene(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("fsi_beam_test_" + std::to_string(::getpid()));
  if (!fs::exists(dir)) fsi::testing::remove_at_exit(dir);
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

// A coupled run takes its end from the coupler: the native [structure.time] may still name
// end_time_s (a scene shared with standalone runs), but a typo beside it is refused.
TEST(BeamScene, CoupledDynamicSceneAcceptsEndTimeAndRefusesTyposInTime) {
  std::string dynamic = kBase;
  dynamic.replace(dynamic.find("analysis = \"static\""), 19, "analysis = \"dynamic\"");
  auto read = [](const std::string& text) { return scene_error(text, true); };
  EXPECT_EQ(read(dynamic + "[structure.time]\ndt_s = 1.0e-4\nend_time_s = 1.0\n"), "");
  EXPECT_EQ(read(dynamic + "[structure.time]\ndt_s = 1.0e-4\n"), "");
  const std::string typo = read(dynamic + "[structure.time]\ndt_s = 1.0e-4\nend_tme_s = 1.0\n");
  EXPECT_NE(typo.find("structure.time.end_tme_s"), std::string::npos) << typo;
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

// ---- a peridynamics [structure] read as a beam (the solver swap by one key) ----------------------
namespace {
// The document's flap as the PD participant's scene (configs/flap_coarse_test.toml), solver swapped.
std::string pd_flap(const std::string& clamp_min, const std::string& clamp_max, const std::string& extra = "") {
  return R"(
[structure]
solver = "beam"
dimension = "plane_strain"
thickness_m = 1.0
spacing_m = 1.0e-4
horizon_factor = 3
youngs_modulus_Pa = 7340.0
density_kg_m3 = 2440.0
damping_kg_m3_s = 1.0e5
integrator = "verlet"
[structure.geometry]
shapes = [ { kind = "rectangle", min_m = [0.015, -3.0e-4], max_m = [0.016, 0.01] } ]
[structure.time]
dt_s = 3.0e-5
end_time_s = 0.3
[[structure.boundary]]
type = "clamp"
min_m = )" + clamp_min + "\nmax_m = " + clamp_max + R"(
[[structure.watch]]
name = "A"
point_m = [0.0155, 0.01]
[structure.coupling]
load_hold = "constant"
velocity = "window_mean"
frame_interval_s = 0.3
tip_watch = "A"
)" + extra;
}
fsi::beam_app::BeamScene read_coupled(const std::string& text) {
  const auto s = fsi::scene::Scene::parse(text, "pd.toml");
  return fsi::beam_app::read_beam_scene(s.root().sub("structure"), true);
}
std::string coupled_error(const std::string& text) {
  try {
    read_coupled(text);
  } catch (const fsi::scene::SceneError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(PeridynamicsVocabulary, TheClampedRectangleBecomesTheCentreline) {
  const auto sc = read_coupled(pd_flap("[-1.0, -1.0]", "[1.0, 0.0]"));
  EXPECT_EQ(sc.vocabulary, "peridynamics");
  EXPECT_NEAR(sc.geometry.root_m.x(), 0.0155, 1e-15);
  EXPECT_NEAR(sc.geometry.root_m.y(), 0.0, 1e-15);  // the clamp's inner edge, the wall
  EXPECT_EQ(sc.geometry.direction, fsi::beam::Vec2(0.0, 1.0));
  EXPECT_NEAR(sc.geometry.length_m, 0.01, 1e-15);
  EXPECT_NEAR(sc.geometry.thickness_m, 1e-3, 1e-15);
  EXPECT_EQ(sc.geometry.depth_m, 1.0);             // the PD's out-of-plane thickness_m
  EXPECT_TRUE(sc.material.plane_strain);           // E' = E/(1 - nu^2), nu = 1/4 (bond-based PD)
  EXPECT_EQ(sc.material.poisson_ratio, 0.25);
  EXPECT_EQ(sc.damping.c_d_N_s_m4, 1.0e5);
  EXPECT_EQ(sc.dt_s, 3.0e-5);
  EXPECT_EQ(sc.elements, 40);                      // element length t/4
  ASSERT_EQ(sc.watches.size(), 1u);
  EXPECT_EQ(sc.coupling.tip_watch, "A");
  EXPECT_TRUE(sc.coupling.window_mean_velocity);
  EXPECT_EQ(sc.frame_interval_s, 0.3);
  // clamped at the top instead: the beam points down from the clamp's lower edge
  const auto top = read_coupled(pd_flap("[-1.0, 0.009]", "[1.0, 1.0]"));
  EXPECT_EQ(top.geometry.direction, fsi::beam::Vec2(0.0, -1.0));
  EXPECT_NEAR(top.geometry.root_m.y(), 0.009, 1e-15);
  EXPECT_NEAR(top.geometry.length_m, 0.0093, 1e-15);
}

TEST(PeridynamicsVocabulary, WhatABeamCannotModelIsRefusedByKey) {
  // a clamp that does not span the width, fracture, a stabilisation the beam lacks, a typo
  const std::string narrow = coupled_error(pd_flap("[0.0152, -1.0]", "[1.0, 0.0]"));
  EXPECT_NE(narrow.find("structure.boundary[0].min_m"), std::string::npos) << narrow;
  const std::string frac = coupled_error(pd_flap("[-1.0, -1.0]", "[1.0, 0.0]", "[structure.fracture]\ncritical_stretch = 0.01\n"));
  EXPECT_NE(frac.find("structure.fracture.enabled"), std::string::npos) << frac;
  std::string text = pd_flap("[-1.0, -1.0]", "[1.0, 0.0]");
  text.replace(text.find("tip_watch"), 0, "fictitious_mass_kg_m3 = 4000.0\n");
  const std::string fict = coupled_error(text);
  EXPECT_NE(fict.find("structure.coupling.fictitious_mass_kg_m3"), std::string::npos) << fict;
  std::string typo = pd_flap("[-1.0, -1.0]", "[1.0, 0.0]");
  typo.replace(typo.find("horizon_factor"), 14, "horizon_factr");
  const std::string t = coupled_error(typo);
  EXPECT_NE(t.find("structure.horizon_factr"), std::string::npos) << t;
  // and a standalone run in this vocabulary is refused (it is a coupled-scene reader)
  try {
    const auto s = fsi::scene::Scene::parse(pd_flap("[-1.0, -1.0]", "[1.0, 0.0]"), "pd.toml");
    fsi::beam_app::read_beam_scene(s.root().sub("structure"), false);
    ADD_FAILURE() << "a standalone PD-vocabulary scene was accepted";
  } catch (const fsi::scene::SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("structure.spacing_m"), std::string::npos) << e.what();
  }
}

TEST(PeridynamicsVocabulary, WatchPointsRideOnTheirSection) {
  const auto sc = read_coupled(pd_flap("[-1.0, -1.0]", "[1.0, 0.0]"));
  auto run = fsi::beam_app::make_run(sc);
  auto& m = *run.model;
  fsi::beam::Vec d = fsi::beam::Vec::Zero(m.dofs());
  // rotate the tip section by θ about its node and move it by (a, b): a point off the centreline at
  // r0 moves by (a, b) + (R(θ) − I) r0
  const int tip = m.nodes() - 1;
  const double th = 0.3, a = 1e-3, b = -2e-4;
  d[3 * tip] = a, d[3 * tip + 1] = b, d[3 * tip + 2] = th;
  const fsi::beam::Vec2 X(0.0160, 0.01), r0 = X - m.reference_node(tip);
  const auto u = fsi::beam_app::watch_displacement(m, d, X);
  EXPECT_NEAR(u.x(), a + (std::cos(th) - 1) * r0.x() - std::sin(th) * r0.y(), 1e-15);
  EXPECT_NEAR(u.y(), b + std::sin(th) * r0.x() + (std::cos(th) - 1) * r0.y(), 1e-15);
}

TEST(PeridynamicsVocabulary, TheOutlineIsOneOpenChainAtTheElementSpacing) {
  // what the fluid's marker builder needs (fluid_solver/adapter/surface_markers.cpp): consecutive
  // points at most the element length apart around the faces and the tip, and the clamped root
  // edge (length t) longer than 2.5 × that spacing, so the wetted outline is one open chain.
  const auto sc = read_coupled(pd_flap("[-1.0, -1.0]", "[1.0, 0.0]"));
  auto run = fsi::beam_app::make_run(sc);
  const auto& m = *run.model;
  const int n = int(m.surface().size());
  const double h = sc.geometry.length_m / sc.elements;
  double volume = 0;
  for (int k = 0; k < n; ++k) volume += m.surface()[k].volume_m3;
  EXPECT_NEAR(volume, 1e-2 * 1e-3 * 1.0, 1e-17);
  for (int k = 0; k + 1 < n; ++k)
    EXPECT_LE((m.reference_surface_point(k + 1) - m.reference_surface_point(k)).norm(), h * (1 + 1e-12)) << k;
  EXPECT_GT((m.reference_surface_point(n - 1) - m.reference_surface_point(0)).norm(), 2.5 * h);
  EXPECT_EQ(n, 2 * 41 + 3);  // two faces of 41 nodes and 3 points across the tip face
}
