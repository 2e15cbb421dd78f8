#pragma once
// The `ect dpm` subcommands (scene, run, verify, bench), each in its own cli/cmd_dpm_<name>.cpp.
#include "group_command.hpp"

namespace ect::cli {

struct DpmCommandRegistrar : GroupCommandRegistrar {
  DpmCommandRegistrar(std::string name, CommandSetup setup) : GroupCommandRegistrar("dpm", std::move(name), std::move(setup)) {}
};

}  // namespace ect::cli
