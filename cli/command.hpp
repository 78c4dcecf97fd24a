// Sub-command registry of the ttfit executable. Each cli/cmd_*.cpp registers its command with
// a static RegisterCommand object (below), so adding a command touches only its own file.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace ttfit::cli {

// A command's set-up adds its options to `sub` and returns the action run after parsing.
// The action returns the process exit code. Exceptions it throws are mapped by main():
// std::invalid_argument (bad input: file, key, value) -> exit 2, anything else -> exit 1.
using CommandAction = std::function<int()>;
using CommandSetup = std::function<CommandAction(CLI::App& sub)>;

struct CommandInfo {
  std::string name;
  std::string description;
  CommandSetup setup;
};

std::vector<CommandInfo>& CommandRegistry();

struct RegisterCommand {
  RegisterCommand(std::string name, std::string description, CommandSetup setup) {
    CommandRegistry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

// Exit codes shared by all commands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;    // a simulation or fit failed, or an I/O error
inline constexpr int kExitBadInput = 2;   // bad command line, model, plan, dataset or config

}  // namespace ttfit::cli
