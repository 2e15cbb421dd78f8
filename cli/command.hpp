#pragma once
// Subcommand registry. Each cli/cmd_<name>.cpp defines one subcommand and
// registers it with a static CommandRegistrar, so adding a command touches one
// file. All logic lives in the library; a command parses options, calls the
// library and prints. Errors propagate as exceptions; main() prints one line on
// stderr and returns a non-zero exit code (see cli/main.cpp).
#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ect::cli {

// Exit codes shared by all subcommands (documented in README and docs/cli.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;            // bad input, I/O error, invalid option
inline constexpr int kExitUsage = 2;            // command-line parse error
inline constexpr int kExitValidationFailed = 3; // calibration drift above threshold / check failed
// 128 + signal number (130 for SIGINT, 143 for SIGTERM): interrupted, outputs removed.

// Thrown by throw_if_interrupted(); main() reports it and exits with 128 + signal.
struct Interrupted : std::runtime_error {
  explicit Interrupted(int sig) : std::runtime_error("interrupted; partial outputs removed"), signal(sig) {}
  int signal;
};
// While an InterruptScope lives, the first SIGINT/SIGTERM only sets a flag (a second
// one terminates at once: SA_RESETHAND). Commands that stream outputs open a scope and
// call throw_if_interrupted() between steps and from their progress callbacks, so that
// the exception unwinds through the writers, which remove their temporary files.
// Commands without a scope keep the default behaviour (terminate at once).
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
};
void throw_if_interrupted();

// `setup` adds the subcommand to the app and returns the function that runs it
// (called only if that subcommand was chosen); the function returns the exit code.
using CommandSetup = std::function<std::function<int()>(CLI::App& app)>;

struct CommandEntry {
  std::string name;
  CommandSetup setup;
};

std::vector<CommandEntry>& command_registry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, CommandSetup setup) {
    command_registry().push_back({std::move(name), std::move(setup)});
  }
};

// True if stderr is a terminal (progress bars are drawn only then).
bool stderr_is_terminal();

// Writes `text` to `path` atomically (temporary name + rename); never partial.
void write_text_file_atomic(const std::string& path, const std::string& text);

}  // namespace ect::cli
