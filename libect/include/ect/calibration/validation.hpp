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
// calibration, minus 1) shows how far the calibration drifted before the run.
#include <array>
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

struct ValidationOptions {
  double threshold = kDriftThreshold;  // allowed change in normalised capacitance
  ValidationCriterion criterion = ValidationCriterion::kPlaneMean;
  void validate() const;    // 0 < threshold, finite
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
  double statistic = 0;         // the value compared with the threshold (per criterion)
  bool passed = true;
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
  // JSON object with all fields above (criterion as its enum string).
  std::string to_json() const;
};

// Throws DataError if a packed segment is missing (naming it), the recording and the
// calibration do not match (check_compatible), or a segment holds non-finite values.
ValidationReport validate_calibration(const data::Recording& recording, const data::Calibration& calibration,
                                      const ValidationOptions& options = {});

}  // namespace ect::calibration
