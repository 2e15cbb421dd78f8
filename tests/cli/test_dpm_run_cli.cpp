// `ect dpm run` and `ect dpm verify`: the CLI's file equals the library's run, an interrupted run
// leaves no output and a checkpoint that restarts, bad input is one line on stderr, and the
// verification table is the library's.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/dpm/run.hpp"
#include "ect/sim/dpm/verification.hpp"
#include "support/support.hpp"

using namespace ect::sim::dpm;
namespace fs = std::filesystem;


TEST(CliDpmRun, FileEqualsTheLibraryRun) {
  const auto dir = ect::test::fresh_output_dir("cli_dpm_run");
  const DpmScene scene = ect::test::small_dpm_scene(0.01);
  write_scene(scene, (dir / "s.toml").string());
  const auto r = ect::test::run_ect("dpm run " + (dir / "s.toml").string() + " -o " + (dir / "cli.h5").string() +
                                    " --float64 --threads 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["run"]["frames"].get<long>(), 2);
  DpmRunOptions o;
  o.output_path = (dir / "lib.h5").string();
  o.float64 = true;
  run_dpm(read_scene((dir / "s.toml").string()), o);
  const auto a = ect::io::read_simulation_file((dir / "cli.h5").string());
  const auto b = ect::io::read_simulation_file(o.output_path);
  EXPECT_EQ(a.porosity, b.porosity);
  EXPECT_EQ(a.p_bottom_pa, b.p_bottom_pa);
  EXPECT_EQ(a.header.scene_hash, b.header.scene_hash);
  EXPECT_EQ(a.header.scene_text, b.header.scene_text);
  EXPECT_TRUE(r.err.empty()) << r.err;  // no progress line into a pipe
}

TEST(CliDpmRun, InterruptLeavesNoOutputAndACheckpointThatRestarts) {
  const auto dir = ect::test::fresh_output_dir("cli_dpm_interrupt");
  DpmScene scene = preset_scene(ScenePreset::kCi, 1.0);  // minutes to the end: the signal comes first
  // (sent once the first checkpoint exists, so the test does not depend on the machine's speed)
  write_scene(scene, (dir / "ci.toml").string());
  const std::string out = (dir / "run.h5").string(), ck = out + ".checkpoint";
  // SIGTERM to the running command (a background job of a non-interactive shell ignores SIGINT
  // until the program installs its own handler, which ect does; TERM avoids depending on it).
  const std::string err = (dir / "stderr").string();
  const std::string cmd = "sh -c '" + ect::test::ect_program() + " dpm run " + (dir / "ci.toml").string() + " -o " +
                          out + " --threads 1 --checkpoint-every 0.001 2>" + err +
                          " & pid=$!; i=0; while [ ! -f " + ck + " ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i+1)); done;"
                          " sleep 0.5; kill -TERM $pid; wait $pid'";
  const int status = std::system(cmd.c_str());
  ect::test::CommandResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.err = ect::test::read_text(err);
  EXPECT_EQ(r.code, 143) << r.err;
  EXPECT_NE(r.err.find("interrupted"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  ASSERT_TRUE(fs::exists(ck)) << "no checkpoint within 60 s";
  EXPECT_FALSE(fs::exists(ck + ".tmp"));
  // The checkpoint restarts (to an end time it has already passed: the file holds its samples).
  const auto again = ect::test::run_ect("dpm run " + (dir / "ci.toml").string() + " -o " + out + " --restart " + ck +
                                        " --end-time 0.0001 --json");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_GT(nlohmann::json::parse(again.out)["run"]["restarted_from_s"].get<double>(), 0.0);
  EXPECT_EQ(ect::test::run_ect("check " + out).code, 0);
}

TEST(CliDpmRun, BadInputIsOneLineAndNoOutput) {
  const auto dir = ect::test::fresh_output_dir("cli_dpm_run_bad");
  const std::string scene = (dir / "s.toml").string();
  write_scene(ect::test::small_dpm_scene(0.01), scene);
  {
    const auto r = ect::test::run_ect("dpm run " + scene + " -o " + scene);
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("refusing to overwrite an input"), std::string::npos) << r.err;
  }
  {
    std::string text = ect::test::read_text(scene);
    text += "\n[extra]\nkey = 1\n";
    const std::string bad = (dir / "bad.toml").string();
    std::FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    const auto r = ect::test::run_ect("dpm run " + bad + " -o " + (dir / "x.h5").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("extra"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "x.h5"));
  }
  {
    const auto r = ect::test::run_ect("dpm run " + scene + " -o " + (dir / "y.h5").string() + " --checkpoint-every -1");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("checkpoint_every_s"), std::string::npos) << r.err;
  }
}

TEST(CliDpmVerify, QuickTableEqualsTheLibrary) {
  const auto r = ect::test::run_ect("dpm verify --quick --threads 2 --json");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["passed"].get<bool>());
  VerificationOptions o;
  o.quick = true;
  const auto rows = run_verification(o);
  ASSERT_EQ(j["rows"].size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(j["rows"][k]["check"].get<std::string>(), rows[k].name);
    EXPECT_EQ(j["rows"][k]["measured"].get<double>(), rows[k].measured) << rows[k].name;  // threads: same bits
  }
}
