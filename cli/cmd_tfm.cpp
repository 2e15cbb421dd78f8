// ect tfm: the two-fluid model with kinetic theory of granular flow (thesis ch. 2.3). This file only
// creates the group; each subcommand is its own cli/cmd_tfm_<name>.cpp (tfm_command.hpp).
#include "tfm_command.hpp"

namespace ect::cli {
namespace {

const CommandRegistrar kRegistrar("tfm", [](CLI::App& app) {
  return setup_group(app, "tfm", "Two-fluid model with kinetic theory of granular flow (ch. 2.3)");
});

}  // namespace
}  // namespace ect::cli
