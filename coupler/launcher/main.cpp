// fsi-launch SCENE [--out DIR] [--bin-dir B] [--root R] [--timeout S]

#include <filesystem>
#include <iostream>

#include "cli/cli.hpp"
#include "launcher.hpp"
#include "scene/scene.hpp"

int main(int argc, char** argv) {
  fsi::cli::CommandLine app{"fsi-launch: run a scene (coupler and participants), write DIR/summary.json"};
  fsi::launch::Options o;
  app.option("scene", o.scene, "scene file (TOML)", true);
  app.option("--out", o.out, "output directory (default runs/<scene name> under --root)");
  app.option("--bin-dir", o.bin_dir, "where the executables are (default: next to fsi-launch)");
  app.option("--root", o.root, "repository root (default: the current directory)");
  app.option("--timeout", o.timeout_s, "stop everything after this many seconds (0: no limit)");
  app.option("--grace", o.grace_s, "after a failure, seconds the others get to stop on their own before TERM");
  app.flag("--restart", o.restart, "resume the run in --out from its newest complete checkpoint set (docs/reliability.md)");
  if (const int rc = app.parse(argc, argv); rc >= 0) return rc;
  if (o.bin_dir.empty()) o.bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();
  if (o.root.empty()) o.root = std::filesystem::current_path().string();
  fsi::launch::Plan p;
  try {
    p = fsi::launch::plan(o);
  } catch (const fsi::scene::SceneError& e) {
    std::cerr << "fsi-launch: " << e.what() << "\n";
    return fsi::scene::exit_code_bad_scene;
  } catch (const std::exception& e) {
    std::cerr << "fsi-launch: " << e.what() << "\n";
    return fsi::scene::exit_code_bad_scene;
  }
  return fsi::launch::run(p, o);
}
