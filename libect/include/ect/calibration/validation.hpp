#pragma once
// Calibration (drift) check of a run, thesis section 6.2.3 / Fig. 6.8: the gas flow is
// stopped at the start and at the end of every run, giving packed-bed segments
// "packed-start" and "packed-end"; the run is discarded if the two differ by more than 5 %.
//
// Procedure: the calibration is drift-corrected from the START packed bed (eqs. 3.4-3.7,
// drift.hpp); both segments are normalised with it and averaged over their frames per
// pair m, giving n_start,m (= 1 up to rounding) and n_end,m. Then per plane:
//   delta_m          = n_end,m - n_start,m
//   plane_mean_delta = mean_m delta_m   (the thesis compares plane-averaged C_n)
//   mean_abs_delta   = mean_m |delta_m|,  max_abs_delta = max_m |delta_m|
// Verdict: criterion plane-mean fails if |plane_mean_delta| > threshold on any plane;
// pair-max fails if max_abs_delta > threshold on any plane. Both statistics are always
// reported. start_offset (plane mean of packed-start normalised with the ORIGINAL
// calibration, minus 1) shows how far the calibration drifted before the run, and is
// judged per pair: a plane also fails if any pair's packed-start bed, normalised with the
// original calibration, is more than start_offset_limit from 1 (default 0.5: the packed
// bed reads closer to the empty-vessel calibration than to the packed-bed one, e.g. a
// channel stuck at 1 nF or at 0 F, or a calibration of another sensor or day).
#include <array>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"

namespace ect::calibration {

enum class ValidationCriterion { kPlaneMean, kPairMax };
inline constexpr std::array<std::pair<ValidationCriterion, std::string_view>, 2> kValidationCriterionNames{{
    {ValidationCriterion::kPlaneMean, "plane-mean"},
    {ValidationCriterion::kPairMax, "pair-max"},
}};
inline std::string to_string(ValidationCriterion c) { return enum_to_string(kValidationCriterionNames, c); }
inline ValidationCriterion validation_criterion_from_string(std::string_view s) {
  return enum_from_string(kValidationCriterionNames, s, "criterion");
}

// Largest allowed change of the packed bed between start and end of a run, in
// normalised capacitance (fraction of C_H - C_L): the thesis's 5 % (section 6.2.3).
// The one place this value is typed; the CLI shows it through its bound default.
inline constexpr double kDriftThreshold = 0.05;

// Largest allowed |n_start,m - 1| of any pair, n_start,m the packed-start bed normalised with
// the calibration as given (before drift correction), in normalised units (see above).
inline constexpr double kStartOffsetLimit = 0.5;

struct ValidationOptions {
  double threshold = kDriftThreshold;  // allowed change in normalised capacitance
  ValidationCriterion criterion = ValidationCriterion::kPlaneMean;
  double start_offset_limit = kStartOffsetLimit;  // allowed |n_start,m - 1| per pair (inf = not judged)
  // Pairs (0-based indices) left out of every statistic, per plane name: the dead pairs a
  // run excludes from its reconstruction (pipeline::ReconstructRunOptions::exclude_dead).
  std::map<std::string, std::vector<int>> excluded_pairs;
  void validate() const;    // 0 < threshold, finite; start_offset_limit > 0
};

struct PlaneValidation {
  std::string name;
  double start_mean = 0;        // plane mean of n_start,m
  double end_mean = 0;          // plane mean of n_end,m
  double plane_mean_delta = 0;  // end_mean - start_mean
  double mean_abs_delta = 0;
  double max_abs_delta = 0;
  int worst_pair = -1;          // pair index (0-based) of max_abs_delta
  std::string worst_pair_label; // "(a,b)", 1-based electrodes
  double start_offset = 0;      // drift of the packed-start bed against the original calibration
  double max_abs_start_offset = 0;      // max_m |n_start,m - 1| (original calibration)
  std::string start_offset_pair_label;  // "(a,b)" of max_abs_start_offset
  bool start_offset_passed = true;      // max_abs_start_offset <= start_offset_limit
  // Frames of the packed segments at a saturation limit (filled by pipeline::prepare_run,
  // which knows the saturation options; any fails the plane).
  long saturated_frames = 0;
  std::string saturated_pairs;  // "(a,b), (c,d)": the pairs at a limit in those frames
  double statistic = 0;         // the value compared with the threshold (per criterion)
  bool drift_passed = true;     // statistic <= threshold
  bool passed = true;           // drift, start offset and saturation all pass
};

struct ValidationReport {
  double threshold = kDriftThreshold;
  ValidationCriterion criterion = ValidationCriterion::kPlaneMean;
  long start_frames = 0;
  long end_frames = 0;
  std::vector<PlaneValidation> planes;
  bool passed = true;
  std::string worst_plane;      // plane with the largest statistic
  double worst_statistic = 0;
  double start_offset_limit = kStartOffsetLimit;
  // JSON object with all fields above (criterion as its enum string).
  std::string to_json() const;
  // Why the check failed, one sentence naming the first failing plane ("" if passed).
  std::string failure_reason() const;
};

// Throws DataError if a packed segment is missing (naming it), the recording and the
// calibration do not match (check_compatible), or a segment holds non-finite values.
ValidationReport validate_calibration(const data::Recording& recording, const data::Calibration& calibration,
                                      const ValidationOptions& options = {});

}  // namespace ect::calibration
