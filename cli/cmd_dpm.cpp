// ect dpm: the discrete particle model (soft-sphere CFD-DEM, thesis ch. 2.2). This file only
// creates the group; each subcommand is its own cli/cmd_dpm_<name>.cpp (dpm_command.hpp).
#include "dpm_command.hpp"

namespace ect::cli {
namespace {

const CommandRegistrar kRegistrar("dpm", [](CLI::App& app) {
  return setup_group(app, "dpm", "Discrete particle model (soft-sphere CFD-DEM, thesis ch. 2.2)");
});

}  // namespace
}  // namespace ect::cli
