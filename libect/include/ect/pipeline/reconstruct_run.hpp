#pragma once
// The toolkit's main job as one library call: a recording, a sensitivity matrix
// and a calibration in, porosity tomograms and a verdict out. `ect reconstruct`
// is a thin layer over this.
//
// Steps, per plane (thesis chapter 3 and section 6.2.3):
//  1. consistency: recording, calibration and sensitivity belong to the same sensor
//     (SHA-256 of the sensor file, electrode count) -> DataError otherwise;
//  2. optional temporal median over N frames (thesis: 5 frames, 100 -> 20 Hz);
//  3. calibration moved to the run's pressure (gas permittivity, ideal gas), if the
//     calibration was measured at another pressure;
//  4. drift check: packed-bed frames at the start and end of the run compared in
//     normalised units; a failing run throws ValidationFailed unless `force`;
//  5. drift-corrected normalisation (eq. 3.7 with the sign derived in docs/calibration.md),
//     C_H,1 from the packed-start frames;
//  6. reconstruction with one precomputed operator for the whole block of frames;
//  7. concentration model K_EN -> X -> porosity eps = 1 - alpha X.
//  8. the images go to a TomogramSink block by block (a file writer, or memory).
// Frames with non-finite or saturated inputs are flagged (Tomogram::frame_flags) and
// imaged as NaN, never silently.
#include <functional>
#include <string>

#include "ect/calibration/drift.hpp"
#include "ect/calibration/median.hpp"
#include "ect/calibration/validation.hpp"
#include "ect/concentration/concentration.hpp"
#include "ect/core/error.hpp"
#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/reconstruct/reconstructor.hpp"
#include "ect/sensitivity/sensitivity_matrix.hpp"

namespace ect::pipeline {

// Thrown when the drift check fails and the run was not forced.
class ValidationFailed : public DataError {
 public:
  ValidationFailed(const std::string& what, calibration::ValidationReport report)
      : DataError(what), report_(std::move(report)) {}
  const calibration::ValidationReport& report() const { return report_; }

 private:
  calibration::ValidationReport report_;
};

// How the stored normalised sensitivity is scaled before reconstruction.
enum class RowScaling {
  kSecant,   // each pair's row scaled to sum to 1: the linear model is exact at both
             // calibration points (empty, packed bed); default
  kTangent,  // as stored: S = s * (eps_f - eps_e) / (C_f - C_e) (linearised at empty)
};
inline constexpr std::array<std::pair<RowScaling, std::string_view>, 2> kRowScalingNames{{
    {RowScaling::kSecant, "secant"},
    {RowScaling::kTangent, "tangent"},
}};
inline std::string to_string(RowScaling r) { return enum_to_string(kRowScalingNames, r); }
inline RowScaling row_scaling_from_string(std::string_view s) {
  return enum_from_string(kRowScalingNames, s, "row_scaling");
}

// Product defaults for the reconstruction: the thesis method (SVD-Landweber, 50 steps)
// regularised towards the normalised LBP image (prior = lbp), with secant row scaling.
// Together they reconstruct uniform beds exactly and cut the image error on FD phantoms
// by 30-60% against the textbook form (docs/reconstruction.md, "Reference image").
inline reconstruct::ReconstructionOptions default_run_reconstruction() {
  reconstruct::ReconstructionOptions o;
  o.prior = reconstruct::StartImage::kLbp;
  return o;
}

struct ReconstructRunOptions {
  reconstruct::ReconstructionOptions reconstruction = default_run_reconstruction();
  RowScaling row_scaling = RowScaling::kSecant;
  concentration::ConcentrationModel model = concentration::ConcentrationModel::kInvertedMaxwell;
  double packing_fraction = 0.0;  // alpha; 0 = from the sensor file
  // K_EN outside [0,1]: extrapolate the model (thesis-comparable PDFs, porosity may
  // exceed 1) or clamp; counted either way (docs/concentration.md).
  concentration::RangePolicy range_policy = concentration::RangePolicy::kExtrapolate;
  calibration::ValidationOptions validation;  // threshold 0.05
  bool force = false;                         // image a run that fails validation
  bool drift_correction = true;
  calibration::DriftReference drift_reference = calibration::DriftReference::kStart;
  bool pressure_correction = true;
  int median_window = 1;  // 1 = off; odd N > 1 = median over N frames
  calibration::MedianMode median_mode = calibration::MedianMode::kDecimate;
  std::string segment;    // "" = every frame; else only this segment
  std::vector<std::string> planes;  // "" = every plane of the recording
  // Frames normalised, reconstructed, converted and handed to the sink at once
  // (buffers of this size are allocated once per run); rounded up to a multiple of
  // reconstruction.block_frames, so that the results are bit-identical whatever its value.
  long stream_frames = 1024;
  // Provenance copied into the tomogram ("path sha256:...", ect::file_source()).
  std::string recording_source, sensitivity_source, calibration_source;
  void validate() const;
};

struct PlaneRunSummary {
  std::string name;
  reconstruct::ReconstructionSummary reconstruction;
  concentration::ConcentrationSummary concentration;
  long flagged_frames = 0;
  double drift_mean_normalised = 0.0;  // drift of the packed-start bed vs the calibration
};

struct ReconstructRunSummary {
  long frames = 0;  // per plane, after median filtering and segment selection
  double frame_rate_hz = 0.0;
  std::vector<PlaneRunSummary> planes;
  bool validated = false;  // validation could be run (segments present)
  calibration::ValidationReport validation;
  bool forced = false;
  std::string method;
  std::string model;
  double relaxation = 0.0;        // absolute Landweber relaxation used (NaN if none)
  double relaxation_limit = 0.0;  // 2 / sigma_max^2
  double sigma_max = 0.0;
  double seconds_setup = 0.0;       // operator precomputation
  double seconds_reconstruct = 0.0; // normalisation + reconstruction + concentration
  double seconds_output = 0.0;      // inside the sink (writing, compressing)
  std::vector<std::string> notes;   // what was corrected (pressure, drift, median)
  long clamped_pixels() const;
  std::string to_json() const;
};

struct ReconstructRunResult {
  data::Tomogram tomogram;
  ReconstructRunSummary summary;
};

using ProgressFn = std::function<void(double fraction)>;

// Streams the tomogram block by block into `sink` (e.g. io::TomogramWriter), so that
// memory does not grow with the run's length. Nothing reaches the sink before the
// checks and the drift verdict have passed. Throws DataError for inconsistent
// inputs, ValidationFailed for a drifted run, and whatever the sink throws.
ReconstructRunSummary reconstruct_run(const data::Recording& recording, const sensitivity::SensitivityMatrix& s,
                                      const data::Calibration& calibration, const ReconstructRunOptions& options,
                                      data::TomogramSink& sink, const ProgressFn& progress = {});

// The same, collecting the tomogram in memory (data::TomogramCollector).
ReconstructRunResult reconstruct_run(const data::Recording& recording, const sensitivity::SensitivityMatrix& s,
                                     const data::Calibration& calibration, const ReconstructRunOptions& options,
                                     const ProgressFn& progress = {});

// Masked columns of the normalised sensitivity matrix (M x mask count): what the
// reconstructors take. Pixel order: ascending flat index of the masked pixels.
Eigen::MatrixXd masked_sensitivity(const sensitivity::SensitivityMatrix& s);
// The same with the given row scaling (kSecant: every row divided by its sum).
Eigen::MatrixXd masked_sensitivity(const sensitivity::SensitivityMatrix& s, RowScaling scaling);

// Throws DataError unless recording/calibration/sensitivity name the same sensor file hash.
void check_same_sensor(const data::Recording& recording, const data::Calibration& calibration,
                       const sensitivity::SensitivityMatrix& s);

}  // namespace ect::pipeline
