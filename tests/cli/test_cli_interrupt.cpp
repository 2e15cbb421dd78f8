// SIGINT/SIGTERM during `ect sensitivity`, `import`, `calibrate`, `synth` and `analyze`:
// the command removes its temporaries (and a folder it made), prints one line and exits
// with 128 + signal (cli/command.hpp, InterruptScope with folders). SIGKILL cannot be
// handled: `ect check --stale-temporaries DIR [--remove]` finds what it leaves.
//
// No timing: each command reads an input that is a FIFO nobody writes, so it waits inside
// its run, with its signal scope open, until the test sends the signal; the test waits
// until the process has blocked SIGTERM (/proc/<pid>/status, SigBlk) and, to stand for a
// writer's temporary, creates "<output>.tmp-<pid>" itself before signalling.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/support.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

const std::string kSrc = ECT_SOURCE_DIR;

// `ect` with `args`, stderr to `err`; returns the process id.
pid_t spawn_ect(const std::vector<std::string>& args, const fs::path& err) {
  std::vector<std::string> all = {ect::test::ect_program()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, all[0].c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// True once the main thread of `pid` blocks SIGTERM (the command's scope is open), within 60 s.
bool wait_for_scope(pid_t pid) {
  for (int i = 0; i < 6000; ++i) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(in, line);)
      if (line.rfind("SigBlk:", 0) == 0) {
        const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
        if (mask & (1ULL << (SIGTERM - 1))) return true;
      }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

struct Stopped {
  int code = -1;        // exit status, or 128 + signal if killed by it (not handled)
  bool exited = false;  // ended through exit, not by the signal's default action
  std::string err;
};

// Starts `args`, waits for the scope, runs `before_signal(pid)`, sends `sig`, waits for the end.
template <class F>
Stopped interrupt(const std::vector<std::string>& args, const fs::path& dir, int sig, F before_signal) {
  Stopped s;
  const fs::path err = dir / "stderr";
  const pid_t pid = spawn_ect(args, err);
  EXPECT_GT(pid, 0);
  if (pid <= 0) return s;
  const bool ready = wait_for_scope(pid);
  EXPECT_TRUE(ready) << "the command never blocked SIGTERM";
  before_signal(pid);
  kill(pid, ready ? sig : SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  s.exited = WIFEXITED(status);
  s.code = s.exited ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  s.err = ect::test::read_text(err);
  return s;
}

fs::path make_fifo(const fs::path& path) {
  EXPECT_EQ(mkfifo(path.c_str(), 0600), 0) << path;
  return path;
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names.push_back(fs::relative(e.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

void touch(const fs::path& p) { std::ofstream(p) << "partial"; }

}  // namespace

// Each command: a temporary of its output is removed, the exit code is 128 + signal, no output.
TEST(CliInterrupt, WritingCommandsRemoveTheirTemporariesAndExitWith128PlusSignal) {
  const fs::path dir = ect::test::fresh_output_dir("cli_interrupt");
  const std::string sensor = kSrc + "/sensors/pvc300-12e.toml";
  struct Case {
    std::string name;
    std::vector<std::string> args;  // FIFO = the blocking input
    std::string output;             // file whose temporary the test creates
    int sig;
  };
  const fs::path fifo = make_fifo(dir / "input.fifo");
  const std::string out = (dir / "out.h5").string();
  const std::vector<Case> cases = {
      {"sensitivity", {"sensitivity", fifo.string(), "-o", out}, out, SIGTERM},
      {"import", {"import", fifo.string(), "--sensor", sensor, "--units", "fF", "-o", out}, out, SIGINT},
      {"calibrate", {"calibrate", "--empty", fifo.string(), "--full", fifo.string(), "-o", out}, out, SIGTERM},
      {"synth", {"synth", "--sensor", fifo.string(), "-o", (dir / "synth").string()},
       (dir / "synth" / ".run.h5.synth-").string(), SIGTERM},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    fs::create_directories(dir / "synth");
    std::string temporary;
    const auto s = interrupt(c.args, dir, c.sig, [&](pid_t pid) {
      // The writer's names: "<output>.tmp-<pid>" (synth: ".<file>.synth-<pid>").
      temporary = c.name == "synth" ? c.output + std::to_string(pid) : c.output + ".tmp-" + std::to_string(pid);
      touch(temporary);
    });
    EXPECT_TRUE(s.exited) << "ended by the signal's default action, nothing removed";
    EXPECT_EQ(s.code, 128 + c.sig) << s.err;
    EXPECT_NE(s.err.find("ect " + c.name + ": interrupted; partial outputs removed"), std::string::npos) << s.err;
    EXPECT_FALSE(fs::exists(temporary)) << temporary;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir / "synth" / "run.h5"));
  }
  EXPECT_EQ(entries(dir), (std::vector<std::string>{"input.fifo", "stderr", "synth"}));
}

// `ect analyze`: a folder the run made is removed whole; in a folder that existed, only the
// run's temporaries (a partial PNG) go.
TEST(CliInterrupt, AnalyzeLeavesNoPartialFolder) {
  const fs::path dir = ect::test::fresh_output_dir("cli_interrupt_analyze");
  const fs::path fifo = make_fifo(dir / "tomogram.fifo");
  const fs::path fresh = dir / "fresh", old = dir / "old";
  {
    const auto s = interrupt({"analyze", "all", fifo.string(), "-o", fresh.string()}, dir, SIGTERM, [&](pid_t pid) {
      // What the run would have written by now: its folder, a figure, a partial PNG.
      fs::create_directories(fresh / "run1");
      touch(fresh / "run1" / "pdf.svg");
      touch(fresh / "run1" / ("pdf.png.tmp-" + std::to_string(pid)));
    });
    EXPECT_EQ(s.code, 143) << s.err;
    EXPECT_FALSE(fs::exists(fresh)) << "partial folder left";
  }
  {
    fs::create_directories(old / "run1");
    touch(old / "run1" / "pdf.svg");  // from an earlier, complete run
    const auto s = interrupt({"analyze", "pdf", fifo.string(), "-o", old.string()}, dir, SIGINT, [&](pid_t pid) {
      touch(old / "run1" / ("pdf.png.tmp-" + std::to_string(pid)));
    });
    EXPECT_EQ(s.code, 130) << s.err;
    EXPECT_EQ(entries(old), (std::vector<std::string>{"run1", "run1/pdf.svg"}));
  }
}

// What SIGKILL leaves is found by name and a process id that no longer runs; a running
// process's temporaries are never listed.
TEST(CliInterrupt, StaleTemporariesAreListedAndRemoved) {
  const fs::path dir = ect::test::fresh_output_dir("cli_stale_temporaries");
  // A process id that has ended: a child that exited and was reaped.
  pid_t gone = 0;
  {
    std::vector<char*> argv = {const_cast<char*>("true"), nullptr};
    ASSERT_EQ(posix_spawnp(&gone, "true", nullptr, nullptr, argv.data(), environ), 0);
    int status = 0;
    waitpid(gone, &status, 0);
  }
  const std::string g = std::to_string(gone), me = std::to_string(::getpid());
  fs::create_directories(dir / "sub" / ("analysis.tmp-" + g));
  touch(dir / "sub" / ("analysis.tmp-" + g) / "pdf.png");
  touch(dir / ("S.h5.tmp-" + g));
  touch(dir / ("t.h5.tmp-" + g + "-0"));
  touch(dir / (".run.h5.synth-" + g));
  touch(dir / ("mine.h5.tmp-" + me));     // this process runs: not stale
  touch(dir / "notes.tmp-draft.txt");     // no process id: not a temporary
  const auto list = ect::test::run_ect("check --stale-temporaries " + dir.string() + " --json");
  EXPECT_EQ(list.code, 3) << list.err;
  const auto j = nlohmann::json::parse(list.out);
  std::vector<std::string> listed;
  for (const auto& t : j["temporaries"]) {
    listed.push_back(fs::path(t["path"].get<std::string>()).filename().string());
    EXPECT_EQ(t["pid"], gone);
  }
  EXPECT_EQ(listed, (std::vector<std::string>{".run.h5.synth-" + g, "S.h5.tmp-" + g, "analysis.tmp-" + g,
                                              "t.h5.tmp-" + g + "-0"}));
  const auto removed = ect::test::run_ect("check --stale-temporaries " + dir.string() + " --remove");
  EXPECT_EQ(removed.code, 0) << removed.err;
  EXPECT_NE(removed.out.find("4 stale temporaries"), std::string::npos) << removed.out;
  EXPECT_EQ(entries(dir), (std::vector<std::string>{"mine.h5.tmp-" + me, "notes.tmp-draft.txt", "sub"}));
  EXPECT_EQ(ect::test::run_ect("check --stale-temporaries " + dir.string()).code, 0);
  EXPECT_EQ(ect::test::run_ect("check " + (dir / "S.h5").string() + " --remove").code, 1);
}
