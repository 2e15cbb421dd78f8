#include "ect/analysis/spectrum.hpp"

#include <fftw3.h>

#include <cmath>
#include <mutex>
#include <numbers>

#include "ect/core/error.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

namespace {
// FFTW's planner keeps global state: creating or destroying plans from two
// threads at once is undefined, executing them is fine.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

void WelchOptions::validate() const {
  const std::string at = "spectrum options";
  require(segment_length >= 8, at, "segment_length", segment_length, ">= 8");
  require(overlap >= 0.0 && overlap <= 0.95, at, "overlap", overlap, "in [0, 0.95]");
  const int step = segment_length - static_cast<int>(std::lround(overlap * segment_length));
  require(step >= 1, at, "overlap", overlap, "a segment step of >= 1 sample");
}

struct WelchEstimator::Impl {
  WelchOptions options;
  int n = 0;
  double* in = nullptr;
  fftw_complex* out = nullptr;
  fftw_plan plan = nullptr;
  Eigen::VectorXd window;
  double window_power = 0.0;  // sum w^2

  explicit Impl(const WelchOptions& o) : options(o), n(o.segment_length) {
    window.resize(n);
    for (int i = 0; i < n; ++i) window[i] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * i / n));
    window_power = window.squaredNorm();
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    in = fftw_alloc_real(n);
    out = fftw_alloc_complex(n / 2 + 1);
    plan = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
    if (!plan) {
      fftw_free(in);
      fftw_free(out);
      throw Error("spectrum: FFTW could not plan a real transform of length " + std::to_string(n));
    }
  }
  ~Impl() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(out);
  }
};

WelchEstimator::WelchEstimator(const WelchOptions& options) {
  options.validate();
  impl_ = std::make_unique<Impl>(options);
}
WelchEstimator::~WelchEstimator() = default;
WelchEstimator::WelchEstimator(WelchEstimator&&) noexcept = default;
WelchEstimator& WelchEstimator::operator=(WelchEstimator&&) noexcept = default;

const WelchOptions& WelchEstimator::options() const { return impl_->options; }

void WelchEstimator::check_length(long samples) const {
  require(samples >= impl_->n, "spectrum", "segment_length", impl_->n,
          "<= samples in the window = " + std::to_string(samples) + " (shorten the segment or lengthen the window)");
}

PowerSpectrum WelchEstimator::estimate(const Eigen::Ref<const Eigen::VectorXd>& signal, double sample_rate_hz) {
  Impl& m = *impl_;
  const int n = m.n;
  const long len = signal.size();
  const std::string at = "spectrum";
  require(sample_rate_hz > 0 && std::isfinite(sample_rate_hz), at, "sample_rate_hz", sample_rate_hz, "> 0");
  check_length(len);
  if (!signal.allFinite()) throw DataError(at + ": the signal contains non-finite samples");

  const int step = n - static_cast<int>(std::lround(m.options.overlap * n));
  const int segments = static_cast<int>((len - n) / step + 1);
  const double mean = signal.mean();
  const int nf = n / 2 + 1;
  PowerSpectrum ps;
  ps.segment_length = n;
  ps.segments = segments;
  ps.samples_used = static_cast<long>(segments - 1) * step + n;
  ps.df_hz = sample_rate_hz / n;
  ps.variance = (signal.array() - mean).square().mean();
  ps.frequency_hz.resize(nf);
  for (int k = 0; k < nf; ++k) ps.frequency_hz[k] = k * ps.df_hz;
  ps.psd.setZero(nf);
  for (int s = 0; s < segments; ++s) {
    const auto seg = signal.segment(static_cast<long>(s) * step, n);
    double offset = 0.0;
    if (m.options.detrend == Detrend::kMean) offset = mean;
    if (m.options.detrend == Detrend::kSegmentMean) offset = seg.mean();
    for (int i = 0; i < n; ++i) m.in[i] = (seg[i] - offset) * m.window[i];
    fftw_execute(m.plan);
    for (int k = 0; k < nf; ++k) ps.psd[k] += m.out[k][0] * m.out[k][0] + m.out[k][1] * m.out[k][1];
  }
  const double scale = 1.0 / (segments * sample_rate_hz * m.window_power);
  for (int k = 0; k < nf; ++k) {
    const bool single = (k == 0) || (n % 2 == 0 && k == n / 2);  // DC and Nyquist appear once
    ps.psd[k] *= scale * (single ? 1.0 : 2.0);
  }
  ps.total_power = ps.psd.sum() * ps.df_hz;
  int kmax = 0;
  if (nf > 1) {
    ps.psd.tail(nf - 1).maxCoeff(&kmax);  // skip DC
    kmax += 1;
  }
  ps.peak_frequency_hz = ps.frequency_hz[kmax];
  return ps;
}

PowerSpectrum welch_psd(const Eigen::Ref<const Eigen::VectorXd>& signal, double sample_rate_hz,
                        const WelchOptions& options) {
  WelchEstimator est(options);
  return est.estimate(signal, sample_rate_hz);
}

PlaneSpectrum plane_spectrum(const data::Tomogram& tomo, const std::string& plane, const SpectrumOptions& options,
                             WelchEstimator& estimator) {
  const PlaneSeries s = plane_series(tomo, plane, options.quantity, options.window, options.non_finite);
  PlaneSpectrum out;
  out.plane = plane;
  out.quantity = options.quantity;
  out.non_finite_frames = s.non_finite_frames;
  out.spectrum = estimator.estimate(s.values, tomo.frame_rate_hz);
  return out;
}

PlaneSpectrum plane_spectrum(const data::Tomogram& tomo, const std::string& plane, const SpectrumOptions& options) {
  options.validate();
  WelchEstimator est(options.welch);
  return plane_spectrum(tomo, plane, options, est);
}

nlohmann::json to_json(const PlaneSpectrum& s) {
  using detail_analysis::json_number;
  return {{"plane", s.plane},
          {"quantity", to_string(s.quantity)},
          {"segment_length", s.spectrum.segment_length},
          {"segments", s.spectrum.segments},
          {"df_hz", json_number(s.spectrum.df_hz)},
          {"variance", json_number(s.spectrum.variance)},
          {"total_power", json_number(s.spectrum.total_power)},
          {"peak_frequency_hz", json_number(s.spectrum.peak_frequency_hz)},
          {"non_finite_frames", s.non_finite_frames}};
}

}  // namespace ect::analysis
