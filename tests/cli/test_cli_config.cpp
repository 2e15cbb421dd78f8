// `--config FILE` (docs/cli.md, "Config files"): options read from a TOML file give the same
// result as the same options on the command line; the command line overrides the file; unknown
// sections and keys are usage errors naming the key, in every section; the example config of the
// demo's chain names only real options.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {

using ect::test::run_ect;

std::string write_config(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace

TEST(InvariantCliConfig, OptionsFromTheFileEqualTheSameOptionsOnTheCommandLine) {
  const fs::path dir = ect::test::fresh_output_dir("cli-config-roundtrip");
  // A section of a whole-run file, with a number list, a choice, a flag and numbers in other units.
  const std::string cfg = write_config(dir, "run.toml",
                                       "[umf]\n"
                                       "particles = \"glass\"\n"
                                       "pressures = [1, 4, 16]\n"
                                       "reference-bar = 4\n"
                                       "correlation = \"wen-yu\"\n"
                                       "temperature-k = 300\n"
                                       "json = true\n"
                                       "\n[reconstruct]\nmethod = \"tikhonov\"\n");
  const auto line = run_ect("umf --particles glass --pressures 1,4,16 --reference-bar 4 --correlation wen-yu "
                            "--temperature-k 300 --json");
  ASSERT_EQ(line.code, 0) << line.err;
  const auto file = run_ect("umf --config " + cfg);
  ASSERT_EQ(file.code, 0) << file.err;
  EXPECT_EQ(file.out, line.out);
  const auto defaults = run_ect("umf --json");
  EXPECT_NE(defaults.out, line.out);  // the file did change something
  // The same file before the subcommand.
  EXPECT_EQ(run_ect("--config " + cfg + " umf").out, line.out);

  // The command line overrides the file.
  const auto over = run_ect("umf --config " + cfg + " --correlation ergun");
  ASSERT_EQ(over.code, 0) << over.err;
  EXPECT_EQ(nlohmann::json::parse(over.out)["correlation"], "ergun");
  EXPECT_EQ(nlohmann::json::parse(over.out)["rows"].size(), 3u);

  // Keys before any section are the reading command's own (a one-command file).
  const std::string flat = write_config(dir, "umf.toml",
                                        "particles = \"glass\"\npressures = [1, 4, 16]\nreference-bar = 4\n"
                                        "correlation = \"wen-yu\"\ntemperature-k = 300\njson = true\n");
  EXPECT_EQ(run_ect("umf --config " + flat).out, line.out);
}

TEST(InvariantCliConfig, FileWritingCommandGivesTheSameFile) {
  const fs::path dir = ect::test::fresh_output_dir("cli-config-scene");
  const std::string a = (dir / "a.toml").string(), b = (dir / "b.toml").string();
  ASSERT_EQ(run_ect("tfm scene --preset ci --pressure-bar 4 --end-time 0.5 --name x -o " + a).code, 0);
  const std::string cfg = write_config(dir, "run.toml",
                                       "[tfm.scene]\npreset = \"ci\"\npressure-bar = 4\nend-time = 0.5\n"
                                       "name = \"x\"\noutput = \"" + b + "\"\n");
  const auto r = run_ect("tfm scene --config " + cfg);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ect::test::read_text(a), ect::test::read_text(b));
  EXPECT_FALSE(ect::test::read_text(a).empty());
}

TEST(BadInputCliConfig, UnknownKeysAndSectionsAreUsageErrorsNamingThem) {
  const fs::path dir = ect::test::fresh_output_dir("cli-config-bad");
  // A misspelt key in the section of the command that runs.
  const std::string own = write_config(dir, "own.toml", "[umf]\nparticle = \"glass\"\n");
  const auto r = run_ect("umf --config " + own);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.rfind("ect umf: error: " + own + ": [umf] key 'particle' is not an option of ect umf", 0), 0u)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // ... in another command's section: refused as well, whichever command reads the file.
  const std::string other = write_config(dir, "other.toml", "[umf]\nparticles = \"glass\"\n[reconstruct]\nmethd = 1\n");
  const auto o = run_ect("umf --config " + other + " --json");
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("[reconstruct] key 'methd' is not an option of ect reconstruct"), std::string::npos) << o.err;
  EXPECT_EQ(nlohmann::json::parse(o.out)["exit_code"], 2);
  // An unknown section.
  const std::string section = write_config(dir, "section.toml", "[reconstruc]\nmethod = \"lbp\"\n");
  const auto s = run_ect("umf --config " + section);
  EXPECT_EQ(s.code, 2);
  EXPECT_NE(s.err.find("[reconstruc] is not a subcommand of ect"), std::string::npos) << s.err;
  // Values are checked as on the command line.
  const std::string value = write_config(dir, "value.toml", "[umf]\nparticles = \"glas\"\n");
  const auto v = run_ect("umf --config " + value);
  EXPECT_EQ(v.code, 2);
  EXPECT_NE(v.err.find("--particles 'glas' is not one of"), std::string::npos) << v.err;
  // A missing file.
  const auto missing = run_ect("umf --config " + (dir / "none.toml").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("none.toml"), std::string::npos) << missing.err;
}

// The example of docs/cli.md: every key of every section names an option of its subcommand (the
// check runs whichever command reads the file), and each section parses for its own command.
TEST(InvariantCliConfig, ExampleConfigOfTheDemoChainNamesOnlyRealOptions) {
  const std::string example = ect::test::source_path("examples/demo-run.toml");
  const auto r = run_ect("umf --config " + example + " --json");
  EXPECT_EQ(r.code, 0) << r.err;
  const std::string doc = ect::test::read_text(ect::test::source_path("docs/cli.md"));
  EXPECT_NE(doc.find("examples/demo-run.toml"), std::string::npos);
  // Its [reconstruct] section is read by reconstruct: the inputs it names do not exist here, and
  // the refusal names the first of them (the file's value, not a missing option).
  const fs::path dir = ect::test::fresh_output_dir("cli-config-example");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);  // where out/demo/ does not exist
  const auto rec = run_ect("reconstruct --config " + example);
  fs::current_path(cwd);
  EXPECT_EQ(rec.code, 2);
  EXPECT_NE(rec.err.find("out/demo/sample/run.h5"), std::string::npos) << rec.err;
}
