// ect: command-line front end of libect. Thin by design: see cli/command.hpp.
#include <unistd.h>

#include <signal.h>

#include <csignal>

#include <algorithm>
#include <atomic>
#include <thread>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "command.hpp"
#include "options.hpp"
#include "ect/core/error.hpp"
#include "ect/io/temporaries.hpp"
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

struct InterruptScope::Watcher {
  std::vector<std::string> dirs;
  std::string folder;         // output folder, "" = none
  bool folder_is_new = false; // created by this run: removed on a signal or an error
  int exceptions = 0;         // std::uncaught_exceptions() when the scope began
  sigset_t set{}, old_mask{};
  std::atomic<bool> stop{false};
  std::thread thread;
};

namespace {
std::string g_command_name = "ect";
}  // namespace

void set_command_name(std::string name) { g_command_name = std::move(name); }

std::string folder_of(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

// Removes what a stopped run leaves: its temporaries, and its output folder if it made it.
void clean_up(const InterruptScope::Watcher& w);

InterruptScope::InterruptScope(std::vector<std::string> dirs, std::string output_folder)
    : watcher_(std::make_unique<Watcher>()) {
  Watcher& w = *watcher_;
  w.dirs = std::move(dirs);
  w.folder = std::move(output_folder);
  std::error_code ec;
  w.folder_is_new = !w.folder.empty() && !std::filesystem::exists(w.folder, ec);
  w.exceptions = std::uncaught_exceptions();
  sigemptyset(&w.set);
  sigaddset(&w.set, SIGINT);
  sigaddset(&w.set, SIGTERM);
  // Blocked here, before the library starts any thread (OpenMP): every later thread inherits
  // the mask, so only the watcher receives the signals, and it may call any function.
  pthread_sigmask(SIG_BLOCK, &w.set, &w.old_mask);
  w.thread = std::thread([&w] {
    const timespec tick{0, 100'000'000};  // how often the watcher looks at `stop`
    while (!w.stop.load()) {
      const int sig = sigtimedwait(&w.set, nullptr, &tick);
      if (sig <= 0) continue;
      clean_up(w);
      std::fprintf(stderr, "%s: interrupted; partial outputs removed\n", g_command_name.c_str());
      std::fflush(stderr);
      std::_Exit(128 + sig);  // no destructors: the main thread may be inside a writer
    }
  });
}

void clean_up(const InterruptScope::Watcher& w) {
  for (const auto& d : w.dirs) io::remove_temporaries_of(d, ::getpid());
  if (w.folder.empty()) return;
  std::error_code ec;
  if (w.folder_is_new)
    std::filesystem::remove_all(w.folder, ec);
  else
    io::remove_temporaries_of(w.folder, ::getpid(), true);
}

InterruptScope::~InterruptScope() {
  if (watcher_) {
    watcher_->stop = true;
    watcher_->thread.join();
    if (std::uncaught_exceptions() > watcher_->exceptions) clean_up(*watcher_);  // left by an error
    pthread_sigmask(SIG_SETMASK, &watcher_->old_mask, nullptr);
    return;
  }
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
  set_command_name(std::string("ect ") + (argc > 1 ? argv[1] : ""));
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
