#pragma once
// Subcommands register themselves here (one static Registration per cmd_<name>.cpp), so adding a
// subcommand never touches main.cpp.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace gridlight::cli {

// Adds the subcommand to `app` and returns the function that runs it after parsing (exit code).
using CommandFactory = std::function<std::function<int()>(CLI::App& app)>;

struct CommandInfo {
  std::string name;
  CommandFactory factory;
};

std::vector<CommandInfo>& command_registry();

struct Registration {
  Registration(const std::string& name, CommandFactory factory);
};

// Subcommands the SDK plans but that are not built yet: `gridlight NAME` says so plainly.
const std::vector<std::pair<std::string, std::string>>& planned_commands();

}  // namespace gridlight::cli
