// ect dpm run: runs a DPM scene file and writes a simulation file (data-schema/simulation.md). The
// run, its sampling and checkpoints live in the library (ect/sim/dpm/run.hpp); this file reads the
// scene, draws the progress line and prints the summary.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "dpm_command.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/dpm/run.hpp"
#include "options.hpp"
#include "run_command.hpp"

namespace ect::cli {
namespace {

struct DpmRunArgs {
  sim::dpm::DpmRunOptions options;  // the library's defaults, bound below
  std::string scene;
  bool quiet = false;
  bool json = false;
};

std::string clock_text(double s) {
  char b[32];
  if (s >= 3600)
    std::snprintf(b, sizeof b, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  else
    std::snprintf(b, sizeof b, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  return b;
}

int run_dpm_command(const DpmRunArgs& a) {
  const InterruptScope interrupt_scope;  // Ctrl-C: stop after the step; the last checkpoint stays
  refuse_overwriting_inputs(a.options.output_path, {a.scene, a.options.restart_path});
  a.options.validate();
  const sim::dpm::DpmScene scene = sim::dpm::read_scene(a.scene);
  ProgressLine line(a.quiet);
  auto progress = [&](const sim::dpm::DpmProgress& p) {
    throw_if_interrupted();
    if (!line.due(p.time_s, p.end_time_s)) return;
    std::fprintf(stderr, "\r[%5.1f%%] t = %.4f / %.4g s  %.3g particle-steps/s  %s left   ",
                 100 * p.time_s / p.end_time_s, p.time_s, p.end_time_s, p.particle_steps_per_s,
                 clock_text(p.remaining_wall_s).c_str());
    std::fflush(stderr);
  };
  const sim::dpm::DpmRunSummary r = sim::dpm::run_dpm(scene, a.options, progress);
  line.clear();
  const nlohmann::json j = sim::dpm::run_summary_json(scene, r);
  if (a.json) {
    nlohmann::json out = j;
    out["output"] = a.options.output_path;
    out["wall_s"] = r.wall_s;
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  const auto& s = r.simulation;
  std::printf("%s: %s, %zu particles, t = %.4g s (%ld flow steps, %ld collision steps), %ld frames, %ld pressure "
              "samples, %ld snapshots\n",
              a.options.output_path.c_str(), scene.name.c_str(), s.particles, s.time_s, s.flow_steps,
              s.collision_steps, r.frames, r.pressure_samples, r.snapshots);
  std::printf("speed: %.3g particle-steps/s on %d threads, wall %.1f s (DEM %.1f, gas %.1f, coupling %.1f; coupled/DEM "
              "%.2f)\n",
              s.particle_steps_per_s, r.threads, s.wall_s, s.dem_wall_s, s.gas_wall_s, s.coupling_wall_s,
              s.coupled_over_dem);
  std::printf("accuracy: solids volume %.1e, momentum exchange %.1e, min gas fraction %.3f, max overlap %.2f %% of d, "
              "gas Courant %.2f, mass defect %.1e\n",
              s.max_solids_volume_error, s.max_momentum_exchange_error, s.min_gas_fraction,
              100 * s.max_overlap_fraction, s.max_gas_courant, s.max_gas_mass_defect);
  if (r.restarted_from_s >= 0) std::printf("restarted from t = %.4g s\n", r.restarted_from_s);
  return kExitOk;
}

const DpmCommandRegistrar kRegistrar("run", [](CLI::App& dpm) {
  auto a = std::make_shared<DpmRunArgs>();
  auto* cmd = dpm.add_subcommand("run", "Run a DPM scene file and write a simulation file");
  cmd->footer("Run a DPM scene file (coupled CFD-DEM, Table 2.2) and write a simulation file");
  cmd->add_option("scene", a->scene, "Scene file (TOML; `ect dpm scene` writes one)")->required()->check(CLI::ExistingFile);
  Binder bind(cmd, "sim::dpm::DpmRunOptions");
  auto& o = a->options;
  bind_run_options(bind, o);
  cmd->add_flag("--quiet", a->quiet, "No progress line (a pipe gets none either)");
  cmd->add_flag("--json", a->json, "Print the run summary as JSON (speed, accuracy, run, simplifications, output)");
  return [a] { return run_dpm_command(*a); };
});

}  // namespace
}  // namespace ect::cli
