#pragma once
// Subcommand registry. Each cli/cmd_<name>.cpp defines one subcommand and
// registers it with a static CommandRegistrar, so adding a command touches one
// file. All logic lives in the library; a command parses options, calls the
// library and prints. Errors propagate as exceptions; main() prints one line on
// stderr and returns a non-zero exit code (see cli/main.cpp).
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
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
// What SIGINT/SIGTERM do while an InterruptScope lives: the one mechanism of every command
// that writes outputs. Two forms:
//  * InterruptScope{} (cooperative): the first signal only sets a flag (a second one
//    terminates at once: SA_RESETHAND). The command calls throw_if_interrupted() between
//    steps and from its progress callbacks, so that the exception unwinds through the
//    writers, which remove their temporaries; main() exits with 128 + signal. For commands
//    with such places to stop (reconstruct, dpm run, tfm run: those keep a checkpoint).
//  * InterruptScope{dirs} (immediate): for commands whose library calls have no place to
//    stop (sensitivity, import, calibrate, synth, analyze). The signals are blocked in every
//    thread and a watcher thread waits for them; on the first one it removes this process's
//    temporaries in `dirs` (the folders the command writes into; names as in
//    ect/io/temporaries.hpp), prints one line and ends the process with 128 + signal.
//    A complete output renamed into place before the signal stays.
// Commands without a scope keep the default behaviour (terminate at once).
class InterruptScope {
 public:
  InterruptScope();
  // `output_folder` (optional): a folder the command fills. If this run creates it, it is
  // removed on a signal and when the scope is left by an exception (no partial folder);
  // if it existed, this process's temporaries inside it (recursively) are removed.
  explicit InterruptScope(std::vector<std::string> dirs, std::string output_folder = "");
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  struct Watcher;

 private:
  std::unique_ptr<Watcher> watcher_;
};
// The folder an output path is written into ("." for a bare file name).
std::string folder_of(const std::string& path);
// The command's name for messages ("ect sensitivity"), set by main().
void set_command_name(std::string name);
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
