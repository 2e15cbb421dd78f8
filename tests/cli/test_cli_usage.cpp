// The CLI checks what it is given (docs/cli.md, "Conventions" and "Exit codes"): a name not in an
// option's list or a number outside its bounds is a usage error (exit code 2) in the option's own
// name and unit; an unknown subcommand is named and the valid ones listed; every error is one line
// `ect <sub>: error: ...`; with --json an error is also a JSON object on stdout; `Usage:` names
// `ect`; the subcommand summaries fit 80 columns; one default pressure; text rounds, JSON does not.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "ect/analysis/cross_correlation.hpp"
#include "ect/analysis/fluidization.hpp"
#include "ect/core/gas_reference.hpp"
#include "ect/reconstruct/reconstructor.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {

using ect::test::run_ect;
const std::string kSensor = ect::test::sensor_path("pvc300-12e.toml");  // passes ExistingFile anywhere

template <class Table>
std::string joined(const Table& table) {
  std::string out;
  for (const auto& [e, name] : table) out += (out.empty() ? "" : "|") + std::string(name);
  return out;
}

long lines_of(const std::string& s) { return std::count(s.begin(), s.end(), '\n'); }

// One line, `ect <command>: error: ...`, that contains `what`.
void expect_one_error_line(const ect::test::CommandResult& r, const std::string& command, const std::string& what) {
  EXPECT_EQ(lines_of(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("ect " + command + ": error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
}

}  // namespace

TEST(BadInputCliUsage, UnknownEnumNamesAreUsageErrorsListingTheChoices) {
  const auto method = run_ect("reconstruct " + kSensor + " --sensitivity " + kSensor + " --calibration " + kSensor +
                              " -o x.h5 --method foo");
  EXPECT_EQ(method.code, 2) << method.err;
  expect_one_error_line(method, "reconstruct",
                        "--method 'foo' is not one of " + joined(ect::reconstruct::kMethodNames));

  const auto particles = run_ect("umf --particles glas");
  EXPECT_EQ(particles.code, 2) << particles.err;
  expect_one_error_line(particles, "umf",
                        "--particles 'glas' is not one of " + joined(ect::analysis::kParticlePresetNames) + "|custom");

  const auto peak = run_ect("analyze velocity " + kSensor + " -o out --peak-fit foo");
  EXPECT_EQ(peak.code, 2) << peak.err;
  expect_one_error_line(peak, "analyze velocity",
                        "--peak-fit 'foo' is not one of " + joined(ect::analysis::kPeakFitNames));

  // --help shows the choices.
  const auto help = run_ect("reconstruct --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("{" + joined(ect::reconstruct::kMethodNames) + "}"), std::string::npos) << help.out;
}

TEST(BadInputCliUsage, BoundedNumbersAreCheckedInTheOptionsOwnNameAndUnit) {
  const auto spacing = run_ect("sensitivity " + kSensor + " --spacing-mm -1");
  EXPECT_EQ(spacing.code, 2) << spacing.err;
  expect_one_error_line(spacing, "sensitivity", "--spacing-mm -1 must be > 0 mm");
  EXPECT_EQ(spacing.err.find("spacing_m"), std::string::npos) << spacing.err;

  const auto shapes = run_ect("synth --sensor " + kSensor + " -o out --shapes 0");
  EXPECT_EQ(shapes.code, 2) << shapes.err;
  expect_one_error_line(shapes, "synth", "--shapes 0 must be in [1, 64]");

  const auto median = run_ect("validate " + kSensor + " --calibration " + kSensor + " --median 4");
  EXPECT_EQ(median.code, 2) << median.err;
  expect_one_error_line(median, "validate", "--median 4 must be an odd integer >= 1");

  const auto threshold = run_ect("validate " + kSensor + " --calibration " + kSensor + " --threshold 0");
  EXPECT_EQ(threshold.code, 2) << threshold.err;
  expect_one_error_line(threshold, "validate", "--threshold 0 must be > 0");

  const auto pressures = run_ect("umf --pressures 1,-8");
  EXPECT_EQ(pressures.code, 2) << pressures.err;
  expect_one_error_line(pressures, "umf", "--pressures -8 must be > 0 bar");

  const auto text = run_ect("umf --multiple three");
  EXPECT_EQ(text.code, 2) << text.err;
  expect_one_error_line(text, "umf", "--multiple 'three' is not a number");
}

TEST(BadInputCliUsage, UnknownSubcommandsAtEveryLevel) {
  const auto top = run_ect("frobnicate");
  EXPECT_EQ(top.code, 2);
  EXPECT_EQ(lines_of(top.err), 1) << top.err;
  EXPECT_EQ(top.err.rfind("ect: error: unknown subcommand 'frobnicate'", 0), 0u) << top.err;
  for (const char* sub : {"reconstruct", "umf", "analyze", "dpm", "sensitivity"})
    EXPECT_NE(top.err.find(sub), std::string::npos) << top.err;

  const auto group = run_ect("dpm frob");
  EXPECT_EQ(group.code, 2);
  EXPECT_EQ(group.err.rfind("ect dpm: error: unknown subcommand 'frob'", 0), 0u) << group.err;
  for (const char* sub : {"bench", "run", "scene", "verify"}) EXPECT_NE(group.err.find(sub), std::string::npos);

  const auto none = run_ect("");
  EXPECT_EQ(none.code, 2);
  EXPECT_EQ(none.err.rfind("ect: error: a subcommand is required: analyze, ", 0), 0u) << none.err;
  const auto no_group_sub = run_ect("analyze");
  EXPECT_EQ(no_group_sub.code, 2);
  EXPECT_NE(no_group_sub.err.find("velocity"), std::string::npos) << no_group_sub.err;
}

TEST(BadInputCliUsage, OneErrorStyleForParseAndLibraryErrors) {
  const auto parse = run_ect("umf --no-such-option");
  EXPECT_EQ(parse.code, 2);
  expect_one_error_line(parse, "umf", "--no-such-option");
  const auto missing = run_ect("calibrate --empty " + kSensor);
  EXPECT_EQ(missing.code, 2);
  expect_one_error_line(missing, "calibrate", "--full");
  const auto library = run_ect("sensitivity " + ect::test::source_path("sensors/invalid/arcs-overlap.toml"));
  EXPECT_EQ(library.code, 1);
  expect_one_error_line(library, "sensitivity", "electrodes.span_deg = 31");
  // Nested subcommands carry their whole name.
  const auto nested = run_ect("dpm verify --no-such-option");
  EXPECT_EQ(nested.code, 2);
  expect_one_error_line(nested, "dpm verify", "--no-such-option");
  const auto required = run_ect("dpm run");
  EXPECT_EQ(required.code, 2);
  expect_one_error_line(required, "dpm run", "scene is required");
}

TEST(BadInputCliUsage, JsonErrorsAreJsonOnStdout) {
  const auto usage = run_ect("umf --particles glas --json");
  EXPECT_EQ(usage.code, 2);
  expect_one_error_line(usage, "umf", "--particles 'glas'");
  const auto u = nlohmann::json::parse(usage.out);
  EXPECT_EQ(u["ok"], false);
  EXPECT_EQ(u["exit_code"], 2);
  EXPECT_EQ(u["command"], "ect umf");
  EXPECT_NE(u["error"].get<std::string>().find("--particles 'glas' is not one of"), std::string::npos);

  const auto error = run_ect("sensitivity " + ect::test::source_path("sensors/invalid/arcs-overlap.toml") + " --json");
  EXPECT_EQ(error.code, 1);
  const auto e = nlohmann::json::parse(error.out);
  EXPECT_EQ(e["ok"], false);
  EXPECT_EQ(e["exit_code"], 1);
  EXPECT_NE(e["error"].get<std::string>().find("electrodes.span_deg = 31"), std::string::npos);

  // Success: "ok": true first, the command's summary unchanged after it.
  const auto ok = run_ect("umf --json");
  ASSERT_EQ(ok.code, 0) << ok.err;
  const auto j = nlohmann::ordered_json::parse(ok.out);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.begin().key(), "ok");
  EXPECT_EQ(j["ok"], true);
  EXPECT_FALSE(j.contains("exit_code"));
  EXPECT_TRUE(j.contains("rows"));
}

TEST(InvariantCliUsage, UsageNamesEctAndSummariesFit80Columns) {
  const auto top = run_ect("--help");
  ASSERT_EQ(top.code, 0);
  EXPECT_NE(top.out.find("Usage: ect [OPTIONS] SUBCOMMAND"), std::string::npos) << top.out;
  EXPECT_EQ(top.out.find(ect::test::ect_program()), std::string::npos) << "the build path in --help";
  const auto sub = run_ect("reconstruct --help");
  EXPECT_NE(sub.out.find("Usage: ect reconstruct [OPTIONS]"), std::string::npos) << sub.out;
  for (const char* cmd : {"", "analyze", "dpm", "tfm"}) {
    const auto r = run_ect(std::string(cmd) + " --help");
    ASSERT_EQ(r.code, 0) << cmd;
    std::stringstream ss(r.out);
    bool in_list = false;
    int listed = 0;
    for (std::string line; std::getline(ss, line);) {
      if (line == "Subcommands:") in_list = true;
      if (!in_list || line == "Subcommands:" || line.empty()) continue;
      if (line.rfind("  ", 0) != 0) break;
      ++listed;
      EXPECT_LE(line.size(), 80u) << "ect " << cmd << ": " << line;
    }
    EXPECT_GE(listed, 4) << "ect " << cmd << " --help lists its subcommands:\n" << r.out;
  }
}

// Every option that sets an operating pressure defaults to the same value: the reference 1 bar.
TEST(InvariantCliUsage, OneDefaultPressureAcrossCommands) {
  const auto dump = run_ect("--options-json");
  ASSERT_EQ(dump.code, 0);
  int seen = 0;
  for (const auto& cmd : nlohmann::json::parse(dump.out))
    for (const auto& opt : cmd["options"]) {
      const std::string name = opt["name"];
      const std::string shown = opt["default"];
      if (name.find("pressure-bar") == std::string::npos && name != "--reference-bar") continue;
      if (shown.empty()) continue;  // per-file pressures (analyze), from the file
      ++seen;
      EXPECT_EQ(std::stod(shown) * 1e5, ect::kReferencePressurePa) << cmd["command"] << " " << name;
    }
  EXPECT_GE(seen, 6);  // import, synth (2), dpm scene, tfm scene, umf
}

// Text rounds to 3-4 significant figures; JSON keeps the full double.
TEST(InvariantCliUsage, TextRoundsJsonKeepsFullPrecision) {
  const auto text = run_ect("umf --particles glass");
  ASSERT_EQ(text.code, 0) << text.err;
  const std::regex number(R"((\d+)\.(\d+)(e[-+]?\d+)?)");
  int numbers = 0;
  for (auto it = std::sregex_iterator(text.out.begin(), text.out.end(), number); it != std::sregex_iterator(); ++it) {
    std::string digits = (*it)[1].str() + (*it)[2].str();
    digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
    EXPECT_LE(digits.size(), 4u) << it->str() << " in\n" << text.out;
    ++numbers;
  }
  EXPECT_GT(numbers, 20);
  const auto json = run_ect("umf --particles glass --json");
  ASSERT_EQ(json.code, 0);
  const auto j = nlohmann::json::parse(json.out);
  const double viscosity = j["gas"]["viscosity_pa_s"];
  EXPECT_EQ(viscosity, ect::analysis::nitrogen(293.15).viscosity_pa_s);  // every digit
}
