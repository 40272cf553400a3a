// fsi-structure: the peridynamics participant. Standalone (no [coupling]) it runs the scene's
// [structure] table through StructureRun. Exit codes per docs/conventions.md.
#include <CLI/CLI.hpp>

#include <chrono>
#include <iostream>

#include "fsi/structure/coupled.hpp"
#include "fsi/structure/structure_run.hpp"

int main(int argc, char** argv) {
  CLI::App app{"fsi-structure: bond-based peridynamics participant"};
  std::string scene_path, out_dir = "out", endpoint, name = "structure";
  bool check = false;
  app.add_option("--scene", scene_path, "scene file (TOML)")->required();
  app.add_option("--out", out_dir, "output directory");
  app.add_option("--endpoint", endpoint, "coupler endpoint (coupled runs)");
  app.add_option("--name", name, "participant name");
  app.add_flag("--check", check, "validate the [structure] table and exit");
  CLI11_PARSE(app, argc, argv);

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
      return fsi::structure::adapter::main_coupled(scene_path, out_dir, endpoint, name, check);
    if (root.has("coupling"))
      return fail(2, scene_path + ": the scene has [coupling]; run it with ./fsi run (fsi-structure needs --endpoint)");
    auto cfg = fsi::structure::read_run_config(root.sub("structure"),
                                               std::filesystem::path(scene_path).parent_path());
    if (check) return 0;
    run = std::make_unique<fsi::structure::StructureRun>(std::move(cfg), out_dir, name);
  } catch (const fsi::scene::SceneError& e) {
    return fail(2, e.what());
  } catch (const fsi::structure::TimeStepRefused& e) {
    return fail(2, e.what());
  } catch (const std::invalid_argument& e) {
    return fail(2, std::string(e.what()) + " (" + scene_path + ")");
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
