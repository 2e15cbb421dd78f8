// ect tfm scene: writes a TFM scene file (TOML) from a preset at a pressure. The presets, the file
// format and the derived gas values live in the library (ect/sim/tfm/scene.hpp).
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ect/core/error.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "options.hpp"
#include "tfm_command.hpp"

namespace ect::cli {
namespace {

struct TfmSceneArgs {
  sim::tfm::TfmSceneOptions options;  // the library's defaults, bound below
  std::string output;
  bool json = false;
};

int run_scene(const TfmSceneArgs& a) {
  const sim::tfm::TfmScene scene = sim::tfm::make_tfm_scene(a.options);
  sim::tfm::write_tfm_scene(scene, a.output);
  const std::string hash = sim::tfm::tfm_scene_hash(scene);
  const long cells = static_cast<long>(scene.cells[0]) * scene.cells[1] * scene.cells[2];
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"name", scene.name},
                        {"preset", scene.preset},
                        {"scene_hash", hash},
                        {"cells", cells},
                        {"pressure_bar", scene.pressure_bar},
                        {"gas_density_kg_m3", scene.gas_density_kg_m3()},
                        {"gas_viscosity_pa_s", scene.gas_viscosity_pa_s()},
                        {"inflow_mode", scene.excess_mode ? "excess" : "absolute"},
                        {"superficial_velocity_m_s", scene.superficial_velocity_m_s()}};
    if (scene.u_mf_m_s) j["u_mf_m_s"] = *scene.u_mf_m_s;
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s: scene %s, %d x %d x %d cells, %g bar, gas %.4g kg/m^3, u_sup %.4g m/s, scene hash %s\n",
                a.output.c_str(), scene.name.c_str(), scene.cells[0], scene.cells[1], scene.cells[2],
                scene.pressure_bar, scene.gas_density_kg_m3(), scene.superficial_velocity_m_s(), hash.c_str());
  }
  return kExitOk;
}

const TfmCommandRegistrar kRegistrar("scene", [](CLI::App& tfm) {
  auto a = std::make_shared<TfmSceneArgs>();
  auto* cmd = tfm.add_subcommand("scene", "Write a TFM scene file (TOML) from a preset at a pressure");
  Binder bind(cmd, "sim::tfm::TfmSceneOptions");
  auto& o = a->options;
  bind.choice("--preset", o.preset, sim::tfm::kTfmPresetNames, "preset",
              "table5.4 (thesis Table 5.4) | rig30 (30 cm rig, ch. 6) | fluidisedBed (OpenFOAM tutorial) | ci");
  bind.value("--pressure-bar", o.pressure_bar, "pressure_bar",
             "Operating (absolute) pressure [bar]; u_mf from thesis Table 5.2 (table5.4, ci) or 6.1 (rig30), "
             "else from the drag closure");
  auto* excess = bind.optional("--excess-velocity", o.excess_velocity_m_s, "excess_velocity_m_s",
                               "Superficial velocity minus u_mf [m/s] (table5.4: 0.177; rig30: 0.30)");
  auto* velocity = bind.optional("--velocity", o.velocity_m_s, "velocity_m_s",
                                 "Absolute superficial velocity [m/s] instead of an excess over u_mf");
  excess->excludes(velocity);
  bind.optional("--end-time", o.end_s, "end_s", "Simulated time [s]");
  bind.custom<std::optional<std::string>>(
      "--name", o.name, [](const std::string& s) { return std::optional<std::string>(s); },
      [](const std::optional<std::string>& v) { return v ? *v : std::string(); }, "name",
      "Scene name (default <preset>-<pressure>bar)");
  cmd->add_option("-o,--output", a->output, "Scene file to write (TOML)")->required();
  cmd->add_flag("--json", a->json,
                "Print JSON: output, name, preset, scene_hash, cells, pressure_bar, gas_density_kg_m3, "
                "gas_viscosity_pa_s, inflow_mode, superficial_velocity_m_s, u_mf_m_s");
  return [a] { return run_scene(*a); };
});

}  // namespace
}  // namespace ect::cli
