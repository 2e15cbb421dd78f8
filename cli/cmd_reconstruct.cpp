// ect reconstruct REC.h5 --sensitivity S.h5 --calibration CAL.h5 -o TOMO.h5:
// the main job (library: pipeline::reconstruct_run).
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/pipeline/reconstruct_run.hpp"

namespace ect::cli {
namespace {

struct ReconstructArgs {
  std::string recording, sensitivity, calibration, output;
  std::string method = "landweber", model = "inverted-maxwell", relaxation_mode = "relative";
  std::string range_policy = "extrapolate";
  std::string precision = "float32";
  std::string compression = "fast";
  int write_threads = 0;
  std::string prior = "lbp", row_scaling = "secant";
  std::string criterion = "plane-mean", median_mode = "decimate", stopping = "fixed";
  int iterations = 50;
  double relaxation = reconstruct::ReconstructionOptions{}.relaxation;
  double tikhonov = reconstruct::ReconstructionOptions{}.tikhonov_t;
  std::string tikhonov_mode = "relative";
  double ilbp_gain = reconstruct::ReconstructionOptions{}.ilbp_gain;
  std::string ilbp_gain_mode = "relative";
  double packing = 0.0, threshold = 0.05, noise_level = 0.0;
  int median = 1, threads = 1;
  bool force = false, json = false, no_drift = false;
  std::string segment;
  std::vector<std::string> planes;
};

int run(const ReconstructArgs& a) {
  namespace fs = std::filesystem;
  const InterruptScope interrupt_scope;  // Ctrl-C: stop at the next step, remove the partial output
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& in : {a.recording, a.sensitivity, a.calibration})
    if (fs::exists(a.output) && fs::equivalent(a.output, in))
      throw ect::Error("output " + a.output + " is an input file; refusing to overwrite an input");
  pipeline::ReconstructRunOptions opt;
  auto& r = opt.reconstruction;
  r.method = reconstruct::method_from_string(a.method);
  r.iterations = a.iterations;
  r.relaxation = a.relaxation;
  r.relaxation_mode = reconstruct::parameter_mode_from_string(a.relaxation_mode);
  r.tikhonov_t = a.tikhonov;
  r.tikhonov_mode = reconstruct::parameter_mode_from_string(a.tikhonov_mode);
  r.stopping = reconstruct::stopping_rule_from_string(a.stopping);
  r.ilbp_gain = a.ilbp_gain;
  r.ilbp_gain_mode = reconstruct::parameter_mode_from_string(a.ilbp_gain_mode);
  r.noise_level = a.noise_level;
  r.threads = a.threads;
  r.precision = reconstruct::precision_from_string(a.precision);
  r.prior = reconstruct::start_image_from_string(a.prior);
  opt.row_scaling = pipeline::row_scaling_from_string(a.row_scaling);
  opt.model = concentration::concentration_model_from_string(a.model);
  opt.packing_fraction = a.packing;
  opt.range_policy = concentration::range_policy_from_string(a.range_policy);
  opt.validation.threshold = a.threshold;
  opt.validation.criterion = calibration::validation_criterion_from_string(a.criterion);
  opt.force = a.force;
  opt.drift_correction = !a.no_drift;
  opt.median_window = a.median;
  opt.median_mode = calibration::median_mode_from_string(a.median_mode);
  opt.segment = a.segment;
  opt.planes = a.planes;
  opt.recording_source = file_source(a.recording);
  opt.sensitivity_source = file_source(a.sensitivity);
  opt.calibration_source = file_source(a.calibration);
  opt.validate();
  io::TomogramWriteOptions wopt;
  wopt.compression = io::compression_from_string(a.compression);
  wopt.threads = a.write_threads;
  wopt.validate();

  throw_if_interrupted();
  const auto rec = io::read_recording(a.recording);
  const auto s = io::read_sensitivity(a.sensitivity);
  const auto cal = io::read_calibration(a.calibration);
  throw_if_interrupted();
  const bool tty = stderr_is_terminal();
  auto progress = [tty](double f) {
    throw_if_interrupted();  // Ctrl-C: the writer's destructor removes its temporary
    if (tty) std::fprintf(stderr, "\r[%3.0f%%] reconstructing", 100 * f), std::fflush(stderr);
  };
  pipeline::ReconstructRunSummary sum;
  try {
    // The writer streams into "<output>.tmp-<pid>" and renames only when complete.
    io::TomogramWriter writer(a.output, wopt);
    sum = pipeline::reconstruct_run(rec, s, cal, opt, writer, progress);
  } catch (const pipeline::ValidationFailed& e) {
    if (tty) std::fprintf(stderr, "\r%40s\r", "");
    if (a.json) std::cout << e.report().to_json() << "\n";
    std::cerr << "ect reconstruct: " << e.what() << "\n";
    return kExitValidationFailed;
  }
  if (tty) std::fprintf(stderr, "\r%40s\r", "");
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (a.json) {
    auto j = nlohmann::json::parse(sum.to_json());
    j["output"] = a.output;
    j["seconds"]["total"] = total;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("%s -> %s\n", a.recording.c_str(), a.output.c_str());
  std::printf("  %ld frames x %zu planes at %.4g Hz, method %s (%d iterations), model %s\n", sum.frames,
              sum.planes.size(), sum.frame_rate_hz, sum.method.c_str(), a.iterations, sum.model.c_str());
  if (sum.validated)
    std::printf("  validation: %s (worst plane %s: %.4f, threshold %.3g)%s\n",
                sum.validation.passed ? "pass" : "FAIL", sum.validation.worst_plane.c_str(),
                sum.validation.worst_statistic, sum.validation.threshold, sum.forced ? " -- forced" : "");
  for (const auto& p : sum.planes)
    std::printf("  plane %s: %ld flagged frames, %ld pixel values outside [0,1] (K_EN), drift of packed bed %+.4f\n",
                p.name.c_str(), p.flagged_frames, p.concentration.clamped(), p.drift_mean_normalised);
  for (const auto& n : sum.notes) std::printf("  note: %s\n", n.c_str());
  std::printf("  time: %.3f s total (operator %.3f s, reconstruction %.3f s, writing %.3f s)\n", total,
              sum.seconds_setup, sum.seconds_reconstruct, sum.seconds_output);
  return kExitOk;
}

const CommandRegistrar kRegistrar("reconstruct", [](CLI::App& app) {
  auto a = std::make_shared<ReconstructArgs>();
  auto* sub = app.add_subcommand("reconstruct",
                                 "Validate the calibration of a recording and reconstruct porosity tomograms. "
                                 "Exit code 0 = done, 3 = drift check failed (nothing written), 1 = error");
  sub->add_option("recording", a->recording, "Recording (HDF5)")->required()->check(CLI::ExistingFile);
  sub->add_option("--sensitivity", a->sensitivity, "Sensitivity file from `ect sensitivity`")->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--calibration", a->calibration, "Calibration file from `ect calibrate`")->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output", a->output, "Tomogram file to write (HDF5)")->required();
  sub->add_option("--method", a->method, "lbp|ilbp|tikhonov|landweber|projected-landweber")->capture_default_str();
  sub->add_option("--iterations", a->iterations, "Landweber steps / iterations")->capture_default_str();
  sub->add_option("--relaxation", a->relaxation, "Landweber relaxation (see --relaxation-mode)")->capture_default_str();
  sub->add_option("--relaxation-mode", a->relaxation_mode,
                  "relative: fraction of 2/sigma_max^2 (carries over between sensors); absolute: L itself")
      ->capture_default_str();
  sub->add_option("--tikhonov", a->tikhonov, "Tikhonov constant t (see --tikhonov-mode)")->capture_default_str();
  sub->add_option("--tikhonov-mode", a->tikhonov_mode, "relative: t * sigma_max^2; absolute: t")->capture_default_str();
  sub->add_option("--ilbp-gain", a->ilbp_gain, "Iterative-LBP gain (see --ilbp-gain-mode)")->capture_default_str();
  sub->add_option("--ilbp-gain-mode", a->ilbp_gain_mode, "relative: fraction of the stability limit; absolute")
      ->capture_default_str();
  sub->add_option("--stopping", a->stopping, "fixed|discrepancy (iterative methods)")->capture_default_str();
  sub->add_option("--noise-level", a->noise_level, "RMS noise per pair in normalised units (discrepancy rule)");
  sub->add_option("--model", a->model,
                  "parallel|series|maxwell|inverted-maxwell|inverted-maxwell-printed (thesis eq. 3.35 as printed, "
                  "docs/concentration.md)")
      ->capture_default_str();
  sub->add_option("--range-policy", a->range_policy,
                  "K_EN outside [0,1]: extrapolate (porosity may exceed 1, as in the thesis PDFs) | clamp")
      ->capture_default_str();
  sub->add_option("--packing", a->packing, "Packing solids fraction alpha (default: sensor file)");
  sub->add_option("--threshold", a->threshold, "Drift-check threshold (normalised units)")->capture_default_str();
  sub->add_option("--criterion", a->criterion, "Drift-check criterion plane-mean|pair-max")->capture_default_str();
  sub->add_flag("--force", a->force, "Reconstruct even if the drift check fails");
  sub->add_flag("--no-drift-correction", a->no_drift, "Use the calibration as stored (eq. 3.3, not eq. 3.7)");
  sub->add_option("--median", a->median, "Temporal median over N frames (odd; 1 = off; thesis: 5)")
      ->capture_default_str();
  sub->add_option("--median-mode", a->median_mode, "decimate (100 -> 20 Hz for N = 5) | sliding")
      ->capture_default_str();
  sub->add_option("--segment", a->segment, "Reconstruct only this segment (e.g. analysis)");
  sub->add_option("--plane", a->planes, "Reconstruct only these planes");
  sub->add_option("--prior", a->prior,
                  "tikhonov/landweber reference image: lbp (default: uniform beds exact) | zero (textbook)")
      ->capture_default_str();
  sub->add_option("--row-scaling", a->row_scaling,
                  "secant (rows of S sum to 1: exact at both calibration points) | tangent (as stored)")
      ->capture_default_str();
  sub->add_option("--precision", a->precision,
                  "float32 (default: tomograms are stored as float32; 2x faster) | float64")
      ->capture_default_str();
  sub->add_option("--threads", a->threads, "Threads for iterative methods")->capture_default_str();
  sub->add_option("--compression", a->compression,
                  "Image datasets: fast (shuffle + deflate 1, RLE) | small (deflate 6) | none")
      ->capture_default_str();
  sub->add_option("--write-threads", a->write_threads, "Threads compressing the output (0 = all cores)")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "Print a machine-readable JSON summary");
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
