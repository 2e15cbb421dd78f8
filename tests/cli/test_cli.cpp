// CLI = library, exit codes and bad input, by running the real `ect` binary.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kEct = ect::test::ect_program();
const std::string kSrc = ECT_SOURCE_DIR;

using Result = ect::test::CommandResult;
Result run(const std::string& args) { return ect::test::run_ect(args); }

// Shared by the tests of this process; removed when the process exits.
fs::path scratch() {
  struct RemovedAtExit {
    fs::path dir;
    ~RemovedAtExit() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  };
  static const RemovedAtExit scratch{[] {
    fs::path d = fs::temp_directory_path() / ("ect-cli-data-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }()};
  return scratch.dir;
}
}  // namespace

TEST(InvariantCli, SensitivityFileEqualsLibraryResult) {
  const std::string out = (scratch() / "s.h5").string();
  const auto r = run("sensitivity " + kSrc + "/sensors/pvc300-12e.toml --spacing-mm 6 -o " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto file = ect::io::read_sensitivity(out);
  ect::sensitivity::SensitivityOptions opt;
  opt.mesh.spacing_m = 6e-3;
  const auto lib = ect::sensitivity::build_sensitivity(ect::geometry::load_sensor(kSrc + "/sensors/pvc300-12e.toml"), opt);
  EXPECT_EQ((file.raw - lib.raw).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((file.normalised - lib.normalised).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(file.sensor.source_sha256, lib.sensor.source_sha256);
}

// The extrapolated mode: the file equals the library's result, the JSON carries the error estimate,
// and --check (which verifies one mesh) is refused before anything is written.
TEST(InvariantCli, ExtrapolatedSensitivityFileEqualsLibraryAndReportsItsEstimate) {
  const std::string out = (scratch() / "sx.h5").string();
  const std::string sensor = kSrc + "/sensors/pvc300-12e.toml";
  const auto r = run("sensitivity " + sensor + " --extrapolate --base-spacing-mm 24 --accuracy 0.05 --json -o " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"estimated_error\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"accuracy_met\": true"), std::string::npos) << r.out;
  const auto file = ect::io::read_sensitivity(out);
  ect::sensitivity::SensitivityOptions opt;
  opt.extrapolation.enabled = true;
  opt.extrapolation.base_spacing_m = 24e-3;
  opt.extrapolation.accuracy = 0.05;
  const auto lib = ect::sensitivity::build_sensitivity(ect::geometry::load_sensor(sensor), opt);
  EXPECT_EQ((file.pair_empty - lib.pair_empty).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((file.raw - lib.raw).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(file.resolution.refinement, 4);  // the finest level
  EXPECT_DOUBLE_EQ(file.resolution.spacing_m, 24e-3);
  const std::string refused = (scratch() / "sc.h5").string();
  const auto c = run("sensitivity " + sensor + " --extrapolate --check 16:16 -o " + refused);
  EXPECT_EQ(c.code, 1);
  EXPECT_NE(c.err.find("--check with --extrapolate"), std::string::npos) << c.err;
  EXPECT_FALSE(fs::exists(refused));
}

TEST(InvariantCli, MainJobPassesAndDriftedRunIsRefused) {
  const fs::path d = scratch();
  const std::string s = (d / "s.h5").string();
  if (!fs::exists(s)) ASSERT_EQ(run("sensitivity " + kSrc + "/sensors/pvc300-12e.toml --spacing-mm 6 -o " + s).code, 0);
  const std::string shortrun = " --packed-start 1 --ramp 0.5 --bubbling 3 --packed-end 1 --spacing-mm 6 --shapes 2";
  ASSERT_EQ(run("synth --sensor " + kSrc + "/sensors/pvc300-12e.toml -o " + (d / "ok").string() + shortrun).code, 0);
  ASSERT_EQ(run("synth --sensor " + kSrc + "/sensors/pvc300-12e.toml --drift 0.2 --jump 0 -o " +
                (d / "drifted").string() + shortrun).code, 0);
  ASSERT_EQ(run("calibrate --empty " + (d / "ok/empty.h5").string() + " --full " + (d / "ok/full.h5").string() +
                " -o " + (d / "cal.h5").string()).code, 0);
  const std::string cal = " --calibration " + (d / "cal.h5").string();
  EXPECT_EQ(run("validate " + (d / "ok/run.h5").string() + cal).code, 0);
  const auto bad = run("validate " + (d / "drifted/run.h5").string() + cal + " --json");
  EXPECT_EQ(bad.code, 3) << bad.out;
  EXPECT_NE(bad.out.find("\"passed\": false"), std::string::npos) << bad.out;

  const std::string tomo = (d / "tomo.h5").string();
  const auto ok = run("reconstruct " + (d / "ok/run.h5").string() + " --sensitivity " + s + cal + " -o " + tomo + " --json");
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("\"out_of_range_values\""), std::string::npos);
  const auto t = ect::io::read_tomogram(tomo);
  EXPECT_EQ(t.planes.size(), 2u);
  EXPECT_EQ(t.planes[0].porosity.cols(), 550);

  // CLI = library (the CLI's defaults: float32 arithmetic), and the output's
  // compression and thread count change the file size, never the images.
  ect::pipeline::ReconstructRunOptions lib_opt;
  lib_opt.reconstruction.precision = ect::reconstruct::Precision::kFloat32;
  const auto lib = ect::pipeline::reconstruct_run(ect::io::read_recording((d / "ok/run.h5").string()),
                                                  ect::io::read_sensitivity(s),
                                                  ect::io::read_calibration((d / "cal.h5").string()), lib_opt);
  const std::string raw = (d / "tomo-raw.h5").string();
  ASSERT_EQ(run("reconstruct " + (d / "ok/run.h5").string() + " --sensitivity " + s + cal + " -o " + raw +
                " --compression none --write-threads 1").code, 0);
  const auto t_raw = ect::io::read_tomogram(raw);
  EXPECT_GT(fs::file_size(raw), fs::file_size(tomo));
  for (std::size_t p = 0; p < 2; ++p)
    for (const auto* other : {&t_raw, &lib.tomogram}) {
      const auto& a = t.planes[p].porosity;
      const auto& b = other->planes[p].porosity;
      ASSERT_EQ(a.cols(), b.cols());
      long differ = 0;
      for (Eigen::Index i = 0; i < a.size(); ++i)
        if (t.mask[static_cast<std::size_t>(i % a.rows())] && a.data()[i] != b.data()[i]) ++differ;
      EXPECT_EQ(differ, 0) << "plane " << p;
      EXPECT_EQ(t.planes[p].range.out_of_range, other->planes[p].range.out_of_range);
    }

  // A drifted run is refused, nothing is written; --force images it.
  const std::string tomo2 = (d / "tomo2.h5").string();
  const auto refused = run("reconstruct " + (d / "drifted/run.h5").string() + " --sensitivity " + s + cal + " -o " + tomo2);
  EXPECT_EQ(refused.code, 3);
  EXPECT_FALSE(fs::exists(tomo2));
  EXPECT_EQ(run("reconstruct " + (d / "drifted/run.h5").string() + " --sensitivity " + s + cal + " --force -o " + tomo2).code, 0);
  EXPECT_TRUE(fs::exists(tomo2));

  // Refuses to overwrite an input.
  const auto over = run("reconstruct " + (d / "ok/run.h5").string() + " --sensitivity " + s + cal + " -o " + s);
  EXPECT_EQ(over.code, 1);
  EXPECT_NE(over.err.find("refusing to overwrite"), std::string::npos) << over.err;
}

TEST(BadInputCli, InvalidSensorGivesOneLineAndExitCode1) {
  const auto r = run("sensitivity " + kSrc + "/sensors/invalid/arcs-overlap.toml -o " + (scratch() / "x.h5").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("electrodes.span_deg = 31"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(scratch() / "x.h5"));
}

TEST(BadInputCli, UnknownOptionIsAUsageError) {
  EXPECT_EQ(run("reconstruct --no-such-option").code, 2);
}

TEST(InvariantCli, QuickBenchRunsAndWritesChartsAndTables) {
  // `ect bench --quick` is the CI form of the method study (issue 5): it must finish and
  // write CSV tables and PNG charts (the full form writes docs/benchmarks/).
  // Run from a folder without sensors/: the bundled sensors are found from the program's
  // location (install prefix or source tree), not the working directory.
  const fs::path out = scratch() / "bench";
  const fs::path elsewhere = scratch() / "elsewhere";
  fs::create_directories(elsewhere);
  const fs::path cwd = fs::current_path();
  fs::current_path(elsewhere);
  const auto r = run("bench --quick --no-report -o " + out.string());
  fs::current_path(cwd);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(elsewhere / "sensors"));
  int csv = 0, png = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (e.path().extension() == ".csv" && fs::file_size(e.path()) > 0) ++csv;
    if (e.path().extension() == ".png" && fs::file_size(e.path()) > 0) ++png;
  }
  EXPECT_GE(csv, 3);
  EXPECT_GE(png, 3);
}
