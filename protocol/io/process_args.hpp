// The command line every fsi process takes (docs/conventions.md):
//   --scene F.toml (required)  --out DIR  --endpoint E  --name NAME  --check  --restart WINDOW
// Header-only: the executables link CLI11 themselves.
#pragma once
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <string>

namespace fsi::io {

struct ProcessArgs {
  std::string scene_path{}, out_dir{}, endpoint{}, name{};
  bool check = false;
  long restart = -1;  // the window to resume at from DIR/checkpoints; -1: a fresh run
};

// What a process says of its own options in --help.
struct ProcessHelp {
  std::string endpoint = "coupler endpoint (coupled runs)";
  std::string name = "participant name (file prefix of the outputs)";
  std::string check = "validate the scene and exit";
};

inline void add_process_options(CLI::App& app, ProcessArgs& a, const ProcessHelp& help = {}) {
  app.add_option("--scene", a.scene_path, "scene file (TOML)")->required();
  app.add_option("--out", a.out_dir, "output directory");
  app.add_option("--endpoint", a.endpoint, help.endpoint);
  app.add_option("--name", a.name, help.name);
  app.add_flag("--check", a.check, help.check);
  app.add_option("--restart", a.restart, "resume at this window from DIR/checkpoints (fsi-launch --restart picks it)");
}

// The process's command line parsed (`defaults`: its own --out and --name); --help, or an option
// CLI11 refuses, ends the process here as CLI11_PARSE would (exit 0, or CLI11's code).
inline ProcessArgs parse_process_args(int argc, char** argv, const std::string& description, ProcessArgs defaults,
                                      const ProcessHelp& help = {}) {
  CLI::App app{description};
  add_process_options(app, defaults, help);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::exit(app.exit(e));
  }
  return defaults;
}

}  // namespace fsi::io
