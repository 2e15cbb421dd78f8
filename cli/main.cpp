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
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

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
  // SIGUSR1 only wakes the watcher when the scope ends (else the join waits for the tick:
  // up to 100 ms added to every command).
  sigaddset(&w.set, SIGUSR1);
  // Blocked here, before the library starts any thread (OpenMP): every later thread inherits
  // the mask, so only the watcher receives the signals, and it may call any function.
  pthread_sigmask(SIG_BLOCK, &w.set, &w.old_mask);
  w.thread = std::thread([&w] {
    const timespec tick{0, 100'000'000};  // how often the watcher looks at `stop`
    while (!w.stop.load()) {
      const int sig = sigtimedwait(&w.set, nullptr, &tick);
      if (sig <= 0 || sig == SIGUSR1) continue;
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
    pthread_kill(watcher_->thread.native_handle(), SIGUSR1);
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

namespace {
using namespace ect::cli;

// The subcommand path a command line names ("analyze all" -> {app, analyze, all}), found before
// CLI11 parses it, so that an unknown word is named and the valid ones listed, errors carry the
// command's name, and a config file is applied to the command it is for.
struct CommandPath {
  std::vector<CLI::App*> apps;  // root first
  std::string name = "ect";     // "ect analyze all"
  std::string config_file;      // --config FILE (or --config=FILE), "" = none
  std::string error;            // unknown or missing subcommand, "" = none
  bool json = false;            // --json on the command line
};

// The subcommand `name` of `app`, or null.
CLI::App* find_subcommand(CLI::App& app, const std::string& name) {
  for (CLI::App* s : app.get_subcommands([](CLI::App*) { return true; }))
    if (s->check_name(name)) return s;
  return nullptr;
}

std::string subcommand_list(const CLI::App& app) {
  std::string out;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
    out += (out.empty() ? "" : ", ") + s->get_name();
  return out;
}

CommandPath resolve_path(CLI::App& app, int argc, char** argv) {
  CommandPath p;
  p.apps.push_back(&app);
  bool descending = true;
  for (int i = 1; i < argc; ++i) {
    const std::string t = argv[i];
    if (t == "--json") p.json = true;
    if (t == "--config" && i + 1 < argc) {
      p.config_file = argv[++i];
      continue;
    }
    if (t.rfind("--config=", 0) == 0) {
      p.config_file = t.substr(9);
      continue;
    }
    if (!descending) continue;
    CLI::App* cur = p.apps.back();
    const bool has_subcommands = !cur->get_subcommands([](const CLI::App*) { return true; }).empty();
    if (!has_subcommands || (!t.empty() && t[0] == '-')) {
      descending = false;
      continue;
    }
    CLI::App* next = find_subcommand(*cur, t);
    if (!next) {
      p.error = "unknown subcommand '" + t + "'; the subcommands of " + p.name + " are: " + subcommand_list(*cur);
      descending = false;
      continue;
    }
    p.apps.push_back(next);
    p.name += " " + t;
  }
  CLI::App* leaf = p.apps.back();
  const bool wants_help = [&] {
    for (int i = 1; i < argc; ++i)
      if (std::string(argv[i]) == "-h" || std::string(argv[i]) == "--help" || std::string(argv[i]) == "--help-all" ||
          std::string(argv[i]) == "--version")
        return true;
    return false;
  }();
  if (p.error.empty() && !wants_help && !leaf->get_subcommands([](const CLI::App*) { return true; }).empty())
    p.error = "a subcommand is required: " + subcommand_list(*leaf) + " (" + p.name + " --help)";
  return p;
}

// Reads a TOML config file (`--config run.toml`, docs/cli.md) for the command `path` names:
// its [section] (the subcommand path joined with '.', e.g. [reconstruct], [analyze.all]) and
// any keys before the first section. Keys are the long option names without the leading
// dashes (`spacing-mm = 6`), or a positional's name (`recording = "run.h5"`). Every key of
// every section is checked against the options of its subcommand, so a file that describes a
// whole run is refused at once for a misspelt key, whichever command reads it; the sections
// of the other commands are then left out (their files need not exist yet).
class CommandConfig : public CLI::ConfigTOML {
 public:
  CommandConfig(CLI::App& root, const CommandPath& path) : root_(root), path_(path) {}

  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
    std::vector<std::string> selected;
    for (std::size_t i = 1; i < path_.apps.size(); ++i) selected.push_back(path_.apps[i]->get_name());
    const std::string file = path_.config_file;
    std::vector<CLI::ConfigItem> kept;
    for (CLI::ConfigItem item : CLI::ConfigTOML::from_config(input)) {
      const bool marker = item.name == "++" || item.name == "--";
      if (item.parents.empty()) {
        if (marker) continue;
        item.parents = selected;
      }
      CLI::App* sub = &root_;
      std::string section;
      for (const auto& name : item.parents) {
        section += (section.empty() ? "" : ".") + name;
        sub = find_subcommand(*sub, name);
        if (!sub)
          throw CLI::ConfigError(file + ": [" + section + "] is not a subcommand of ect (sections are subcommand "
                                 "paths, e.g. [reconstruct], [analyze.all])");
      }
      if (!marker) {
        const CLI::Option* o = sub->get_option_no_throw("--" + item.name);
        if (!o && item.name.size() == 1) o = sub->get_option_no_throw("-" + item.name);
        if (!o) o = sub->get_option_no_throw(item.name);
        const std::string where = section.empty() ? "" : "[" + section + "] ";
        if (!o || o->get_name() == "--config" || o == sub->get_help_ptr())
          throw CLI::ConfigError(file + ": " + where + "key '" + item.name + "' is not an option of ect " +
                                 detail_join(item.parents) + " (keys are option names without the dashes)");
      }
      if (item.parents == selected) kept.push_back(std::move(item));
    }
    return kept;
  }

 private:
  static std::string detail_join(const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : " ") + s;
    return out;
  }
  CLI::App& root_;
  const CommandPath& path_;
};

// Every subcommand without subcommands of its own (the ones that run).
void leaves(CLI::App& app, std::vector<CLI::App*>& out) {
  auto subs = app.get_subcommands([](const CLI::App*) { return true; });
  if (subs.empty() && app.get_parent()) out.push_back(&app);
  for (CLI::App* s : subs) leaves(*s, out);
}

// `text` broken into lines of at most `width` columns at spaces.
std::string wrapped(const std::string& text, std::size_t width) {
  std::istringstream words(text);
  std::string out, line;
  for (std::string w; words >> w;) {
    if (!line.empty() && line.size() + 1 + w.size() > width) {
      out += line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + w;
  }
  return out + line;
}

// The descriptions below the options (the long form of each one-line summary), wrapped.
void wrap_footers(CLI::App& app) {
  if (!app.get_footer().empty()) app.footer(wrapped(app.get_footer(), 80));
  for (CLI::App* s : app.get_subcommands([](CLI::App*) { return true; })) wrap_footers(*s);
}

// Help of the apps that list subcommands: a narrow first column, so that each one-line summary
// fits 80 columns.
void narrow_subcommand_column(CLI::App& app) {
  auto subs = app.get_subcommands([](const CLI::App*) { return true; });
  if (subs.empty()) return;
  auto f = std::make_shared<CLI::Formatter>();
  f->column_width(16);
  app.formatter(f);
  for (CLI::App* s : subs) narrow_subcommand_column(*s);
}

// With --json an error is also a JSON object on stdout (docs/cli.md).
void print_error(const CommandPath& path, bool json, const std::string& message, int code) {
  std::string msg = message;
  std::replace(msg.begin(), msg.end(), '\n', ' ');
  std::cerr << path.name << ": error: " << msg << "\n";
  if (json) {
    nlohmann::ordered_json j;
    j["ok"] = false;
    j["command"] = path.name;
    j["error"] = msg;
    j["exit_code"] = code;
    std::cout << j.dump(2) << "\n";
  }
}

// The JSON a command printed, with "ok" (true for exit code 0) and, on failure, the exit code;
// text that is not one JSON object is passed on as it is.
std::string with_status(const std::string& out, int code) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(out);
  } catch (const nlohmann::json::exception&) {
    return out;
  }
  if (!j.is_object() || j.contains("ok")) return out;
  nlohmann::ordered_json k;
  k["ok"] = code == kExitOk;
  if (code != kExitOk) k["exit_code"] = code;
  for (auto& [key, value] : j.items()) k[key] = std::move(value);
  return k.dump(2) + "\n";
}

// Collects std::cout while a --json command runs (with_status adds "ok").
class CaptureStdout {
 public:
  CaptureStdout() : old_(std::cout.rdbuf(buffer_.rdbuf())) {}
  ~CaptureStdout() { restore(); }
  std::string restore() {
    if (old_) std::cout.rdbuf(old_);
    old_ = nullptr;
    return buffer_.str();
  }

 private:
  std::ostringstream buffer_;
  std::streambuf* old_;
};
}  // namespace

int main(int argc, char** argv) {
  using namespace ect::cli;
  CLI::App app{"ect: electrical capacitance tomography toolkit (libect " + std::string(ect::kVersion) + ")", "ect"};
  app.set_version_flag("--version", std::string(ect::kVersion));
  app.require_subcommand(1);
  // Set before the subcommands are added (they copy it): a config key that names no option is
  // an error (CommandConfig names it first).
  app.allow_config_extras(CLI::config_extras_mode::error);
  CLI::Option* config = app.set_config("--config", "", "Read options from a TOML file (docs/cli.md)");
  config->type_name("TEXT")->check(CLI::ExistingFile);
  auto& registry = command_registry();
  std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (auto& entry : registry) {
    const std::size_t before = app.get_subcommands({}).size();
    auto run = entry.setup(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) runners.emplace_back(subs.back(), std::move(run));
  }
  // `ect <sub> --config FILE`: every command takes the file (the root's config option reads it).
  std::vector<CLI::App*> commands;
  leaves(app, commands);
  for (CLI::App* c : commands)
    c->add_option_function<std::string>(
          "--config", [config](const std::string& f) { config->add_result(f); },
          "Read options from a TOML file: keys of its [" +
              [c] {
                std::string s;
                for (const CLI::App* a = c; a && a->get_parent(); a = a->get_parent())
                  s = a->get_name() + (s.empty() ? "" : "." + s);
                return s;
              }() +
              "] section (option names without dashes); the command line overrides it (docs/cli.md)")
        ->check(CLI::ExistingFile)
        ->trigger_on_parse()
        ->configurable(false);
  narrow_subcommand_column(app);
  wrap_footers(app);
  // Developer aid (hidden from --help): every option of every subcommand with its default
  // and the library field it is bound to (cli/options.hpp; tests/cli/test_cli_defaults.cpp).
  if (argc == 2 && std::string(argv[1]) == "--options-json") {
    std::cout << options_json(app) << "\n";
    return kExitOk;
  }
  const CommandPath path = resolve_path(app, argc, argv);
  app.config_formatter(std::make_shared<CommandConfig>(app, path));
  set_command_name(path.name);
  bool json = path.json;
  if (!path.error.empty()) {
    print_error(path, json, path.error, kExitUsage);
    return kExitUsage;
  }
  std::unique_ptr<CaptureStdout> capture;
  try {
    try {
      app.parse(argc, argv);  // bound options convert and check their values here (cli/options.hpp)
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
      print_error(path, json, parse_error_text(e), kExitUsage);
      return kExitUsage;
    }
    // --json given on the command line or by the config file (json = true).
    if (const CLI::Option* j = path.apps.back()->get_option_no_throw("--json"); j && j->count() > 0) {
      try {
        json = j->as<bool>();
      } catch (const CLI::ParseError&) {
        json = true;
      }
    }
    for (auto& [sub, run] : runners)
      if (sub->parsed()) {
        std::fflush(stdout);
        if (json)
          capture = std::make_unique<CaptureStdout>();
        else
          std::cout.precision(4);  // text summaries: 4 significant figures (JSON keeps full precision)
        const int code = run();
        if (capture) {
          std::fflush(stdout);
          std::cout << with_status(capture->restore(), code);
        }
        return code;
      }
  } catch (const Interrupted& e) {
    if (capture) capture->restore();
    std::cerr << path.name << ": " << e.what() << "\n";
    if (json) std::cout << nlohmann::ordered_json{{"ok", false}, {"command", path.name}, {"error", e.what()},
                                                  {"exit_code", 128 + e.signal}}.dump(2) << "\n";
    return 128 + e.signal;
  } catch (const std::exception& e) {
    if (capture) capture->restore();
    print_error(path, json, e.what(), kExitError);
    return kExitError;
  }
  return kExitOk;
}
