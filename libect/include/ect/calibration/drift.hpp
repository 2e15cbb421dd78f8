#pragma once
// Drift-corrected normalisation, thesis section 3.3, eqs. 3.4-3.7.
//
// Drifts and jumps are assumed to move C_L and C_H equally, so the span of the
// original calibration (subscript 0) is kept (eq. 3.4) and only the packed-bed value
// is re-measured (subscript 1) from packed-bed frames of the run:
//   C_H,1 - C_L,1 = C_H,0 - C_L,0                                    (3.4)
//   C_L,1 = C_H,1 - (C_H,0 - C_L,0)                                  (3.5)
//   C_n = (C - C_L,1) / (C_H,1 - C_L,1)                              (3.6)
//       = (C - C_L,0 - (C_H,1 - C_H,0)) / (C_H,0 - C_L,0)            (3.7, corrected sign)
// i.e. both calibration values move by the drift d = C_H,1 - C_H,0 [F] per pair.
// The thesis prints eq. 3.7 with "+ (C_H,1 - C_H,0)"; substituting 3.5 into 3.6 gives
// "-" (with "+", the drifted packed bed would read 1 + 2d/span instead of 1). This
// library implements 3.5/3.6, i.e. the "-" sign (docs/calibration.md).
// C_H,1 is the MEAN over the frames of the chosen packed-bed segment(s).
#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"

namespace ect::calibration {

// Which packed-bed segment(s) give C_H,1.
enum class DriftReference { kStart, kEnd, kBoth };
inline constexpr std::array<std::pair<DriftReference, std::string_view>, 3> kDriftReferenceNames{{
    {DriftReference::kStart, "start"},
    {DriftReference::kEnd, "end"},
    {DriftReference::kBoth, "both"},
}};
inline std::string to_string(DriftReference r) { return enum_to_string(kDriftReferenceNames, r); }
inline DriftReference drift_reference_from_string(std::string_view s) {
  return enum_from_string(kDriftReferenceNames, s, "drift_reference");
}

struct DriftOptions {
  // kBoth: C_H,1 = (mean(start) + mean(end)) / 2, each segment weighted equally.
  DriftReference reference = DriftReference::kStart;
  std::string start_segment = data::kSegmentPackedStart;
  std::string end_segment = data::kSegmentPackedEnd;
  void validate() const;  // segment names non-empty
};

// Eqs. 3.4-3.5: copy of `original` with C_H = c_high_new and C_L = c_high_new -
// (C_H,0 - C_L,0); noise estimates are kept. Throws DataError on size mismatch or
// non-finite c_high_new (naming plane and pair).
data::PlaneCalibration drift_corrected(const data::PlaneCalibration& original, const Eigen::VectorXd& c_high_new);

// Per-pair mean over the frames [segment.begin, segment.end) of `frames`
// (pairs x frames). Throws DataError naming plane and segment if the segment is
// empty or out of range, or naming plane, pair "(a,b)" and frame on a non-finite value.
Eigen::VectorXd segment_mean(const Eigen::Ref<const Eigen::MatrixXd>& frames, const data::Segment& segment,
                             const std::string& plane_name, int electrode_count);

struct PlaneDrift {
  std::string name;
  Eigen::VectorXd drift_f;      // d = C_H,1 - C_H,0 per pair [F]
  double mean_normalised = 0;   // plane mean of d / (C_H,0 - C_L,0)
  double max_abs_normalised = 0;  // max over pairs of |d| / (C_H,0 - C_L,0)
};

// Summary of a drift correction: the corrected calibration plus the measured drift.
struct DriftCorrection {
  data::Calibration calibration;  // planes of the RECORDING, in its order, drift-corrected
  std::vector<PlaneDrift> planes;
  long frames_used = 0;           // packed-bed frames averaged per plane
};

// Drift-corrects `calibration` with the packed-bed segment(s) of `recording`.
// Throws DataError for a missing segment (naming it), incompatible recording /
// calibration (see check_compatible) or non-finite values in the segment.
DriftCorrection correct_drift(const data::Recording& recording, const data::Calibration& calibration,
                              const DriftOptions& options = {});

}  // namespace ect::calibration
