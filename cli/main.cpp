// ect: command-line front end of libect. Thin by design: see cli/command.hpp.
#include <unistd.h>

#include <signal.h>

#include <csignal>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "command.hpp"
#include "options.hpp"
#include "ect/core/error.hpp"
#include "ect/version.hpp"

namespace ect::cli {

std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> registry;
  return registry;
}

namespace {
volatile std::sig_atomic_t g_signal = 0;  // the signal received, 0 = none
extern "C" void on_signal(int sig) { g_signal = sig; }
struct sigaction g_old_int {}, g_old_term {};
}  // namespace

InterruptScope::InterruptScope() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // the second signal gets the default action
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

void throw_if_interrupted() {
  if (g_signal) throw Interrupted(g_signal);
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void write_text_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path + ": cannot open for writing");
    out << text;
    if (!out) throw Error(path + ": write failed");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace ect::cli

int main(int argc, char** argv) {
  using namespace ect::cli;
  CLI::App app{"ect: electrical capacitance tomography toolkit (libect " + std::string(ect::kVersion) + ")"};
  app.set_version_flag("--version", std::string(ect::kVersion));
  app.require_subcommand(1);
  auto& registry = command_registry();
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (auto& entry : registry) {
    const std::size_t before = app.get_subcommands({}).size();
    auto run = entry.setup(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) runners.emplace_back(subs.back(), std::move(run));
  }
  // Developer aid (hidden from --help): every option of every subcommand with its default
  // and the library field it is bound to (cli/options.hpp; tests/cli/test_cli_defaults.cpp).
  if (argc == 2 && std::string(argv[1]) == "--options-json") {
    std::cout << options_json(app) << "\n";
    return kExitOk;
  }
  try {
    try {
      app.parse(argc, argv);  // bound options convert their values here (cli/options.hpp)
    } catch (const CLI::ParseError& e) {
      return app.exit(e) == 0 ? kExitOk : kExitUsage;
    }
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const Interrupted& e) {
    std::cerr << "ect " << (argc > 1 ? argv[1] : "") << ": " << e.what() << "\n";
    return 128 + e.signal;
  } catch (const std::exception& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    std::cerr << "ect " << (argc > 1 ? argv[1] : "") << ": error: " << msg << "\n";
    return kExitError;
  }
  return kExitOk;
}
