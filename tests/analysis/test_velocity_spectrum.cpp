// Twin-plane cross-correlation, Welch spectra and u_mf correlations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ect/analysis/cross_correlation.hpp"
#include "ect/analysis/fluidization.hpp"
#include "ect/analysis/series.hpp"
#include "ect/analysis/spectrum.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/sensor.hpp"
#include "support/support.hpp"
#include "synthetic.hpp"
#include "twin_plane.hpp"

namespace ea = ect::analysis;
using ect::test::BubbleSignal;
using ect::test::make_tomogram;

namespace {

constexpr double kDelayFrames = 4.3;
constexpr double kSpacing = 0.05;  // m, thesis plane-centre distance
constexpr double kFrameRate = 100.0;

// Two planes: the upper plane sees the lower plane's bubble signal `delay` frames later
// (twin_plane.hpp), without per-pixel noise on the porosity.
ect::data::Tomogram twin_plane_tomogram(long frames, unsigned seed, double delay = kDelayFrames) {
  return ect::test::twin_plane_tomogram(frames, seed, delay, kFrameRate, false);
}

Eigen::VectorXd signal(long n, const std::function<double(long)>& f) {
  Eigen::VectorXd v(n);
  for (long i = 0; i < n; ++i) v[i] = f(i);
  return v;
}

}  // namespace

TEST(VerificationVelocity, NonIntegerDelayOfBubbleSignalWithNoise) {
  const auto t = twin_plane_tomogram(4000, 11);
  for (auto fit : {ea::PeakFit::kParabolic, ea::PeakFit::kGaussian}) {
    ea::VelocityOptions o;
    o.ccf.fit = fit;
    const auto v = ea::twin_plane_velocity(t, "P1", "P2", kSpacing, o);
    const auto& c = v.overall;
    ASSERT_TRUE(c.valid) << c.flag;
    EXPECT_EQ(c.lags.size(), 101);
    EXPECT_EQ(c.lags[c.peak_index], 4);
    EXPECT_NEAR(c.peak_lag, kDelayFrames, 0.1) << ea::to_string(fit);
    const double expected_v = kSpacing / (kDelayFrames / kFrameRate);
    EXPECT_NEAR(c.velocity_m_s, expected_v, 0.02 * expected_v) << ea::to_string(fit);
    EXPECT_NEAR(c.delay_s, c.peak_lag / kFrameRate, 1e-12);
    EXPECT_GT(c.peak_coefficient, 0.8);
    // CS from the raw product (eq. 6.2): positive, and at most 1 for a positive CCF.
    EXPECT_GT(c.strength, 0.0);
    EXPECT_LT(c.strength, 1.0);
    EXPECT_NEAR(c.strength, (c.raw_max - c.raw_min) / c.raw_max, 1e-12);
    EXPECT_EQ(c.fit_used, fit);
  }
}

TEST(VerificationVelocity, RawPeakSearchFindsTheSameDelay) {
  const auto t = twin_plane_tomogram(4000, 12);
  ea::VelocityOptions o;
  o.ccf.peak_on = ea::CcfKind::kRaw;
  const auto v = ea::twin_plane_velocity(t, "P1", "P2", kSpacing, o);
  ASSERT_TRUE(v.overall.valid) << v.overall.flag;
  EXPECT_NEAR(v.overall.peak_lag, kDelayFrames, 0.1);
}

TEST(VerificationVelocity, SlidingWindowsAndRingsAgreeWithTheOverallDelay) {
  const auto t = twin_plane_tomogram(3000, 13);
  ea::VelocityOptions o;
  o.sliding_length = 1000;
  o.sliding_step = 500;
  o.region = ea::CcfRegion::kRing;
  o.ring_count = 7;
  const auto v = ea::twin_plane_velocity(t, "P1", "P2", kSpacing, o);
  ASSERT_EQ(v.sliding.size(), 5u);
  EXPECT_EQ(v.sliding.front().begin_frame, 0);
  EXPECT_EQ(v.sliding.back().end_frame, 3000);
  EXPECT_NEAR(v.sliding[0].centre_time_s, 4.995, 1e-9);
  EXPECT_EQ(v.sliding_valid, 5);
  for (const auto& s : v.sliding) EXPECT_NEAR(s.ccf.peak_lag, kDelayFrames, 0.25);
  const double expected_v = kSpacing / (kDelayFrames / kFrameRate);
  EXPECT_NEAR(v.sliding_median_velocity_m_s, expected_v, 0.05 * expected_v);
  ASSERT_EQ(v.regions.size(), 7u);
  for (std::size_t k = 0; k < v.regions.size(); ++k) {
    EXPECT_EQ(v.region_ids[k], static_cast<int>(k));
    ASSERT_TRUE(v.regions[k].valid) << v.regions[k].flag;
    EXPECT_NEAR(v.regions[k].peak_lag, kDelayFrames, 0.2) << "ring " << k;
  }
}

TEST(VerificationVelocity, PerPixelCorrelationCoversTheMask) {
  const auto t = twin_plane_tomogram(600, 14);
  ea::VelocityOptions o;
  o.region = ea::CcfRegion::kPixel;
  o.ccf.max_lag = 20;
  const auto v = ea::twin_plane_velocity(t, "P1", "P2", kSpacing, o);
  ASSERT_EQ(v.regions.size(), 812u);
  int good = 0;
  for (std::size_t k = 0; k < v.regions.size(); ++k) {
    EXPECT_TRUE(t.mask[v.region_ids[k]]);
    good += v.regions[k].valid && std::abs(v.regions[k].peak_lag - kDelayFrames) < 0.5;
  }
  EXPECT_GT(good, 700);  // single pixels carry the 5% pixel noise
}

TEST(InvariantVelocity, ReversedPlanesGiveNegativeDelayAndAFlag) {
  const auto t = twin_plane_tomogram(3000, 15);
  const auto v = ea::twin_plane_velocity(t, "P2", "P1", kSpacing, {});
  EXPECT_FALSE(v.overall.valid);
  EXPECT_NEAR(v.overall.peak_lag, -kDelayFrames, 0.1);
  EXPECT_NE(v.overall.flag.find("non-positive delay"), std::string::npos) << v.overall.flag;
  EXPECT_TRUE(std::isnan(v.overall.velocity_m_s));
}

TEST(UnitVelocity, RawAndNormalisedCcfMatchTheirDefinitions) {
  // Direct evaluation of eq. 6.1 (mean over the overlapping products) and of rho.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.3, 1.0);
  const Eigen::VectorXd x1 = signal(60, [&](long) { return u(rng); });
  const Eigen::VectorXd x2 = signal(60, [&](long) { return u(rng); });
  ea::CcfOptions o;
  o.max_lag = 7;
  const auto c = ea::cross_correlate(x1, x2, kFrameRate, kSpacing, o);
  const Eigen::VectorXd f1 = (1.0 - x1.array()).matrix(), f2 = (1.0 - x2.array()).matrix();
  const double m1 = f1.mean(), m2 = f2.mean();
  const double s1 = std::sqrt((f1.array() - m1).square().mean()), s2 = std::sqrt((f2.array() - m2).square().mean());
  for (int i = 0; i < c.lags.size(); ++i) {
    const int m = c.lags[i];
    double raw = 0, cov = 0;
    int count = 0;
    for (int t = 0; t < 60; ++t)
      if (t + m >= 0 && t + m < 60) {
        raw += f1[t] * f2[t + m];
        cov += (f1[t] - m1) * (f2[t + m] - m2);
        ++count;
      }
    EXPECT_EQ(count, 60 - std::abs(m));
    EXPECT_NEAR(c.raw[i], raw / count, 1e-12) << "lag " << m;
    EXPECT_NEAR(c.normalised[i], cov / count / (s1 * s2), 1e-12) << "lag " << m;
  }
  EXPECT_EQ(c.lags[0], -7);
  EXPECT_EQ(c.lags[14], 7);
}

TEST(InvariantVelocity, FlatSignalIsFlagged) {
  const Eigen::VectorXd flat = Eigen::VectorXd::Constant(500, 0.7);
  const Eigen::VectorXd other = signal(500, [](long i) { return 0.7 + 0.01 * std::sin(i * 0.3); });
  const auto c = ea::cross_correlate(flat, other, kFrameRate, kSpacing, {});
  EXPECT_FALSE(c.valid);
  EXPECT_NE(c.flag.find("flat"), std::string::npos) << c.flag;
  EXPECT_TRUE(std::isnan(c.velocity_m_s));
  EXPECT_NEAR(c.raw_max, 0.3 * 0.3, 0.01);
}

TEST(InvariantVelocity, NearlyFlatNoiseIsWeak) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1e-3);
  const Eigen::VectorXd a = signal(3000, [&](long) { return 0.8 + g(rng); });
  const Eigen::VectorXd b = signal(3000, [&](long) { return 0.8 + g(rng); });
  const auto c = ea::cross_correlate(a, b, kFrameRate, kSpacing, {});
  EXPECT_FALSE(c.valid);
  EXPECT_NE(c.flag.find("weak"), std::string::npos) << c.flag;
}

TEST(InvariantVelocity, PeriodicSignalIsAmbiguous) {
  // Period 20 frames, delay 4.3: maxima at 4.3, 4.3 +- 20, ... are equally high.
  const auto x1 = signal(2000, [](long i) { return 0.8 - 0.1 * std::sin(2 * M_PI * i / 20.0); });
  const auto x2 = signal(2000, [](long i) { return 0.8 - 0.1 * std::sin(2 * M_PI * (i - 4.3) / 20.0); });
  const auto c = ea::cross_correlate(x1, x2, kFrameRate, kSpacing, {});
  EXPECT_FALSE(c.valid);
  EXPECT_NE(c.flag.find("ambiguous"), std::string::npos) << c.flag;
}

TEST(InvariantVelocity, DelayBeyondTheLagRangeIsAnEdgePeak) {
  const auto t = twin_plane_tomogram(3000, 16, 12.0);
  ea::VelocityOptions o;
  o.ccf.max_lag = 8;
  const auto v = ea::twin_plane_velocity(t, "P1", "P2", kSpacing, o);
  EXPECT_FALSE(v.overall.valid);
  EXPECT_NE(v.overall.flag.find("edge"), std::string::npos) << v.overall.flag;
  EXPECT_EQ(v.overall.lags[v.overall.peak_index], 8);
}

TEST(BadInputVelocity, SinglePlaneSamePlaneAndBadSpacing) {
  const auto one = make_tomogram(300, 1, [](int, int, long f) { return 0.5f + 0.1f * std::sin(f * 0.2f); });
  try {
    ea::twin_plane_velocity(one, "P1", "P2", kSpacing, {});
    FAIL() << "single-plane tomogram accepted";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("two planes"), std::string::npos) << e.what();
  }
  const auto two = twin_plane_tomogram(300, 17);
  EXPECT_THROW(ea::twin_plane_velocity(two, "P1", "P1", kSpacing, {}), ect::OptionError);
  EXPECT_THROW(ea::twin_plane_velocity(two, "P1", "P2", 0.0, {}), ect::OptionError);
  EXPECT_THROW(ea::twin_plane_velocity(two, "P1", "P3", kSpacing, {}), ect::DataError);
  ea::VelocityOptions o;
  o.window = {250, 300};  // 50 frames <= 2 * max_lag
  EXPECT_THROW(ea::twin_plane_velocity(two, "P1", "P2", kSpacing, o), ect::OptionError);
  o.window = {0, 400};
  EXPECT_THROW(ea::twin_plane_velocity(two, "P1", "P2", kSpacing, o), ect::OptionError);
  o = {};
  o.ccf.max_lag = 0;
  EXPECT_THROW(o.validate(), ect::OptionError);
  const Eigen::VectorXd a = Eigen::VectorXd::Zero(200), b = Eigen::VectorXd::Zero(150);
  EXPECT_THROW(ea::cross_correlate(a, b, kFrameRate, kSpacing, {}), ect::OptionError);
}

TEST(UnitVelocity, PlaneSpacingFromTheSensorFile) {
  const auto sensor = ect::test::thesis_sensor();
  EXPECT_NEAR(ea::plane_spacing(sensor, "P2", "P3"), 0.05, 1e-12);
  EXPECT_NEAR(ea::plane_spacing(sensor, "P1", "P4"), 0.15, 1e-12);
  EXPECT_THROW(ea::plane_spacing(sensor, "P1", "P9"), ect::DataError);
}

TEST(VerificationVelocity, NaNFramesAreBridgedAndCounted) {
  auto t = twin_plane_tomogram(2000, 18);
  for (long f = 100; f < 103; ++f) t.planes[1].permittivity(528, f) = std::nanf("");
  const auto v = ea::twin_plane_velocity(t, "P1", "P2", kSpacing, {});
  EXPECT_EQ(v.non_finite_frames_upper, 3);
  EXPECT_EQ(v.non_finite_frames_lower, 0);
  ASSERT_TRUE(v.overall.valid) << v.overall.flag;
  EXPECT_NEAR(v.overall.peak_lag, kDelayFrames, 0.1);
  ea::VelocityOptions strict;
  strict.non_finite = ea::NonFinitePolicy::kError;
  EXPECT_THROW(ea::twin_plane_velocity(t, "P1", "P2", kSpacing, strict), ect::DataError);
}

TEST(KnownAnswerSpectrum, SinusoidPeaksAtItsFrequencyAndParsevalHolds) {
  const double fs = 100.0, f0 = 3.0, amp = 0.05;
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0.0, 0.01);
  const auto x = signal(6000, [&](long i) { return 0.7 + amp * std::sin(2 * M_PI * f0 * i / fs) + g(rng); });
  const auto ps = ea::welch_psd(x, fs, {});
  EXPECT_EQ(ps.segment_length, 512);
  EXPECT_EQ(ps.segments, (6000 - 512) / 256 + 1);
  EXPECT_NEAR(ps.df_hz, fs / 512, 1e-12);
  EXPECT_EQ(ps.frequency_hz.size(), 257);
  EXPECT_NEAR(ps.peak_frequency_hz, f0, ps.df_hz);
  // Parseval: sum(PSD) df = variance = amp^2/2 + noise^2.
  EXPECT_NEAR(ps.variance, amp * amp / 2 + 1e-4, 0.03 * ps.variance);
  EXPECT_NEAR(ps.total_power, ps.variance, 0.02 * ps.variance);
  // Most of the power lies within +-2 bins of f0.
  const int k0 = static_cast<int>(std::round(f0 / ps.df_hz));
  const double near = ps.psd.segment(k0 - 2, 5).sum() * ps.df_hz;
  EXPECT_GT(near, 0.9 * amp * amp / 2);
}

TEST(KnownAnswerSpectrum, WhiteNoiseIsFlatAtTwiceVarianceOverFs) {
  const double fs = 100.0, sd = 0.2;
  std::mt19937 rng(22);
  std::normal_distribution<double> g(0.0, sd);
  const auto x = signal(20000, [&](long) { return g(rng); });
  for (auto d : {ea::Detrend::kMean, ea::Detrend::kSegmentMean, ea::Detrend::kNone}) {
    ea::WelchOptions o;
    o.segment_length = 256;
    o.detrend = d;
    const auto ps = ea::welch_psd(x, fs, o);
    EXPECT_NEAR(ps.total_power, ps.variance, 0.03 * ps.variance) << ea::to_string(d);
    const double level = 2 * sd * sd / fs;  // one-sided density of white noise
    const double mid = ps.psd.segment(20, 80).mean();
    EXPECT_NEAR(mid, level, 0.05 * level) << ea::to_string(d);
  }
}

TEST(UnitSpectrum, EstimatorIsReusableAndPlaneSpectrumUsesFrameRate) {
  ea::WelchEstimator est({});
  const auto x = signal(2048, [](long i) { return std::sin(2 * M_PI * 10.0 * i / 100.0); });
  const auto a = est.estimate(x, 100.0);
  const auto b = est.estimate(x, 100.0);
  EXPECT_EQ(a.psd, b.psd);
  ea::WelchEstimator moved = std::move(est);
  EXPECT_EQ(moved.estimate(x, 100.0).psd, a.psd);
  const auto t = make_tomogram(
      1024, 1, [](int, int, long) { return 0.5f; },
      [](int, int, long f) { return static_cast<float>(0.8 + 0.1 * std::sin(2 * M_PI * 5.0 * f / 50.0)); }, 50.0);
  ea::SpectrumOptions so;
  so.welch.segment_length = 256;
  const auto ps = ea::plane_spectrum(t, "P1", so);
  EXPECT_NEAR(ps.spectrum.peak_frequency_hz, 5.0, ps.spectrum.df_hz);
  EXPECT_NEAR(ps.spectrum.df_hz, 50.0 / 256, 1e-12);
}

TEST(BadInputSpectrum, SegmentLongerThanWindowAndBadOptions) {
  const Eigen::VectorXd x = Eigen::VectorXd::Random(300);
  EXPECT_THROW(ea::welch_psd(x, 100.0, {}), ect::OptionError);  // 512 > 300
  ea::WelchOptions o;
  o.segment_length = 4;
  EXPECT_THROW(o.validate(), ect::OptionError);
  o = {};
  o.overlap = 1.0;
  EXPECT_THROW(o.validate(), ect::OptionError);
  Eigen::VectorXd y = Eigen::VectorXd::Random(1000);
  y[10] = std::nan("");
  EXPECT_THROW(ea::welch_psd(y, 100.0, {}), ect::DataError);
}

TEST(KnownAnswerUmf, SmallAndLargeParticleLimits) {
  const ea::Gas n2 = ea::nitrogen(293.15);
  EXPECT_NEAR(n2.viscosity_pa_s, 1.75e-5, 0.02e-5);
  EXPECT_NEAR(n2.density(1e5), 1e5 * 0.0280134 / (8.314462618 * 293.15), 1e-9);
  const double g = ea::kStandardGravity;
  // Small particles (Ar << 1): Ergun -> u = d^2 (rho_p - rho_g) g eps^3 / (150 mu (1 - eps)),
  // Wen & Yu -> u = d^2 (rho_p - rho_g) g / (1650 mu).
  const ea::Particles fine{"fine", 20e-6, 1500.0, 1.0, 0.4};
  const double rg = n2.density(1e5), mu = n2.viscosity_pa_s, dd = fine.diameter_m * fine.diameter_m;
  const auto er = ea::minimum_fluidization(fine, n2, 1e5, ea::UmfCorrelation::kErgun);
  const auto wy = ea::minimum_fluidization(fine, n2, 1e5, ea::UmfCorrelation::kWenYu);
  EXPECT_LT(er.archimedes, 1.0);
  EXPECT_NEAR(er.u_mf_m_s, dd * (1500 - rg) * g * 0.064 / (150 * mu * 0.6), 0.01 * er.u_mf_m_s);
  EXPECT_NEAR(wy.u_mf_m_s, dd * (1500 - rg) * g / (1650 * mu), 0.01 * wy.u_mf_m_s);
  // Large particles (Ar >> 1e7): Wen & Yu -> Re = sqrt(0.0408 Ar) - 33.7,
  // Ergun -> u^2 = d (rho_p - rho_g) g eps^3 / (1.75 rho_g).
  const ea::Particles coarse{"coarse", 6e-3, 2500.0, 1.0, 0.4};
  const double rg20 = n2.density(20e5);
  const auto er2 = ea::minimum_fluidization(coarse, n2, 20e5, ea::UmfCorrelation::kErgun);
  const auto wy2 = ea::minimum_fluidization(coarse, n2, 20e5, ea::UmfCorrelation::kWenYu);
  EXPECT_GT(er2.archimedes, 1e8);
  EXPECT_NEAR(er2.u_mf_m_s, std::sqrt(6e-3 * (2500 - rg20) * g * 0.064 / (1.75 * rg20)), 0.03 * er2.u_mf_m_s);
  EXPECT_NEAR(wy2.u_mf_m_s, std::sqrt(6e-3 * (2500 - rg20) * g / (24.5 * rg20)), 0.03 * wy2.u_mf_m_s);
}

TEST(InvariantUmf, DecreasesWithPressureForBothCorrelationsAndParticles) {
  for (const auto& parts : {ea::lldpe_particles(), ea::glass_particles()}) {
    for (const auto correlation : {ea::UmfCorrelation::kErgun, ea::UmfCorrelation::kWenYu}) {
      ea::UmfSeriesOptions o;
      o.particles = parts;
      o.correlation = correlation;
      const auto s = ea::velocity_series(o);
      EXPECT_EQ(s.correlation, correlation);
      ASSERT_EQ(s.rows.size(), 6u);
      EXPECT_NEAR(s.rows[0].pressure_pa, 1e5, 1e-9);
      for (std::size_t i = 1; i < s.rows.size(); ++i) {
        EXPECT_LT(s.rows[i].u_mf_ergun_m_s, s.rows[i - 1].u_mf_ergun_m_s) << parts.name;
        EXPECT_LT(s.rows[i].u_mf_wen_yu_m_s, s.rows[i - 1].u_mf_wen_yu_m_s) << parts.name;
        EXPECT_LT(s.rows[i].u_multiple_m_s, s.rows[i - 1].u_multiple_m_s);
      }
      for (const auto& r : s.rows) {
        EXPECT_NEAR(r.u_constant_excess_m_s, r.u_mf_m_s + s.u_mf_reference_m_s, 1e-12);
        EXPECT_NEAR(r.u_multiple_m_s, 3.0 * r.u_mf_m_s, 1e-12);
        EXPECT_EQ(r.u_mf_m_s, correlation == ea::UmfCorrelation::kErgun ? r.u_mf_ergun_m_s : r.u_mf_wen_yu_m_s);
        // Ergun with eps_mf = 0.4, phi = 1 and Wen & Yu agree within a factor 2 for Geldart B.
        EXPECT_LT(std::abs(std::log(r.u_mf_ergun_m_s / r.u_mf_wen_yu_m_s)), std::log(2.0));
      }
      EXPECT_NEAR(s.rows[0].u_constant_excess_m_s, 2 * s.rows[0].u_mf_m_s, 1e-12);
    }
  }
}

TEST(InvariantUmf, SeriesDefaultIsErgun) {
  // Ergun with the presets' eps_mf reproduces the thesis tables (test_umf.cpp); Wen & Yu
  // is 19 % low for LLDPE at 1 bar, so the series default to Ergun.
  EXPECT_EQ(ea::UmfSeriesOptions{}.correlation, ea::UmfCorrelation::kErgun);
  EXPECT_EQ(ea::UmfSeries{}.correlation, ea::UmfCorrelation::kErgun);
  const auto s = ea::velocity_series(ea::UmfSeriesOptions{});
  EXPECT_EQ(s.correlation, ea::UmfCorrelation::kErgun);
  for (const auto& r : s.rows) EXPECT_EQ(r.u_mf_m_s, r.u_mf_ergun_m_s);
}

TEST(UnitUmf, ThesisTablesAreConsistentWithTheirDefinition) {
  for (const auto* table : {&ea::kThesisTable61Lldpe, &ea::kThesisTable62Glass}) {
    const double u1 = (*table)[0].u_mf_m_s;
    for (const auto& r : *table) {
      EXPECT_NEAR(r.u_constant_excess_m_s, r.u_mf_m_s + u1, 0.011) << r.pressure_bar;  // rounded to 0.01
      EXPECT_NEAR(r.u_three_umf_m_s, 3 * r.u_mf_m_s, 0.021) << r.pressure_bar;
    }
  }
}

TEST(BadInputUmf, InvalidParticlesAndPressures) {
  ea::Particles p = ea::lldpe_particles();
  p.voidage_mf = 1.2;
  EXPECT_THROW(ea::minimum_fluidization(p, ea::nitrogen(), 1e5, ea::UmfCorrelation::kErgun), ect::OptionError);
  EXPECT_THROW(ea::minimum_fluidization(ea::lldpe_particles(), ea::nitrogen(), -1.0, ea::UmfCorrelation::kWenYu),
               ect::OptionError);
  ea::Particles light = ea::lldpe_particles();
  light.density_kg_m3 = 1.0;  // lighter than nitrogen at 20 bar
  EXPECT_THROW(ea::minimum_fluidization(light, ea::nitrogen(), 20e5, ea::UmfCorrelation::kWenYu), ect::OptionError);
  EXPECT_THROW(ea::umf_correlation_from_string("richardson"), ect::OptionError);
  EXPECT_EQ(ea::umf_correlation_from_string("wen-yu"), ea::UmfCorrelation::kWenYu);
}

TEST(UnitSeries, RunsAreSortedByPressureWithCommonPdfBins) {
  const auto low = twin_plane_tomogram(800, 31);
  // A second run with a shifted porosity distribution.
  auto high = twin_plane_tomogram(800, 32);
  for (auto& p : high.planes) p.porosity.array() += 0.15f;
  ea::RunOptions o;
  o.plane_spacing_m = kSpacing;
  o.spectra.welch.segment_length = 256;
  const auto rh = ea::analyse_run(high, "20 bar", 20e5, o);
  const auto rl = ea::analyse_run(low, "1 bar", 1e5, o);
  ASSERT_EQ(rh.pdfs.size(), 2u);
  ASSERT_EQ(rh.spectra.size(), 2u);
  ASSERT_TRUE(rh.velocity.has_value());
  const auto c = ea::compare_runs({rh, rl}, "P1");
  ASSERT_EQ(c.labels.size(), 2u);
  EXPECT_EQ(c.labels[0], "1 bar");
  EXPECT_EQ(c.rows[0].pdf_l1_to_first, 0.0);
  EXPECT_GT(c.rows[1].pdf_l1_to_first, 0.5);
  EXPECT_NEAR(c.rows[1].mean_porosity - c.rows[0].mean_porosity, 0.15, 0.02);
  EXPECT_EQ(c.pdf_density.cols(), 2);
  EXPECT_EQ(c.pdf_density.rows(), c.pdf_centres.size());
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(c.pdf_density.col(j).sum() * 0.01, 1.0, 1e-9);
  EXPECT_EQ(c.radial_porosity.rows(), 14);
  EXPECT_TRUE(c.rows[0].has_velocity);
  EXPECT_TRUE(c.rows[0].velocity_valid) << c.rows[0].velocity_flag;
  EXPECT_THROW(ea::compare_runs({}, "P1"), ect::OptionError);
  EXPECT_THROW(ea::compare_runs({rl}, "P9"), ect::DataError);
}
