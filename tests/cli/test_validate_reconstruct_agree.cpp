// `ect validate` and `ect reconstruct` reach the drift verdict through the same
// preparation (pipeline::prepare_run), so they must give the same verdict (exit code)
// and the same figures (the validation report, bit for bit) on passing, failing and
// edge-case runs: median filter on, a run at another temperature and pressure than the
// calibration, other criterion and threshold, packing fraction given, and a sensitivity
// file with a broken gas derivative (both refuse with the same message). A sensitivity
// without any gas derivative cannot be written to a file; that case is covered in
// tests/pipeline/test_prepare_run.cpp.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ect/calibration/build.hpp"
#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "ect/sim/synthetic_recording.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
using namespace ect;

namespace {

const std::string kEct = ect::test::ect_program();

using Result = ect::test::CommandResult;
std::string slurp(const fs::path& p) { return ect::test::read_text(p); }

Result ect_run(const std::string& args) { return ect::test::run_ect(args); }

// Short synthetic runs (FD capacitances, 6 mm mesh), their calibration and sensitivity
// files, written once per test binary.
struct Files {
  fs::path dir;
  std::string s, s_nan, cal, pass, fail, warm, warm_fail;
  Files() {
    dir = fs::temp_directory_path() / ("ect-agree-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const auto sensor = geometry::load_sensor(std::string(ECT_SOURCE_DIR) + "/sensors/pvc300-12e.toml");
    sensitivity::SensitivityOptions so;
    so.mesh.spacing_m = 6e-3;
    auto sm = sensitivity::build_sensitivity(sensor, so);
    s = (dir / "s.h5").string();
    io::write_sensitivity(s, sm);
    sm.gas_derivative[3] = std::numeric_limits<double>::quiet_NaN();  // a broken sensitivity file
    s_nan = (dir / "s-nan.h5").string();
    io::write_sensitivity(s_nan, sm);

    auto short_run = [](double drift) {
      sim::SyntheticRunOptions o = ect::test::short_synthetic_run(drift, 2);
      o.jump_fraction = 0.0;
      return o;
    };
    const auto ok = sim::make_synthetic_run(sensor, short_run(0.015));
    const auto drifted = sim::make_synthetic_run(sensor, short_run(0.2));
    cal = (dir / "cal.h5").string();
    io::write_calibration(cal, calibration::calibration_from_recordings(ok.empty, ok.full));
    pass = (dir / "pass.h5").string();
    fail = (dir / "fail.h5").string();
    io::write_recording(pass, ok.run);
    io::write_recording(fail, drifted.run);
    // The same runs at 330 K and 3 bar (the calibration is at 1 bar, 293.15 K): the
    // calibration is moved to the run's pressure at the run's temperature.
    auto warm_rec = [](data::Recording r) {
      r.conditions.temperature_k = 330.0;
      r.conditions.pressure_pa = 3.0e5;
      return r;
    };
    warm = (dir / "warm.h5").string();
    warm_fail = (dir / "warm-fail.h5").string();
    io::write_recording(warm, warm_rec(ok.run));
    io::write_recording(warm_fail, warm_rec(drifted.run));
  }
  ~Files() { fs::remove_all(dir); }
};

const Files& files() {
  static const Files f;
  return f;
}

// The validation report of each command (validate: its --json without the notes;
// reconstruct: "validation" of the summary, or the report printed on refusal).
struct Verdicts {
  Result validate, reconstruct;
  nlohmann::json validate_report, reconstruct_report;
  std::vector<std::string> validate_notes, reconstruct_notes;
};

Verdicts both(const std::string& recording, const std::string& sensitivity, const std::string& options) {
  const auto& f = files();
  Verdicts v;
  v.validate = ect_run("validate " + recording + " --calibration " + f.cal + " --sensitivity " + sensitivity + " " +
                       options + " --json");
  const std::string tomo = (f.dir / "t.h5").string();
  v.reconstruct = ect_run("reconstruct " + recording + " --sensitivity " + sensitivity + " --calibration " + f.cal +
                          " -o " + tomo + " " + options + " --json");
  fs::remove(tomo);
  // The CLI's status fields ("ok", and "exit_code" on failure; docs/cli.md) are checked here
  // and left out of the reports, which must agree between the two commands.
  auto without_status = [](nlohmann::json j, int code) {
    EXPECT_EQ(j["ok"], code == 0) << j.dump(1);
    j.erase("ok");
    if (code != 0) {
      EXPECT_EQ(j["exit_code"], code);
      j.erase("exit_code");
    }
    return j;
  };
  if (v.validate.code == 0 || v.validate.code == 3) {
    v.validate_report = without_status(nlohmann::json::parse(v.validate.out), v.validate.code);
    v.validate_notes = v.validate_report["notes"].get<std::vector<std::string>>();
    v.validate_report.erase("notes");
  }
  if (v.reconstruct.code == 0) {
    const auto j = nlohmann::json::parse(v.reconstruct.out);
    v.reconstruct_report = j["validation"];
    v.reconstruct_notes = j["notes"].get<std::vector<std::string>>();
  } else if (v.reconstruct.code == 3) {
    v.reconstruct_report = without_status(nlohmann::json::parse(v.reconstruct.out), 3);
  }
  return v;
}

void expect_same(const Verdicts& v, int expected_code) {
  EXPECT_EQ(v.validate.code, expected_code) << v.validate.err;
  EXPECT_EQ(v.reconstruct.code, v.validate.code) << v.reconstruct.err;
  ASSERT_FALSE(v.validate_report.is_null()) << v.validate.err;
  EXPECT_EQ(v.validate_report, v.reconstruct_report) << "validate:\n"
                                                     << v.validate_report.dump(1) << "\nreconstruct:\n"
                                                     << v.reconstruct_report.dump(1);
  EXPECT_EQ(v.validate_report["passed"], expected_code == 0);
  // The preparation's notes (median, pressure) open reconstruct's notes.
  if (v.reconstruct.code == 0) {
    ASSERT_LE(v.validate_notes.size(), v.reconstruct_notes.size());
    for (std::size_t i = 0; i < v.validate_notes.size(); ++i) EXPECT_EQ(v.validate_notes[i], v.reconstruct_notes[i]);
  }
}

bool mentions(const std::vector<std::string>& notes, const std::string& text) {
  for (const auto& n : notes)
    if (n.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(InvariantCliAgree, PassingAndFailingRunsGiveTheSameVerdictAndFigures) {
  const auto& f = files();
  {
    SCOPED_TRACE("pass");
    expect_same(both(f.pass, f.s, ""), 0);
  }
  {
    SCOPED_TRACE("fail");
    expect_same(both(f.fail, f.s, ""), 3);
  }
}

TEST(InvariantCliAgree, MedianFilteredRunsAgree) {
  const auto& f = files();
  const auto on = both(f.pass, f.s, "--median 5");
  {
    SCOPED_TRACE("pass, median 5 decimate");
    expect_same(on, 0);
    EXPECT_TRUE(mentions(on.validate_notes, "median over 5 frames"));
  }
  {
    SCOPED_TRACE("fail, median 5 sliding");
    expect_same(both(f.fail, f.s, "--median 5 --median-mode sliding"), 3);
  }
  // The filter changes the figures, so agreeing on them is not trivial.
  const auto off = both(f.pass, f.s, "");
  EXPECT_NE(on.validate_report["planes"][0]["max_abs_delta"], off.validate_report["planes"][0]["max_abs_delta"]);
  EXPECT_NE(on.validate_report["start_frames"], off.validate_report["start_frames"]);
}

TEST(InvariantCliAgree, RunAtAnotherTemperatureAndPressureAgrees) {
  const auto& f = files();
  const auto warm = both(f.warm, f.s, "");
  {
    SCOPED_TRACE("pass, 330 K, 3 bar");
    expect_same(warm, 0);
    EXPECT_TRUE(mentions(warm.validate_notes, "calibration moved from 1 bar to the run's 3 bar"));
  }
  {
    SCOPED_TRACE("fail, 330 K, 3 bar");
    expect_same(both(f.warm_fail, f.s, ""), 3);
  }
  {
    SCOPED_TRACE("packing fraction given");
    expect_same(both(f.warm, f.s, "--packing 0.55"), 0);
  }
  // The pressure correction changes the figures against the uncorrected run.
  const auto cold = both(f.pass, f.s, "");
  EXPECT_NE(warm.validate_report["planes"][0]["start_offset"], cold.validate_report["planes"][0]["start_offset"]);
}

TEST(InvariantCliAgree, OtherCriterionAndThresholdAgree) {
  const auto& f = files();
  const auto pass = both(f.pass, f.s, "");
  ASSERT_FALSE(pass.validate_report.is_null());
  // A threshold just below the pass run's largest pair change fails it under pair-max.
  double worst = 0.0;
  for (const auto& p : pass.validate_report["planes"]) worst = std::max(worst, p["max_abs_delta"].get<double>());
  char below[32];
  std::snprintf(below, sizeof below, "%.6g", worst * 0.9);
  {
    SCOPED_TRACE("pair-max, threshold below the worst pair");
    expect_same(both(f.pass, f.s, std::string("--criterion pair-max --threshold ") + below), 3);
  }
  {
    SCOPED_TRACE("pair-max, threshold 1");
    expect_same(both(f.fail, f.s, "--criterion pair-max --threshold 1"), 0);
  }
}

TEST(BadInputCliAgree, BrokenGasDerivativeIsRefusedAlikeByBoth) {
  // A sensitivity file with a non-finite dC/deps_gas: both commands refuse it with the
  // same one-line message and exit code 1, whether or not the pressures differ.
  const auto& f = files();
  for (const std::string& rec : {f.warm, f.pass}) {
    SCOPED_TRACE(rec);
    const auto v = both(rec, f.s_nan, "");
    EXPECT_EQ(v.validate.code, 1) << v.validate.out;
    EXPECT_EQ(v.reconstruct.code, 1) << v.reconstruct.out;
    EXPECT_NE(v.validate.err.find("gas_derivative: element 3 = nan"), std::string::npos) << v.validate.err;
    auto message = [](const std::string& err) {
      const auto at = err.find(": error: ");
      return at == std::string::npos ? "(no error line) " + err : err.substr(at);
    };
    EXPECT_EQ(message(v.validate.err), message(v.reconstruct.err));
  }
}

// A channel stuck at 1 nF used to pass `ect validate` (the start offset was printed, not
// judged). It fails now, naming the pair and the limit; `ect reconstruct` refuses it (a
// dead channel) and images the run with the pair left out under --exclude-dead.
TEST(BadInputCliAgree, StuckChannelFailsValidateAndIsExcludedOnRequest) {
  const auto& f = files();
  auto rec = io::read_recording(f.pass);
  rec.planes[0].capacitance.row(4).setConstant(1e-9);  // pair index 4 = (1,6)
  const std::string stuck = (f.dir / "stuck.h5").string();
  io::write_recording(stuck, rec);
  const auto v = ect_run("validate " + stuck + " --calibration " + f.cal);
  EXPECT_EQ(v.code, 3) << v.out << v.err;
  EXPECT_NE(v.out.find("plane P1, pair (1,6)"), std::string::npos) << v.out;
  EXPECT_NE(v.out.find("limit 0.5"), std::string::npos) << v.out;
  EXPECT_EQ(ect_run("validate " + f.pass + " --calibration " + f.cal).code, 0);  // the normal run passes
  // It is saturated as well (1 nF is far beyond C_H); with both judgements off it passes.
  EXPECT_NE(v.out.find("packed-bed frames saturated"), std::string::npos) << v.out;
  const auto off = ect_run("validate " + stuck + " --calibration " + f.cal +
                           " --start-offset-limit inf --saturation-span inf");
  EXPECT_EQ(off.code, 0) << off.out << off.err;

  const std::string tomo = (f.dir / "stuck-t.h5").string();
  const std::string common = "reconstruct " + stuck + " --sensitivity " + f.s + " --calibration " + f.cal + " -o " + tomo;
  const auto refused = ect_run(common);
  EXPECT_EQ(refused.code, 1) << refused.err;
  EXPECT_NE(refused.err.find("dead (constant) pair(s) (1,6)"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--exclude-dead"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(tomo));
  const auto excluded = ect_run(common + " --exclude-dead --json");
  ASSERT_EQ(excluded.code, 0) << excluded.err;
  const auto j = nlohmann::json::parse(excluded.out);
  EXPECT_EQ(j["planes"][0]["excluded_pairs"], nlohmann::json::array({4}));
  EXPECT_EQ(j["planes"][1]["excluded_pairs"], nlohmann::json::array());
  EXPECT_EQ(j["validation"]["passed"], true);  // judged without the excluded pair
  EXPECT_EQ(j["planes"][0]["flagged_frames"], 0);
  const auto t = io::read_tomogram(tomo);
  EXPECT_NE(t.parameters_json.find(R"x("dead_pairs_excluded":{"P1":["(1,6)"]})x"), std::string::npos)
      << t.parameters_json;
  fs::remove(tomo);
  fs::remove(stuck);
}
