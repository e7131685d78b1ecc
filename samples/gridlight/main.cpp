// gridlight: the command line over the SDK. Each subcommand lives in cmd_<name>.cpp.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "command_registry.hpp"
#include "gridlight/core/error.hpp"

int main(int argc, char** argv) {
  using namespace gridlight::cli;
  CLI::App app{"gridlight: one-shot structured light, SURF tracking and AR rendering"};
  app.require_subcommand(1);
  std::map<CLI::App*, std::function<int()>> runners;
  std::set<std::string> built;
  for (const auto& command : command_registry()) {
    auto runner = command.factory(app);
    runners[app.get_subcommand(command.name)] = std::move(runner);
    built.insert(command.name);
  }
  for (const auto& [name, description] : planned_commands()) {
    if (built.count(name)) continue;
    CLI::App* sub = app.add_subcommand(name, description + " (not built yet)");
    sub->allow_extras();
    runners[sub] = [name = name]() {
      std::fprintf(stderr, "gridlight %s: this stage is not built yet in this version of Gridlight.\n", name.c_str());
      return 3;
    };
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  for (CLI::App* sub : app.get_subcommands()) {
    try {
      return runners.at(sub)();
    } catch (const gridlight::Error& e) {
      std::fprintf(stderr, "gridlight %s: error: %s\n", sub->get_name().c_str(), e.what());
      return 1;
    } catch (const CLI::Error& e) {
      std::fprintf(stderr, "gridlight %s: %s\n", sub->get_name().c_str(), e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "gridlight %s: unexpected error: %s\n", sub->get_name().c_str(), e.what());
      return 1;
    }
  }
  return 0;
}
