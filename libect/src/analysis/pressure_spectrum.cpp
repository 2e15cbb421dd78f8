#include "ect/analysis/pressure_spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/core/error.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

void PressureSpectrumOptions::validate() const {
  const std::string at = "pressure spectrum options";
  require(!(window_end_s <= window_begin_s), at, "window_end_s", window_end_s, "> window_begin_s");
  require(fft_points >= 8, at, "fft_points", fft_points, ">= 8");
  welch.validate();
}

PressureSpectrum pressure_drop_spectrum(const Eigen::Ref<const Eigen::VectorXd>& t,
                                        const Eigen::Ref<const Eigen::VectorXd>& pb,
                                        const Eigen::Ref<const Eigen::VectorXd>& pt,
                                        const PressureSpectrumOptions& o) {
  o.validate();
  const std::string at = "pressure spectrum";
  if (pb.size() != t.size() || pt.size() != t.size())
    throw DataError(at + ": " + std::to_string(t.size()) + " times but " + std::to_string(pb.size()) +
                    " bottom and " + std::to_string(pt.size()) + " top pressures");
  std::vector<double> tw, dp;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(pb[i]) || !std::isfinite(pt[i]))
      throw DataError(at + ": sample " + std::to_string(i) + " is not finite");
    if (i > 0 && !(t[i] > t[i - 1]))
      throw DataError(at + ": time of sample " + std::to_string(i) + " (" + detail::to_text(t[i]) +
                      " s) is not after the previous one");
    if (t[i] >= o.window_begin_s && t[i] < o.window_end_s) {
      tw.push_back(t[i]);
      dp.push_back(pb[i] - pt[i]);
    }
  }
  const long n = static_cast<long>(dp.size());
  require(n >= 8, at, "samples in the window", n,
          ">= 8 (the series holds " + std::to_string(t.size()) + " samples; widen the window)");
  const double dt = (tw.back() - tw.front()) / static_cast<double>(n - 1);
  for (long i = 1; i < n; ++i) {
    const double d = tw[static_cast<std::size_t>(i)] - tw[static_cast<std::size_t>(i - 1)];
    if (std::abs(d - dt) > 1e-6 * dt)
      throw DataError(at + ": interval before the sample at " + detail::to_text(tw[static_cast<std::size_t>(i)]) +
                      " s is " + detail::to_text(d) + " s, not the mean interval " + detail::to_text(dt) +
                      " s (the samples must be uniform)");
  }
  const Eigen::Map<const Eigen::VectorXd> signal(dp.data(), n);
  PressureSpectrum s;
  s.samples = n;
  s.sample_interval_s = dt;
  s.mean_pa = signal.mean();
  s.std_pa = std::sqrt((signal.array() - s.mean_pa).square().mean());
  const double fs = 1.0 / dt;
  WelchOptions single{static_cast<int>(std::min<long>(o.fft_points, n)), 0.0, Detrend::kMean};
  s.periodogram = welch_psd(signal.head(single.segment_length), fs, single);
  WelchOptions w = o.welch;
  w.segment_length = static_cast<int>(std::min<long>(w.segment_length, n));
  s.welch = welch_psd(signal, fs, w);
  s.dominant_frequency_hz = s.welch.peak_frequency_hz;
  s.periodogram_peak_hz = s.periodogram.peak_frequency_hz;
  double num = 0.0, den = 0.0;
  for (Eigen::Index k = 1; k < s.welch.psd.size(); ++k) {
    num += s.welch.frequency_hz[k] * s.welch.psd[k];
    den += s.welch.psd[k];
  }
  s.mean_frequency_hz = den > 0.0 ? num / den : std::numeric_limits<double>::quiet_NaN();
  return s;
}

nlohmann::json to_json(const PressureSpectrum& s) {
  using detail_analysis::json_number;
  return {{"samples", s.samples},
          {"sample_interval_s", json_number(s.sample_interval_s)},
          {"mean_pa", json_number(s.mean_pa)},
          {"std_pa", json_number(s.std_pa)},
          {"dominant_frequency_hz", json_number(s.dominant_frequency_hz)},
          {"periodogram_peak_hz", json_number(s.periodogram_peak_hz)},
          {"mean_frequency_hz", json_number(s.mean_frequency_hz)},
          {"periodogram_segment_length", s.periodogram.segment_length},
          {"periodogram_df_hz", json_number(s.periodogram.df_hz)},
          {"welch_segment_length", s.welch.segment_length},
          {"welch_segments", s.welch.segments},
          {"welch_df_hz", json_number(s.welch.df_hz)},
          {"welch_total_power_pa2", json_number(s.welch.total_power)}};
}

}  // namespace ect::analysis
