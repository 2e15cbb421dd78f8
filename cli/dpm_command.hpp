#pragma once
// Registry of the `ect dpm` subcommands (scene, run, verify, bench): each lives in its own
// cli/cmd_dpm_<name>.cpp and registers itself here; cli/cmd_dpm.cpp adds the `dpm` group and
// every registered subcommand to it, in name order.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "command.hpp"

namespace ect::cli {

// `setup` adds the subcommand to the `dpm` group and returns the function that runs it.
std::vector<CommandEntry>& dpm_command_registry();

struct DpmCommandRegistrar {
  DpmCommandRegistrar(std::string name, CommandSetup setup) {
    dpm_command_registry().push_back({std::move(name), std::move(setup)});
  }
};

}  // namespace ect::cli
