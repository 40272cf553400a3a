#include "cli/cli.hpp"

#include <CLI/CLI.hpp>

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
