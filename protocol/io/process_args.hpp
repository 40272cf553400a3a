// The command line every fsi process takes (docs/conventions.md):
//   --scene F.toml (required)  --out DIR  --endpoint E  --name NAME  --check  --restart WINDOW
// Compiled once in protocol/cli/cli.cpp (link fsi::cli): CLI11 is header-only and costs several
// CPU-seconds in every unit that includes it (docs/flap-study.md §6e).
#pragma once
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

// The process's command line parsed (`defaults`: its own --out and --name); --help, or an option
// CLI11 refuses, ends the process here as CLI11_PARSE would (exit 0, or CLI11's code).
ProcessArgs parse_process_args(int argc, char** argv, const std::string& description, ProcessArgs defaults,
                               const ProcessHelp& help = {});

}  // namespace fsi::io
