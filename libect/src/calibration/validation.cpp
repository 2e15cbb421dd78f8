#include "ect/calibration/validation.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/calibration/drift.hpp"
#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"

namespace ect::calibration {

void ValidationOptions::validate() const {
  require(std::isfinite(threshold) && threshold > 0.0, "validation options", "threshold", threshold,
          "finite and > 0 (fraction of the normalised span; thesis: " + detail::to_text(kDriftThreshold) + ")");
  require(start_offset_limit > 0.0, "validation options", "start_offset_limit", start_offset_limit,
          "> 0 (normalised units; inf = not judged)");
}

std::string ValidationReport::failure_reason() const {
  // Saturated packed-bed frames first: they also move the start offset and the drift.
  for (const auto& p : planes)
    if (p.saturated_frames > 0)
      return "calibration check failed: plane " + p.name + ", pair" +
             (p.saturated_pairs.find("),") == std::string::npos ? " " : "s ") + p.saturated_pairs + ": " +
             std::to_string(p.saturated_frames) + " frames of the packed-bed segments are at a saturation limit";
  for (const auto& p : planes)
    if (!p.start_offset_passed)
      return "calibration check failed: plane " + p.name + ", pair " + p.start_offset_pair_label +
             ": the packed bed at the start reads " + detail::to_text(p.max_abs_start_offset) +
             " (normalised) away from the calibration's packed bed, limit " + detail::to_text(start_offset_limit) +
             " (a stuck or broken channel, or a calibration of another sensor)";
  for (const auto& p : planes)  // the worst plane (largest statistic) fails if any does
    if (!p.drift_passed && p.name == worst_plane)
      return "calibration drift check failed: plane " + p.name + " changed by " + detail::to_text(p.statistic) +
             " (normalised) between the packed bed at the start and at the end, threshold " + detail::to_text(threshold);
  return "";
}

std::string ValidationReport::to_json() const {
  nlohmann::json j;
  j["threshold"] = threshold;
  j["criterion"] = to_string(criterion);
  j["start_frames"] = start_frames;
  j["end_frames"] = end_frames;
  j["passed"] = passed;
  j["worst_plane"] = worst_plane;
  j["worst_statistic"] = worst_statistic;
  j["start_offset_limit"] = start_offset_limit;
  nlohmann::json planes_json = nlohmann::json::array();
  for (const auto& p : planes) {
    planes_json.push_back({{"name", p.name},
                           {"start_mean", p.start_mean},
                           {"end_mean", p.end_mean},
                           {"plane_mean_delta", p.plane_mean_delta},
                           {"mean_abs_delta", p.mean_abs_delta},
                           {"max_abs_delta", p.max_abs_delta},
                           {"worst_pair", p.worst_pair_label},
                           {"start_offset", p.start_offset},
                           {"max_abs_start_offset", p.max_abs_start_offset},
                           {"start_offset_pair", p.start_offset_pair_label},
                           {"start_offset_passed", p.start_offset_passed},
                           {"saturated_frames", p.saturated_frames},
                           {"saturated_pairs", p.saturated_pairs},
                           {"drift_passed", p.drift_passed},
                           {"statistic", p.statistic},
                           {"passed", p.passed}});
  }
  j["planes"] = std::move(planes_json);
  return j.dump(2);
}

ValidationReport validate_calibration(const data::Recording& recording, const data::Calibration& calibration,
                                      const ValidationOptions& options) {
  options.validate();
  recording.validate("calibration check: recording");
  check_compatible(recording, calibration, "calibration check");
  const data::Segment& start = recording.segment(data::kSegmentPackedStart);  // DataError names it
  const data::Segment& end = recording.segment(data::kSegmentPackedEnd);

  DriftOptions drift_options;
  drift_options.reference = DriftReference::kStart;
  const DriftCorrection drift = correct_drift(recording, calibration, drift_options);

  ValidationReport report;
  report.threshold = options.threshold;
  report.criterion = options.criterion;
  report.start_offset_limit = options.start_offset_limit;
  report.start_frames = start.size();
  report.end_frames = end.size();
  report.worst_statistic = -1.0;
  const int e = recording.electrode_count;
  for (std::size_t k = 0; k < recording.planes.size(); ++k) {
    const data::PlaneRecording& rp = recording.planes[k];
    const Normaliser corrected(drift.calibration.planes[k]);
    const Normaliser original(calibration.plane(rp.name));
    // The normalisation is affine, so the mean of normalised frames is the normalised mean.
    const Eigen::VectorXd raw_start = segment_mean(rp.capacitance, start, rp.name, e);
    const Eigen::VectorXd raw_end = segment_mean(rp.capacitance, end, rp.name, e);
    Eigen::ArrayXd n_start = (raw_start - corrected.offset()).array() * corrected.scale().array();
    Eigen::ArrayXd n_end = (raw_end - corrected.offset()).array() * corrected.scale().array();
    Eigen::ArrayXd n_start_original = (raw_start - original.offset()).array() * original.scale().array();
    // Pairs left out (excluded_pairs): kept[i] is the pair index of statistic row i.
    std::vector<Eigen::Index> kept;
    const auto ex = options.excluded_pairs.find(rp.name);
    for (Eigen::Index m = 0; m < n_start.size(); ++m)
      if (ex == options.excluded_pairs.end() ||
          std::find(ex->second.begin(), ex->second.end(), static_cast<int>(m)) == ex->second.end())
        kept.push_back(m);
    if (kept.empty()) throw DataError("calibration check: plane " + rp.name + ": every pair is excluded");
    if (kept.size() != static_cast<std::size_t>(n_start.size())) {
      n_start = Eigen::ArrayXd(n_start(kept));
      n_end = Eigen::ArrayXd(n_end(kept));
      n_start_original = Eigen::ArrayXd(n_start_original(kept));
    }
    const Eigen::ArrayXd delta = n_end - n_start;

    PlaneValidation pv;
    pv.name = rp.name;
    pv.start_mean = n_start.mean();
    pv.end_mean = n_end.mean();
    pv.plane_mean_delta = delta.mean();
    pv.mean_abs_delta = delta.abs().mean();
    Eigen::Index worst = 0;
    pv.max_abs_delta = delta.abs().maxCoeff(&worst);
    pv.worst_pair = static_cast<int>(kept[static_cast<std::size_t>(worst)]);
    pv.worst_pair_label = pair_label(e, pv.worst_pair);
    pv.start_offset = n_start_original.mean() - 1.0;
    Eigen::Index worst_start = 0;
    pv.max_abs_start_offset = (n_start_original - 1.0).abs().maxCoeff(&worst_start);
    pv.start_offset_pair_label = pair_label(e, static_cast<int>(kept[static_cast<std::size_t>(worst_start)]));
    pv.start_offset_passed = pv.max_abs_start_offset <= options.start_offset_limit;
    pv.statistic = options.criterion == ValidationCriterion::kPlaneMean ? std::abs(pv.plane_mean_delta)
                                                                        : pv.max_abs_delta;
    pv.drift_passed = pv.statistic <= options.threshold;
    pv.passed = pv.drift_passed && pv.start_offset_passed;
    report.passed = report.passed && pv.passed;
    if (pv.statistic > report.worst_statistic) {
      report.worst_statistic = pv.statistic;
      report.worst_plane = pv.name;
    }
    report.planes.push_back(std::move(pv));
  }
  return report;
}

}  // namespace ect::calibration
