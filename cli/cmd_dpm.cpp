// ect dpm: the discrete particle model (soft-sphere CFD-DEM, thesis ch. 2.2). This file only
// creates the group; each subcommand is its own cli/cmd_dpm_<name>.cpp (dpm_command.hpp).
#include <algorithm>
#include <functional>
#include <memory>
#include <vector>

#include "dpm_command.hpp"

namespace ect::cli {

std::vector<CommandEntry>& dpm_command_registry() {
  static std::vector<CommandEntry> registry;
  return registry;
}

namespace {

const CommandRegistrar kRegistrar("dpm", [](CLI::App& app) {
  auto* dpm = app.add_subcommand("dpm", "Discrete particle model (soft-sphere CFD-DEM, thesis ch. 2.2)");
  dpm->require_subcommand(1);
  auto& registry = dpm_command_registry();
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  auto runs = std::make_shared<std::vector<std::pair<CLI::App*, std::function<int()>>>>();
  for (auto& entry : registry) {
    auto run = entry.setup(*dpm);
    runs->emplace_back(dpm->get_subcommand(entry.name), std::move(run));
  }
  return std::function<int()>([runs] {
    for (auto& [sub, run] : *runs) {
      if (sub->parsed()) return run();
    }
    return kExitUsage;
  });
});

}  // namespace
}  // namespace ect::cli
