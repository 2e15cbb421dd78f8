#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ect/calibration/gas.hpp"
#include "ect/concentration/concentration.hpp"
#include "ect/core/error.hpp"
#include "ect/data/calibration.hpp"

using namespace ect::concentration;

namespace {

constexpr ConcentrationModel kAllModels[] = {ConcentrationModel::kParallel, ConcentrationModel::kSeries,
                                             ConcentrationModel::kMaxwell, ConcentrationModel::kInvertedMaxwell,
                                             ConcentrationModel::kInvertedMaxwellPrinted};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr RangePolicy kAllPolicies[] = {RangePolicy::kClamp, RangePolicy::kExtrapolate};

// Clamp by default: these options are also used at ratios K where the default
// extrapolation limit 0.5 would put the pole of series/maxwell inside the range.
ConcentrationOptions options_for(ConcentrationModel m, double k_high, double k_low = 1.0,
                                 RangePolicy policy = RangePolicy::kClamp) {
  ConcentrationOptions o;
  o.model = m;
  o.k_high = k_high;
  o.k_low = k_low;
  o.range_policy = policy;
  if (policy == RangePolicy::kExtrapolate) {
    // Largest "round" limit <= 0.5 that keeps the pole -1/g at least 2x outside.
    const double g = moebius_parameter(m, (k_high - k_low) / k_low);
    o.extrapolation_limit = g * 0.5 < 0.5 ? 0.5 : 0.25 / g;
  }
  return o;
}

// Closed-form inverses written from the model formulas in absolute form (thesis 3.28,
// 3.32, 3.34 and the derived inverted-Maxwell inverse), valid as analytic continuation.
double closed_form_inverse(ConcentrationModel m, double y, double k) {
  switch (m) {
    case ConcentrationModel::kParallel: return y;
    case ConcentrationModel::kSeries: return k * y / (1 + y * (k - 1));
    case ConcentrationModel::kMaxwell: return y * (2 + k) / (3 + y * (k - 1));
    case ConcentrationModel::kInvertedMaxwell: return 3 * k * y / (2 * k + 1 + (k - 1) * y);
    case ConcentrationModel::kInvertedMaxwellPrinted: return (2 * y * k + y) / (3 * k + y - y * k);  // eq. 3.35
  }
  return kNaN;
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
    case ConcentrationModel::kInvertedMaxwellPrinted: {
      // No mixing law: eq. 3.35 as printed solved for K_EN, K_EN = 3K X / (2K + 1 + (K-1) X).
      const double k = kh / kl;
      return 3 * k * x / (2 * k + 1 + (k - 1) * x);
    }
  }
  return kNaN;
}

}  // namespace

TEST(UnitConcentrationNames, RoundTripAndRejectUnknown) {
  for (auto m : kAllModels) EXPECT_EQ(concentration_model_from_string(to_string(m)), m);
  EXPECT_EQ(to_string(ConcentrationModel::kInvertedMaxwell), "inverted-maxwell");
  EXPECT_EQ(concentration_quantity_from_string("porosity"), ConcentrationQuantity::kPorosity);
  for (auto p : kAllPolicies) EXPECT_EQ(range_policy_from_string(to_string(p)), p);
  EXPECT_EQ(to_string(RangePolicy::kClamp), "clamp");
  EXPECT_EQ(to_string(RangePolicy::kExtrapolate), "extrapolate");
  EXPECT_THROW(range_policy_from_string("extrapolated"), ect::OptionError);
  try {
    concentration_model_from_string("maxwel");
    FAIL() << "expected OptionError";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("maxwel"), std::string::npos);
    EXPECT_NE(msg.find("inverted-maxwell"), std::string::npos);
  }
}

TEST(UnitConcentrationNames, MixingLawListAndFullNameList) {
  // The iteration list holds the four mixing laws; the name list adds the printed eq. 3.35.
  ASSERT_EQ(kConcentrationModelNames.size(), 4u);
  ASSERT_EQ(kAllConcentrationModelNames.size(), 5u);
  for (std::size_t i = 0; i < kConcentrationModelNames.size(); ++i)
    EXPECT_EQ(kConcentrationModelNames[i], kAllConcentrationModelNames[i]);
  for (const auto& [m, name] : kConcentrationModelNames) EXPECT_NE(m, ConcentrationModel::kInvertedMaxwellPrinted);
  EXPECT_EQ(to_string(ConcentrationModel::kInvertedMaxwellPrinted), "inverted-maxwell-printed");
  EXPECT_EQ(concentration_model_from_string("inverted-maxwell-printed"), ConcentrationModel::kInvertedMaxwellPrinted);
}

TEST(KnownAnswerConcentration, ReferenceGasPermittivityIsTable31) {
  EXPECT_EQ(ect::kReferenceGasPermittivity, 1.00056);  // air, 1 bar (thesis Table 3.1)
  EXPECT_EQ(ConcentrationOptions{}.k_low, ect::kReferenceGasPermittivity);
  EXPECT_EQ(ect::data::Calibration{}.low_gas_permittivity, ect::kReferenceGasPermittivity);
}

TEST(KnownAnswerConcentration, PackedBedPermittivityEq325) {
  EXPECT_NEAR(packed_bed_permittivity(6.0, 1.0, 0.6), 4.0, 1e-12);  // thesis glass example
  EXPECT_NEAR(packed_bed_permittivity(2.25, 1.00056, 0.6), ConcentrationOptions{}.k_high, 1e-12);
}

TEST(KnownAnswerConcentration, EndpointsMapToThemselves) {
  for (double k : {1.0 + 1e-9, 1.75, 4.0, 80.0})
    for (auto m : kAllModels)
    for (auto policy : kAllPolicies) {
      ConcentrationConverter c(options_for(m, k, 1.0, policy));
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

// The printed eq. 3.35 is offered as its own model: its inverse is the printed formula, and
// for the default LLDPE bed (K_H = 1.750224, K_L = 1.00056, alpha = 0.6) it gives porosities
// higher than the derived inverted-maxwell inverse by 0.017 at K_EN = 0.9 and 0.046 at 0.5
// (docs/concentration.md; 0.0167 and 0.0461 before rounding).
TEST(KnownAnswerConcentration, PrintedEq335AgainstTheDerivedInverse) {
  const double k = 1.75;
  for (double y = 0.0; y <= 1.0; y += 0.05)
    EXPECT_NEAR(volume_fraction(ConcentrationModel::kInvertedMaxwellPrinted, y, k), (2 * y * k + y) / (3 * k + y - y * k),
                1e-15);
  ConcentrationOptions printed;  // LLDPE defaults
  printed.model = ConcentrationModel::kInvertedMaxwellPrinted;
  const ConcentrationConverter p(printed), d(ConcentrationOptions{});
  ASSERT_EQ(d.options().model, ConcentrationModel::kInvertedMaxwell);
  EXPECT_NEAR(p.porosity(0.9) - d.porosity(0.9), 0.017, 0.0005);
  EXPECT_NEAR(p.porosity(0.5) - d.porosity(0.5), 0.046, 0.0005);
  // The same differences from the closed forms: alpha (X_derived - X_printed).
  const double kk = printed.ratio();
  for (double y : {0.5, 0.9})
    EXPECT_NEAR(p.porosity(y) - d.porosity(y),
                0.6 * (3 * kk * y / (2 * kk + 1 + (kk - 1) * y) - (2 * y * kk + y) / (3 * kk + y - y * kk)), 1e-15);
  // Above the parallel bound: X < K_EN inside (0, 1); the endpoints are shared.
  for (double y = 0.05; y < 1.0; y += 0.05) EXPECT_LT(p.volume_fraction(y), y);
  EXPECT_EQ(p.volume_fraction(0.0), 0.0);
  EXPECT_EQ(p.volume_fraction(1.0), 1.0);
  EXPECT_NEAR(p.moebius_parameter(), -(kk - 1) / (3 * kk), 1e-15);
}

TEST(InvariantConcentration, RoundTripAndMonotone) {
  for (double k : {1.0 + 1e-6, 1.75, 6.0, 80.0})
    for (auto m : kAllModels)
    for (auto policy : kAllPolicies) {
      ConcentrationConverter c(options_for(m, k, 1.0, policy));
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

// Every model, forward and inverse of one family: inverse(forward(x)) = x for the
// normalised relations and for the mixing rule in absolute permittivities, and the
// mixing rule is K_L + (K_H - K_L) times the normalised forward relation.
TEST(VerificationConcentration, MixtureAndInverseRoundTripForEveryModel) {
  for (const auto& [m, name] : kAllConcentrationModelNames)
    for (double kh : {1.00056 * 1.001, 1.750224, 4.0, 20.0}) {
      const double kl = 1.00056, k = kh / kl;
      for (int i = 0; i <= 200; ++i) {
        const double x = i / 200.0;
        const double y = normalised_permittivity(m, x, k);
        EXPECT_NEAR(volume_fraction(m, y, k), x, 1e-14) << name << " K_H=" << kh << " X=" << x;
        const double ke = mixture_permittivity(m, x, kl, kh);
        EXPECT_NEAR(ke, kl + (kh - kl) * y, 1e-14 * kh) << name;
        EXPECT_NEAR(mixture_volume_fraction(m, std::fmin(ke, kh), kl, kh), x, 1e-12) << name << " K_H=" << kh;
      }
      EXPECT_EQ(mixture_permittivity(m, 0.0, kl, kh), kl) << name;
      EXPECT_NEAR(mixture_permittivity(m, 1.0, kl, kh), kh, 4e-15 * kh) << name;
    }
}

// The mixing rules in absolute permittivities against their definitions (thesis 3.26,
// 3.29 and Maxwell-Garnett in both phase arrangements).
TEST(VerificationConcentration, MixingRulesMatchTheirDefinitions) {
  const double lo = 1.0, hi = 4.0, x = 0.3;
  EXPECT_DOUBLE_EQ(mixture_permittivity(ConcentrationModel::kParallel, x, lo, hi), x * hi + (1 - x) * lo);
  EXPECT_NEAR(1.0 / mixture_permittivity(ConcentrationModel::kSeries, x, lo, hi), x / hi + (1 - x) / lo, 1e-14);
  // Maxwell-Garnett (packed-bed spheres in gas): (e - lo)/(e + 2 lo) = x (hi - lo)/(hi + 2 lo).
  const double em = mixture_permittivity(ConcentrationModel::kMaxwell, x, lo, hi);
  EXPECT_NEAR((em - lo) / (em + 2 * lo), x * (hi - lo) / (hi + 2 * lo), 1e-14);
  // Inverted: gas spheres (fraction 1-x) in packed bed.
  const double ei = mixture_permittivity(ConcentrationModel::kInvertedMaxwell, x, lo, hi);
  EXPECT_NEAR((ei - hi) / (ei + 2 * hi), (1 - x) * (lo - hi) / (lo + 2 * hi), 1e-14);
  // Wiener bounds: series <= maxwell <= inverted-maxwell <= parallel < printed eq. 3.35.
  EXPECT_LT(mixture_permittivity(ConcentrationModel::kSeries, x, lo, hi), em);
  EXPECT_LT(em, ei);
  EXPECT_LT(ei, mixture_permittivity(ConcentrationModel::kParallel, x, lo, hi));
  EXPECT_GT(mixture_permittivity(ConcentrationModel::kInvertedMaxwellPrinted, x, lo, hi), x * hi + (1 - x) * lo);
  // Equal permittivities are a valid (uniform) medium for the forward rule.
  for (auto m : kAllModels) EXPECT_EQ(mixture_permittivity(m, 0.4, 2.0, 2.0), 2.0);
}

TEST(KnownAnswerConcentration, GasSolidsPermittivityIsEq325ForAnyPorosity) {
  EXPECT_EQ(gas_solids_permittivity(2.25, 1.00056, 0.0), 2.25);
  EXPECT_EQ(gas_solids_permittivity(2.25, 1.00056, 1.0), 1.00056);
  EXPECT_NEAR(gas_solids_permittivity(2.25, 1.00056, 0.4), packed_bed_permittivity(2.25, 1.00056, 0.6), 1e-15);
  EXPECT_NEAR(gas_solids_permittivity(6.0, 1.0, 0.45), 6.0 * 0.55 + 0.45, 1e-15);
}

TEST(BadInputConcentration, MixtureArgumentsAreChecked) {
  EXPECT_THROW(mixture_permittivity(ConcentrationModel::kParallel, 0.5, 2.0, 1.0), ect::OptionError);
  EXPECT_THROW(mixture_permittivity(ConcentrationModel::kParallel, 1.2, 1.0, 2.0), ect::OptionError);
  EXPECT_THROW(mixture_permittivity(ConcentrationModel::kSeries, kNaN, 1.0, 2.0), ect::OptionError);
  EXPECT_THROW(mixture_permittivity(ConcentrationModel::kSeries, 0.5, 0.0, 2.0), ect::OptionError);
  EXPECT_THROW(mixture_volume_fraction(ConcentrationModel::kMaxwell, 1.5, 2.0, 2.0), ect::OptionError);
  try {
    mixture_volume_fraction(ConcentrationModel::kMaxwell, 2.5, 1.0, 2.0);
    FAIL() << "expected OptionError";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("mixture_permittivity = 2.5"), std::string::npos) << msg;
  }
  EXPECT_THROW(gas_solids_permittivity(2.25, 1.00056, 1.1), ect::OptionError);
  EXPECT_THROW(gas_solids_permittivity(0.5, 1.00056, 0.4), ect::OptionError);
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
      // Extrapolated, including beyond the limit guard: still finite and ~ parallel.
      ConcentrationConverter e(options_for(m, 1.0 + eps, 1.0, RangePolicy::kExtrapolate));
      for (double y : {-1e300, -0.5, -0.25, 1.25, 1.5, 1e300}) {
        const double x = e.volume_fraction(y);
        const double yl = std::fmin(std::fmax(y, -0.5), 1.5);
        ASSERT_TRUE(std::isfinite(x));
        EXPECT_NEAR(x, yl, 4 * eps + 1e-15) << to_string(m) << " y=" << y;
      }
    }
  }
}

TEST(InvariantConcentration, AnyFiniteInputGivesFiniteBoundedOutput) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-300, 300);
  for (double k : {1.0 + 1e-12, 1.75, 80.0})
    for (auto m : kAllModels)
      for (auto policy : kAllPolicies) {
        ConcentrationOptions o = options_for(m, k, 1.0, policy);
        ConcentrationConverter c(o);
        // Bounds of the policy from the model formula at the ends of the K_EN range.
        const double lo = policy == RangePolicy::kClamp ? 0.0 : -o.extrapolation_limit;
        const double hi = policy == RangePolicy::kClamp ? 1.0 : 1.0 + o.extrapolation_limit;
        EXPECT_EQ(c.lowest_normalised_permittivity(), lo);
        EXPECT_EQ(c.highest_normalised_permittivity(), hi);
        const double x_lo = closed_form_inverse(m, lo, k);
        const double x_hi = closed_form_inverse(m, hi, k);
        const double tol = 1e-12 * (1 + std::fabs(x_lo) + std::fabs(x_hi));
        for (int i = 0; i < 2000; ++i) {
          const double v = (i % 2 ? 1 : -1) * std::pow(10.0, exponent(rng));
          const double x = c.volume_fraction(v);
          const double p = c.porosity(v);
          ASSERT_TRUE(std::isfinite(x) && x >= x_lo - tol && x <= x_hi + tol) << to_string(policy) << " " << v;
          ASSERT_TRUE(std::isfinite(p) && p >= 1 - o.packing_fraction * (x_hi + tol) &&
                      p <= 1 - o.packing_fraction * (x_lo - tol))
              << to_string(policy) << " " << v;
        }
        for (double v : {std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                         std::numeric_limits<double>::denorm_min(), 1.0 + 1e-16, -0.0, -1e-300, 1.0 - 1e-16})
          ASSERT_TRUE(std::isfinite(c.volume_fraction(v)) && std::isfinite(c.porosity(v)));
      }
}

// Under kExtrapolate, outside [0, 1] the converter is the model formula itself, whose
// forward form, evaluated with the absolute-permittivity mixing law, returns K_EN.
TEST(VerificationConcentration, ExtrapolateIsTheAnalyticContinuation) {
  const double kh = 1.750224, kl = 1.00056, k = kh / kl;
  for (auto m : kAllModels) {
    ConcentrationOptions o = options_for(m, kh, kl, RangePolicy::kExtrapolate);
    ASSERT_EQ(o.extrapolation_limit, 0.5);  // default limit is valid at this K for all models
    ConcentrationConverter c(o);
    for (double y : {-0.5, -0.3, -0.05, -1e-9, 1 + 1e-9, 1.05, 1.3, 1.5}) {
      const double x = c.volume_fraction(y);
      EXPECT_NEAR(x, closed_form_inverse(m, y, k), 1e-13) << to_string(m) << " y=" << y;
      EXPECT_NEAR(reference(m, x, kh, kl), y, 1e-12) << to_string(m) << " y=" << y;
      const double p = c.porosity(y);
      EXPECT_NEAR(p, 1 - o.packing_fraction * x, 1e-15);
      if (y < 0) {
        EXPECT_LT(x, 0.0);
        EXPECT_GT(p, 1.0);  // porosity above 1 is kept (thesis section 6.3.1)
      } else {
        EXPECT_GT(x, 1.0);
        EXPECT_LT(p, 1.0 - o.packing_fraction);  // denser than the packed bed
      }
    }
    // Strictly monotone over the whole extended range.
    double prev = -kInf;
    for (int i = 0; i <= 2000; ++i) {
      const double y = -0.5 + 2.0 * i / 2000.0;
      const double x = c.volume_fraction(y);
      EXPECT_GT(x, prev) << to_string(m) << " y=" << y;
      prev = x;
    }
    // The guard: beyond +-limit the value at the limit.
    EXPECT_EQ(c.volume_fraction(-0.7), c.volume_fraction(-0.5));
    EXPECT_EQ(c.volume_fraction(-1e300), c.volume_fraction(-0.5));
    EXPECT_EQ(c.volume_fraction(2.0), c.volume_fraction(1.5));
    EXPECT_EQ(c.volume_fraction(1e300), c.volume_fraction(1.5));
  }
}

TEST(InvariantConcentration, PoliciesAgreeInsideTheUnitInterval) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto m : kAllModels) {
    ConcentrationConverter clamp(options_for(m, 1.75, 1.0, RangePolicy::kClamp));
    ConcentrationConverter extra(options_for(m, 1.75, 1.0, RangePolicy::kExtrapolate));
    for (int i = 0; i < 1000; ++i) {
      const double y = i == 0 ? 0.0 : i == 1 ? 1.0 : u(rng);
      EXPECT_EQ(clamp.volume_fraction(y), extra.volume_fraction(y));
      EXPECT_EQ(clamp.porosity(y), extra.porosity(y));
    }
    // Outside, clamp pins to the endpoints and extrapolate does not.
    EXPECT_EQ(clamp.volume_fraction(-0.2), 0.0);
    EXPECT_EQ(clamp.volume_fraction(1.2), 1.0);
    EXPECT_LT(extra.volume_fraction(-0.2), 0.0);
    EXPECT_GT(extra.volume_fraction(1.2), 1.0);
  }
}

TEST(UnitConcentrationBatch, CountsClampedAndNonFiniteFloat) {
  ConcentrationOptions o = options_for(ConcentrationModel::kInvertedMaxwell, 1.75);
  o.packing_fraction = 0.6;
  o.range_policy = RangePolicy::kClamp;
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
  EXPECT_EQ(s.limited, 0);  // no limit guard under clamp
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

TEST(UnitConcentrationBatch, CountsOutOfRangeAndLimitedUnderExtrapolate) {
  ConcentrationOptions o = options_for(ConcentrationModel::kInvertedMaxwell, 1.75);
  o.packing_fraction = 0.6;
  o.range_policy = RangePolicy::kExtrapolate;
  o.extrapolation_limit = 0.5;
  ConcentrationConverter c(o);
  Eigen::MatrixXf k(3, 4);  // pixels x frames
  k << -0.2f, 0.5f, 1.3f, -0.5f,
       0.0f, std::numeric_limits<float>::quiet_NaN(), 1.0f, 1.5f,
       2.0f, std::numeric_limits<float>::infinity(), -1e30f, 1e30f;
  Eigen::MatrixXf out(3, 4);
  const ConcentrationSummary s = c.convert(k, out, ConcentrationQuantity::kPorosity);
  EXPECT_EQ(s.values, 12);
  EXPECT_EQ(s.clamped_low, 3);   // -0.2, -1e30, -0.5: out of range, converted by extrapolation
  EXPECT_EQ(s.clamped_high, 4);  // 1.3, 2.0, 1.5, 1e30
  EXPECT_EQ(s.clamped(), 7);
  EXPECT_EQ(s.non_finite, 2);
  EXPECT_EQ(s.limited, 3);  // 2.0, -1e30, 1e30 beyond [-0.5, 1.5]; the limits themselves are not
  EXPECT_NEAR(out(0, 0), 1.0 - 0.6 * closed_form_inverse(o.model, -0.2, 1.75), 1e-6);
  EXPECT_GT(out(0, 0), 1.0f);
  EXPECT_LT(out(0, 2), 0.4f);
  EXPECT_NEAR(out(0, 2), 1.0 - 0.6 * closed_form_inverse(o.model, 1.3, 1.75), 1e-6);
  EXPECT_EQ(out(2, 0), out(1, 3));  // 2.0 limited to 1.5
  EXPECT_EQ(out(2, 2), out(0, 3));  // -1e30 limited to -0.5
  EXPECT_EQ(out(2, 3), out(1, 3));
  EXPECT_TRUE(std::isnan(out(1, 1)));
  EXPECT_TRUE(std::isnan(out(2, 1)));
  for (int i = 0; i < 12; ++i)
    if (std::isfinite(k(i))) EXPECT_TRUE(std::isfinite(out(i)));
  // Double, in place, same counts.
  Eigen::MatrixXd kd = k.cast<double>();
  const ConcentrationSummary sd = c.convert(kd, ConcentrationQuantity::kVolumeFraction);
  EXPECT_EQ(sd.clamped_low, 3);
  EXPECT_EQ(sd.clamped_high, 4);
  EXPECT_EQ(sd.limited, 3);
  EXPECT_EQ(sd.non_finite, 2);
}

TEST(UnitConcentrationOptions, DefaultsExtrapolateWithLimitHalf) {
  const ConcentrationOptions o;
  EXPECT_EQ(o.range_policy, RangePolicy::kExtrapolate);
  EXPECT_EQ(o.extrapolation_limit, 0.5);
  ConcentrationConverter c(o);
  EXPECT_GT(c.porosity(-0.1), 1.0);
}

// Pole of X = (1+g) y / (1 + g y) at y = -1/g. Series at K = 4: g = 3, pole -1/3.
TEST(BadInputConcentration, PoleInsideExtrapolationRangeIsRejected) {
  ConcentrationOptions o = options_for(ConcentrationModel::kSeries, 4.0);
  o.range_policy = RangePolicy::kExtrapolate;
  o.extrapolation_limit = 0.5;
  try {
    o.validate();
    FAIL() << "expected OptionError";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("extrapolation_limit = 0.5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("pole"), std::string::npos) << msg;
    EXPECT_NE(msg.find("series"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0.333333"), std::string::npos) << msg;  // 1/g
  }
  EXPECT_THROW(ConcentrationConverter{o}, ect::OptionError);
  o.extrapolation_limit = 1.0 / 3.0;  // pole exactly at -limit (3 * (1/3.0) == 1 in double)
  EXPECT_THROW(o.validate(), ect::OptionError);
  o.range_policy = RangePolicy::kClamp;  // the limit is irrelevant under clamp
  EXPECT_NO_THROW(o.validate());

  // Maxwell: valid below K = 7 (g = 2) at limit 0.5, rejected above; inverted-maxwell never.
  EXPECT_NO_THROW(options_for(ConcentrationModel::kMaxwell, 6.9, 1.0, RangePolicy::kClamp).validate());
  ConcentrationOptions mx = options_for(ConcentrationModel::kMaxwell, 6.9);
  mx.range_policy = RangePolicy::kExtrapolate;
  EXPECT_NO_THROW(mx.validate());
  mx.k_high = 7.1;
  EXPECT_THROW(mx.validate(), ect::OptionError);
  ConcentrationOptions im = options_for(ConcentrationModel::kInvertedMaxwell, 1e12);
  im.range_policy = RangePolicy::kExtrapolate;
  EXPECT_NO_THROW(im.validate());

  // Printed eq. 3.35 (g = -(K-1)/(3K) = -1/4 at K = 4): pole at K_EN = 4, so the limit must
  // stay below -1/g - 1 = 3; the default 0.5 is valid at every K.
  ConcentrationOptions pr = options_for(ConcentrationModel::kInvertedMaxwellPrinted, 1e12, 1.0,
                                        RangePolicy::kExtrapolate);
  EXPECT_NO_THROW(pr.validate());
  pr.k_high = 4.0;
  pr.extrapolation_limit = 2.9;
  EXPECT_NO_THROW(pr.validate());
  pr.extrapolation_limit = 3.0;
  try {
    pr.validate();
    FAIL() << "expected OptionError";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("inverted-maxwell-printed"), std::string::npos) << msg;
    EXPECT_NE(msg.find("-1/g - 1 = 3"), std::string::npos) << msg;
  }
}

// The largest accepted limit brings the pole within rounding of -limit: the result at the
// guard is huge but finite, for any finite input.
TEST(InvariantConcentration, LimitNextToThePoleStaysFinite) {
  ConcentrationOptions o = options_for(ConcentrationModel::kSeries, 4.0);
  o.range_policy = RangePolicy::kExtrapolate;
  double limit = 1.0 / 3.0;
  while (!(1.0 - 3.0 * limit > 0.0)) limit = std::nextafter(limit, 0.0);
  o.extrapolation_limit = limit;
  ConcentrationConverter c(o);
  for (double v : {-std::numeric_limits<double>::max(), -1.0, -limit, -0.3, 0.0, 1.0, 1.0 + limit,
                   std::numeric_limits<double>::max()}) {
    EXPECT_TRUE(std::isfinite(c.volume_fraction(v))) << v;
    EXPECT_TRUE(std::isfinite(c.porosity(v))) << v;
  }
  EXPECT_LT(c.volume_fraction(-1.0), -1e10);  // near the pole, as the formula says
  // Parallel has no pole: any finite limit is accepted and stays finite.
  ConcentrationOptions par = options_for(ConcentrationModel::kParallel, 1.75);
  par.range_policy = RangePolicy::kExtrapolate;
  par.extrapolation_limit = std::numeric_limits<double>::max();
  ConcentrationConverter cp(par);
  for (double v : {-std::numeric_limits<double>::max(), std::numeric_limits<double>::max()}) {
    EXPECT_TRUE(std::isfinite(cp.volume_fraction(v))) << v;
    EXPECT_TRUE(std::isfinite(cp.porosity(v))) << v;
  }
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
  for (double l : {-0.1, kNaN, kInf})
    for (auto policy : kAllPolicies) {
      ConcentrationOptions p = o;
      p.range_policy = policy;
      p.extrapolation_limit = l;
      expect_option_error(p, "extrapolation_limit");
    }
}

TEST(BadInputConcentration, ForwardOutsideRangeAndShapeMismatch) {
  ConcentrationConverter c{ConcentrationOptions{}};
  EXPECT_THROW(c.normalised_permittivity(1.5), ect::OptionError);
  EXPECT_THROW(c.normalised_permittivity(kNaN), ect::OptionError);
  Eigen::MatrixXd in(4, 2), out(4, 3);
  in.setZero();
  EXPECT_THROW(c.convert(in, out, ConcentrationQuantity::kPorosity), ect::DataError);
}
