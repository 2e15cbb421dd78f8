#include "ect/calibration/drift.hpp"

#include <cmath>
#include <string>

#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"

namespace ect::calibration {

void DriftOptions::validate() const {
  require(!start_segment.empty(), "drift options", "start_segment", "''", "a non-empty segment name");
  require(!end_segment.empty(), "drift options", "end_segment", "''", "a non-empty segment name");
}

data::PlaneCalibration drift_corrected(const data::PlaneCalibration& original, const Eigen::VectorXd& c_high_new) {
  const Normaliser check(original);  // validates C_L, C_H of the original (names plane and pair)
  const int e = electrode_count_for_pairs(original.c_high.size());
  if (c_high_new.size() != original.c_high.size())
    throw DataError("drift correction of plane '" + original.name + "': new C_H has " +
                    std::to_string(c_high_new.size()) + " values, the calibration has " +
                    std::to_string(original.c_high.size()) + " pairs");
  for (Eigen::Index m = 0; m < c_high_new.size(); ++m)
    if (!std::isfinite(c_high_new[m]))
      throw DataError("drift correction of plane '" + original.name + "' pair " +
                      pair_label(e, static_cast<int>(m)) + ": new C_H = " + detail::to_text(c_high_new[m]) +
                      " is not finite");
  data::PlaneCalibration out = original;
  out.c_high = c_high_new;                                          // C_H,1
  out.c_low = c_high_new - (original.c_high - original.c_low);      // eq. 3.5
  return out;
}

Eigen::VectorXd segment_mean(const Eigen::Ref<const Eigen::MatrixXd>& frames, const data::Segment& segment,
                             const std::string& plane_name, int electrode_count) {
  if (segment.begin < 0 || segment.begin >= segment.end || segment.end > frames.cols())
    throw DataError("plane '" + plane_name + "': segment '" + segment.name + "' = [" +
                    std::to_string(segment.begin) + ", " + std::to_string(segment.end) +
                    ") violates 0 <= begin < end <= frames = " + std::to_string(frames.cols()));
  const auto block = frames.middleCols(segment.begin, segment.size());
  for (Eigen::Index j = 0; j < block.cols(); ++j)
    for (Eigen::Index m = 0; m < block.rows(); ++m)
      if (!std::isfinite(block(m, j)))
        throw DataError("plane '" + plane_name + "' pair " + pair_label(electrode_count, static_cast<int>(m)) +
                        ": non-finite capacitance " + detail::to_text(block(m, j)) + " at frame " +
                        std::to_string(segment.begin + j) + " of segment '" + segment.name + "'");
  return block.rowwise().mean();
}

DriftCorrection correct_drift(const data::Recording& recording, const data::Calibration& calibration,
                              const DriftOptions& options) {
  options.validate();
  recording.validate("drift correction: recording");
  check_compatible(recording, calibration, "drift correction");
  const bool use_start = options.reference != DriftReference::kEnd;
  const bool use_end = options.reference != DriftReference::kStart;
  // Looked up before any work so that a missing segment is reported by name first.
  const data::Segment* start = use_start ? &recording.segment(options.start_segment) : nullptr;
  const data::Segment* end = use_end ? &recording.segment(options.end_segment) : nullptr;

  DriftCorrection result;
  result.calibration = calibration;
  result.calibration.planes.clear();
  result.frames_used = (start ? start->size() : 0) + (end ? end->size() : 0);
  const int e = recording.electrode_count;
  for (const auto& rp : recording.planes) {
    const data::PlaneCalibration& original = calibration.plane(rp.name);
    Eigen::VectorXd c_high_new;
    if (start && end)
      c_high_new = 0.5 * (segment_mean(rp.capacitance, *start, rp.name, e) +
                          segment_mean(rp.capacitance, *end, rp.name, e));
    else
      c_high_new = segment_mean(rp.capacitance, start ? *start : *end, rp.name, e);
    data::PlaneCalibration corrected = drift_corrected(original, c_high_new);

    PlaneDrift pd;
    pd.name = rp.name;
    pd.drift_f = c_high_new - original.c_high;
    const Eigen::ArrayXd normalised = pd.drift_f.array() / (original.c_high - original.c_low).array();
    pd.mean_normalised = normalised.mean();
    pd.max_abs_normalised = normalised.abs().maxCoeff();
    result.planes.push_back(std::move(pd));
    result.calibration.planes.push_back(std::move(corrected));
  }
  std::string note = "drift-corrected (thesis eqs. 3.4-3.7) from segment(s) ";
  if (start) note += "'" + start->name + "'";
  if (start && end) note += " and ";
  if (end) note += "'" + end->name + "'";
  note += " of recording '" + recording.description + "'";
  result.calibration.provenance += (result.calibration.provenance.empty() ? "" : "; ") + note;
  return result;
}

}  // namespace ect::calibration
