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
#include "ect/io/simulation_file.hpp"
#include "ect/sim/tfm/run.hpp"
#include "options.hpp"
#include "run_command.hpp"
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
  const InterruptScope interrupt_scope;  // Ctrl-C: stop after the step; the last checkpoint stays
  refuse_overwriting_inputs(a.options.output_path, {a.scene, a.options.restart_path});
  a.options.validate();
  const sim::tfm::TfmScene scene = sim::tfm::read_tfm_scene(a.scene);
  ProgressLine line(a.quiet);
  auto progress = [&](const sim::tfm::TfmProgress& p) {
    throw_if_interrupted();
    if (!line.due(p.time_s, p.end_time_s)) return;
    std::fprintf(stderr, "\r[%5.1f%%] t = %.4f / %.4g s  %.3g cell-steps/s  %.0f s left   ",
                 100 * p.time_s / p.end_time_s, p.time_s, p.end_time_s, p.cell_steps_per_s, p.remaining_wall_s);
    std::fflush(stderr);
  };
  const sim::tfm::TfmRunSummary r = sim::tfm::run_tfm(scene, a.options, progress);
  line.clear();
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
  auto* cmd = tfm.add_subcommand("run", "Run a TFM scene file and write a simulation file");
  cmd->footer("Run a TFM scene file (two-fluid model, KTGF) and write a simulation file");
  cmd->add_option("scene", a->scene, "Scene file (TOML; `ect tfm scene` writes one)")->required()->check(CLI::ExistingFile);
  Binder bind(cmd, "sim::tfm::TfmRunOptions");
  auto& o = a->options;
  bind_run_options(bind, o);
  bind.custom<std::vector<io::CellField>>(
          "--cell-fields", o.cell_fields, io::cell_fields_from_string, io::cell_fields_to_string, "cell_fields",
          "Cell fields stored with each frame: comma list of solids_velocity, gas_velocity, granular_temperature, "
          "or all, none");
  cmd->add_flag("--quiet", a->quiet, "No progress line (a pipe gets none either)");
  cmd->add_flag("--json", a->json, "Print the run summary as JSON (speed, accuracy, run, answer, simplifications)");
  return [a] { return run_tfm_command(*a); };
});

}  // namespace
}  // namespace ect::cli
