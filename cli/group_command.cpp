#include "group_command.hpp"

#include <algorithm>
#include <map>
#include <memory>
#include <utility>

namespace ect::cli {

std::vector<CommandEntry>& group_registry(const std::string& group) {
  static std::map<std::string, std::vector<CommandEntry>> registry;
  return registry[group];
}

std::function<int()> setup_group(CLI::App& app, const std::string& group, const std::string& description) {
  auto* sub = app.add_subcommand(group, description);
  sub->require_subcommand(1);
  auto& registry = group_registry(group);
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  auto runs = std::make_shared<std::vector<std::pair<CLI::App*, std::function<int()>>>>();
  for (auto& entry : registry) {
    auto run = entry.setup(*sub);
    runs->emplace_back(sub->get_subcommand(entry.name), std::move(run));
  }
  return [runs] {
    for (auto& [s, run] : *runs)
      if (s->parsed()) return run();
    return kExitUsage;
  };
}

}  // namespace ect::cli
