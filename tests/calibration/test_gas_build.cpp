#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "ect/calibration/build.hpp"
#include "ect/calibration/gas.hpp"
#include "ect/core/error.hpp"
#include "synthetic.hpp"

using namespace ect::calibration;
using ect::kReferenceTemperatureK;
using ect_test::kPairs;

namespace {
template <class E>
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

TEST(KnownAnswerGas, ThesisTable31) {
  EXPECT_NEAR(gas_permittivity(Gas::kAir, 1e5), 1.00056, 1e-15);
  EXPECT_NEAR(gas_permittivity(Gas::kAir, 20e5), 1.0112, 1e-12);  // Table 3.1, air 20 bar
  EXPECT_NEAR(gas_permittivity("nitrogen", 20e5), 1.0112, 1e-12);
  EXPECT_NEAR(gas_permittivity(1.00056, 10e5), 1.0056, 1e-12);
  // eps - 1 is proportional to density: double T halves it, zero-pressure limit is vacuum.
  EXPECT_NEAR(gas_permittivity(Gas::kNitrogen, 1e5, 2 * kReferenceTemperatureK) - 1.0, 0.00028, 1e-15);
  EXPECT_NEAR(gas_permittivity(Gas::kAir, 1.0), 1.0 + 0.00056e-5, 1e-15);
  EXPECT_EQ(gas_from_string("air"), Gas::kAir);
}

TEST(BadInputGas, RejectsBadStateAndUnknownGas) {
  for (double p : {0.0, -1.0, kNaN, std::numeric_limits<double>::infinity()}) {
    const std::string msg = error_of<ect::OptionError>([&] { gas_permittivity(Gas::kAir, p); });
    EXPECT_NE(msg.find("pressure_pa"), std::string::npos) << msg;
  }
  EXPECT_THROW(gas_permittivity(Gas::kAir, 1e5, 0.0), ect::OptionError);
  EXPECT_THROW(gas_permittivity(0.5, 1e5), ect::OptionError);
  const std::string msg = error_of<ect::OptionError>([] { gas_permittivity("helium", 1e5); });
  EXPECT_NE(msg.find("helium"), std::string::npos);
  EXPECT_NE(msg.find("air|nitrogen"), std::string::npos) << msg;
}

TEST(KnownAnswerPressureCorrection, ShiftsLowFullyAndHighByGasFraction) {
  auto cal = ect_test::make_calibration(2, 21);
  cal.low_pressure_pa = 1e5;
  cal.high_pressure_pa = 1e5;
  Eigen::VectorXd dc = Eigen::VectorXd::LinSpaced(kPairs, 1e-15, 5e-15);  // dC/deps_gas [F]
  PressureCorrectionOptions o;
  o.target_pressure_pa = 20e5;
  o.packing_fraction = 0.6;
  const auto out = correct_for_pressure(cal, dc, o);
  const double d_eps = 1.0112 - 1.00056;
  for (std::size_t p = 0; p < cal.planes.size(); ++p)
    for (int m = 0; m < kPairs; ++m) {
      EXPECT_NEAR(out.planes[p].c_low[m] - cal.planes[p].c_low[m], d_eps * dc[m], 1e-27);
      EXPECT_NEAR(out.planes[p].c_high[m] - cal.planes[p].c_high[m], 0.4 * d_eps * dc[m], 1e-27);
    }
  EXPECT_EQ(out.low_pressure_pa, 20e5);
  EXPECT_EQ(out.high_pressure_pa, 20e5);
  EXPECT_NEAR(out.low_gas_permittivity, 1.0112, 1e-12);
  EXPECT_NE(out.provenance.find("pressure-corrected"), std::string::npos);
  // Back to 1 bar restores the original calibration.
  o.target_pressure_pa = 1e5;
  const auto back = correct_for_pressure(out, dc, o);
  for (std::size_t p = 0; p < cal.planes.size(); ++p) {
    EXPECT_TRUE(back.planes[p].c_low.isApprox(cal.planes[p].c_low, 1e-12));
    EXPECT_TRUE(back.planes[p].c_high.isApprox(cal.planes[p].c_high, 1e-12));
  }
  // C_H measured at another pressure than C_L: only the C_H shift changes.
  auto mixed = cal;
  mixed.high_pressure_pa = 20e5;
  o.target_pressure_pa = 20e5;
  const auto m2 = correct_for_pressure(mixed, dc, o);
  EXPECT_TRUE(m2.planes[0].c_high.isApprox(cal.planes[0].c_high, 1e-15));
  EXPECT_NEAR(m2.planes[0].c_low[3] - cal.planes[0].c_low[3], d_eps * dc[3], 1e-27);
}

TEST(BadInputPressureCorrection, WrongDerivativeSizeOrValue) {
  const auto cal = ect_test::make_calibration(1, 22);
  PressureCorrectionOptions o;
  EXPECT_THROW(correct_for_pressure(cal, Eigen::VectorXd::Zero(28), o), ect::DataError);
  Eigen::VectorXd dc = Eigen::VectorXd::Zero(kPairs);
  dc[65] = kNaN;
  const std::string msg = error_of<ect::DataError>([&] { correct_for_pressure(cal, dc, o); });
  EXPECT_NE(msg.find("(11,12)"), std::string::npos) << msg;
  o.packing_fraction = 0.0;
  EXPECT_THROW(correct_for_pressure(cal, Eigen::VectorXd::Zero(kPairs), o), ect::OptionError);
}

TEST(KnownAnswerCalibrationBuild, MeanAndSampleStd) {
  // 3 electrodes, 3 pairs, frames 1,2,3 (x1e-15) empty and 5,6,7 full.
  ect::data::Recording empty, full;
  for (auto* r : {&empty, &full}) {
    r->electrode_count = 3;
    r->time_s = Eigen::VectorXd::LinSpaced(3, 0.0, 0.02);
    r->planes.push_back({"A", Eigen::MatrixXd(3, 3)});
  }
  empty.planes[0].capacitance << 1, 2, 3, 1, 2, 3, 1, 2, 3;
  full.planes[0].capacitance << 5, 6, 7, 5, 6, 7, 5, 5, 5;
  empty.planes[0].capacitance *= 1e-15;
  full.planes[0].capacitance *= 1e-15;
  full.conditions.pressure_pa = 3e5;
  const auto cal = calibration_from_recordings(empty, full);
  ASSERT_EQ(cal.planes.size(), 1u);
  EXPECT_NEAR(cal.planes[0].c_low[0], 2e-15, 1e-28);
  EXPECT_NEAR(cal.planes[0].c_high[1], 6e-15, 1e-28);
  EXPECT_NEAR(cal.planes[0].noise_low[2], 1e-15, 1e-28);
  EXPECT_NEAR(cal.planes[0].noise_high[2], 0.0, 1e-30);
  EXPECT_EQ(cal.electrode_count, 3);
  EXPECT_EQ(cal.high_pressure_pa, 3e5);
  // The empty recording's pressure (the reference 1 bar by default).
  EXPECT_NEAR(cal.low_gas_permittivity,
              gas_permittivity(Gas::kNitrogen, empty.conditions.pressure_pa, empty.conditions.temperature_k), 1e-15);
}

TEST(VerificationCalibrationBuild, RecoversLevelsAndNoise) {
  const auto ref = ect_test::make_calibration(2, 23);
  const double noise = 0.5e-15;
  const long frames = 400;
  const auto empty = ect_test::make_constant({ref.planes[0].c_low, ref.planes[1].c_low}, noise, frames, 1);
  const auto full = ect_test::make_constant({ref.planes[0].c_high, ref.planes[1].c_high}, noise, frames, 2);
  CalibrationBuildOptions o;
  o.measured_at = "2024-01-01";
  const auto cal = calibration_from_recordings(empty, full, o);
  EXPECT_EQ(cal.measured_at, "2024-01-01");
  for (int p = 0; p < 2; ++p)
    for (int m = 0; m < kPairs; ++m) {
      EXPECT_NEAR(cal.planes[p].c_low[m], ref.planes[p].c_low[m], 5 * noise / std::sqrt(double(frames)));
      EXPECT_NEAR(cal.planes[p].c_high[m], ref.planes[p].c_high[m], 5 * noise / std::sqrt(double(frames)));
      // Relative standard error of a 400-sample std is about 3.5 %.
      EXPECT_NEAR(cal.planes[p].noise_low[m] / noise, 1.0, 0.2);
      EXPECT_NEAR(cal.planes[p].noise_high[m] / noise, 1.0, 0.2);
    }
  EXPECT_NO_THROW(cal.validate("test"));
}

TEST(BadInputCalibrationBuild, ClearErrors) {
  const auto ref = ect_test::make_calibration(1, 24);
  const auto empty = ect_test::make_constant({ref.planes[0].c_low}, 1e-16, 20, 1);
  const auto full = ect_test::make_constant({ref.planes[0].c_high}, 1e-16, 20, 2);

  auto nan_full = full;
  nan_full.planes[0].capacitance(1, 4) = kNaN;
  std::string msg = error_of<ect::DataError>([&] { calibration_from_recordings(empty, nan_full); });
  EXPECT_NE(msg.find("(1,3)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("P1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("full"), std::string::npos) << msg;

  auto dead = full;
  dead.planes[0].capacitance.row(11) = empty.planes[0].capacitance.row(11);  // C_H == C_L on (2,3)
  dead.planes[0].capacitance.row(11).array() -= 1e-15;
  msg = error_of<ect::DataError>([&] { calibration_from_recordings(empty, dead); });
  EXPECT_NE(msg.find("(2,3)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("C_H"), std::string::npos) << msg;

  // Swapped recordings fail on the first pair.
  msg = error_of<ect::DataError>([&] { calibration_from_recordings(full, empty); });
  EXPECT_NE(msg.find("(1,2)"), std::string::npos) << msg;

  auto wrong_pairs = full;
  wrong_pairs.planes[0].capacitance.conservativeResize(65, Eigen::NoChange);
  EXPECT_THROW(calibration_from_recordings(empty, wrong_pairs), ect::DataError);

  auto renamed = full;
  renamed.planes[0].name = "Q";
  msg = error_of<ect::DataError>([&] { calibration_from_recordings(empty, renamed); });
  EXPECT_NE(msg.find("P1"), std::string::npos) << msg;

  auto helium = empty;
  helium.conditions.gas = "helium";
  msg = error_of<ect::OptionError>([&] { calibration_from_recordings(helium, full); });
  EXPECT_NE(msg.find("helium"), std::string::npos) << msg;
  CalibrationBuildOptions explicit_eps;
  explicit_eps.low_gas_permittivity = 1.000065;
  EXPECT_NEAR(calibration_from_recordings(helium, full, explicit_eps).low_gas_permittivity, 1.000065, 1e-15);

  CalibrationBuildOptions seg;
  seg.segment = "packed-start";
  msg = error_of<ect::DataError>([&] { calibration_from_recordings(empty, full, seg); });
  EXPECT_NE(msg.find("packed-start"), std::string::npos) << msg;
  CalibrationBuildOptions bad_eps;
  bad_eps.low_gas_permittivity = 0.5;
  EXPECT_THROW(calibration_from_recordings(empty, full, bad_eps), ect::OptionError);
}
