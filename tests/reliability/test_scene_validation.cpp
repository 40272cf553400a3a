// Scene validation against the real executables: each bad scene must be refused by fsi-launch
// before any coupled or standalone process starts, with exit code 2 and a message naming the
// file, the line, the key and what is accepted (issue 8). The scenes are the shipped configs/
// with one deliberate mistake each.
#include <regex>

#include "util.hpp"

using namespace fsi::reliability;

namespace {

struct BadScene {
  const char* id;
  const char* config;   // configs/<config>.toml, or "" for the dummies scene
  const char* find;     // text replaced (must occur), "" to append
  const char* replace;  // replacement (or appended text)
  const char* key;      // the key the message must name
  bool needs_range;     // the message must say what is accepted
  const char* find2 = "";     // a second replacement in the same scene ("" : none)
  const char* replace2 = "";
};

std::ostream& operator<<(std::ostream& o, const BadScene& b) { return o << b.id; }

const BadScene cases[] = {
    // unknown keys (typos)
    {"fluid_unknown_key", "cylinder_re40", "re = 160.0", "re = 160.0\nrey = 3", "fluid.rey", false},
    {"structure_unknown_key", "pd_cantilever", "youngs_modulus_Pa = 1e9", "youngs_modulus_Pa = 1e9\nyoungs_modulus = 1e9",
     "structure.youngs_modulus", false},
    {"coupling_unknown_key", "", "windows = 10", "windows = 10\nwindow_timout_s = 3", "coupling.window_timout_s", false},
    // a misspelt required key: named as unknown, with the right name (not "missing")
    {"structure_misspelt_required_key", "pd_cantilever", "youngs_modulus_Pa = 1e9", "youngs_modulus_pa = 1e9",
     "did you mean 'youngs_modulus_Pa'", false},
    // wrong types
    {"fluid_re_string", "cylinder_re40", "re = 160.0", "re = \"high\"", "fluid.re", false},
    {"fluid_nx_float", "cylinder_re40", "nx = 240", "nx = 240.5", "fluid.domain.nx", false},
    {"structure_E_string", "pd_cantilever", "youngs_modulus_Pa = 1e9", "youngs_modulus_Pa = \"1 GPa\"", "structure.youngs_modulus_Pa",
     false},
    {"beam_elements_float", "beam_flap_bodyforce", "elements = 20", "elements = 2.5", "structure.elements", false},
    // missing required keys
    {"fluid_missing_re", "cylinder_re40", "re = 160.0", "", "fluid.re", false},
    {"structure_missing_E", "pd_cantilever", "youngs_modulus_Pa = 1e9", "", "structure.youngs_modulus_Pa", false},
    {"coupling_missing_windows", "", "windows = 10", "", "windows", false},
    // out of range
    {"fluid_re_negative", "cylinder_re40", "re = 160.0", "re = -5.0", "fluid.re", true},
    {"fluid_re_zero", "cylinder_re40", "re = 160.0", "re = 0.0", "fluid.re", true},
    {"structure_E_zero", "pd_cantilever", "youngs_modulus_Pa = 1e9", "youngs_modulus_Pa = 0.0", "structure.youngs_modulus_Pa", true},
    {"structure_E_negative", "pd_bar", "youngs_modulus_Pa = 200e9", "youngs_modulus_Pa = -200e9", "structure.youngs_modulus_Pa", true},
    {"structure_m_below_1", "pd_cantilever", "horizon_factor = 3", "horizon_factor = 0.5", "structure.horizon_factor", true},
    {"beam_E_zero", "beam_flap_bodyforce", "youngs_modulus_Pa = 7340.0", "youngs_modulus_Pa = 0.0",
     "structure.material.youngs_modulus_Pa", true},
    {"coupling_timeout_negative", "", "window_timeout_s = 5", "window_timeout_s = -1", "coupling.window_timeout_s", true},
    // security: a non-loopback endpoint needs [coupling.security] (CURVE keys; test_security.cpp)
    {"coupling_endpoint_any_interface", "", "windows = 10", "windows = 10\nendpoint = \"tcp://0.0.0.0:5555\"", "coupling.endpoint",
     true},
    {"coupling_endpoint_remote_host", "", "windows = 10", "windows = 10\nendpoint = \"tcp://10.1.2.3:*\"", "coupling.endpoint", true},
    // time step beyond stability
    {"structure_dt_unstable", "pd_bar", "dt_s = 1.94598e-7", "dt_s = 1.0e-5", "structure.time.dt_s", true},
    {"fluid_cfl_above_1", "cylinder_re40", "cfl = 0.8", "cfl = 1.5", "fluid.time.cfl", true},
    {"fluid_dt_unstable", "cylinder_re40", "cfl = 0.8", "dt = 0.5", "fluid.time.dt", true},
    // bodies outside the domain, grid too coarse for a body
    {"fluid_body_outside", "cylinder_re40", "center = [1.0, 0.5]", "center = [5.0, 0.5]", "center", true},
    {"fluid_body_partly_outside", "cylinder_re40", "center = [1.0, 0.5]", "center = [1.0, 0.95]", "center", true},
    {"fluid_grid_too_coarse", "cylinder_re40", "nx = 240\nny = 60", "nx = 16\nny = 4", "diameter", true},
    {"structure_load_outside", "pd_cantilever", "min_m = [0.0995, -1.0]       # the last column of nodes\nmax_m = [1.0, 1.0]",
     "min_m = [5.0, -1.0]\nmax_m = [6.0, 1.0]", "structure.load", false},
    // the implicit scheme's velocity bound and first-iterate extrapolation (docs/fsi.md 7.4)
    {"coupling_velocity_tolerance_negative", "flap_re125_c1e5", "velocity_tolerance_m_s = 1.0e-5", "velocity_tolerance_m_s = -1.0e-5",
     "coupling.velocity_tolerance_m_s", true},
    {"coupling_extrapolation_unknown", "flap_re125_c1e5", "extrapolation = \"linear\"", "extrapolation = \"quadratic\"",
     "coupling.extrapolation", true},
    // an inflow ramp (issue 15) with a negative or zero duration, or an unknown law
    {"fluid_ramp_negative_duration", "turek_hron/cfd1", "duration = 2.0", "duration = -2.0", "fluid.bc.west.ramp.duration", true},
    {"fluid_ramp_zero_duration", "turek_hron/fsi3", "duration = 2.0", "duration = 0.0", "fluid.bc.west.ramp.duration", true},
    {"fluid_ramp_unknown_law", "turek_hron/cfd3", "law = \"cosine\"", "law = \"cos\"", "fluid.bc.west.ramp.law", true},
    // a stretched grid (issue 16 item 3) that is not monotone, or has a ratio below 1
    {"fluid_stretch_not_monotone", "cylinder_re40", "nx = 240\nny = 60",
     "nx = 240\nny = 4\nstretch_y = { law = \"list\", faces = [0.0, 0.3, 0.2, 0.6, 1.0] }", "fluid.domain.stretch_y.faces", true},
    {"fluid_stretch_ratio_below_1", "cylinder_re40", "nx = 240\nny = 60",
     "nx = 240\nny = 60\nstretch_y = { law = \"tanh_band\", center = 0.5, width = 0.2, ratio = 0.5 }", "fluid.domain.stretch_y.ratio",
     true},
    // missing files
    {"fluid_missing_inflow_table", "cylinder_re40", "profile = \"parabolic\", u_max = 1.5", "profile = \"table\", file = \"no-such-profile.csv\"",
     "file", false},
    {"structure_missing_point_file", "pd_cantilever", "shapes = [ { kind = \"rectangle\", min_m = [-1.5e-3, 0.0], max_m = [0.1, 0.01] } ]",
     "points_file = \"no-such-points.csv\"", "no-such-points.csv", false},
    // [launch] placement: a CPU the machine does not have
    {"launch_cpu_missing", "", "", "\n[launch]\ncpus = [0, 4096]\n", "launch.cpus", true},
    // [launch] scheduling: only "normal" and "batch"
    {"launch_scheduling_unknown", "", "", "\n[launch]\nscheduling = \"realtime\"\n", "launch.scheduling", true},
    // a key that has no effect in a coupled run
    {"coupled_fluid_exact_end", "flap_coarse_test", "end_time = 20.0 ", "exact_end = false\nend_time = 20.0 ", "fluid.time.exact_end",
     false},
    // the structure's material model (issue 15): PMB cannot take a Poisson ratio other than the lattice's,
    // the LPS takes -1 < nu < 0.5, gravity is two numbers
    {"structure_pmb_poisson_ratio", "pd_cantilever", "density_kg_m3 = 1000", "density_kg_m3 = 1000\npoisson_ratio = 0.4",
     "structure.poisson_ratio", true},
    {"structure_lps_poisson_ratio_range", "turek_hron/csm1", "poisson_ratio = 0.4", "poisson_ratio = 0.5", "structure.poisson_ratio", true},
    {"structure_lps_1d", "pd_bar", "dimension = \"1d\"", "dimension = \"1d\"\nmodel = \"lps\"", "structure.model", false},
    {"structure_unknown_model", "turek_hron/csm1", "\nmodel = \"lps\"", "\nmodel = \"correspondence\"", "structure.model", true},
    {"structure_gravity_scalar", "turek_hron/csm1", "gravity_m_s2 = [0.0, -2.0]", "gravity_m_s2 = -2.0", "structure.gravity_m_s2", true},
    {"structure_gravity_three", "turek_hron/csm3", "gravity_m_s2 = [0.0, -2.0]", "gravity_m_s2 = [0.0, -2.0, 0.0]", "structure.gravity_m_s2",
     true},
    // the PD step derived from [coupling] substeps when [structure.time] dt_s is omitted (issue 20 item 6)
    {"coupling_substeps_unstable", "flap_re125_c1e5", "dt_s = 4.411764705882353e-05", "dt_safety = 0.9", "coupling.substeps", true,
     "substeps = 34 ", "substeps = 10 "},
    {"structure_interface_unknown", "flap_re125_c1e5", "interface = \"body_surface\"", "interface = \"outline\"",
     "structure.coupling.interface", true},
    // the coupled fluid's enclosed fluid and marker position: a choice from a list
    {"fluid_enclosed_fluid_unknown", "turek_hron/fsi3", "enclosed_fluid = \"measured\"", "enclosed_fluid = \"yes\"",
     "fluid.coupling.enclosed_fluid", true},
    {"fluid_marker_position_unknown", "turek_hron/fsi3", "marker_position = \"midpoint\"", "marker_position = \"middle\"",
     "fluid.coupling.marker_position", true},
    // [coupling.acceleration] has one reader (fsi::acceleration::read_scene): its limits, at --check
    {"coupling_acceleration_relaxation_above_1", "flap_re125_c1e5", "relaxation = 0.1 ", "relaxation = 1.5 ",
     "coupling.acceleration.relaxation", true},
    {"coupling_acceleration_filter_limit_1", "flap_re125_c1e5", "filter_limit = 1.0e-2", "filter_limit = 1.0",
     "coupling.acceleration.filter_limit", true},
    {"beam_gravity_string", "turek_hron/csm1_beam", "gravity_m_s2 = [0.0, -2.0]", "gravity_m_s2 = \"down\"", "structure.gravity_m_s2", true},
    // syntax
    {"toml_syntax_error", "cylinder_re40", "re = 160.0", "re = = 160.0", "", false},
};

std::string dummies_base() { return dummies_scene(10); }

class SceneValidation : public ::testing::TestWithParam<BadScene> {};

}  // namespace

TEST_P(SceneValidation, RefusedBeforeAnyProcessStartsWithFileLineKeyAndRange) {
  const BadScene& b = GetParam();
  TempDir d;
  std::string text = *b.config ? slurp(fs::path(source) / "configs" / (std::string(b.config) + ".toml")) : dummies_base();
  ASSERT_FALSE(text.empty()) << b.config;
  if (*b.find) {
    const auto pos = text.find(b.find);
    ASSERT_NE(pos, std::string::npos) << "the base scene changed: '" << b.find << "' not in " << b.config;
    text.replace(pos, std::strlen(b.find), b.replace);
    if (*b.find2) {
      const auto pos2 = text.find(b.find2);
      ASSERT_NE(pos2, std::string::npos) << "the base scene changed: '" << b.find2 << "' not in " << b.config;
      text.replace(pos2, std::strlen(b.find2), b.replace2);
    }
  } else {
    text += b.replace;
  }
  Launch l(d, text);
  auto r = l.finish(60);
  const std::string file = (d.path / "scene.toml").string();
  EXPECT_EQ(r.code, 2) << r.output;
  // a scene the launcher itself cannot read is refused before the output directory exists
  if (r.summary.is_object()) {
    EXPECT_EQ(r.summary.value("status", ""), "invalid") << r.summary.dump(1) << "\n" << r.output;
  }
  // nothing ran: no endpoint published, no part summary, no progress line, no output frames
  EXPECT_FALSE(fs::exists(l.out / "coupler.endpoint"));
  if (fs::exists(l.out)) {
    for (auto& e : fs::directory_iterator(l.out)) EXPECT_EQ(e.path().filename(), "summary.json") << "written: " << e.path();
  }
  EXPECT_EQ(r.output.find("steps/s"), std::string::npos) << r.output;
  // the message: file:line[:col], the key, and the accepted range where a range applies
  EXPECT_TRUE(std::regex_search(r.output, std::regex(std::regex_replace(file, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                                                     ":[0-9]+")))
      << "no " << file << ":LINE in\n" << r.output;
  if (*b.key) {
    EXPECT_NE(r.output.find(b.key), std::string::npos) << "key '" << b.key << "' not named in\n" << r.output;
  }
  if (b.needs_range) {
    const bool range = std::regex_search(r.output, std::regex(R"(accepted|must be|exceeds the stab|\(0, |\[0, |between|at least|at most)"));
    EXPECT_TRUE(range) << "no accepted range in\n" << r.output;
  }
}

INSTANTIATE_TEST_SUITE_P(Bad, SceneValidation, ::testing::ValuesIn(cases),
                         [](const ::testing::TestParamInfo<BadScene>& i) { return std::string(i.param.id); });

TEST(SceneValidationFiles, MissingSceneFileIsRefusedWithExit2) {
  TempDir d;
  Launch l(d, d.path / "no-such-scene.toml", {});
  auto r = l.finish(30);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no-such-scene.toml"), std::string::npos) << r.output;
}

TEST(SceneValidationFiles, EveryShippedSceneIsAccepted) {
  // the cases above are only meaningful if the unmodified scenes pass the same checks
  for (auto& e : fs::directory_iterator(fs::path(source) / "configs")) {
    if (e.path().extension() != ".toml") continue;
    TempDir d;
    // each owner's --check on the unmodified scene (nothing runs)
    const std::string s = slurp(e.path());
    for (auto [table, exe] : {std::pair{"[fluid]", "fsi-fluid"}, {"[coupling]", "fsi-coupler"}, {"[dummies]", "fsi-dummy"},
                              {"[structure]", "fsi-structure"}}) {
      if (s.find(table) == std::string::npos) continue;
      if (std::string(exe) == "fsi-fluid" && s.find("[dummies]") != std::string::npos) continue;
      // fsi-structure serves the standalone peridynamics scenes (the beam and the Python plate have their own)
      if (std::string(exe) == "fsi-structure" && (s.find("[coupling]") != std::string::npos || s.find("solver = \"beam\"") != std::string::npos ||
                                                  s.find("solver = \"python-plate\"") != std::string::npos))
        continue;
      const std::string cmd = bin + "/" + exe + " --check --scene " + e.path().string() + " --name fluid > /dev/null 2>&1";
      EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    }
  }
}
