// The ttfit executable: parses arguments, dispatches to a registered command, maps errors to
// exit codes and prints one-line reasons. It holds no physics.
#include "cli/checks.hpp"
#include "cli/command.hpp"
#include "common/provenance.hpp"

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
  ttfit::SetInvocation(argc, argv);  // provenance of every output folder
  app.set_version_flag("--version", fmt::format("ttfit {} (git {})", ttfit::TtfitVersion(), ttfit::TtfitGitCommit()));
  std::map<CLI::App*, CommandAction> actions;
  for (auto& info : CommandRegistry()) {
    CLI::App* sub = app.add_subcommand(info.name, info.description);
    actions[sub] = info.setup(*sub);
  }
  // Every error is one line "ttfit <cmd>: error: <reason>" with control characters escaped.
  const auto report = [&app](const std::string& reason) {
    std::string cmd = "ttfit";
    for (const CLI::App* sub : app.get_subcommands()) cmd += " " + sub->get_name();
    std::fprintf(stderr, "%s: error: %s\n", ttfit::EscapeControl(cmd).c_str(), ttfit::EscapeControl(reason).c_str());
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string reason = e.what();
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == ' ')) reason.pop_back();
    report(reason);
    return kExitBadInput;
  }
  for (auto& [sub, action] : actions) {
    if (sub->parsed()) {
      try {
        return action();
      } catch (const std::invalid_argument& e) {
        report(e.what());
        return kExitBadInput;
      } catch (const std::bad_alloc&) {
        report("out of memory");
        return kExitFailure;
      } catch (const std::exception& e) {
        report(e.what());
        return kExitFailure;
      }
    }
  }
  return kExitBadInput;
}
