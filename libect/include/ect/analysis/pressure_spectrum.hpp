#pragma once
// Spectral analysis of the bed pressure drop (thesis section 4.4.3, Fig. 4.10, Table 4.3;
// Link et al. 2005): dp(t) = p_bottom(t) - p_top(t) of absolute pressures sampled every
// 4 ms, transformed over 2048 points, and the same signal by Welch's method.
//
// Two spectra of the mean-removed dp over the window's samples (spectrum.hpp conventions:
// periodic Hann window, one-sided density [Pa^2/Hz], sum_k P_k df = windowed mean square):
//   * periodogram: one segment of min(fft_points, samples) samples starting at the first
//     sample of the window (the thesis's 2048-point transform; a shorter run gives a
//     shorter segment, reported in segment_length);
//   * welch: segments of min(welch.segment_length, samples) samples, welch.overlap.
// Dominant frequency = frequency of the largest density with k >= 1 (spectrum.hpp); mean
// frequency = sum_{k>=1} f_k P_k / sum_{k>=1} P_k of the Welch spectrum (the "average
// frequency of the spectral analysis" of Table 4.3, read as the power-weighted mean).
// The std of dp is the population standard deviation over the window's samples.
//
// The samples must be uniformly spaced: every interval within 1e-6 relative of the mean
// interval (DataError naming the sample otherwise); the sample rate is 1 / mean interval.
#include <Eigen/Core>
#include <limits>
#include <nlohmann/json_fwd.hpp>

#include "ect/analysis/spectrum.hpp"

namespace ect::analysis {

struct PressureSpectrumOptions {
  // Samples with window_begin_s <= t < window_end_s (infinite = open).
  double window_begin_s = -std::numeric_limits<double>::infinity();
  double window_end_s = std::numeric_limits<double>::infinity();
  int fft_points = 2048;  // periodogram length (thesis: 2048), >= 8
  WelchOptions welch{256, 0.5, Detrend::kMean};  // 256 x 4 ms = 1.02 s segments, df = 0.98 Hz
  void validate() const;  // OptionError naming the field
};

struct PressureSpectrum {
  long samples = 0;
  double sample_interval_s = 0.0;
  double mean_pa = 0.0;      // mean pressure drop
  double std_pa = 0.0;       // population std of the pressure drop
  PowerSpectrum periodogram;
  PowerSpectrum welch;
  double dominant_frequency_hz = 0.0;  // Welch peak (k >= 1)
  double periodogram_peak_hz = 0.0;    // periodogram peak (k >= 1)
  double mean_frequency_hz = 0.0;      // power-weighted mean of the Welch spectrum (k >= 1)
};

// `time_s`, `p_bottom_pa`, `p_top_pa` of equal length (DataError otherwise), times
// strictly increasing; OptionError when the window holds fewer than 8 samples.
PressureSpectrum pressure_drop_spectrum(const Eigen::Ref<const Eigen::VectorXd>& time_s,
                                        const Eigen::Ref<const Eigen::VectorXd>& p_bottom_pa,
                                        const Eigen::Ref<const Eigen::VectorXd>& p_top_pa,
                                        const PressureSpectrumOptions& options);

// Scalars: samples, sample_interval_s, mean_pa, std_pa, dominant_frequency_hz,
// periodogram_peak_hz, mean_frequency_hz, segment lengths and counts, df of both.
nlohmann::json to_json(const PressureSpectrum& s);

}  // namespace ect::analysis
