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
}

FrameQuality assess_quality(const Eigen::Ref<const Eigen::MatrixXd>& raw, const QualityOptions& options) {
  options.validate();
  const Eigen::Index pairs = raw.rows();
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
      if (v <= options.saturation_low_f || v >= options.saturation_high_f) {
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
