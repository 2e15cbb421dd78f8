// The CLI tests leave nothing in the temporary directory: their shared scratch folders
// (ect-cli-data-<pid>, ect-test-run-<pid>, ect-cli-analyze-<pid>) are removed when the
// test process exits.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;

TEST(CliLeftovers, TestProcessRemovesItsScratchFolders) {
  // Another run of this test program, on one test that uses both folders.
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  std::vector<std::string> args = {
      exe, "--gtest_filter=InvariantCli.SensitivityFileEqualsLibraryResult:BadInputCliAnalyze.BadValuesLeaveNoOutputFolder"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the inner test failed";
  for (const char* prefix : {"ect-cli-data-", "ect-test-run-", "ect-cli-analyze-"}) {
    const fs::path left = fs::temp_directory_path() / (prefix + std::to_string(pid));
    EXPECT_FALSE(fs::exists(left)) << "left behind: " << left;
  }
}
