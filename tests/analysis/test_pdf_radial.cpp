// Porosity PDF, radial profile, plane fluctuation and windows.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include "ect/analysis/fluctuation.hpp"
#include "ect/analysis/porosity_pdf.hpp"
#include "ect/analysis/radial_profile.hpp"
#include "ect/analysis/window.hpp"
#include "ect/core/error.hpp"
#include "synthetic.hpp"

namespace ea = ect::analysis;
using ect::test::make_tomogram;

namespace {

// Porosity uniform on [0.35, 1.05): mean 0.7, variance 0.7^2/12, 1/14 above 1.
ect::data::Tomogram uniform_tomogram(long frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.35f, 1.05f);
  return make_tomogram(frames, 1, [&](int, int, long) { return u(rng); });
}

}  // namespace

TEST(KnownAnswerPdf, UniformDistributionMomentsAndDensity) {
  const auto t = uniform_tomogram(400, 1);  // 324,800 samples
  const ea::PorosityPdf pdf = ea::porosity_pdf(t, "P1", {});
  EXPECT_EQ(pdf.total_count, 400L * 812);
  EXPECT_EQ(pdf.frames_used, 400);
  EXPECT_EQ(pdf.frames_skipped, 0);
  EXPECT_NEAR(pdf.integral(), 1.0, 1e-12);
  EXPECT_EQ(pdf.below_range + pdf.above_range, 0);
  EXPECT_NEAR(pdf.mean, 0.70, 0.002);
  EXPECT_NEAR(pdf.variance, 0.7 * 0.7 / 12.0, 0.0005);
  EXPECT_NEAR(pdf.fraction_above_one, 0.05 / 0.70, 0.002);
  EXPECT_NEAR(pdf.fraction_below_packed, 0.05 / 0.70, 0.002);
  // Interior bins of a uniform density 1/0.7 = 1.4286 (about 3250 samples per bin).
  for (int k = 0; k < pdf.bin_count(); ++k) {
    const double c = pdf.bin_centre(k);
    if (c > 0.37 && c < 1.03) EXPECT_NEAR(pdf.density[k], 1.0 / 0.7, 0.1) << "bin centre " << c;
    if (c < 0.345 || c > 1.055) EXPECT_EQ(pdf.counts[k], 0) << "bin centre " << c;
  }
  EXPECT_NEAR(pdf.bin_width, 0.01, 1e-15);
  EXPECT_NEAR(pdf.lower_edge, 0.0, 1e-12);
  EXPECT_NEAR(pdf.upper_edge(), 1.2, 1e-9);
}

TEST(KnownAnswerPdf, MeanAndVarianceMatchTheSamplesExactly) {
  std::vector<float> v;
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.55f, 0.12f);
  for (int i = 0; i < 20000; ++i) v.push_back(g(rng));
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double var = 0;
  for (float x : v) var += (x - mean) * (x - mean);
  var /= v.size();
  const auto pdf = ea::porosity_pdf(std::span<const float>(v), {});
  EXPECT_NEAR(pdf.mean, mean, 1e-9);
  EXPECT_NEAR(pdf.variance, var, 1e-9);
  EXPECT_NEAR(pdf.integral(), 1.0, 1e-12);
  // The histogram mean agrees with the sample mean to within half a bin.
  EXPECT_NEAR((pdf.centres().array() * pdf.density.array()).sum() * pdf.bin_width, mean, 0.005);
}

TEST(UnitPdf, RangeExtendsByWholeBinsToKeepAllValues) {
  const std::vector<float> v{-0.031f, 0.2f, 0.5f, 1.0f, 1.37f};
  const auto pdf = ea::porosity_pdf(std::span<const float>(v), {});
  EXPECT_NEAR(pdf.lower_edge, -0.04, 1e-12);
  EXPECT_NEAR(pdf.upper_edge(), 1.38, 1e-9);
  EXPECT_EQ(pdf.below_range + pdf.above_range, 0);
  EXPECT_NEAR(pdf.integral(), 1.0, 1e-12);
  EXPECT_NEAR(pdf.fraction_above_one, 0.2, 1e-12);  // 1.37 only; 1.0 is not above 1
  EXPECT_NEAR(pdf.min_value, -0.031, 1e-6);
  EXPECT_NEAR(pdf.max_value, 1.37, 1e-6);
}

TEST(UnitPdf, FixedRangeCountsValuesOutside) {
  ea::PdfOptions o;
  o.extend_range = false;
  const std::vector<float> v{-0.5f, 0.25f, 0.75f, 2.0f};
  const auto pdf = ea::porosity_pdf(std::span<const float>(v), o);
  EXPECT_EQ(pdf.below_range, 1);
  EXPECT_EQ(pdf.above_range, 1);
  EXPECT_EQ(pdf.total_count, 4);
  EXPECT_NEAR(pdf.integral(), 0.5, 1e-12);
  EXPECT_EQ(pdf.bin_count(), 120);
}

TEST(UnitPdf, L1DistanceIdenticalDisjointAndPartial) {
  const std::vector<float> a{0.41f, 0.42f, 0.43f, 0.44f};
  const std::vector<float> b{0.81f, 0.82f, 0.83f, 0.84f};
  const std::vector<float> c{0.41f, 0.42f, 0.83f, 0.84f};
  const auto pa = ea::porosity_pdf(std::span<const float>(a), {});
  const auto pb = ea::porosity_pdf(std::span<const float>(b), {});
  const auto pc = ea::porosity_pdf(std::span<const float>(c), {});
  EXPECT_NEAR(ea::pdf_l1_distance(pa, pa), 0.0, 1e-12);
  EXPECT_NEAR(ea::pdf_l1_distance(pa, pb), 2.0, 1e-12);
  EXPECT_NEAR(ea::pdf_l1_distance(pa, pc), 1.0, 1e-12);
  EXPECT_NEAR(ea::pdf_l1_distance(pc, pa), 1.0, 1e-12);
}

TEST(BadInputPdf, DifferentBinWidthsCannotBeCompared) {
  const std::vector<float> a{0.5f, 0.6f};
  ea::PdfOptions o;
  o.bin_width = 0.02;
  const auto p1 = ea::porosity_pdf(std::span<const float>(a), {});
  const auto p2 = ea::porosity_pdf(std::span<const float>(a), o);
  EXPECT_THROW(ea::pdf_l1_distance(p1, p2), ect::OptionError);
}

TEST(BadInputPdf, OptionsNameTheField) {
  ea::PdfOptions o;
  o.bin_width = 0.0;
  try {
    o.validate();
    FAIL() << "bin_width = 0 accepted";
  } catch (const ect::OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("bin_width"), std::string::npos) << e.what();
  }
  o = {};
  o.range_max = -1.0;
  EXPECT_THROW(o.validate(), ect::OptionError);
  const std::vector<float> bad{0.5f, std::nanf("")};
  EXPECT_THROW(ea::porosity_pdf(std::span<const float>(bad), {}), ect::DataError);
}

TEST(BadInputWindow, EmptyAndBeyondTheRecording) {
  const auto t = uniform_tomogram(50, 2);
  ea::PdfOptions o;
  o.window = {10, 10};
  EXPECT_THROW(ea::porosity_pdf(t, "P1", o), ect::OptionError);
  o.window = {40, 60};
  EXPECT_THROW(ea::porosity_pdf(t, "P1", o), ect::OptionError);
  o.window = {50, -1};
  EXPECT_THROW(ea::porosity_pdf(t, "P1", o), ect::OptionError);
  o.window = {-1, 10};
  EXPECT_THROW(ea::porosity_pdf(t, "P1", o), ect::OptionError);
  EXPECT_THROW(ea::window_from_seconds(t, 1.0, 2.0), ect::OptionError);  // recording is 0..0.49 s
  EXPECT_THROW(ea::window_from_seconds(t, 0.3, 0.3), ect::OptionError);
  EXPECT_THROW(ea::porosity_pdf(t, "P7", {}), ect::DataError);
}

TEST(UnitWindow, SecondsSelectHalfOpenFrameRange) {
  const auto t = uniform_tomogram(50, 2);
  const ea::FrameWindow w = ea::window_from_seconds(t, 0.1, 0.3);
  EXPECT_EQ(w.begin, 10);
  EXPECT_EQ(w.end, 30);
  ea::PdfOptions o;
  o.window = w;
  EXPECT_EQ(ea::porosity_pdf(t, "P1", o).frames_used, 20);
}

TEST(BadInputNonFinite, NaNFramesAreSkippedAndCountedOrRejected) {
  auto t = uniform_tomogram(100, 3);
  for (long f : {7L, 8L, 50L}) t.planes[0].porosity(528, f) = std::nanf("");  // centre pixel
  ASSERT_TRUE(t.mask[528]);
  const auto pdf = ea::porosity_pdf(t, "P1", {});
  EXPECT_EQ(pdf.frames_skipped, 3);
  EXPECT_EQ(pdf.frames_used, 97);
  EXPECT_EQ(pdf.total_count, 97L * 812);
  const auto rp = ea::radial_profile(t, "P1", {});
  EXPECT_EQ(rp.frames_skipped, 3);
  EXPECT_TRUE(rp.porosity.allFinite());
  const auto fl = ea::plane_fluctuation(t, "P1", {});
  EXPECT_EQ(fl.frames_skipped, 3);
  ea::PdfOptions strict;
  strict.non_finite = ea::NonFinitePolicy::kError;
  try {
    ea::porosity_pdf(t, "P1", strict);
    FAIL() << "NaN frame accepted under policy error";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 7"), std::string::npos) << e.what();
  }
  // A window made only of NaN frames is an error even under skip.
  ea::PdfOptions o;
  o.window = {7, 9};
  EXPECT_THROW(ea::porosity_pdf(t, "P1", o), ect::DataError);
}

TEST(UnitNonFinite, TimeSeriesBridgeNaNFramesLinearly) {
  auto t = make_tomogram(10, 1, [](int, int, long f) { return static_cast<float>(f); });
  t.planes[0].permittivity(528, 4) = std::nanf("");
  t.planes[0].permittivity(528, 5) = std::nanf("");
  const auto s = ea::plane_series(t, "P1", ea::Quantity::kPermittivity, {}, ea::NonFinitePolicy::kSkip);
  EXPECT_EQ(s.non_finite_frames, 2);
  EXPECT_NEAR(s.values[4], 4.0, 1e-9);
  EXPECT_NEAR(s.values[5], 5.0, 1e-9);
  EXPECT_EQ(s.finite[4], 0);
}

TEST(BadInputTomogram, InconsistentShapesAreDataErrors) {
  auto t = uniform_tomogram(5, 4);
  t.mask.resize(100);
  EXPECT_THROW(ea::porosity_pdf(t, "P1", {}), ect::DataError);
  auto u = uniform_tomogram(5, 4);
  u.time_s.resize(3);
  EXPECT_THROW(ea::plane_fluctuation(u, "P1", {}), ect::DataError);
}

TEST(InvariantRings, FourteenRingsOfFiftyEightPixels) {
  const auto mask = ect::test::centre_inside_mask(32);
  ASSERT_EQ(std::count(mask.begin(), mask.end(), 1), 812);
  const ea::RingPartition rings(32, mask, 14);
  ASSERT_EQ(rings.ring_count(), 14);
  std::set<int> seen;
  for (int k = 0; k < 14; ++k) {
    EXPECT_EQ(rings.ring(k).size(), 58u) << "ring " << k;
    for (int p : rings.ring(k)) {
      EXPECT_TRUE(mask[p]);
      EXPECT_EQ(rings.ring_of(p), k);
      EXPECT_TRUE(seen.insert(p).second) << "pixel " << p << " in two rings";
    }
    if (k > 0) EXPECT_LE(rings.max_radius()[k - 1], rings.min_radius()[k] + 1e-12);
    EXPECT_GT(rings.mean_radius()[k], k > 0 ? rings.mean_radius()[k - 1] : 0.0);
  }
  EXPECT_EQ(seen.size(), 812u);
  for (int p = 0; p < 1024; ++p)
    if (!mask[p]) EXPECT_EQ(rings.ring_of(p), -1);
}

TEST(InvariantRings, NonDividingCountsDifferByAtMostOne) {
  const auto mask = ect::test::centre_inside_mask(32);
  for (int k : {1, 5, 13, 15, 29}) {
    const ea::RingPartition rings(32, mask, k);
    std::size_t lo = 1000, hi = 0, total = 0;
    for (const auto& r : rings.rings()) {
      lo = std::min(lo, r.size());
      hi = std::max(hi, r.size());
      total += r.size();
    }
    EXPECT_EQ(total, 812u) << k;
    EXPECT_LE(hi - lo, 1u) << k;
    EXPECT_GE(rings.ring(k - 1).size(), rings.ring(0).size()) << "larger rings lie outward";
  }
  EXPECT_THROW(ea::RingPartition(32, mask, 0), ect::OptionError);
  EXPECT_THROW(ea::RingPartition(32, mask, 813), ect::OptionError);
}

TEST(KnownAnswerRadial, QuadraticRadialFunctionOnEqualAreaRings) {
  // eps(r, t) = 0.45 + 0.4 (1 - (r/R)^2) * (1 + 0.2 sin(2 pi t / 20)); over 40
  // frames (two periods) the time factor averages to 1. On equal-area ring k of
  // K, <(r/R)^2> = (k + 1/2) / K, so the ring value is 0.45 + 0.4 (1 - (k + 1/2)/K)
  // up to the pixelisation of the disc.
  const ea::RingPartition geom(32, ect::test::centre_inside_mask(32), 14);
  const auto t = make_tomogram(40, 1, [&](int, int p, long f) {
    const double r = geom.radius(p);
    return static_cast<float>(0.45 + 0.4 * (1 - r * r) * (1 + 0.2 * std::sin(2 * M_PI * f / 20.0)));
  });
  const auto rp = ea::radial_profile(t, "P1", {});
  ASSERT_EQ(rp.porosity.size(), 14);
  for (int k = 0; k < 14; ++k) {
    EXPECT_EQ(rp.pixel_count[k], 58);
    EXPECT_NEAR(rp.porosity[k], 0.45 + 0.4 * (1 - (k + 0.5) / 14.0), 0.01) << "ring " << k;
    const double r1 = std::sqrt(k / 14.0), r2 = std::sqrt((k + 1) / 14.0);
    const double mean_r = 2.0 / 3.0 * (r2 * r2 * r2 - r1 * r1 * r1) / (r2 * r2 - r1 * r1);
    EXPECT_NEAR(rp.mean_radius[k], mean_r, 0.03) << "ring " << k;
    if (k > 0) EXPECT_LT(rp.porosity[k], rp.porosity[k - 1]);
    // Ring-average std over time: amplitude 0.08 (1 - <r^2>) / sqrt(2).
    EXPECT_NEAR(rp.porosity_std[k], 0.4 * 0.2 * (1 - (k + 0.5) / 14.0) / std::sqrt(2.0), 0.003);
  }
  for (int p = 0; p < 1024; ++p)
    EXPECT_EQ(std::isnan(rp.mean_image[p]), t.mask[p] == 0) << p;
}

TEST(KnownAnswerFluctuation, SinusoidalPlaneAverage) {
  // Plane averages: eps = 0.5 + 0.1 sin(2 pi f / 25), x = 0.8 - 0.05 sin(...),
  // over 200 frames (8 periods): std = A / sqrt(2). A pixel-dependent pattern with
  // zero plane mean is added so that only the plane average matters.
  const auto t = make_tomogram(
      200, 2,
      [](int, int p, long f) {
        return static_cast<float>(0.5 + 0.1 * std::sin(2 * M_PI * f / 25.0) + ((p % 2) ? 0.02 : -0.02));
      },
      [](int, int, long f) { return static_cast<float>(0.8 - 0.05 * std::sin(2 * M_PI * f / 25.0)); });
  const auto fl = ea::plane_fluctuation(t, "P2", {});
  EXPECT_EQ(fl.frames_used, 200);
  EXPECT_NEAR(fl.std_porosity, 0.1 / std::sqrt(2.0), 1e-3);
  EXPECT_NEAR(fl.std_permittivity, 0.05 / std::sqrt(2.0), 1e-4);
  EXPECT_NEAR(fl.mean_permittivity, 0.8, 1e-5);
  EXPECT_NEAR(fl.mean_porosity, 0.5, 1e-4);  // the mask is symmetric: as many odd as even pixels
}
