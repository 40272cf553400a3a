// fsi-structure: the peridynamics participant. Standalone (no [coupling]) it runs the scene's
// [structure] table through StructureRun. Exit codes per docs/conventions.md.
#include <io/process_args.hpp>
#include <fsi/fracture/fracture_run.hpp>

#include <unistd.h>

#include <chrono>
#include <iostream>

#include "fsi/structure/coupled.hpp"
#include "fsi/structure/structure_run.hpp"

namespace {
// The standalone run built (a --check builds it too, into `run_dir`, a scratch folder it removes on
// a refusal); a refused time step or a bad load/boundary region names its table's line.
std::unique_ptr<fsi::structure::StructureRun> make_standalone_run(const fsi::scene::Table& root, fsi::structure::RunConfig cfg,
                                                                  const std::string& run_dir, const std::string& name,
                                                                  bool check) {
  try {
    return std::make_unique<fsi::structure::StructureRun>(std::move(cfg), run_dir, name);
  } catch (const fsi::structure::TimeStepRefused& e) {
    if (check) std::filesystem::remove_all(run_dir);
    const auto s = root.sub("structure");
    const auto time = s.sub_opt("time");
    if (time && time->has("dt_s")) time->fail("dt_s", e.what());
    throw;
  } catch (const std::invalid_argument& e) {
    if (check) std::filesystem::remove_all(run_dir);
    // "structure.load[i]: ..." / "structure.boundary[i]: ...": name that table's line
    const std::string msg = e.what();
    for (const char* kind : {"load", "boundary"}) {
      const std::string prefix = std::string("structure.") + kind + "[";
      if (msg.rfind(prefix, 0) != 0) continue;
      const auto tables = root.sub("structure").tables(kind);
      const std::size_t i = std::stoul(msg.substr(prefix.size()));
      if (i < tables.size()) tables[i].fail("min_m", msg.substr(msg.find(':') + 2));
    }
    throw;
  }
}
}  // namespace

int main(int argc, char** argv) {
  const auto args = fsi::io::parse_process_args(argc, argv, "fsi-structure: bond-based peridynamics participant",
                                                {.out_dir = "out", .name = "structure"},
                                                {.check = "validate the [structure] table and exit"});
  const auto& [scene_path, out_dir, endpoint, name, check, restart] = args;

  const auto start = std::chrono::steady_clock::now();
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  fsi::io::PartSummary failed;
  auto fail = [&](int code, const std::string& msg) {
    std::cerr << "fsi-structure: " << msg << "\n";
    if (!check) {
      try { std::filesystem::create_directories(out_dir); failed.write(out_dir, name, "failed", msg, wall()); } catch (...) {}
    }
    return code;
  };

  std::unique_ptr<fsi::structure::StructureRun> run;
  try {
    auto scene = fsi::scene::Scene::load(scene_path);
    auto root = scene.root();
    // Coupled runs (and their --check) are served by the FSI adapter (structure_solver/adapter/).
    if (!endpoint.empty() || (check && root.has("coupling")))
      return fsi::structure::adapter::main_coupled(scene_path, out_dir, endpoint, name, check, restart);
    if (root.has("coupling"))
      return fail(2, scene_path + ": the scene has [coupling]; run it with ./fsi run (fsi-structure needs --endpoint)");
    // Pre-cracks, contact and fragment tracking (structure_solver/fracture/) run their own loop.
    if (fsi::fracture::is_fracture_scene(scene_path)) {
      fsi::io::PartSummary summary;
      fsi::fracture::run_fracture_scene(scene_path, out_dir, name, summary, check);
      if (!check) summary.write(out_dir, name, "ok", "", wall());
      return 0;
    }
    auto cfg = fsi::structure::read_run_config(root.sub("structure"),
                                               std::filesystem::path(scene_path).parent_path());
    // --check builds the model too (into a scratch directory), so that a time step beyond the
    // stability bound is refused before anything runs; its scene line is named
    const std::string run_dir = check ? (std::filesystem::temp_directory_path() / ("fsi-structure-check-" + std::to_string(::getpid()))).string() : out_dir;
    run = make_standalone_run(root, std::move(cfg), run_dir, name, check);
    if (check) {
      run.reset();
      std::filesystem::remove_all(run_dir);
      return 0;
    }
  } catch (const fsi::scene::SceneError& e) {
    return fail(2, e.what());
  } catch (const fsi::structure::TimeStepRefused& e) {
    return fail(2, e.what());
  } catch (const std::invalid_argument& e) {
    return fail(2, std::string(e.what()) + " (" + scene_path + ")");
  } catch (const fsi::structure::NumericalFailure& e) {  // from a fracture run
    return fail(3, e.what());
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
  try {
    run->run();
  } catch (const fsi::structure::NumericalFailure& e) {
    failed = run->part_summary();
    return fail(3, e.what());
  } catch (const std::exception& e) {
    failed = run->part_summary();
    return fail(1, e.what());
  }
  run->part_summary().write(out_dir, name, "ok", "", wall());
  return 0;
}
