#pragma once
// The programs' command lines: named options, positionals and flags, parsed by CLI11 behind this
// small interface. CLI11 (Debian's 2.1) is header-only and costs several CPU-seconds per unit that
// includes it; compiled here once instead of in every main() (docs/flap-study.md, "First run").
#include <memory>
#include <string>

namespace CLI {
class App;
}

namespace fsi::cli {

class CommandLine {
 public:
  explicit CommandLine(const std::string& description);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  // `name` as CLI11 takes it: "--out" (named) or "scene" (positional).
  void option(const std::string& name, std::string& value, const std::string& help, bool required = false);
  void option(const std::string& name, long& value, const std::string& help);
  void option(const std::string& name, double& value, const std::string& help);
  void flag(const std::string& name, bool& value, const std::string& help);

  // Parses the command line. Returns −1 when the program goes on; otherwise the code main()
  // returns: 0 after --help (printed), CLI11's exit code after a usage error (printed to stderr).
  int parse(int argc, char** argv);

 private:
  std::unique_ptr<CLI::App> app_;
};

}  // namespace fsi::cli
