#pragma once
// Command groups (`ect dpm <sub>`, `ect tfm <sub>`): each subcommand lives in its own
// cli/cmd_<group>_<name>.cpp and registers itself with a GroupCommandRegistrar; the group's own
// file (cli/cmd_<group>.cpp) adds the group and every registered subcommand, in name order.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "command.hpp"

namespace ect::cli {

std::vector<CommandEntry>& group_registry(const std::string& group);

struct GroupCommandRegistrar {
  GroupCommandRegistrar(const std::string& group, std::string name, CommandSetup setup) {
    group_registry(group).push_back({std::move(name), std::move(setup)});
  }
};

// Adds `group` (one subcommand required) with its registered subcommands to app; returns the
// function that runs the parsed one.
std::function<int()> setup_group(CLI::App& app, const std::string& group, const std::string& description);

}  // namespace ect::cli
