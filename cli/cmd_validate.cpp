// ect validate REC.h5 --calibration CAL.h5 [--sensitivity S.h5]: the drift check of
// thesis section 6.2.3, prepared exactly as `ect reconstruct` prepares a run
// (pipeline::prepare_run: median, pressure correction, drift check), so that both
// commands give the same verdict and figures. Exit 0 = pass, 3 = fail
// (kExitValidationFailed), 1 = error.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "command.hpp"
#include "ect/core/error.hpp"
#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "options.hpp"

namespace ect::cli {
namespace {

struct ValidateArgs {
  std::string recording, calibration, sensitivity;
  pipeline::RunPreparationOptions opt;  // library defaults, bound to the options below
  bool json = false;
};

int run(const ValidateArgs& a) {
  a.opt.validate();
  const io::RecordingReader rec(a.recording);  // reads the packed-bed frames only
  const auto cal = io::read_calibration(a.calibration);
  std::optional<data::SensitivityMatrix> s;
  if (!a.sensitivity.empty()) s = io::read_sensitivity(a.sensitivity);
  const pipeline::PreparedRun prep = pipeline::prepare_run(rec, cal, s ? &*s : nullptr, a.opt);
  if (!prep.validated)
    throw DataError(a.recording + ": no drift check possible: the recording needs both a '" +
                    std::string(data::kSegmentPackedStart) + "' and a '" + std::string(data::kSegmentPackedEnd) +
                    "' segment (ect import --segment NAME:BEGIN:END)");
  const auto& report = prep.validation;
  if (a.json) {
    auto j = nlohmann::json::parse(report.to_json());
    j["notes"] = prep.notes;
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s: %s (criterion %s, threshold %.3g)\n", a.recording.c_str(), report.passed ? "PASS" : "FAIL",
                calibration::to_string(report.criterion).c_str(), report.threshold);
    for (const auto& p : report.planes) {
      std::printf("  plane %s: packed bed end - start = %+.4f (plane mean), max |pair| %.4f on %s -> %s; start offset "
                  "vs calibration %+.4f (plane mean), max |pair| %.4g on %s, limit %.3g -> %s",
                  p.name.c_str(), p.plane_mean_delta, p.max_abs_delta, p.worst_pair_label.c_str(),
                  p.drift_passed ? "pass" : "FAIL", p.start_offset, p.max_abs_start_offset,
                  p.start_offset_pair_label.c_str(), report.start_offset_limit, p.start_offset_passed ? "pass" : "FAIL");
      if (p.saturated_frames > 0)
        std::printf("; %ld packed-bed frames saturated (pairs %s) -> FAIL", p.saturated_frames, p.saturated_pairs.c_str());
      std::printf("\n");
    }
    if (!report.passed) std::printf("  %s\n", report.failure_reason().c_str());
    for (const auto& n : prep.notes) std::printf("  note: %s\n", n.c_str());
  }
  return report.passed ? kExitOk : kExitValidationFailed;
}

const CommandRegistrar kRegistrar("validate", [](CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* sub = app.add_subcommand("validate", "Drift check: packed bed at the start and end of a recording");
  sub->footer("Drift check: compare the packed-bed frames at the start and end of a run in normalised units, "
              "prepared as `ect reconstruct` prepares it. Exit code 0 = pass, 3 = fail, 1 = error");
  sub->add_option("recording", a->recording, "Recording (HDF5) with packed-start and packed-end segments")
      ->required()->check(CLI::ExistingFile);
  sub->add_option("--calibration", a->calibration, "Calibration file (HDF5)")->required()->check(CLI::ExistingFile);
  sub->add_option("--sensitivity", a->sensitivity,
                  "Sensitivity file: move the calibration to the run's pressure with its gas derivative "
                  "(as `ect reconstruct` does)");
  Binder bind(sub, "pipeline::RunPreparationOptions");
  bind_preparation(bind, "", a->opt);
  sub->add_flag("--json", a->json, "Print the report as JSON");
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
