// The ttfit executable: parses arguments, dispatches to a registered command, maps errors to
// exit codes and prints one-line reasons. It holds no physics.
#include "cli/command.hpp"

#include <fmt/core.h>

#include <cstdio>
#include <exception>
#include <map>
#include <stdexcept>

namespace ttfit::cli {
std::vector<CommandInfo>& CommandRegistry() {
  static std::vector<CommandInfo> registry;
  return registry;
}
}  // namespace ttfit::cli

int main(int argc, char** argv) {
  using namespace ttfit::cli;
  CLI::App app{"ttfit: calibrate lumped-parameter torsional drivetrain models against measured "
               "torque transmissibility FRFs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "ttfit 0.1.0");
  std::map<CLI::App*, CommandAction> actions;
  for (auto& info : CommandRegistry()) {
    CLI::App* sub = app.add_subcommand(info.name, info.description);
    actions[sub] = info.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitBadInput;
  }
  for (auto& [sub, action] : actions) {
    if (sub->parsed()) {
      try {
        return action();
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "ttfit %s: error: %s\n", sub->get_name().c_str(), e.what());
        return kExitBadInput;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "ttfit %s: failed: %s\n", sub->get_name().c_str(), e.what());
        return kExitFailure;
      }
    }
  }
  return kExitBadInput;
}
