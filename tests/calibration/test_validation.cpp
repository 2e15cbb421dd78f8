#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ect/calibration/validation.hpp"
#include "ect/core/error.hpp"
#include "synthetic.hpp"

using namespace ect::calibration;
using ect_test::kPairs;

namespace {

// Run whose packed-end bed moved by `end_shift` (uniform, in units of the span) on
// plane index `plane`, and whose packed-start moved by `start_shift` on every plane.
ect::data::Recording run_with(const ect::data::Calibration& cal, double end_shift, int plane, double start_shift,
                              double noise = 0.01) {
  ect_test::RunSpec spec;
  spec.noise = noise;
  for (std::size_t p = 0; p < cal.planes.size(); ++p) {
    spec.start_drift.push_back(Eigen::VectorXd::Constant(kPairs, start_shift));
    spec.end_drift.push_back(Eigen::VectorXd::Constant(kPairs, start_shift + (int(p) == plane ? end_shift : 0.0)));
  }
  return ect_test::make_run(cal, spec);
}

}  // namespace

TEST(VerificationCalibrationCheck, PassesBelowAndFailsAboveThreshold) {
  const auto cal = ect_test::make_calibration(3, 31);
  const auto ok = validate_calibration(run_with(cal, 0.03, 1, 0.0), cal);
  EXPECT_TRUE(ok.passed);
  ASSERT_EQ(ok.planes.size(), 3u);
  EXPECT_EQ(ok.worst_plane, "P2");
  EXPECT_NEAR(ok.planes[1].plane_mean_delta, 0.03, 0.002);
  EXPECT_NEAR(ok.planes[0].plane_mean_delta, 0.0, 0.002);
  EXPECT_NEAR(ok.planes[1].start_mean, 1.0, 1e-12);  // normalised with the start-corrected calibration
  EXPECT_NEAR(ok.planes[1].end_mean, 1.03, 0.002);
  EXPECT_EQ(ok.start_frames, 100);
  EXPECT_EQ(ok.end_frames, 100);

  const auto bad = validate_calibration(run_with(cal, -0.07, 2, 0.0), cal);
  EXPECT_FALSE(bad.passed);
  EXPECT_EQ(bad.worst_plane, "P3");
  EXPECT_FALSE(bad.planes[2].passed);
  EXPECT_TRUE(bad.planes[0].passed);
  EXPECT_NEAR(bad.planes[2].plane_mean_delta, -0.07, 0.002);
  EXPECT_NEAR(bad.worst_statistic, 0.07, 0.002);

  ValidationOptions loose;
  loose.threshold = 0.1;
  EXPECT_TRUE(validate_calibration(run_with(cal, -0.07, 2, 0.0), cal, loose).passed);
}

TEST(VerificationCalibrationCheck, DriftBeforeTheRunIsCorrectedNotFailed) {
  // The whole bed drifted by 0.15 since the calibration, but not during the run.
  const auto cal = ect_test::make_calibration(2, 32);
  const auto r = validate_calibration(run_with(cal, 0.0, 0, 0.15), cal);
  EXPECT_TRUE(r.passed);
  for (const auto& p : r.planes) {
    EXPECT_NEAR(p.start_offset, 0.15, 0.002);
    EXPECT_NEAR(p.plane_mean_delta, 0.0, 0.002);
  }
}

TEST(VerificationCalibrationCheck, PairMaxCriterionCatchesOneBadPair) {
  const auto cal = ect_test::make_calibration(1, 33);
  ect_test::RunSpec spec;
  spec.noise = 0.005;
  spec.start_drift = {Eigen::VectorXd::Zero(kPairs)};
  spec.end_drift = {Eigen::VectorXd::Zero(kPairs)};
  spec.end_drift[0][21] = 0.2;  // pair (3,4)
  const auto run = ect_test::make_run(cal, spec);
  const auto mean_report = validate_calibration(run, cal);
  EXPECT_TRUE(mean_report.passed);  // 0.2 / 66 = 0.003 on the plane mean
  EXPECT_NEAR(mean_report.planes[0].max_abs_delta, 0.2, 0.003);
  EXPECT_EQ(mean_report.planes[0].worst_pair, 21);
  EXPECT_EQ(mean_report.planes[0].worst_pair_label, "(3,4)");
  ValidationOptions o;
  o.criterion = ValidationCriterion::kPairMax;
  const auto pair_report = validate_calibration(run, cal, o);
  EXPECT_FALSE(pair_report.passed);
  EXPECT_NEAR(pair_report.planes[0].statistic, 0.2, 0.003);
  EXPECT_GE(pair_report.planes[0].max_abs_delta, pair_report.planes[0].mean_abs_delta);
}

TEST(UnitCalibrationCheck, JsonReport) {
  const auto cal = ect_test::make_calibration(2, 34);
  const auto r = validate_calibration(run_with(cal, 0.08, 0, 0.0), cal);
  const auto j = nlohmann::json::parse(r.to_json());
  EXPECT_EQ(j["passed"], false);
  EXPECT_EQ(j["criterion"], "plane-mean");
  EXPECT_EQ(j["worst_plane"], "P1");
  EXPECT_DOUBLE_EQ(j["threshold"].get<double>(), 0.05);
  ASSERT_EQ(j["planes"].size(), 2u);
  EXPECT_EQ(j["planes"][0]["name"], "P1");
  EXPECT_NEAR(j["planes"][0]["plane_mean_delta"].get<double>(), 0.08, 0.002);
  EXPECT_EQ(j["planes"][1]["passed"], true);
  EXPECT_TRUE(j["planes"][0].contains("worst_pair"));
  EXPECT_EQ(validation_criterion_from_string(to_string(ValidationCriterion::kPairMax)),
            ValidationCriterion::kPairMax);
}

TEST(BadInputCalibrationCheck, MissingSegmentsAndBadOptions) {
  const auto cal = ect_test::make_calibration(1, 35);
  const auto run = run_with(cal, 0.0, 0, 0.0);
  for (const std::string name : {"packed-start", "packed-end"}) {
    auto r = run;
    std::erase_if(r.segments, [&](const auto& s) { return s.name == name; });
    try {
      validate_calibration(r, cal);
      FAIL() << "expected DataError for missing " << name;
    } catch (const ect::DataError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  for (double t : {0.0, -0.05, std::numeric_limits<double>::quiet_NaN()}) {
    ValidationOptions o;
    o.threshold = t;
    EXPECT_THROW(validate_calibration(run, cal, o), ect::OptionError);
  }
  auto wrong = cal;
  wrong.planes[0].name = "X";
  EXPECT_THROW(validate_calibration(run, wrong), ect::DataError);
}

// A channel stuck at 1 nF used to pass ("start offset vs calibration +1543 -> pass"): the
// start offset was printed, not judged. Now one pair further than start_offset_limit from
// the calibration's packed bed fails its plane, whatever the drift statistic says.
TEST(BadInputCalibrationCheck, StuckChannelFailsTheStartOffset) {
  const auto cal = ect_test::make_calibration(2, 33);
  auto run = run_with(cal, 0.0, 0, 0.0);
  const auto normal = validate_calibration(run, cal);
  EXPECT_TRUE(normal.passed);
  for (const auto& p : normal.planes) {
    EXPECT_TRUE(p.start_offset_passed);
    EXPECT_LT(p.max_abs_start_offset, 0.05);
  }
  run.planes[1].capacitance.row(4).setConstant(1e-9);  // pair index 4 = (1,6) of 12 electrodes
  const auto stuck = validate_calibration(run, cal);
  EXPECT_FALSE(stuck.passed);
  EXPECT_TRUE(stuck.planes[0].passed);
  EXPECT_FALSE(stuck.planes[1].passed);
  EXPECT_TRUE(stuck.planes[1].drift_passed);  // constant: no change between start and end
  EXPECT_FALSE(stuck.planes[1].start_offset_passed);
  EXPECT_EQ(stuck.planes[1].start_offset_pair_label, "(1,6)");
  EXPECT_GT(stuck.planes[1].max_abs_start_offset, kStartOffsetLimit);
  const std::string why = stuck.failure_reason();
  EXPECT_NE(why.find("plane P2, pair (1,6)"), std::string::npos) << why;
  EXPECT_NE(why.find("limit 0.5"), std::string::npos) << why;
  EXPECT_NE(nlohmann::json::parse(stuck.to_json())["planes"][1]["start_offset_passed"], true);
  // A channel at 0 F fails as well; an offset within the limit passes.
  run.planes[1].capacitance.row(4).setZero();
  EXPECT_FALSE(validate_calibration(run, cal).planes[1].start_offset_passed);
  EXPECT_TRUE(validate_calibration(run_with(cal, 0.0, 0, 0.4), cal).passed);
  EXPECT_FALSE(validate_calibration(run_with(cal, 0.0, 0, 0.6), cal).passed);
  ValidationOptions off;
  off.start_offset_limit = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(validate_calibration(run_with(cal, 0.0, 0, 0.6), cal, off).passed);
  off.start_offset_limit = 0.0;
  EXPECT_THROW(off.validate(), ect::OptionError);
}
