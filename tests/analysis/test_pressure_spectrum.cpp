// Pressure-drop spectra (thesis 4.4.3) of known signals.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ect/analysis/pressure_spectrum.hpp"
#include "ect/core/error.hpp"

namespace ea = ect::analysis;

namespace {
struct Series {
  Eigen::VectorXd t, pb, pt;
};
// dp = offset + a sin(2 pi f t) sampled every 4 ms, absolute pressures around 8 bar.
Series sinusoid(long n, double f_hz, double a_pa, double offset_pa) {
  Series s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (long i = 0; i < n; ++i) {
    s.t[i] = 0.5 + 0.004 * static_cast<double>(i);
    s.pt[i] = 8e5;
    s.pb[i] = 8e5 + offset_pa + a_pa * std::sin(2.0 * std::numbers::pi * f_hz * 0.004 * static_cast<double>(i));
  }
  return s;
}
}  // namespace

TEST(KnownAnswerPressureSpectrum, SinusoidOnABinGivesItsFrequencyAndStd) {
  // 250 Hz sampling: f = 21 x 250/256 Hz lies on a bin of the 256-point Welch segments and
  // of the 2048-point periodogram; 2048 samples hold 168 whole periods.
  const double f = 21.0 * 250.0 / 256.0;
  const Series s = sinusoid(2048, f, 30.0, 270.0);
  const ea::PressureSpectrum p = ea::pressure_drop_spectrum(s.t, s.pb, s.pt, {});
  EXPECT_EQ(p.samples, 2048);
  EXPECT_NEAR(p.sample_interval_s, 0.004, 1e-12);
  EXPECT_NEAR(p.mean_pa, 270.0, 1e-9);
  EXPECT_NEAR(p.std_pa, 30.0 / std::sqrt(2.0), 1e-9);
  EXPECT_EQ(p.periodogram.segment_length, 2048);
  EXPECT_EQ(p.periodogram.segments, 1);
  EXPECT_EQ(p.welch.segment_length, 256);
  EXPECT_EQ(p.welch.segments, 15);
  EXPECT_NEAR(p.dominant_frequency_hz, f, 1e-12);
  EXPECT_NEAR(p.periodogram_peak_hz, f, 1e-12);
  // The periodic Hann window spreads an on-bin line over bins k-1, k, k+1 symmetrically.
  EXPECT_NEAR(p.mean_frequency_hz, f, 1e-6);
  // Parseval with a flat-spectrum check: total power = variance for whole periods.
  EXPECT_NEAR(p.welch.total_power, 450.0, 1e-6);
}

TEST(KnownAnswerPressureSpectrum, ShortRunsShortenTheSegmentsAndTheWindowSelects) {
  const double f = 10.0 * 250.0 / 128.0;  // on a bin of 128-point segments
  const Series s = sinusoid(750, f, 10.0, 0.0);  // a 3 s run
  ea::PressureSpectrumOptions o;
  o.welch.segment_length = 128;
  o.window_begin_s = 1.0;  // 1 s .. 3.496 s: 625 samples
  const ea::PressureSpectrum p = ea::pressure_drop_spectrum(s.t, s.pb, s.pt, o);
  EXPECT_EQ(p.samples, 625);
  EXPECT_EQ(p.periodogram.segment_length, 625);
  EXPECT_NEAR(p.dominant_frequency_hz, f, 1e-12);
}

TEST(BadInputPressureSpectrum, NonUniformSamplesAndEmptyWindowsAreRefused) {
  Series s = sinusoid(100, 10.0, 1.0, 0.0);
  s.t[50] += 0.001;
  EXPECT_THROW(ea::pressure_drop_spectrum(s.t, s.pb, s.pt, {}), ect::DataError);
  s = sinusoid(100, 10.0, 1.0, 0.0);
  ea::PressureSpectrumOptions o;
  o.window_begin_s = 100.0;
  EXPECT_THROW(ea::pressure_drop_spectrum(s.t, s.pb, s.pt, o), ect::OptionError);
  EXPECT_THROW(ea::pressure_drop_spectrum(s.t, s.pb.head(99), s.pt, {}), ect::DataError);
}
