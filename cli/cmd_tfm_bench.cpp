// ect tfm bench: the TFM side by side with OpenFOAM v1912's twoPhaseEulerFoam on the same scene and
// closures (ect/sim/tfm/openfoam_case.hpp): cell-steps/s of both, their ratio, outer iterations per
// step and the physics cross-check (bed height, mean solids fraction per band).
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/sim/tfm/openfoam_case.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "options.hpp"
#include "tfm_command.hpp"

namespace ect::cli {
namespace {

struct TfmBenchArgs {
  sim::tfm::TfmBenchOptions options;  // the library's defaults, bound below
  sim::tfm::TfmPreset preset = sim::tfm::TfmPreset::kFluidisedBed;
  std::string scene;
  bool json = false;
};

nlohmann::json side_json(const sim::tfm::TfmBenchSide& s) {
  return {{"code", s.code},
          {"command", s.command},
          {"steps", s.steps},
          {"simulated_s", s.simulated_s},
          {"wall_s", s.wall_s},
          {"cell_steps_per_s", s.cell_steps_per_s},
          {"outer_iterations_per_step", s.outer_iterations_per_step},
          {"bed_height_m", s.profile.bed_height_m},
          {"band_height_m", s.profile.band_height_m},
          {"band_eps_s", s.profile.band_eps_s}};
}

void print_side(const sim::tfm::TfmBenchSide& s) {
  std::printf("%-8s %6ld steps to t = %.4g s, %.3g s, %.3e cell-steps/s, %.2f outer iterations/step, bed height "
              "%.4g m\n",
              s.code.c_str(), s.steps, s.simulated_s, s.wall_s, s.cell_steps_per_s, s.outer_iterations_per_step,
              s.profile.bed_height_m);
}

int run_bench(const TfmBenchArgs& a) {
  sim::tfm::TfmScene scene;
  if (!a.scene.empty()) {
    scene = sim::tfm::read_tfm_scene(a.scene);
  } else {
    sim::tfm::TfmSceneOptions so;
    so.preset = a.preset;
    scene = sim::tfm::make_tfm_scene(so);
  }
  const auto r = sim::tfm::run_tfm_bench(scene, a.options);
  nlohmann::json j = {{"scene", r.scene},   {"cells", r.cells},          {"dt_s", r.dt_s},
                      {"closure_changes", r.closure_changes}, {"ours", side_json(r.ours)}};
  if (r.openfoam) {
    j["openfoam"] = side_json(*r.openfoam);
    j["case_dir"] = r.case_dir;
    j["ours_over_openfoam_cell_steps"] = r.ours.cell_steps_per_s / r.openfoam->cell_steps_per_s;
    j["openfoam_over_ours_time_to_solution"] = r.openfoam->wall_s / r.ours.wall_s;
  }
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("scene %s: %ld cells, dt %.3g s, %ld steps\n", r.scene.c_str(), r.cells, r.dt_s, a.options.steps);
  for (const auto& c : r.closure_changes) std::printf("both codes run: %s\n", c.c_str());
  print_side(r.ours);
  if (r.openfoam) {
    print_side(*r.openfoam);
    std::printf("ours / openfoam: %.2f in cell-steps/s (ours on %d thread(s), OpenFOAM serial); time to the same "
                "simulated time %.2f x faster\n",
                r.ours.cell_steps_per_s / r.openfoam->cell_steps_per_s, a.options.threads,
                r.openfoam->wall_s / r.ours.wall_s);
    std::printf("mean solids fraction per %.3g m band (bottom first): ours | openfoam\n", r.ours.profile.band_height_m);
    for (std::size_t b = 0; b < r.ours.profile.band_eps_s.size(); ++b)
      std::printf("  %5.3f-%5.3f m  %.4f | %.4f\n", b * r.ours.profile.band_height_m,
                  (b + 1) * r.ours.profile.band_height_m, r.ours.profile.band_eps_s[b], r.openfoam->profile.band_eps_s[b]);
    std::printf("case and logs: %s\n", r.case_dir.c_str());
  }
  return kExitOk;
}

const TfmCommandRegistrar kRegistrar("bench", [](CLI::App& tfm) {
  auto a = std::make_shared<TfmBenchArgs>();
  auto* cmd = tfm.add_subcommand("bench", "TFM speed and physics beside OpenFOAM twoPhaseEulerFoam");
  cmd->footer("TFM speed and physics side by side with OpenFOAM v1912 twoPhaseEulerFoam on the same scene");
  cmd->add_option_function<std::string>(
         "--case", [a](const std::string& s) { a->preset = sim::tfm::tfm_preset_from_string(s); },
         "Preset scene at 1 bar: fluidisedBed (default) | table5.4 | ci | rig30")
      ->type_name("TEXT");
  cmd->add_option("--scene", a->scene, "Scene file instead of a preset")->check(CLI::ExistingFile);
  Binder bind(cmd, "sim::tfm::TfmBenchOptions");
  auto& o = a->options;
  bind.value("--steps", o.steps, "steps", "Time steps of the scene's dt (OpenFOAM's; ours runs the same time)");
  bind.value("--threads", o.threads, "threads", "Our OpenMP threads (OpenFOAM runs serial)");
  bind.flag("--openfoam", o.openfoam, "openfoam",
            "Also write and run the OpenFOAM case (Debian openfoam; scripts/bench-tfm.sh installs it)");
  bind.value("--work-dir", o.work_dir, "work_dir", "Folder of the OpenFOAM case and its logs");
  bind.value("--bands", o.bands, "bands", "Horizontal bands of the solids-fraction profile");
  cmd->add_flag("--json", a->json, "Print JSON instead of a table");
  return [a] { return run_bench(*a); };
});

}  // namespace
}  // namespace ect::cli
