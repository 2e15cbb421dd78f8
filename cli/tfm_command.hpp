#pragma once
// The `ect tfm` subcommands (scene, run, verify, bench), each in its own cli/cmd_tfm_<name>.cpp.
#include "group_command.hpp"

namespace ect::cli {

struct TfmCommandRegistrar : GroupCommandRegistrar {
  TfmCommandRegistrar(std::string name, CommandSetup setup) : GroupCommandRegistrar("tfm", std::move(name), std::move(setup)) {}
};

}  // namespace ect::cli
