// A structure-only fracture run from a scene file: the [structure] table as StructureRun reads it
// (read_run_config, apply_setup) plus the fracture keys of scene_setup.hpp (pre-cracks, contact,
// fragments), then an explicit time loop with the contact force applied every step, fragment
// tracking, .vtp frames (displacement, velocity, damage, fragment id), `DIR/<name>_fragments.csv`
// and the part summary (headline: fragments = detached pieces, bonds_broken, max_damage).
//
// Until StructureRun passes scene_keys() to its finish(), the fracture keys are removed from a
// copy of the table before read_run_config sees it (so its typo check still covers the rest).
#pragma once
#include <filesystem>
#include <string>

#include <io/io.hpp>

namespace fsi::fracture {

struct FractureRunSummary {
  long steps = 0;
  double dt_s = 0, end_time_s = 0;
  int fragments_detached = 0;
  long long bonds_broken = 0;
  double max_damage = 0;
};

// Runs the scene; writes everything under `out`; returns the headline numbers. Throws
// scene::SceneError (bad scene), structure::NumericalFailure (diverged) or std::exception.
FractureRunSummary run_fracture_scene(const std::string& scene_path, const std::filesystem::path& out,
                                      const std::string& name, io::PartSummary& summary, bool check_only = false);

// True when the scene's [structure] table uses any fracture key (fsi-structure then runs it here).
bool is_fracture_scene(const std::string& scene_path);

}  // namespace fsi::fracture
