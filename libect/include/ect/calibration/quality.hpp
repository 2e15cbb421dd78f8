#pragma once
// Quality flags for a block of RAW frames (pairs x frames, farads) so that bad frames
// are flagged and never silently imaged:
//  * per frame: kFrameNonFinite if any pair is NaN/inf, kFrameSaturated if any pair is
//    at a saturation limit (value <= saturation_low_f or >= saturation_high_f).
//    The bit values are those of data::PlaneTomogram::frame_flags (1 and 2).
//  * per pair: kPairDead if its finite values vary by no more than dead_tolerance_f over
//    the block (constant channel; also a pair with fewer than two finite values),
//    kPairSaturated if it is at a limit in at least one frame.
// Limits are scalar (the instrument's range, every pair) and, optionally, per pair
// (from the calibration: SaturationOptions and quality_options() below).
#include <Eigen/Core>
#include <limits>
#include <vector>

#include "ect/data/calibration.hpp"

namespace ect::calibration {

inline constexpr unsigned char kFrameNonFinite = 1;
inline constexpr unsigned char kFrameSaturated = 2;
inline constexpr unsigned char kPairDead = 1;
inline constexpr unsigned char kPairSaturated = 2;

struct QualityOptions {
  double saturation_low_f = -std::numeric_limits<double>::infinity();  // [F], -inf = no limit
  double saturation_high_f = std::numeric_limits<double>::infinity();  // [F], +inf = no limit
  double dead_tolerance_f = 0.0;  // [F], max - min <= this counts as constant
  // Per-pair limits [F], both empty (none) or one entry per pair (checked against the
  // block's rows); a value <= pair_low_f[m] or >= pair_high_f[m] is saturated as well.
  Eigen::VectorXd pair_low_f, pair_high_f;
  void validate() const;          // low < high (not NaN), tolerance finite and >= 0
};

// Span margin of SaturationOptions: a reading more than one calibration span beyond
// either calibration point (normalised outside [-1, 2]) cannot come from a bed between
// the empty vessel and the packed bed; it is a saturated or faulty channel.
inline constexpr double kSaturationSpanMargin = 1.0;

// Saturation limits of the frames `ect reconstruct` images and `ect validate` judges
// (pipeline::RunPreparationOptions::saturation):
//  * low_f, high_f [F]: the instrument's measuring range; a reading at or beyond a limit
//    is saturated. Default none (+-inf): the range depends on the instrument.
//  * span_margin k: pair m is saturated at a reading <= C_L,m - k (C_H,m - C_L,m) or
//    >= C_H,m + k (C_H,m - C_L,m), i.e. normalised capacitance (eq. 3.3) outside
//    [-k, 1 + k]; default kSaturationSpanMargin = 1, inf = off.
struct SaturationOptions {
  double low_f = -std::numeric_limits<double>::infinity();
  double high_f = std::numeric_limits<double>::infinity();
  double span_margin = kSaturationSpanMargin;
  void validate() const;  // low_f < high_f, span_margin > 0 (inf allowed)
};

// QualityOptions with the scalar limits of `s` and the per-pair limits from `plane`'s C_L, C_H.
QualityOptions quality_options(const SaturationOptions& s, const data::PlaneCalibration& plane);

struct FrameQuality {
  std::vector<unsigned char> frame_flags;   // per frame, kFrame* bits
  std::vector<unsigned char> pair_flags;    // per pair, kPair* bits
  std::vector<long> pair_saturated_frames;  // per pair, frames at a limit
  std::vector<int> dead_pairs;              // pair indices (0-based), ascending
  std::vector<int> saturated_pairs;
  long non_finite_values = 0;
  long non_finite_frames = 0;
  long saturated_frames = 0;
  long flagged_frames = 0;  // frames with any flag
  bool frame_ok(long frame) const { return frame_flags[static_cast<std::size_t>(frame)] == 0; }
  bool all_ok() const { return flagged_frames == 0 && dead_pairs.empty() && saturated_pairs.empty(); }
};

FrameQuality assess_quality(const Eigen::Ref<const Eigen::MatrixXd>& raw, const QualityOptions& options = {});

}  // namespace ect::calibration
