#include "ect/calibration/quality.hpp"

#include <algorithm>
#include <cmath>

#include "ect/core/error.hpp"

namespace ect::calibration {

void QualityOptions::validate() const {
  require(!std::isnan(saturation_low_f) && saturation_low_f != std::numeric_limits<double>::infinity(),
          "quality options", "saturation_low_f", saturation_low_f, "a number or -inf");
  require(!std::isnan(saturation_high_f) && saturation_high_f > saturation_low_f, "quality options",
          "saturation_high_f", saturation_high_f, "> saturation_low_f = " + detail::to_text(saturation_low_f));
  require(std::isfinite(dead_tolerance_f) && dead_tolerance_f >= 0.0, "quality options", "dead_tolerance_f",
          dead_tolerance_f, "finite and >= 0 F");
  require(pair_low_f.size() == pair_high_f.size(), "quality options", "pair_high_f size", pair_high_f.size(),
          "= pair_low_f size " + std::to_string(pair_low_f.size()));
}

void SaturationOptions::validate() const {
  require(!std::isnan(low_f) && low_f != std::numeric_limits<double>::infinity(), "saturation options", "low_f",
          low_f, "a number or -inf [F]");
  require(!std::isnan(high_f) && high_f > low_f, "saturation options", "high_f", high_f,
          "> low_f = " + detail::to_text(low_f) + " F");
  require(span_margin > 0.0, "saturation options", "span_margin", span_margin,
          "> 0 (calibration spans beyond C_L and C_H; inf = no per-pair limit)");
}

QualityOptions quality_options(const SaturationOptions& s, const data::PlaneCalibration& plane) {
  s.validate();
  QualityOptions q;
  q.saturation_low_f = s.low_f;
  q.saturation_high_f = s.high_f;
  if (std::isinf(s.span_margin)) return q;
  const Eigen::ArrayXd span = (plane.c_high - plane.c_low).array();
  q.pair_low_f = plane.c_low.array() - s.span_margin * span;
  q.pair_high_f = plane.c_high.array() + s.span_margin * span;
  return q;
}

FrameQuality assess_quality(const Eigen::Ref<const Eigen::MatrixXd>& raw, const QualityOptions& options) {
  options.validate();
  const Eigen::Index pairs = raw.rows();
  const bool per_pair = options.pair_low_f.size() > 0;
  require(!per_pair || options.pair_low_f.size() == pairs, "quality options", "pair_low_f size",
          options.pair_low_f.size(), "= pairs of the block " + std::to_string(pairs));
  const Eigen::Index frames = raw.cols();
  FrameQuality q;
  q.frame_flags.assign(static_cast<std::size_t>(frames), 0);
  q.pair_flags.assign(static_cast<std::size_t>(pairs), 0);
  q.pair_saturated_frames.assign(static_cast<std::size_t>(pairs), 0);
  std::vector<double> lo(static_cast<std::size_t>(pairs), std::numeric_limits<double>::infinity());
  std::vector<double> hi(static_cast<std::size_t>(pairs), -std::numeric_limits<double>::infinity());
  std::vector<long> finite_count(static_cast<std::size_t>(pairs), 0);
  for (Eigen::Index j = 0; j < frames; ++j) {
    unsigned char flags = 0;
    for (Eigen::Index m = 0; m < pairs; ++m) {
      const double v = raw(m, j);
      const auto mi = static_cast<std::size_t>(m);
      if (!std::isfinite(v)) {
        flags |= kFrameNonFinite;
        ++q.non_finite_values;
        continue;
      }
      if (v <= options.saturation_low_f || v >= options.saturation_high_f ||
          (per_pair && (v <= options.pair_low_f(m) || v >= options.pair_high_f(m)))) {
        flags |= kFrameSaturated;
        ++q.pair_saturated_frames[mi];
      }
      lo[mi] = std::min(lo[mi], v);
      hi[mi] = std::max(hi[mi], v);
      ++finite_count[mi];
    }
    q.frame_flags[static_cast<std::size_t>(j)] = flags;
    if (flags & kFrameNonFinite) ++q.non_finite_frames;
    if (flags & kFrameSaturated) ++q.saturated_frames;
    if (flags) ++q.flagged_frames;
  }
  for (Eigen::Index m = 0; m < pairs; ++m) {
    const auto mi = static_cast<std::size_t>(m);
    // Fewer than two finite values cannot show that the channel responds.
    if (finite_count[mi] < 2 || hi[mi] - lo[mi] <= options.dead_tolerance_f) {
      q.pair_flags[mi] |= kPairDead;
      q.dead_pairs.push_back(static_cast<int>(m));
    }
    if (q.pair_saturated_frames[mi] > 0) {
      q.pair_flags[mi] |= kPairSaturated;
      q.saturated_pairs.push_back(static_cast<int>(m));
    }
  }
  return q;
}

}  // namespace ect::calibration
