#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ect/concentration/concentration.hpp"
#include "ect/core/error.hpp"

using namespace ect::concentration;

namespace {

constexpr ConcentrationModel kAllModels[] = {ConcentrationModel::kParallel, ConcentrationModel::kSeries,
                                             ConcentrationModel::kMaxwell, ConcentrationModel::kInvertedMaxwell};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

ConcentrationOptions options_for(ConcentrationModel m, double k_high, double k_low = 1.0) {
  ConcentrationOptions o;
  o.model = m;
  o.k_high = k_high;
  o.k_low = k_low;
  return o;
}

// Independent references in ABSOLUTE permittivities, straight from the mixing laws,
// then normalised: K_EN = (K_E - K_L) / (K_H - K_L).
double normalise(double k_e, double kh, double kl) { return (k_e - kl) / (kh - kl); }
double parallel_reference(double x, double kh, double kl) { return normalise(x * kh + (1 - x) * kl, kh, kl); }
double series_reference(double x, double kh, double kl) { return normalise(1.0 / (x / kh + (1 - x) / kl), kh, kl); }
// Maxwell-Garnett: inclusions (permittivity ei, volume fraction f) in a host em:
//   (K_E - em)/(K_E + 2 em) = f (ei - em)/(ei + 2 em).
double maxwell_garnett(double em, double ei, double f) {
  const double b = f * (ei - em) / (ei + 2 * em);
  return em * (1 + 2 * b) / (1 - b);
}
double maxwell_reference(double x, double kh, double kl) { return normalise(maxwell_garnett(kl, kh, x), kh, kl); }
double inverted_maxwell_reference(double x, double kh, double kl) {
  return normalise(maxwell_garnett(kh, kl, 1.0 - x), kh, kl);  // gas bubbles (fraction 1-X) in packed bed
}
double reference(ConcentrationModel m, double x, double kh, double kl) {
  switch (m) {
    case ConcentrationModel::kParallel: return parallel_reference(x, kh, kl);
    case ConcentrationModel::kSeries: return series_reference(x, kh, kl);
    case ConcentrationModel::kMaxwell: return maxwell_reference(x, kh, kl);
    case ConcentrationModel::kInvertedMaxwell: return inverted_maxwell_reference(x, kh, kl);
  }
  return kNaN;
}

}  // namespace

TEST(UnitConcentrationNames, RoundTripAndRejectUnknown) {
  for (auto m : kAllModels) EXPECT_EQ(concentration_model_from_string(to_string(m)), m);
  EXPECT_EQ(to_string(ConcentrationModel::kInvertedMaxwell), "inverted-maxwell");
  EXPECT_EQ(concentration_quantity_from_string("porosity"), ConcentrationQuantity::kPorosity);
  try {
    concentration_model_from_string("maxwel");
    FAIL() << "expected OptionError";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("maxwel"), std::string::npos);
    EXPECT_NE(msg.find("inverted-maxwell"), std::string::npos);
  }
}

TEST(KnownAnswerConcentration, PackedBedPermittivityEq325) {
  EXPECT_NEAR(packed_bed_permittivity(6.0, 1.0, 0.6), 4.0, 1e-12);  // thesis glass example
  EXPECT_NEAR(packed_bed_permittivity(2.25, 1.00056, 0.6), ConcentrationOptions{}.k_high, 1e-12);
}

TEST(KnownAnswerConcentration, EndpointsMapToThemselves) {
  for (double k : {1.0 + 1e-9, 1.75, 4.0, 80.0})
    for (auto m : kAllModels) {
      ConcentrationConverter c(options_for(m, k));
      EXPECT_EQ(c.volume_fraction(0.0), 0.0) << to_string(m);
      EXPECT_NEAR(c.volume_fraction(1.0), 1.0, 1e-15) << to_string(m);
      EXPECT_EQ(c.normalised_permittivity(0.0), 0.0);
      EXPECT_NEAR(c.normalised_permittivity(1.0), 1.0, 1e-15);
    }
}

TEST(KnownAnswerConcentration, ParallelIsIdentity) {
  ConcentrationConverter c(options_for(ConcentrationModel::kParallel, 4.0));
  for (double y = 0; y <= 1.0; y += 0.01) {
    EXPECT_DOUBLE_EQ(c.volume_fraction(y), y);
    EXPECT_DOUBLE_EQ(c.normalised_permittivity(y), y);
  }
}

TEST(VerificationConcentration, ForwardMatchesMixingLawsInAbsolutePermittivity) {
  for (double kh : {1.750224, 4.0, 20.0})
    for (auto m : kAllModels) {
      ConcentrationConverter c(options_for(m, kh, 1.00056));
      for (double x = 0; x <= 1.0; x += 0.05)
        EXPECT_NEAR(c.normalised_permittivity(x), reference(m, x, kh, 1.00056), 1e-12)
            << to_string(m) << " K_H=" << kh << " X=" << x;
    }
}

TEST(KnownAnswerConcentration, ThesisClosedFormsSeriesAndMaxwell) {
  const double k = 4.0;
  for (double y = 0; y <= 1.0; y += 0.1) {
    EXPECT_NEAR(volume_fraction(ConcentrationModel::kSeries, y, k), k * y / (1 + y * (k - 1)), 1e-14);  // 3.32
    EXPECT_NEAR(volume_fraction(ConcentrationModel::kMaxwell, y, k), y * (2 + k) / (3 + y * (k - 1)), 1e-14);  // 3.34
    EXPECT_NEAR(normalised_permittivity(ConcentrationModel::kMaxwell, y, k), 3 * y / (2 + k + y * (1 - k)),
                1e-14);  // 3.33
  }
}

// Thesis eq. 3.35 as printed, X = (2 K_EN K + K_EN) / (3K + K_EN - K_EN K), equals our
// FORWARD inverted-Maxwell relation with X and K_EN interchanged, and it violates the
// parallel bound X >= K_EN that every mixture of a higher-permittivity material obeys.
TEST(KnownAnswerConcentration, ThesisEq335IsTheForwardRelation) {
  const double k = 1.75;
  for (double v = 0.05; v < 1.0; v += 0.05) {
    const double thesis_335 = (2 * v * k + v) / (3 * k + v - v * k);
    EXPECT_NEAR(normalised_permittivity(ConcentrationModel::kInvertedMaxwell, v, k), thesis_335, 1e-14);
    EXPECT_LT(thesis_335, v);  // would mean K_EN > X: above the Wiener (parallel) bound
    EXPECT_GT(volume_fraction(ConcentrationModel::kInvertedMaxwell, v, k), v);
  }
}

TEST(InvariantConcentration, RoundTripAndMonotone) {
  for (double k : {1.0 + 1e-6, 1.75, 6.0, 80.0})
    for (auto m : kAllModels) {
      ConcentrationConverter c(options_for(m, k));
      double prev = -1.0;
      for (int i = 0; i <= 1000; ++i) {
        const double x = i / 1000.0;
        const double y = c.normalised_permittivity(x);
        EXPECT_GE(y, 0.0);
        EXPECT_LE(y, 1.0);
        EXPECT_NEAR(c.volume_fraction(y), x, 1e-13) << to_string(m);
        if (i > 0) EXPECT_GT(y, prev) << to_string(m) << " K=" << k << " X=" << x;
        prev = y;
      }
    }
}

// Wiener and Hashin-Shtrikman bounds: series <= maxwell <= inverted-maxwell <= parallel.
TEST(InvariantConcentration, ModelsAreOrderedByTheBounds) {
  for (double k : {1.2, 1.75, 6.0})
    for (double x = 0.01; x < 1.0; x += 0.01) {
      const double s = normalised_permittivity(ConcentrationModel::kSeries, x, k);
      const double mx = normalised_permittivity(ConcentrationModel::kMaxwell, x, k);
      const double im = normalised_permittivity(ConcentrationModel::kInvertedMaxwell, x, k);
      EXPECT_LT(s, mx);
      EXPECT_LT(mx, im);
      EXPECT_LT(im, x);
    }
}

TEST(InvariantConcentration, RatioNearOneStaysFiniteAndTendsToParallel) {
  for (double eps : {1e-15, 1e-12, 1e-6}) {
    for (auto m : kAllModels) {
      ConcentrationConverter c(options_for(m, 1.0 + eps));
      for (double y = 0; y <= 1.0; y += 0.125) {
        const double x = c.volume_fraction(y);
        ASSERT_TRUE(std::isfinite(x));
        EXPECT_NEAR(x, y, 2 * eps + 1e-15);
      }
    }
  }
}

TEST(InvariantConcentration, AnyFiniteInputGivesFiniteBoundedOutput) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-300, 300);
  for (auto m : kAllModels) {
    ConcentrationOptions o = options_for(m, 1.75);
    ConcentrationConverter c(o);
    for (int i = 0; i < 2000; ++i) {
      const double v = (i % 2 ? 1 : -1) * std::pow(10.0, exponent(rng));
      const double x = c.volume_fraction(v);
      const double p = c.porosity(v);
      ASSERT_TRUE(std::isfinite(x) && x >= 0 && x <= 1) << v;
      ASSERT_TRUE(std::isfinite(p) && p >= 1 - o.packing_fraction && p <= 1) << v;
    }
    for (double v : {std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                     std::numeric_limits<double>::denorm_min(), 1.0 + 1e-16, -0.0})
      ASSERT_TRUE(std::isfinite(c.volume_fraction(v)));
  }
}

TEST(UnitConcentrationBatch, CountsClampedAndNonFiniteFloat) {
  ConcentrationOptions o = options_for(ConcentrationModel::kInvertedMaxwell, 1.75);
  o.packing_fraction = 0.6;
  ConcentrationConverter c(o);
  Eigen::MatrixXf k(3, 3);  // pixels x frames
  k << -0.2f, 0.5f, 1.3f,
       0.0f, std::numeric_limits<float>::quiet_NaN(), 1.0f,
       2.0f, std::numeric_limits<float>::infinity(), -1e30f;
  Eigen::MatrixXf out(3, 3);
  const ConcentrationSummary s = c.convert(k, out, ConcentrationQuantity::kPorosity);
  EXPECT_EQ(s.values, 9);
  EXPECT_EQ(s.clamped_low, 2);
  EXPECT_EQ(s.clamped_high, 2);
  EXPECT_EQ(s.non_finite, 2);
  EXPECT_EQ(s.clamped(), 4);
  EXPECT_FLOAT_EQ(out(0, 0), 1.0f);   // clamped to K_EN = 0 -> gas
  EXPECT_FLOAT_EQ(out(0, 2), 0.4f);   // clamped to K_EN = 1 -> packed bed, eps = 1 - alpha
  EXPECT_TRUE(std::isnan(out(1, 1)));
  EXPECT_TRUE(std::isnan(out(2, 1)));
  EXPECT_NEAR(out(0, 1), 1.0 - 0.6 * c.volume_fraction(0.5), 1e-6);
  // In place gives the same.
  Eigen::MatrixXf inplace = k;
  const ConcentrationSummary s2 = c.convert(inplace, ConcentrationQuantity::kPorosity);
  EXPECT_EQ(s2.clamped_low, s.clamped_low);
  EXPECT_EQ(s2.non_finite, s.non_finite);
  for (int i = 0; i < 9; ++i)
    if (!std::isnan(out(i))) EXPECT_EQ(inplace(i), out(i));
}

TEST(UnitConcentrationBatch, DoubleVolumeFractionAndColumnBlock) {
  ConcentrationConverter c(options_for(ConcentrationModel::kSeries, 4.0));
  Eigen::MatrixXd k = Eigen::MatrixXd::Random(50, 8) * 0.5 + Eigen::MatrixXd::Constant(50, 8, 0.5);
  Eigen::MatrixXd x = k;
  // Convert only frames 2..4 of the block (a column block, no copy).
  const ConcentrationSummary s = c.convert(x.middleCols(2, 3), ConcentrationQuantity::kVolumeFraction);
  EXPECT_EQ(s.values, 150);
  EXPECT_EQ(s.clamped(), 0);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 50; ++i) {
      if (j >= 2 && j < 5)
        EXPECT_NEAR(x(i, j), 4.0 * k(i, j) / (1 + 3.0 * k(i, j)), 1e-14);
      else
        EXPECT_EQ(x(i, j), k(i, j));
    }
}

TEST(BadInputConcentration, OptionsValidation) {
  auto expect_option_error = [](ConcentrationOptions o, const std::string& field) {
    try {
      o.validate();
      FAIL() << "expected OptionError for " << field;
    } catch (const ect::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_THROW(ConcentrationConverter{o}, ect::OptionError);
  };
  ConcentrationOptions o;
  EXPECT_NO_THROW(o.validate());
  ConcentrationOptions equal = o;
  equal.k_high = equal.k_low;  // K == 1
  expect_option_error(equal, "k_high");
  ConcentrationOptions inverted = o;
  inverted.k_high = 0.9;
  expect_option_error(inverted, "k_high");
  for (double a : {0.0, -0.1, 1.5, kNaN}) {
    ConcentrationOptions p = o;
    p.packing_fraction = a;
    expect_option_error(p, "packing_fraction");
  }
  for (double kl : {0.0, -1.0, kNaN, kInf}) {
    ConcentrationOptions p = o;
    p.k_low = kl;
    expect_option_error(p, "k_low");
  }
  ConcentrationOptions nan_high = o;
  nan_high.k_high = kNaN;
  expect_option_error(nan_high, "k_high");
}

TEST(BadInputConcentration, ForwardOutsideRangeAndShapeMismatch) {
  ConcentrationConverter c{ConcentrationOptions{}};
  EXPECT_THROW(c.normalised_permittivity(1.5), ect::OptionError);
  EXPECT_THROW(c.normalised_permittivity(kNaN), ect::OptionError);
  Eigen::MatrixXd in(4, 2), out(4, 3);
  in.setZero();
  EXPECT_THROW(c.convert(in, out, ConcentrationQuantity::kPorosity), ect::DataError);
}
