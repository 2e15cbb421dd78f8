#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <random>

#include "ect/calibration/drift.hpp"
#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"
#include "synthetic.hpp"

using namespace ect::calibration;
using ect_test::kPairs;

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ect::DataError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(UnitPairLabel, OrderAndLabels) {
  EXPECT_EQ(electrode_count_for_pairs(66), 12);
  EXPECT_EQ(electrode_count_for_pairs(28), 8);
  EXPECT_EQ(electrode_count_for_pairs(65), -1);
  EXPECT_EQ(pair_label(12, 0), "(1,2)");
  EXPECT_EQ(pair_label(12, 10), "(1,12)");
  EXPECT_EQ(pair_label(12, 11), "(2,3)");
  EXPECT_EQ(pair_label(12, 65), "(11,12)");
  EXPECT_EQ(pair_label(12, 66), "#66");
  int m = 0;
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b, ++m) EXPECT_EQ(pair_electrodes(12, m), std::make_pair(a, b));
}

TEST(KnownAnswerNormalise, TwoPointEq33) {
  const auto cal = ect_test::make_calibration(1, 3);
  const auto& pc = cal.planes[0];
  const Normaliser n(pc);
  Eigen::MatrixXd raw(kPairs, 4);
  raw.col(0) = pc.c_low;
  raw.col(1) = pc.c_high;
  raw.col(2) = 0.5 * (pc.c_low + pc.c_high);
  raw.col(3) = pc.c_low - 0.25 * (pc.c_high - pc.c_low);
  Eigen::MatrixXd out(kPairs, 4);
  n.apply(raw, out);
  Eigen::MatrixXf outf(kPairs, 4);
  n.apply(raw, outf);
  Eigen::MatrixXd inplace = raw;
  n.apply(inplace);
  for (int m = 0; m < kPairs; ++m) {
    EXPECT_NEAR(out(m, 0), 0.0, 1e-12);
    EXPECT_NEAR(out(m, 1), 1.0, 1e-12);
    EXPECT_NEAR(out(m, 2), 0.5, 1e-12);
    EXPECT_NEAR(out(m, 3), -0.25, 1e-12);
    EXPECT_NEAR(n.normalise(m, raw(m, 2)), 0.5, 1e-12);
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(outf(m, j), out(m, j), 1e-6);
      EXPECT_EQ(inplace(m, j), out(m, j));
    }
  }
}

TEST(BadInputNormalise, RejectsBadCalibrationAndShapes) {
  auto cal = ect_test::make_calibration(1, 4);
  auto bad = cal.planes[0];
  bad.c_high[1] = bad.c_low[1];  // pair (1,3)
  std::string msg = error_of([&] { Normaliser{bad}; });
  EXPECT_NE(msg.find("(1,3)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("P1"), std::string::npos) << msg;
  bad = cal.planes[0];
  bad.c_low[11] = std::numeric_limits<double>::quiet_NaN();
  msg = error_of([&] { Normaliser{bad}; });
  EXPECT_NE(msg.find("(2,3)"), std::string::npos) << msg;
  bad = cal.planes[0];
  bad.c_high.conservativeResize(65);
  EXPECT_THROW(Normaliser{bad}, ect::DataError);

  const Normaliser n(cal.planes[0]);
  Eigen::MatrixXd wrong_pairs(28, 3), out(28, 3);
  wrong_pairs.setZero();
  EXPECT_THROW(n.apply(wrong_pairs, out), ect::DataError);
  Eigen::MatrixXd raw = Eigen::MatrixXd::Zero(kPairs, 3), out2(kPairs, 2);
  EXPECT_THROW(n.apply(raw, out2), ect::DataError);
}

TEST(KnownAnswerDrift, CorrectedCalibrationKeepsSpanAndMatchesEq37) {
  const auto cal = ect_test::make_calibration(1, 5);
  const auto& c0 = cal.planes[0];
  const Eigen::VectorXd span = c0.c_high - c0.c_low;
  Eigen::VectorXd c_h1 = c0.c_high + 0.07 * span;
  c_h1[5] -= 0.2 * span[5];
  const auto c1 = drift_corrected(c0, c_h1);
  EXPECT_TRUE((c1.c_high - c1.c_low).isApprox(span, 1e-12));  // eq. 3.4
  EXPECT_TRUE(c1.c_high.isApprox(c_h1, 1e-15));
  const Normaliser n1(c1);
  for (double frac : {0.0, 0.3, 1.2})
    for (int m = 0; m < kPairs; ++m) {
      const double c = c0.c_low[m] + frac * span[m];
      // Eq. 3.6 with eq. 3.5 substituted. The thesis prints eq. 3.7 with "+ (C_H,1 - C_H,0)";
      // substitution gives "-": a bed that drifted by d must still normalise to 1.
      const double eq37 = (c - c0.c_low[m] - (c_h1[m] - c0.c_high[m])) / (c0.c_high[m] - c0.c_low[m]);
      EXPECT_NEAR(n1.normalise(m, c), eq37, 1e-12);
      EXPECT_NEAR(n1.normalise(m, c_h1[m]), 1.0, 1e-12);
    }
}

TEST(VerificationDrift, RecoversInjectedPerPairDrift) {
  const auto cal = ect_test::make_calibration(2, 6);
  ect_test::RunSpec spec;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int p = 0; p < 2; ++p) {
    Eigen::VectorXd ds(kPairs), de(kPairs);
    for (int m = 0; m < kPairs; ++m) {
      ds[m] = u(rng);
      de[m] = u(rng);
    }
    spec.start_drift.push_back(ds);
    spec.end_drift.push_back(de);
  }
  spec.noise = 0.01;
  const auto run = ect_test::make_run(cal, spec);
  // Standard error of a 100-frame mean is 0.001 span; allow 5 sigma.
  const double tol = 5 * spec.noise / std::sqrt(100.0);
  for (auto ref : {DriftReference::kStart, DriftReference::kEnd, DriftReference::kBoth}) {
    DriftOptions o;
    o.reference = ref;
    const DriftCorrection dc = correct_drift(run, cal, o);
    ASSERT_EQ(dc.planes.size(), 2u);
    EXPECT_EQ(dc.frames_used, ref == DriftReference::kBoth ? 200 : 100);
    for (int p = 0; p < 2; ++p) {
      const auto& c0 = cal.planes[p];
      const Eigen::VectorXd span = c0.c_high - c0.c_low;
      const Eigen::VectorXd expected = ref == DriftReference::kStart ? spec.start_drift[p]
                                       : ref == DriftReference::kEnd
                                           ? spec.end_drift[p]
                                           : Eigen::VectorXd(0.5 * (spec.start_drift[p] + spec.end_drift[p]));
      for (int m = 0; m < kPairs; ++m)
        EXPECT_NEAR(dc.planes[p].drift_f[m] / span[m], expected[m], tol) << "plane " << p << " pair " << m;
      EXPECT_NEAR(dc.planes[p].mean_normalised, expected.mean(), tol);
      // The analysis frames carry no drift (C_n = 0.5 against the original calibration),
      // so the corrected calibration (eq. 3.7) maps them to 0.5 - d.
      const Normaliser n(dc.calibration.planes[p]);
      Eigen::MatrixXd analysis = run.planes[p].capacitance.middleCols(100, 200);
      n.apply(analysis);
      const Eigen::VectorXd am = analysis.rowwise().mean();
      for (int m = 0; m < kPairs; ++m) EXPECT_NEAR(am[m], 0.5 - expected[m], 2 * tol);
      EXPECT_EQ(dc.calibration.planes[p].name, c0.name);
      EXPECT_TRUE((dc.calibration.planes[p].c_high - dc.calibration.planes[p].c_low).isApprox(span, 1e-12));
    }
  }
  // Start-corrected normalisation of the packed-start frames averages to 1 per pair.
  const DriftCorrection dc = correct_drift(run, cal);
  const Normaliser n(dc.calibration.planes[0]);
  Eigen::MatrixXd packed = run.planes[0].capacitance.leftCols(100);
  n.apply(packed);
  const Eigen::VectorXd means = packed.rowwise().mean();
  for (int m = 0; m < kPairs; ++m) EXPECT_NEAR(means[m], 1.0, 1e-12);
}

TEST(BadInputDrift, MissingSegmentNonFiniteAndMismatch) {
  const auto cal = ect_test::make_calibration(1, 7);
  auto run = ect_test::make_run(cal, {});
  auto no_end = run;
  no_end.segments.pop_back();
  DriftOptions o;
  o.reference = DriftReference::kEnd;
  std::string msg = error_of([&] { correct_drift(no_end, cal, o); });
  EXPECT_NE(msg.find("packed-end"), std::string::npos) << msg;
  EXPECT_NO_THROW(correct_drift(no_end, cal));  // start only needs packed-start

  auto nan_run = run;
  nan_run.planes[0].capacitance(11, 7) = std::numeric_limits<double>::quiet_NaN();
  msg = error_of([&] { correct_drift(nan_run, cal); });
  EXPECT_NE(msg.find("(2,3)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("frame 7"), std::string::npos) << msg;

  auto other = run;
  other.planes[0].name = "P9";
  msg = error_of([&] { correct_drift(other, cal); });
  EXPECT_NE(msg.find("P9"), std::string::npos) << msg;

  auto wrong_e = run;
  wrong_e.electrode_count = 8;
  EXPECT_THROW(correct_drift(wrong_e, cal), ect::DataError);

  auto sha_run = run;
  auto sha_cal = cal;
  sha_run.sensor_sha256 = "aa";
  sha_cal.sensor_sha256 = "bb";
  EXPECT_THROW(correct_drift(sha_run, sha_cal), ect::DataError);

  EXPECT_THROW(drift_corrected(cal.planes[0], Eigen::VectorXd::Zero(65)), ect::DataError);
  DriftOptions empty_name;
  empty_name.start_segment = "";
  EXPECT_THROW(correct_drift(run, cal, empty_name), ect::OptionError);
  EXPECT_EQ(drift_reference_from_string("both"), DriftReference::kBoth);
  EXPECT_THROW(drift_reference_from_string("middle"), ect::OptionError);
}
