#pragma once
// Power spectral density of a plane-averaged signal by Welch's method
// (P. D. Welch, IEEE Trans. Audio Electroacoust. 15 (1967) 70-73), FFTW3.
//
// The signal (length L, sample rate fs) is split into segments of N samples
// starting every N - round(overlap N) samples (50% overlap by default; a tail
// shorter than a segment is not used). Each segment is detrended (Detrend),
// multiplied by the periodic Hann window w[n] = 0.5 (1 - cos(2 pi n / N)) and
// transformed, X_k = sum_n w[n] x[n] exp(-2 pi i k n / N), k = 0..N/2. The
// one-sided density averaged over the S segments is
//     P_k = (1/S) sum_s c_k |X_k|^2 / (fs * sum_n w[n]^2)     [unit^2 / Hz],
// c_k = 1 for k = 0 and k = N/2, c_k = 2 otherwise, at f_k = k fs / N, df = fs / N.
// With this normalisation Parseval holds in the form
//     sum_k P_k df = (1/S) sum_s sum_n (w x)^2 / sum_n w^2,
// the window-weighted mean square, which equals the variance of the
// mean-removed signal for a stationary signal (exactly so for a flat window).
//
// Thread safety: fftw_plan creation/destruction is not thread-safe, so
// WelchEstimator guards both with a process-wide mutex; executing a plan is
// thread-safe, but one WelchEstimator (its buffers) must be used by one thread
// at a time.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "ect/analysis/window.hpp"
#include "ect/core/enum_names.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::analysis {

enum class Detrend {
  kNone,         // use the samples as they are
  kMean,         // remove the mean of the whole signal (default)
  kSegmentMean,  // remove each segment's own mean
};
inline constexpr std::array<std::pair<Detrend, std::string_view>, 3> kDetrendNames{{
    {Detrend::kNone, "none"},
    {Detrend::kMean, "mean"},
    {Detrend::kSegmentMean, "segment-mean"},
}};
inline std::string to_string(Detrend d) { return enum_to_string(kDetrendNames, d); }
inline Detrend detrend_from_string(std::string_view s) { return enum_from_string(kDetrendNames, s, "detrend"); }

struct WelchOptions {
  int segment_length = 512;  // N [samples]; 512 at 100 Hz gives df = 0.195 Hz
  double overlap = 0.5;      // fraction of N shared by consecutive segments, in [0, 0.95]
  Detrend detrend = Detrend::kMean;
  void validate() const;
};

struct PowerSpectrum {
  Eigen::VectorXd frequency_hz;  // k fs / N, k = 0..N/2
  Eigen::VectorXd psd;           // one-sided density [unit^2/Hz]
  double df_hz = 0.0;
  int segment_length = 0;
  int segments = 0;
  long samples_used = 0;         // samples covered by segments
  double variance = 0.0;         // population variance of the input samples
  double total_power = 0.0;      // sum_k psd_k * df (Parseval check against variance)
  double peak_frequency_hz = 0.0;  // frequency of the largest psd value with k >= 1
};

class WelchEstimator {
 public:
  explicit WelchEstimator(const WelchOptions& options);  // plans the FFT once (mutex-guarded)
  ~WelchEstimator();
  WelchEstimator(WelchEstimator&&) noexcept;
  WelchEstimator& operator=(WelchEstimator&&) noexcept;
  WelchEstimator(const WelchEstimator&) = delete;
  WelchEstimator& operator=(const WelchEstimator&) = delete;

  const WelchOptions& options() const;
  // Throws OptionError if the signal is shorter than one segment or
  // sample_rate_hz <= 0; DataError for non-finite samples.
  PowerSpectrum estimate(const Eigen::Ref<const Eigen::VectorXd>& signal, double sample_rate_hz);
  // The OptionError estimate() throws for a signal of `samples` samples shorter than
  // one segment (checked before a streamed pass forms the signal).
  void check_length(long samples) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-shot convenience (creates a WelchEstimator).
PowerSpectrum welch_psd(const Eigen::Ref<const Eigen::VectorXd>& signal, double sample_rate_hz,
                        const WelchOptions& options);

struct SpectrumOptions {
  WelchOptions welch;
  Quantity quantity = Quantity::kPermittivity;  // plane average of this quantity
  FrameWindow window;
  NonFinitePolicy non_finite = NonFinitePolicy::kSkip;  // non-finite frames are bridged
  void validate() const { welch.validate(); }
};

struct PlaneSpectrum {
  std::string plane;
  Quantity quantity = Quantity::kPermittivity;
  long non_finite_frames = 0;
  PowerSpectrum spectrum;
};

// Spectrum of the plane-averaged signal at the tomogram's frame rate.
PlaneSpectrum plane_spectrum(const data::Tomogram& tomo, const std::string& plane, const SpectrumOptions& options);
// Same, reusing an estimator (its options' welch settings are used).
PlaneSpectrum plane_spectrum(const data::Tomogram& tomo, const std::string& plane, const SpectrumOptions& options,
                             WelchEstimator& estimator);

// JSON object of a plane spectrum's scalars: plane, quantity, segment_length,
// segments, df_hz, variance, total_power, peak_frequency_hz, non_finite_frames
// (the PSD itself is in the chart's CSV). Non-finite numbers are null.
nlohmann::json to_json(const PlaneSpectrum& spectrum);

}  // namespace ect::analysis
