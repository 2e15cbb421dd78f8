// `ect analyze bubbles|pressure|granular|mixing|pdf` on a real small DPM run: each JSON equals
// the library's analysis with the same options (CLI = library), the documented files are
// written, and a simulation analysis refuses a tomogram (and the reverse) in one line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "analysis/synthetic.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/sim/analytics/simulation_analytics.hpp"
#include "ect/sim/dpm/run.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
namespace an = ect::sim::analytics;
using nlohmann::json;

namespace {

struct Files {
  fs::path dir;
  std::string run, tomo;
};

// One small DPM run (400 particles, 0.05 s: 10 frames, 25 pressure samples, 5 snapshots).
const Files& files() {
  static const Files f = [] {
    Files x;
    x.dir = ect::test::fresh_output_dir(std::string("cli_analyze_sim_") +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    x.run = (x.dir / "run.h5").string();
    x.tomo = (x.dir / "tomo.h5").string();
    ect::sim::dpm::DpmRunOptions o;
    o.output_path = x.run;
    o.threads = 1;
    ect::sim::dpm::run_dpm(ect::test::small_dpm_scene(0.05), o);
    ect::io::write_tomogram(x.tomo, ect::test::make_tomogram(10, 1, [](int, int, long) { return 0.5f; }));
    return x;
  }();
  return f;
}

std::string q(const std::string& s) { return "'" + s + "'"; }

json run_json(const std::string& args) {
  const auto r = ect::test::run_ect(args + " --json");
  EXPECT_EQ(r.code, 0) << r.err;
  if (r.code != 0) return json::object();
  json j = json::parse(r.out);
  j.erase("files");
  return j;
}

}  // namespace

TEST(CliAnalyzeSimulation, EachAnalysisEqualsTheLibrary) {
  const Files& f = files();
  an::SimulationAnalysisOptions o;
  o.window = "0.02:";
  o.pressure.welch.segment_length = 16;
  o.mixing_windows = 2;
  for (const auto kind : {an::SimulationAnalysisKind::kBubbles, an::SimulationAnalysisKind::kPressure,
                          an::SimulationAnalysisKind::kGranular, an::SimulationAnalysisKind::kMixing}) {
    const std::string name = an::to_string(kind);
    SCOPED_TRACE(name);
    const fs::path out = f.dir / name;
    std::string extra;
    if (kind == an::SimulationAnalysisKind::kPressure) extra = " --segment-length 16";
    if (kind == an::SimulationAnalysisKind::kMixing) extra = " --windows 2";
    json cli = run_json("analyze " + name + " " + q(f.run) + " --window 0.02: -o " + q(out.string()) + extra);
    json lib = an::analyse_simulation(kind, f.run, o).summary;
    EXPECT_EQ(cli["ok"], true);  // the CLI's status (docs/cli.md); the rest is the library's summary
    cli.erase("ok");
    EXPECT_EQ(cli, lib);
    EXPECT_TRUE(fs::exists(out / "analysis.json"));
    EXPECT_EQ(cli["window_s"]["begin_s"], 0.02);
  }
  // Known facts of the run: pressure samples every 2 ms from 0.02 s; granular samples exist.
  const json p = an::analyse_simulation(an::SimulationAnalysisKind::kPressure, f.run, o).summary;
  EXPECT_NEAR(p["sample_interval_s"].get<double>(), 0.002, 1e-9);
  EXPECT_GT(p["mean_pa"].get<double>(), 0.0);  // the bed's weight
  const json g = an::analyse_simulation(an::SimulationAnalysisKind::kGranular, f.run, o).summary;
  EXPECT_GT(g["cell_samples"].get<long>(), 0);
  const double ax = g["anisotropy_x"], ay = g["anisotropy_y"], az = g["anisotropy_z"];
  EXPECT_NEAR(ax + ay + az, 3.0, 1e-9);
  for (const char* name : {"bubbles.csv", "bubble_velocities.csv", "bubble_size_pdf.csv"})
    EXPECT_TRUE(fs::exists(f.dir / "bubbles" / name)) << name;
  EXPECT_TRUE(fs::exists(f.dir / "mixing" / "mixing_indices.csv"));
  EXPECT_TRUE(fs::exists(f.dir / "pressure" / "pressure_welch.csv"));
  for (const char* name : {"pressure_spectrum.png", "pressure_spectrum.svg"})
    EXPECT_TRUE(fs::exists(f.dir / "pressure" / name)) << name;
  EXPECT_TRUE(fs::exists(f.dir / "granular" / "granular_theta_distribution.png"));
}

TEST(CliAnalyzeSimulation, PdfOfASimulationFileIsTheBedCellPdf) {
  const Files& f = files();
  const json cli = run_json("analyze pdf " + q(f.run) + " -o " + q((f.dir / "pdf").string()));
  ASSERT_EQ(cli["runs"].size(), 1u);
  EXPECT_EQ(cli["kind"], "simulation");
  const json pdf = cli["runs"][0]["pdf"];
  EXPECT_EQ(pdf["bin_width"], 0.01);
  EXPECT_GT(pdf["total_count"].get<long>(), 0);
  EXPECT_TRUE(fs::exists(f.dir / "pdf" / "pdf_run.csv"));
}

TEST(CliAnalyzeSimulation, FileKindsAreKeptApartInOneLine) {
  const Files& f = files();
  {
    const auto r = ect::test::run_ect("analyze bubbles " + q(f.tomo) + " -o " + q((f.dir / "x1").string()));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("is a tomogram file; bubbles analyses simulation files"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  {
    const auto r = ect::test::run_ect("analyze radial " + q(f.run) + " -o " + q((f.dir / "x2").string()));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("is a simulation file; radial analyses tomograms"), std::string::npos) << r.err;
  }
  {
    const auto r = ect::test::run_ect("analyze pdf " + q(f.run) + " " + q(f.tomo) + " -o " + q((f.dir / "x3").string()));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("mix tomogram and simulation files"), std::string::npos) << r.err;
  }
  {
    const auto r = ect::test::run_ect("analyze granular " + q(f.run) + " --window 5:6 -o " + q((f.dir / "x4").string()));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("holds none of the"), std::string::npos) << r.err;
  }
  for (const char* d : {"x1", "x2", "x3", "x4"}) EXPECT_FALSE(fs::exists(f.dir / d)) << d;
}

TEST(CliAnalyzeSimulation, AllOnSimulationFilesWritesEachRunAndTheSeries) {
  const Files& f = files();
  const fs::path out = f.dir / "all";
  const json cli = run_json("analyze all " + q(f.run) + " " + q(f.run) + " --label p1 --label p2 -o " + q(out.string()));
  ASSERT_EQ(cli["runs"].size(), 2u);
  EXPECT_EQ(cli["kind"], "simulation");
  EXPECT_EQ(cli["runs"][1]["label"], "p2");
  EXPECT_EQ(cli["runs"][0]["pressure_bar"], 1.0);
  // Each run's analysis is the library's single analysis with the same (default) options.
  const json lib = an::analyse_simulation(an::SimulationAnalysisKind::kPressure, f.run, {}).summary;
  EXPECT_EQ(cli["runs"][0]["pressure"], lib);
  const std::string table = ect::test::read_text(out / "series" / "series.csv");
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 3) << table;  // header + 2 runs
  EXPECT_TRUE(fs::exists(out / "series" / "series_dp_std.png"));
  EXPECT_TRUE(fs::exists(out / "p2" / "granular" / "granular_theta_classes.csv"));
  const auto r = ect::test::run_ect("analyze all " + q(f.run) + " " + q(f.tomo) + " -o " + q((f.dir / "x5").string()));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("mix tomogram and simulation files"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(f.dir / "x5"));
}
