// Values that are well-formed but cannot be physical are refused with a message
// naming the value and the constraint, instead of giving an image that should not be
// trusted (issue 15): negative capacitances, C_L <= 0, sensors that cannot be told
// apart, empty recordings, 64-bit TOML integers narrowed to int, an infinite radius.
#include <gtest/gtest.h>

#include <fstream>

#include "ect/io/calibration_file.hpp"
#include "ect/io/importer.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

std::string csv_row(int pairs, double value, int negative_at = -1) {
  std::string row;
  for (int m = 0; m < pairs; ++m) row += (m ? "," : "") + ect::detail::to_text(m == negative_at ? -value : value);
  return row + "\n";
}

}  // namespace

TEST(BadInputImplausibleValues, NegativeCapacitanceIsNotImported) {
  ScratchDir dir;
  const auto& s = thesis_sensor();
  std::string text;
  for (int k = 0; k < 5; ++k) text += csv_row(s.pair_count(), 1.25, k == 3 ? 11 : -1);  // frame 3, pair index 11 = (2,3)
  write_text(dir.path("p1.csv"), text);
  ImportOptions o;
  o.unit = CapacitanceUnit::kPicofarad;
  const std::string msg = error_of([&] { (void)import_recording({dir.path("p1.csv")}, {"P1"}, s, o); });
  EXPECT_NE(msg.find("frame 3 pair (2,3) = -1.25e-12 F violates >= 0"), std::string::npos) << msg;
}

TEST(BadInputImplausibleValues, NegativeLowCalibrationIsRefused) {
  ScratchDir dir;
  auto c = make_calibration(thesis_sensor(), 1);
  c.planes[0].c_low[4] = -2.0e-14;  // C_H > C_L still holds
  const std::string msg = error_of([&] { write_calibration(dir.path("c.h5"), c); });
  EXPECT_NE(msg.find("pair index 4: C_L = -2e-14 F violates C_L > 0"), std::string::npos) << msg;
}

TEST(BadInputImplausibleValues, EmptySensorHashDoesNotSkipTheSensorCheck) {
  auto other = thesis_sensor();
  other.name = "another-12e";
  other.source_sha256.clear();  // built in code: no hash
  const auto sens = make_sensitivity(other);
  const auto rec = make_recording(thesis_sensor(), 8, 1);
  const auto cal = make_calibration(thesis_sensor(), 1);
  const std::string msg = error_of([&] { pipeline::check_same_sensor(rec, cal, sens); });
  EXPECT_NE(msg.find("sensor mismatch"), std::string::npos) << msg;
  EXPECT_NE(msg.find("another-12e"), std::string::npos) << msg;
  // The same sensor without a hash on one side is still accepted.
  auto same = thesis_sensor();
  same.source_sha256.clear();
  EXPECT_NO_THROW(pipeline::check_same_sensor(rec, cal, make_sensitivity(same)));
  auto cal_other = cal;
  cal_other.sensor_sha256.clear();
  cal_other.sensor_name = "another-12e";
  const std::string msg2 = error_of([&] { pipeline::check_same_sensor(rec, cal_other, make_sensitivity(same)); });
  EXPECT_NE(msg2.find("sensor mismatch"), std::string::npos) << msg2;
}

TEST(BadInputImplausibleValues, MedianLongerThanTheRunIsRefused) {
  auto rec = make_recording(thesis_sensor(), 8, 1);
  rec.segments.clear();
  const auto cal = make_calibration(thesis_sensor(), 1);
  auto sens = make_sensitivity(thesis_sensor());
  pipeline::RunPreparationOptions o;
  o.median_window = 9;
  o.median_mode = calibration::MedianMode::kDecimate;
  const std::string msg = error_of([&] { (void)pipeline::prepare_run(rec, cal, &sens, o); });
  EXPECT_NE(msg.find("median_window = 9 violates <= frames of the recording = 8"), std::string::npos) << msg;
}

// A CSV cell quoted in an error message cannot send terminal escape sequences.
TEST(BadInputImplausibleValues, ControlCharactersInQuotedCellsAreEscaped) {
  ScratchDir dir;
  const auto& s = thesis_sensor();
  std::string row = "\x1b[2J\x1b]0;owned\x07";
  for (int m = 1; m < s.pair_count(); ++m) row += ",1.0";
  write_text(dir.path("p1.csv"), csv_row(s.pair_count(), 1.0) + row + "\n");
  ImportOptions o;
  o.unit = CapacitanceUnit::kPicofarad;
  const std::string msg = error_of([&] { (void)import_recording({dir.path("p1.csv")}, {"P1"}, s, o); });
  EXPECT_NE(msg.find("'\\x1b[2J\\x1b]0;owned\\x07' is not a number"), std::string::npos) << msg;
  for (unsigned char c : msg) EXPECT_FALSE(c < 0x20 || c == 0x7f) << "raw control character " << int(c) << " in: " << msg;
}

// A dead channel (one pair at 0 F in every frame while the others vary) used to be imaged
// with no flag: it is refused, and imaged only when forced, with the pairs recorded.
TEST(BadInputImplausibleValues, DeadChannelIsRefusedUnlessForcedAndThenRecorded) {
  const auto& sensor = thesis_sensor();
  auto rec = make_recording(sensor, 40, 1);
  rec.segments.clear();  // no drift check on random data
  rec.planes[0].capacitance.row(5).setZero();  // pair index 5 = (1,7)
  const auto cal = make_calibration(sensor, 1);
  const auto sens = make_sensitivity(sensor);
  pipeline::ReconstructRunOptions o;
  const std::string msg = error_of([&] { (void)pipeline::reconstruct_run(rec, sens, cal, o); });
  EXPECT_NE(msg.find("plane P1: 1 dead (constant) pair(s) (1,7)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--force"), std::string::npos) << msg;
  o.force = true;
  const auto forced = pipeline::reconstruct_run(rec, sens, cal, o);
  EXPECT_EQ(forced.tomogram.time_s.size(), 40);
  EXPECT_NE(forced.tomogram.parameters_json.find(R"x("dead_pairs_forced":{"P1":["(1,7)"]})x"), std::string::npos)
      << forced.tomogram.parameters_json;
  // A pair stuck at a constant value only in the analysis segment counts as well.
  auto stuck = make_recording(sensor, 40, 1);
  stuck.segments = {{data::kSegmentAnalysis, 10, 30}};
  stuck.planes[0].capacitance.row(0).segment(10, 20).setConstant(1e-9);
  o.force = false;
  const std::string msg2 = error_of([&] { (void)pipeline::reconstruct_run(stuck, sens, cal, o); });
  EXPECT_NE(msg2.find("(1,2)"), std::string::npos) << msg2;
}
