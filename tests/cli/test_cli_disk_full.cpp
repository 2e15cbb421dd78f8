// A full disk (or a file-size limit) while `ect` writes: the system's reason on one
// line, exit 1 (never a crash at exit: HDF5's exit handler used to close again a file
// whose close had failed, SIGSEGV), and no output or temporary left behind.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSrc = ECT_SOURCE_DIR;

struct ShellResult {
  int code = -1;
  std::string err;
};

// Runs `script` with bash; stderr of the whole script in err.
ShellResult bash(const std::string& script, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = "bash -c '" + script + "' 2>" + err.string();
  const int status = std::system(cmd.c_str());
  ShellResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.err = ect::test::read_text(err);
  return r;
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

class CliDiskFull : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("ect-disk-full-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

// bash: a 64 kB file-size limit (SIGXFSZ ignored, so write() fails with EFBIG).
std::string limited(const std::string& ect_args) {
  return "trap \"\" XFSZ; ulimit -f 64; " + ect::test::ect_program() + " " + ect_args + " >/dev/null";
}

}  // namespace

TEST_F(CliDiskFull, SensitivityReportsTheReasonAndExitsCleanly) {
  const ShellResult r = bash(limited("sensitivity " + kSrc + "/sensors/pvc300-12e.toml --spacing-mm 6 -o " +
                             (dir_ / "out/S.h5").string()),
                     dir_);
  EXPECT_EQ(r.code, 1) << r.err;  // 139 = SIGSEGV at exit before
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("not writable"), std::string::npos) << r.err;
  EXPECT_TRUE(entries(dir_ / "out").empty()) << "left behind: " << entries(dir_ / "out").front();
}

TEST_F(CliDiskFull, SynthWritesAllOutputsOrNone) {
  const ShellResult r = bash(limited("synth --sensor " + kSrc + "/sensors/pvc300-12e.toml -o " + (dir_ / "out").string() +
                             " --packed-start 1 --ramp 0.5 --bubbling 3 --packed-end 1 --spacing-mm 6 --shapes 2"),
                     dir_);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_TRUE(entries(dir_ / "out").empty()) << "left behind: " << entries(dir_ / "out").front();
}

// A real ENOSPC: a 256 kB tmpfs in a user and mount namespace (needs unprivileged user
// namespaces; skipped where the kernel or the container forbids them).
TEST_F(CliDiskFull, NoSpaceLeftOnDeviceIsNamed) {
  const fs::path mnt = dir_ / "mnt";
  fs::create_directories(mnt);
  if (bash("unshare --user --map-root-user --mount true", dir_).code != 0)
    GTEST_SKIP() << "no unprivileged user namespaces here: cannot mount a small tmpfs";
  const ShellResult r = bash("unshare --user --map-root-user --mount sh -c \"mount -t tmpfs -o size=256k none " + mnt.string() +
                         " && " + ect::test::ect_program() + " sensitivity " + kSrc +
                         "/sensors/pvc300-12e.toml --spacing-mm 6 -o " + mnt.string() +
                         "/S.h5 >/dev/null; echo exit=\\$? >&2; echo left: >&2; ls -A " + mnt.string() + " >&2\"",
                     dir_);
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("exit=1\nleft:\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.substr(r.err.find("left:\n") + 6), "") << "left behind on the tmpfs: " << r.err;
}
