// `ect compare` by running the real binary: its JSON equals the library's comparison with
// the same options (CLI = library), it writes the documented files, and bad input gives
// one line on stderr, exit code 1 and no output.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "analysis/synthetic.hpp"
#include "comparison/synthetic_simulation.hpp"
#include "ect/comparison/compare.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
namespace cmp = ect::comparison;
using nlohmann::json;

namespace {

struct Files {
  fs::path dir;
  std::string sim, sim_no_bed, tomo, truth, late_tomo;
};

const Files& files() {
  static const Files f = [] {
    Files x;
    // One folder per test: ctest runs the tests of this file in parallel processes.
    x.dir = ect::test::fresh_output_dir(std::string("cli_compare_") +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    x.sim = (x.dir / "sim.h5").string();
    x.sim_no_bed = (x.dir / "sim_no_bed.h5").string();
    x.tomo = (x.dir / "tomo.h5").string();
    x.truth = (x.dir / "truth.h5").string();
    x.late_tomo = (x.dir / "late.h5").string();
    ect::io::write_simulation_file(x.sim, ect::test::synthetic_simulation());
    ect::io::write_simulation_file(x.sim_no_bed, ect::test::synthetic_simulation(0.06, false));
    auto tomo = ect::test::make_tomogram(10, 2, [](int plane, int px, long f) {
      return px % (4 + plane) == 0 ? 1.0f : 0.455f + 0.001f * static_cast<float>(f);
    });
    ect::io::write_tomogram(x.tomo, tomo);
    ect::io::write_tomogram(x.truth, ect::test::make_tomogram(10, 2, [](int, int px, long) {
                              return px % 6 == 0 ? 1.0f : 0.405f;
                            }));
    tomo.time_s.array() += 50.0;
    ect::io::write_tomogram(x.late_tomo, tomo);
    return x;
  }();
  return f;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

}  // namespace

TEST(CliCompare, JsonEqualsTheLibraryAndFilesAreWritten) {
  const Files& f = files();
  const fs::path out = f.dir / "out";
  const auto r = ect::test::run_ect("compare " + q(f.tomo) + " --sim " + q(f.sim) + " --truth " + q(f.truth) +
                                    " --relative-slab 0.4:0.8 --plane P2 -o " + q(out.string()) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  json cli = json::parse(r.out);
  const json files_written = cli["files"];
  cli.erase("files");
  EXPECT_EQ(cli["ok"], true);  // the CLI's status (docs/cli.md); the rest is the library's
  cli.erase("ok");
  cmp::CompareOptions o;
  o.simulation.relative_slab = "0.4:0.8";
  o.planes = {"P2"};
  const json lib = cmp::to_json(cmp::compare(f.tomo, f.sim, f.truth, o));
  EXPECT_EQ(cli, lib);
  // The slab's known answer (tests/comparison/synthetic_simulation.hpp): half the cells bubble.
  EXPECT_EQ(cli["simulation"]["pdf"]["total_count"], 7 * 32);
  EXPECT_EQ(cli["planes"].size(), 1u);
  EXPECT_EQ(cli["planes"][0]["plane"], "P2");
  for (const char* name : {"compare.json", "pdfs.csv", "features.csv", "distances.csv", "pdf_P2.png", "pdf_P2.svg",
                           "pdf_P2.csv"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  EXPECT_EQ(files_written.size(), 7u);
  const json saved = json::parse(ect::test::read_text(out / "compare.json"));
  EXPECT_EQ(saved["planes"], lib["planes"]);
  // The text form prints a table row per source.
  const auto t = ect::test::run_ect("compare " + q(f.tomo) + " --sim " + q(f.sim) + " -o " + q((f.dir / "out2").string()));
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("P1         simulation"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("P2         tomogram"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("pressure drop std 10 Pa"), std::string::npos) << t.out;
}

TEST(CliCompare, IndependentTimeAxis) {
  const Files& f = files();
  const auto r = ect::test::run_ect("compare " + q(f.late_tomo) + " --sim " + q(f.sim) +
                                    " --time-axis independent --tomogram-window 50.02:50.08 --no-sensitivity -o " +
                                    q((f.dir / "indep").string()) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["tomogram"]["frames"], json::array({2, 8}));
  EXPECT_TRUE(j["simulation"]["bed_height_sensitivity"].empty());
}

TEST(BadInputCliCompare, OneLineErrorsAndNoOutput) {
  const Files& f = files();
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {q(f.tomo) + " --sim " + q(f.sim) + " --window 5:6", "holds no frame of the simulation"},
      {q(f.tomo) + " --sim " + q(f.sim) + " --slab 0.5:0.6", "lies outside the grid's height [0, 0.1] m"},
      {q(f.late_tomo) + " --sim " + q(f.sim), "do not overlap the simulation window"},
      {q(f.tomo) + " --sim " + q(f.sim_no_bed), "/bed_height holds no samples"},
      {q(f.tomo) + " --sim " + q(f.sim) + " --slab 0:0.02 --relative-slab 0:0.5", "give one of them"},
  };
  int i = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const fs::path out = f.dir / ("bad" + std::to_string(i++));
    const auto r = ect::test::run_ect("compare " + c.args + " -o " + q(out.string()));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // A name not in the option's list is a usage error (exit code 2), naming the option.
  const fs::path out = f.dir / "bad-bed-height";
  const auto bed = ect::test::run_ect("compare " + q(f.tomo) + " --sim " + q(f.sim) + " --bed-height top -o " +
                                      q(out.string()));
  EXPECT_EQ(bed.code, 2);
  EXPECT_NE(bed.err.find("--bed-height 'top' is not one of"), std::string::npos) << bed.err;
  EXPECT_FALSE(fs::exists(out));
}
