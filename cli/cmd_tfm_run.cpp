// ect tfm run: runs a TFM scene file and writes a simulation file (data-schema/simulation.md). The
// run, its sampling and checkpoints live in the library (ect/sim/tfm/run.hpp); this file reads the
// scene, draws the progress line and prints the summary.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/core/error.hpp"
#include "ect/sim/tfm/run.hpp"
#include "options.hpp"
#include "tfm_command.hpp"

namespace ect::cli {
namespace {

struct TfmRunArgs {
  sim::tfm::TfmRunOptions options;  // the library's defaults, bound below
  std::string scene;
  bool quiet = false;
  bool json = false;
};

int run_tfm_command(const TfmRunArgs& a) {
  namespace fs = std::filesystem;
  const InterruptScope interrupt_scope;  // Ctrl-C: stop after the step; the last checkpoint stays
  std::error_code ec;
  for (const auto& in : {a.scene, a.options.restart_path})
    if (!in.empty() && fs::exists(a.options.output_path) && fs::equivalent(a.options.output_path, in, ec))
      throw Error("output " + a.options.output_path + " is an input file; refusing to overwrite an input");
  a.options.validate();
  const sim::tfm::TfmScene scene = sim::tfm::read_tfm_scene(a.scene);
  const bool draw = !a.quiet && stderr_is_terminal();
  auto last = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  auto progress = [&](const sim::tfm::TfmProgress& p) {
    throw_if_interrupted();
    if (!draw) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last < std::chrono::milliseconds(200) && p.time_s < p.end_time_s) return;
    last = now;
    std::fprintf(stderr, "\r[%5.1f%%] t = %.4f / %.4g s  %.3g cell-steps/s  %.0f s left   ",
                 100 * p.time_s / p.end_time_s, p.time_s, p.end_time_s, p.cell_steps_per_s, p.remaining_wall_s);
    std::fflush(stderr);
  };
  const sim::tfm::TfmRunSummary r = sim::tfm::run_tfm(scene, a.options, progress);
  if (draw) std::fprintf(stderr, "\r%90s\r", "");
  nlohmann::json j = sim::tfm::tfm_run_summary_json(scene, r);
  if (a.json) {
    j["output"] = a.options.output_path;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  const auto& s = r.solver;
  std::printf("%s: %s, t = %.4g s (%ld steps, dt %.3g..%.3g s, last change: %s), %ld frames, %ld pressure samples, "
              "%ld tracer snapshots of %ld\n",
              a.options.output_path.c_str(), scene.name.c_str(), s.time_s, s.steps, s.dt_min_used_s, s.dt_max_used_s,
              sim::tfm::to_string(s.dt_reason).c_str(), r.frames, r.pressure_samples, r.snapshots, r.tracer_count);
  std::printf("speed: %.3g cell-steps/s on %d threads (%s linear solver), wall %.1f s\n", s.cell_steps_per_s,
              r.threads, s.linear_solver.c_str(), r.wall_s);
  std::printf("accuracy: solids volume %.1e, mixture divergence %.1e, max eps_s %.4f, clamped %ld, rejected steps "
              "%ld, max Courant %.2f\n",
              s.solids_volume_relative_error, s.max_mixture_divergence, s.max_eps_s, s.eps_s_clamped, s.rejected_steps,
              s.max_courant);
  std::printf("answer after %.3g s: dP %.4g +- %.3g Pa, bed height %.4g m, bed gas fraction %.3f, emulsion peak "
              "%.3f\n",
              r.answer.from_s, r.answer.pressure_drop_mean_pa, r.answer.pressure_drop_std_pa,
              r.answer.bed_height_mean_m, r.answer.bed_gas_fraction_mean, r.answer.emulsion_peak);
  if (r.restarted_from_s >= 0) std::printf("restarted from t = %.4g s\n", r.restarted_from_s);
  return kExitOk;
}

const TfmCommandRegistrar kRegistrar("run", [](CLI::App& tfm) {
  auto a = std::make_shared<TfmRunArgs>();
  auto* cmd = tfm.add_subcommand("run", "Run a TFM scene file (two-fluid model, KTGF) and write a simulation file");
  cmd->add_option("scene", a->scene, "Scene file (TOML; `ect tfm scene` writes one)")->required()->check(CLI::ExistingFile);
  Binder bind(cmd, "sim::tfm::TfmRunOptions");
  auto& o = a->options;
  bind.value("-o,--output", o.output_path, "output_path", "Simulation file to write (HDF5, written when complete)")
      ->required();
  bind.value("--threads", o.threads, "threads", "OpenMP threads, 0 = the OpenMP default (results do not depend on it)");
  bind.value("--end-time", o.end_time_s, "end_time_s", "Simulated end time [s] (< 0: the scene's)");
  bind.value("--checkpoint-every", o.checkpoint_every_s, "checkpoint_every_s",
             "Simulated seconds between checkpoints (0: none)");
  bind.value("--checkpoint", o.checkpoint_path, "checkpoint_path", "Checkpoint file (default: <output>.checkpoint)");
  bind.value("--restart", o.restart_path, "restart_path",
             "Continue from this checkpoint (same scene); the file equals the uninterrupted run's")
      ->check(CLI::ExistingFile);
  bind.flag("--float64", o.float64, "float64", "Store fields and snapshots as float64 (default float32)");
  cmd->add_flag("--quiet", a->quiet, "No progress line (a pipe gets none either)");
  cmd->add_flag("--json", a->json, "Print the run summary as JSON (speed, accuracy, run, answer, simplifications)");
  return [a] { return run_tfm_command(*a); };
});

}  // namespace
}  // namespace ect::cli
