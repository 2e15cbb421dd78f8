// ect validate REC.h5 --calibration CAL.h5 [--threshold 0.05]: the drift check of
// thesis section 6.2.3. Exit 0 = pass, 3 = fail (kExitValidationFailed), 1 = error.
#include <iostream>
#include <memory>

#include "command.hpp"
#include "ect/calibration/gas.hpp"
#include "ect/calibration/validation.hpp"
#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"

namespace ect::cli {
namespace {

struct ValidateArgs {
  std::string recording, calibration, sensitivity, criterion = "plane-mean";
  double threshold = 0.05;
  bool json = false;
};

int run(const ValidateArgs& a) {
  const auto rec = io::read_recording(a.recording);
  auto cal = io::read_calibration(a.calibration);
  calibration::ValidationOptions opt;
  opt.threshold = a.threshold;
  opt.criterion = calibration::validation_criterion_from_string(a.criterion);
  opt.validate();
  if (!a.sensitivity.empty()) {
    const auto s = io::read_sensitivity(a.sensitivity);
    calibration::PressureCorrectionOptions po;
    po.target_pressure_pa = rec.conditions.pressure_pa;
    po.packing_fraction = s.sensor.packing_fraction;
    cal = calibration::correct_for_pressure(cal, s.gas_derivative, po);
  }
  const auto report = calibration::validate_calibration(rec, cal, opt);
  if (a.json) {
    std::cout << report.to_json() << "\n";
  } else {
    std::printf("%s: %s (criterion %s, threshold %.3g)\n", a.recording.c_str(), report.passed ? "PASS" : "FAIL",
                calibration::to_string(opt.criterion).c_str(), opt.threshold);
    for (const auto& p : report.planes)
      std::printf("  plane %s: packed bed end - start = %+.4f (plane mean), max |pair| %.4f on %s; start offset "
                  "vs calibration %+.4f -> %s\n",
                  p.name.c_str(), p.plane_mean_delta, p.max_abs_delta, p.worst_pair_label.c_str(), p.start_offset,
                  p.passed ? "pass" : "FAIL");
  }
  return report.passed ? kExitOk : kExitValidationFailed;
}

const CommandRegistrar kRegistrar("validate", [](CLI::App& app) {
  auto a = std::make_shared<ValidateArgs>();
  auto* sub = app.add_subcommand(
      "validate",
      "Drift check: compare the packed-bed frames at the start and end of a run in normalised units. "
      "Exit code 0 = pass, 3 = fail, 1 = error");
  sub->add_option("recording", a->recording, "Recording (HDF5) with packed-start and packed-end segments")
      ->required()->check(CLI::ExistingFile);
  sub->add_option("--calibration", a->calibration, "Calibration file (HDF5)")->required()->check(CLI::ExistingFile);
  sub->add_option("--threshold", a->threshold, "Largest allowed change in normalised capacitance")
      ->capture_default_str();
  sub->add_option("--criterion", a->criterion, "plane-mean (thesis) or pair-max")->capture_default_str();
  sub->add_option("--sensitivity", a->sensitivity,
                  "Sensitivity file: move the calibration to the run's pressure with its gas derivative");
  sub->add_flag("--json", a->json, "Print the report as JSON");
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
