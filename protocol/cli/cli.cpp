#include "cli/cli.hpp"

#include <CLI/CLI.hpp>

#include <cstdlib>

#include "io/process_args.hpp"

namespace fsi::cli {

CommandLine::CommandLine(const std::string& description) : app_(std::make_unique<CLI::App>(description)) {}
CommandLine::~CommandLine() = default;

void CommandLine::option(const std::string& name, std::string& value, const std::string& help, bool required) {
  auto* o = app_->add_option(name, value, help);
  if (required) o->required();
}
void CommandLine::option(const std::string& name, long& value, const std::string& help) { app_->add_option(name, value, help); }
void CommandLine::option(const std::string& name, double& value, const std::string& help) { app_->add_option(name, value, help); }
void CommandLine::flag(const std::string& name, bool& value, const std::string& help) { app_->add_flag(name, value, help); }

int CommandLine::parse(int argc, char** argv) {
  try {
    app_->parse(argc, argv);  // what CLI11_PARSE does
  } catch (const CLI::ParseError& e) {
    return app_->exit(e);
  }
  return -1;
}

}  // namespace fsi::cli

namespace fsi::io {

ProcessArgs parse_process_args(int argc, char** argv, const std::string& description, ProcessArgs defaults,
                               const ProcessHelp& help) {
  CLI::App app{description};
  ProcessArgs& a = defaults;
  app.add_option("--scene", a.scene_path, "scene file (TOML)")->required();
  app.add_option("--out", a.out_dir, "output directory");
  app.add_option("--endpoint", a.endpoint, help.endpoint);
  app.add_option("--name", a.name, help.name);
  app.add_flag("--check", a.check, help.check);
  app.add_option("--restart", a.restart, "resume at this window from DIR/checkpoints (fsi-launch --restart picks it)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::exit(app.exit(e));
  }
  return defaults;
}

}  // namespace fsi::io
