// Drag closures: golden values computed independently (Python, formulas of docs/dpm.md),
// the 135/64 check and the Stokes limits.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/drag.hpp"

using namespace ect::sim::dpm;

TEST(UnitDragModel, NamesRoundTrip) {
  for (const auto& [model, name] : kDragModelNames) {
    EXPECT_EQ(to_string(model), name);
    EXPECT_EQ(drag_model_from_string(name), model);
  }
  EXPECT_THROW(drag_model_from_string("koch_hill"), ect::OptionError);
}

TEST(KnownAnswerDragKochHill, F0AndF3GoldenValues) {
  EXPECT_NEAR(koch_hill_f0(0.1), 2.82323, 5e-6);
  EXPECT_NEAR(koch_hill_f0(0.3), 9.43728, 5e-6);
  EXPECT_NEAR(koch_hill_f0(0.39), 17.06028, 5e-6);
  EXPECT_NEAR(koch_hill_f0(0.4), 18.51852, 5e-6);
  EXPECT_NEAR(koch_hill_f0(0.6), 93.75000, 5e-6);
  EXPECT_NEAR(koch_hill_f3(0.1), 0.12779, 5e-6);
  EXPECT_NEAR(koch_hill_f3(0.3), 0.26894, 5e-6);
  EXPECT_NEAR(koch_hill_f3(0.6), 2.46012, 5e-6);
  // Dilute limit: F0 -> 1 and F3 -> 0.0905 (the isolated-sphere form of 1.10.2).
  EXPECT_DOUBLE_EQ(koch_hill_f0(0.0), 1.0);
  EXPECT_NEAR(koch_hill_f3(0.0), 0.0905, 1e-15);
}

TEST(KnownAnswerDragKochHill, RealQuotient135Over64) {
  // With the integer quotient 135/64 = 2 (a bug in public CFDEM sources) F0(0.3) = 9.49701.
  EXPECT_NEAR(koch_hill_f0(0.3), 9.43728, 5e-6);
  EXPECT_GT(std::abs(koch_hill_f0(0.3) - 9.49701), 0.05);
  // Same quantity from the drag function at Re_p = 0.
  EXPECT_DOUBLE_EQ(drag_f(DragModel::kKochHill, 0.3, 0.0), koch_hill_f0(0.3));
}

TEST(KnownAnswerDragKochHill, JumpAtPhi04IsKept) {
  EXPECT_NEAR(koch_hill_f0(std::nextafter(0.4, 0.0)), 18.32752, 5e-6);
  EXPECT_NEAR(koch_hill_f0(0.4), 18.51852, 5e-6);
}

TEST(KnownAnswerDragKochHill, BetaAtRestN2OneBar) {
  // Design note 1.10.1: beta(phi = 0.3, Re_p -> 0) = 1745.0 kg m^-3 s^-1, mu = 1.747e-5 Pa s, d = 0.5 mm.
  EXPECT_NEAR(drag_beta(DragModel::kKochHill, 0.3, 0.0, 1.747e-5, 0.5e-3), 1744.977, 1e-3);
  // F grows linearly with Re_p with slope F3 / 2.
  const double f10 = drag_f(DragModel::kKochHill, 0.3, 10.0);
  EXPECT_NEAR(f10, 10.78197, 5e-6);
}

TEST(KnownAnswerDragHklBenyahia, PiecewiseGoldenValues) {
  EXPECT_NEAR(drag_f(DragModel::kHklBenyahia, 0.3, 10.0), 12.05325, 5e-6);
  EXPECT_NEAR(drag_f(DragModel::kHklBenyahia, 0.05, 200.0), 10.37828, 5e-6);
  EXPECT_NEAR(drag_f(DragModel::kHklBenyahia, 0.005, 1.0), 1.18750, 5e-6);   // 1 + 3/8 Re, Re = 0.5
  EXPECT_NEAR(drag_f(DragModel::kHklBenyahia, 0.005, 100.0), 3.24715, 5e-6); // F2 + F3 Re
  EXPECT_NEAR(drag_f(DragModel::kHklBenyahia, 0.2, 0.5), 5.45513, 5e-6);     // F0 + F1 Re^2
  EXPECT_NEAR(drag_f(DragModel::kHklBenyahia, 0.4, 10.0), 20.77079, 5e-6);
  EXPECT_DOUBLE_EQ(drag_f(DragModel::kHklBenyahia, 0.0, 0.0), 1.0);
}

TEST(KnownAnswerDragErgunWenYu, BothBranches) {
  EXPECT_NEAR(drag_f(DragModel::kErgunWenYu, 0.4, 10.0), 19.933128, 1e-6);  // Ergun, eps_f = 0.6
  EXPECT_NEAR(drag_f(DragModel::kErgunWenYu, 0.1, 10.0), 2.823064, 1e-6);   // Wen-Yu, eps_f = 0.9
  EXPECT_NEAR(drag_f(DragModel::kErgunWenYu, 0.05, 2000.0), 46.543246, 1e-6);  // C_d = 0.44
  EXPECT_DOUBLE_EQ(drag_f(DragModel::kErgunWenYu, 0.0, 0.0), 1.0);
}

TEST(InvariantDrag, StokesLimitOfTheParticleCoefficient) {
  const double mu = 1.747e-5, d = 0.5e-3;
  for (const auto& [model, name] : kDragModelNames)
    EXPECT_NEAR(drag_coefficient(model, 0.0, 0.0, mu, d), 3.0 * std::numbers::pi * mu * d, 1e-20) << name;
  // c = V beta / phi away from phi = 0.
  const double phi = 0.25, re = 7.0, volume = std::numbers::pi / 6.0 * d * d * d;
  for (const auto& [model, name] : kDragModelNames)
    EXPECT_NEAR(drag_coefficient(model, phi, re, mu, d) / (volume * drag_beta(model, phi, re, mu, d) / phi), 1.0,
                1e-14)
        << name;
}

TEST(BadInputDrag, RejectsOutOfRangeArguments) {
  EXPECT_THROW(drag_f(DragModel::kKochHill, -0.1, 1.0), ect::OptionError);
  EXPECT_THROW(drag_f(DragModel::kKochHill, 1.0, 1.0), ect::OptionError);
  EXPECT_THROW(drag_f(DragModel::kKochHill, 0.3, -1.0), ect::OptionError);
  EXPECT_THROW(drag_f(DragModel::kKochHill, std::nan(""), 1.0), ect::OptionError);
  EXPECT_THROW(drag_beta(DragModel::kKochHill, 0.3, 1.0, 0.0, 0.5e-3), ect::OptionError);
  try {
    drag_f(DragModel::kHklBenyahia, 0.3, -2.0);
    FAIL();
  } catch (const ect::OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("re_p"), std::string::npos);
  }
}
