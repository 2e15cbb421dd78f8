// The progress reporter of the long commands (cli/progress.hpp): its formatting and
// throttling with a clock the test drives, and what `ect` prints on stderr when piped,
// with --progress json and with --quiet.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ect/core/error.hpp"
#include "progress.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
using ect::cli::ProgressMode;
using ect::cli::ProgressReporter;
using ect::cli::ProgressState;

namespace {

// A reporter writing into a string, with a clock the test sets.
struct Harness {
  std::string out;
  double now = 100.0;
  ProgressReporter reporter;
  explicit Harness(ProgressMode mode)
      : reporter(mode, [this](const std::string& s) { out += s; }, [this] { return now; }) {}
};

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(nlohmann::json::parse(l));  // throws if not JSON
  return lines;
}

}  // namespace

TEST(UnitProgress, ModeNamesRoundTripAndUnknownNameIsRefused) {
  for (auto m : {ProgressMode::kAuto, ProgressMode::kBar, ProgressMode::kJson, ProgressMode::kNone})
    EXPECT_EQ(ect::cli::progress_mode_from_string(ect::cli::to_string(m)), m);
  try {
    ect::cli::progress_mode_from_string("xml");
    FAIL() << "no error";
  } catch (const ect::OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("--progress"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("auto|bar|json|none"), std::string::npos) << e.what();
  }
}

TEST(UnitProgress, AutoIsABarOnATerminalAndNothingOtherwiseQuietWins) {
  using ect::cli::resolve_progress_mode;
  EXPECT_EQ(resolve_progress_mode(ProgressMode::kAuto, false, true), ProgressMode::kBar);
  EXPECT_EQ(resolve_progress_mode(ProgressMode::kAuto, false, false), ProgressMode::kNone);
  EXPECT_EQ(resolve_progress_mode(ProgressMode::kJson, false, false), ProgressMode::kJson);
  EXPECT_EQ(resolve_progress_mode(ProgressMode::kBar, false, false), ProgressMode::kBar);
  for (auto m : {ProgressMode::kAuto, ProgressMode::kBar, ProgressMode::kJson})
    for (bool tty : {false, true}) EXPECT_EQ(resolve_progress_mode(m, true, tty), ProgressMode::kNone);
}

TEST(UnitProgress, TimeLeftIsTheLinearExtrapolation) {
  EXPECT_DOUBLE_EQ(ect::cli::estimate_time_left(0.25, 10.0), 30.0);
  EXPECT_DOUBLE_EQ(ect::cli::estimate_time_left(0.8, 4.0), 1.0);
  EXPECT_TRUE(std::isnan(ect::cli::estimate_time_left(0.0, 10.0)));
  EXPECT_EQ(ect::cli::estimate_time_left(1.0, 10.0), 0.0);
}

TEST(UnitProgress, DurationsInSecondsMinutesHours) {
  EXPECT_EQ(ect::cli::duration_text(12.4), "12 s");
  EXPECT_EQ(ect::cli::duration_text(185), "3:05");
  EXPECT_EQ(ect::cli::duration_text(3723), "1:02:03");
  EXPECT_EQ(ect::cli::duration_text(std::nan("")), "--");
}

TEST(UnitProgress, BarLineHasPercentStageBarAndTimesAndFitsItsWidth) {
  const std::string line = ect::cli::progress_bar_line({"factorisation", 0.5, 3.0, 3.0}, 79);
  EXPECT_EQ(line.substr(0, 1), "\r");
  EXPECT_EQ(line.size(), 80u) << line;  // "\r" + 79 columns
  EXPECT_NE(line.find("[ 50%] factorisation"), std::string::npos) << line;
  EXPECT_NE(line.find("|##########          |"), std::string::npos) << line;  // 10 of 20 cells
  EXPECT_NE(line.find("3 s, 3 s left"), std::string::npos) << line;
  EXPECT_EQ(line.find('\n'), std::string::npos);
  // A long stage is cut, not wrapped; 99.9 % is not shown as 100 %.
  const std::string long_line = ect::cli::progress_bar_line({std::string(200, 'x'), 0.999, 1, std::nan("")}, 60);
  EXPECT_EQ(long_line.size(), 61u);
  EXPECT_NE(long_line.find("[ 99%]"), std::string::npos) << long_line;
  EXPECT_NE(long_line.find("1 s, -- left"), std::string::npos) << long_line;
}

TEST(UnitProgress, JsonLineHasTheFourKeysAndNullForAnUnknownEta) {
  const auto j = nlohmann::json::parse(ect::cli::progress_json_line({"pairs", 0.25, 2.0, 6.0}));
  EXPECT_EQ(j.at("stage"), "pairs");
  EXPECT_DOUBLE_EQ(j.at("fraction").get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(j.at("elapsed_s").get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j.at("eta_s").get<double>(), 6.0);
  EXPECT_EQ(j.size(), 4u);
  const auto k = nlohmann::json::parse(ect::cli::progress_json_line({"mesh", 0.0, 0.0, std::nan("")}));
  EXPECT_TRUE(k.at("eta_s").is_null());
}

TEST(UnitProgress, UpdatesOfOneStageAreThrottledANewStageIsAlwaysShown) {
  Harness h(ProgressMode::kJson);
  // 2 s of updates every 1/64 s (exact in binary), then a new stage at the same instant.
  for (int k = 0; k < 128; ++k) {
    h.now = 100.0 + k / 64.0;
    h.reporter.update(k / 256.0, "solves");
  }
  h.reporter.update(0.5, "pairs");
  const auto lines = json_lines(h.out);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_LE(lines.size(), 2 * 10 + 2u);  // at most 10 per second, plus the new stage
  for (std::size_t i = 1; i + 1 < lines.size(); ++i)
    EXPECT_GE(lines[i]["elapsed_s"].get<double>() - lines[i - 1]["elapsed_s"].get<double>(),
              ProgressReporter::kMinInterval);
  EXPECT_EQ(lines.front()["stage"], "solves");
  EXPECT_EQ(lines.back()["stage"], "pairs");
  EXPECT_DOUBLE_EQ(lines.back()["elapsed_s"].get<double>(), 127 / 64.0);
}

TEST(UnitProgress, FractionNeverGoesBackAndFinishEndsAtOne) {
  Harness h(ProgressMode::kJson);
  h.reporter.update(0.6, "a");
  h.now += 1;
  h.reporter.update(0.2, "b");  // smaller: the reporter keeps 0.6
  h.now += 1;
  h.reporter.update(7.0, "c");  // clamped to 1
  h.reporter.finish();
  h.reporter.update(0.1, "after");  // ignored
  const auto lines = json_lines(h.out);
  ASSERT_EQ(lines.size(), 4u) << h.out;
  EXPECT_DOUBLE_EQ(lines[1]["fraction"].get<double>(), 0.6);
  EXPECT_DOUBLE_EQ(lines[2]["fraction"].get<double>(), 1.0);
  EXPECT_EQ(lines[3]["stage"], "done");
  EXPECT_DOUBLE_EQ(lines[3]["fraction"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(lines[3]["eta_s"].get<double>(), 0.0);
}

TEST(UnitProgress, AFailedRunEndsWithoutDoneAndNoneWritesNothing) {
  std::string out;
  {
    ProgressReporter r(ProgressMode::kJson, [&](const std::string& s) { out += s; }, [] { return 0.0; });
    r.update(0.3, "solves");
  }  // left without finish(): an error
  EXPECT_EQ(out.find("done"), std::string::npos) << out;
  EXPECT_EQ(json_lines(out).size(), 1u);

  Harness none(ProgressMode::kNone);
  none.reporter.update(0.5, "x");
  none.reporter.finish();
  EXPECT_EQ(none.out, "");
  Harness autom(ProgressMode::kAuto);  // unresolved auto draws nothing
  autom.reporter.update(0.5, "x");
  EXPECT_EQ(autom.out, "");
}

TEST(UnitProgress, BarIsRedrawnInPlaceAndErasedAtTheEnd) {
  Harness h(ProgressMode::kBar);
  h.reporter.update(0.1, "mesh");
  h.now += 1;
  h.reporter.update(0.5, "solves");
  h.reporter.finish();
  EXPECT_EQ(h.out.find('\n'), std::string::npos) << h.out;  // one line, redrawn with "\r"
  EXPECT_NE(h.out.find("[ 10%] mesh"), std::string::npos);
  EXPECT_NE(h.out.find("[ 50%] solves"), std::string::npos);
  const std::string erase = "\r" + std::string(79, ' ') + "\r";
  ASSERT_GE(h.out.size(), erase.size());
  EXPECT_EQ(h.out.substr(h.out.size() - erase.size()), erase);
}

// --- the commands -------------------------------------------------------------------------

namespace {
const std::string kSensor = ect::test::sensor_path("pvc300-12e.toml");
const std::string kShortRun = " --packed-start 1 --ramp 0.5 --bubbling 3 --packed-end 1 --spacing-mm 6 --shapes 2";

// Every stderr line parses as JSON with the four keys, fractions never decrease, and the
// last line is stage "done" at fraction 1.
void expect_json_progress(const std::string& err, const std::string& must_have_stage) {
  const auto lines = json_lines(err);
  ASSERT_GE(lines.size(), 2u) << err;
  double last = 0;
  bool seen = false;
  for (const auto& l : lines) {
    for (const char* key : {"stage", "fraction", "elapsed_s", "eta_s"}) EXPECT_TRUE(l.contains(key)) << l;
    const double f = l.at("fraction").get<double>();
    EXPECT_GE(f, last) << err;
    EXPECT_LE(f, 1.0);
    last = f;
    seen = seen || l.at("stage") == must_have_stage;
  }
  EXPECT_TRUE(seen) << "no stage '" << must_have_stage << "' in\n" << err;
  EXPECT_EQ(lines.back().at("stage"), "done");
  EXPECT_DOUBLE_EQ(lines.back().at("fraction").get<double>(), 1.0);
}
}  // namespace

TEST(CliProgress, SensitivityPipedShowsNoProgressJsonLinesReachOneQuietIsSilent) {
  const auto piped = ect::test::run_ect("sensitivity " + kSensor + " --spacing-mm 6");
  ASSERT_EQ(piped.code, 0) << piped.err;
  EXPECT_EQ(piped.err, "");  // stderr is a file here, not a terminal

  const auto json = ect::test::run_ect("sensitivity " + kSensor + " --spacing-mm 6 --progress json");
  ASSERT_EQ(json.code, 0) << json.err;
  expect_json_progress(json.err, "factorisation (empty + full)");

  const auto quiet = ect::test::run_ect("sensitivity " + kSensor + " --spacing-mm 6 --progress bar --quiet");
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  EXPECT_NE(quiet.out.find("sensor "), std::string::npos);  // the summary is still printed
}

TEST(CliProgress, SynthReportsItsSolvesAndBadModeIsRefused) {
  const fs::path d = ect::test::fresh_output_dir("cli-progress-synth");
  const auto json =
      ect::test::run_ect("synth --sensor " + kSensor + " -o " + (d / "a").string() + kShortRun + " --progress json");
  ASSERT_EQ(json.code, 0) << json.err;
  expect_json_progress(json.err, "FD solves");

  const auto quiet = ect::test::run_ect("synth --sensor " + kSensor + " -o " + (d / "b").string() + kShortRun +
                                        " --quiet");
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");

  const auto bad = ect::test::run_ect("synth --sensor " + kSensor + " -o " + (d / "c").string() + " --progress xml");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.err.find("--progress"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(d / "c" / "run.h5"));
}

TEST(CliProgress, ReconstructAndAnalyzeOfManyRunsReportJsonAndQuietIsSilent) {
  const fs::path d = ect::test::fresh_output_dir("cli-progress-main-job");
  const std::string s = (d / "s.h5").string(), cal = (d / "cal.h5").string();
  ASSERT_EQ(ect::test::run_ect("sensitivity " + kSensor + " --spacing-mm 6 --quiet -o " + s).code, 0);
  ASSERT_EQ(ect::test::run_ect("synth --sensor " + kSensor + " -o " + (d / "run").string() + kShortRun).code, 0);
  ASSERT_EQ(ect::test::run_ect("calibrate --empty " + (d / "run/empty.h5").string() + " --full " +
                               (d / "run/full.h5").string() + " -o " + cal)
                .code,
            0);
  const std::string rec = (d / "run/run.h5").string() + " --sensitivity " + s + " --calibration " + cal;
  const auto json = ect::test::run_ect("reconstruct " + rec + " -o " + (d / "a.h5").string() + " --progress json");
  ASSERT_EQ(json.code, 0) << json.err;
  expect_json_progress(json.err, "reconstructing");
  const auto quiet = ect::test::run_ect("reconstruct " + rec + " -o " + (d / "b.h5").string() + " --quiet");
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");

  const auto many = ect::test::run_ect("analyze pdf " + (d / "a.h5").string() + " " + (d / "b.h5").string() +
                                       " --label a --label b -o " + (d / "pdf").string() + " --progress json");
  ASSERT_EQ(many.code, 0) << many.err;
  expect_json_progress(many.err, "run 2 of 2: b");
  const auto piped = ect::test::run_ect("analyze pdf " + (d / "a.h5").string() + " -o " + (d / "pdf1").string());
  ASSERT_EQ(piped.code, 0) << piped.err;
  EXPECT_EQ(piped.err, "");
}
