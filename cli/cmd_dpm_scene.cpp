// ect dpm scene: writes a DPM scene file (TOML) from a preset at a pressure, or from an existing
// scene file, with overrides. The presets, the file format and the derived gas values live in the
// library (ect/sim/dpm/scene.hpp).
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "dpm_command.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/dpm/scene.hpp"
#include "options.hpp"

namespace ect::cli {
namespace {

struct DpmSceneArgs {
  sim::dpm::SceneOptions options;  // the library's defaults, bound below
  std::string from;                // scene file to start from instead of a preset
  std::string output;
  bool json = false;
  CLI::Option* preset_option = nullptr;
  CLI::Option* pressure_option = nullptr;
};

std::optional<std::int64_t> parse_seed(const std::string& s) {
  std::int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 0)
    throw OptionError("seed = '" + s + "' is not an integer in [0, 9223372036854775807]");
  return v;
}

int run_scene(const DpmSceneArgs& a) {
  namespace fs = std::filesystem;
  sim::dpm::DpmScene scene;
  if (!a.from.empty()) {
    if (a.preset_option->count() > 0)
      throw OptionError("--preset and --from exclude each other (the scene file replaces the preset)");
    std::error_code ec;
    if (fs::exists(a.output) && fs::equivalent(a.from, a.output, ec))
      throw OptionError("--output " + a.output + " is the input scene " + a.from + ": inputs are never overwritten");
    scene = sim::dpm::read_scene(a.from);
    if (a.pressure_option->count() > 0) scene.pressure_bar = a.options.pressure_bar;
    sim::dpm::apply_overrides(scene, a.options.overrides);
    scene.validate();
  } else {
    scene = sim::dpm::make_scene(a.options);
  }
  sim::dpm::write_scene(scene, a.output);
  const std::string hash = sim::dpm::scene_hash(scene);
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"name", scene.name},
                        {"preset", scene.preset},
                        {"scene_hash", hash},
                        {"particles", scene.particle_count},
                        {"pressure_bar", scene.pressure_bar},
                        {"gas_density_kg_m3", scene.gas_density_kg_m3()},
                        {"gas_viscosity_pa_s", scene.gas_viscosity_pa_s()},
                        {"inflow_mode", sim::dpm::to_string(scene.inflow_mode)},
                        {"superficial_velocity_m_s", scene.superficial_velocity_m_s()},
                        {"u_mf_source", scene.u_mf_source()}};
    if (scene.has_minimum_fluidization_velocity()) j["u_mf_m_s"] = scene.minimum_fluidization_velocity_m_s();
    std::cout << j.dump(2) << "\n";
  } else {
    char inflow[160];
    if (scene.inflow_mode == sim::dpm::InflowMode::kExcess)
      std::snprintf(inflow, sizeof inflow, "u_mf %.4g m/s from %s + excess %.4g m/s",
                    scene.minimum_fluidization_velocity_m_s(), scene.u_mf_source().c_str(), scene.inflow_velocity_m_s);
    else
      std::snprintf(inflow, sizeof inflow, "absolute");
    std::printf("%s: scene %s, %lld particles, %g bar, gas %.4g kg/m^3, u_sup %.4g m/s (%s), scene hash %s\n",
                a.output.c_str(), scene.name.c_str(), static_cast<long long>(scene.particle_count), scene.pressure_bar,
                scene.gas_density_kg_m3(), scene.superficial_velocity_m_s(), inflow, hash.c_str());
  }
  return kExitOk;
}

const DpmCommandRegistrar kRegistrar("scene", [](CLI::App& dpm) {
  auto a = std::make_shared<DpmSceneArgs>();
  auto* cmd = dpm.add_subcommand("scene", "Write a DPM scene file from a preset or a scene, with overrides");
  cmd->footer("Write a DPM scene file (TOML) from a preset at a pressure, or from a scene file, with overrides");
  Binder bind(cmd, "sim::dpm::SceneOptions");
  auto& o = a->options;
  a->preset_option = bind.choice("--preset", o.preset, sim::dpm::kScenePresetNames, "preset",
                                 "thesis (Table 4.1) | slab (25 x 2.5 mm periodic, trend scene) | box3d | cyl | ci");
  a->pressure_option = bind.value("--pressure-bar", o.pressure_bar, "pressure_bar",
                                  "Operating (absolute) pressure [bar]; u_mf from thesis Table 4.2 at 1, 2, 4, 8, "
                                  "16, 32, 64 bar");
  auto* excess = bind.optional("--excess-velocity", o.overrides.excess_velocity_m_s, "overrides.excess_velocity_m_s",
                               "Superficial velocity minus u_mf [m/s] (the preset's: 0.177, thesis Table 4.2)");
  auto* velocity = bind.optional("--velocity", o.overrides.velocity_m_s, "overrides.velocity_m_s",
                                 "Absolute superficial velocity [m/s] instead of an excess over u_mf");
  excess->excludes(velocity);
  bind.optional("--u-mf", o.overrides.u_mf_m_s, "overrides.u_mf_m_s",
                "u_mf [m/s] for the excess velocity (default: thesis Table 4.2; required at other pressures)");
  bind.optional("--temperature-k", o.overrides.temperature_k, "overrides.temperature_k",
                "Gas temperature [K] (the preset's: 293.15)");
  bind.optional("--end-time", o.overrides.end_time_s, "overrides.end_time_s", "Simulated time [s]");
  bind.optional("--collision-dt", o.overrides.collision_dt_s, "overrides.collision_dt_s",
                "Collision time step [s] (thesis 1e-6; scaled presets 2e-6)");
  bind.custom<std::optional<std::int64_t>>(
      "--seed", o.overrides.seed, parse_seed,
      [](const std::optional<std::int64_t>& v) { return v ? std::to_string(*v) : std::string(); }, "overrides.seed",
      "Seed of the initial-packing jitter (the preset's: 1)");
  bind.custom<std::optional<std::string>>(
      "--name", o.overrides.name, [](const std::string& s) { return std::optional<std::string>(s); },
      [](const std::optional<std::string>& v) { return v ? *v : std::string(); }, "overrides.name",
      "Scene name (default <preset>-<pressure>bar)");
  cmd->add_option("--from", a->from, "Scene file to start from instead of a preset (never overwritten)")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->output, "Scene file to write (TOML)")->required();
  cmd->add_flag("--json", a->json,
                "Print JSON: output, name, preset, scene_hash, particles, pressure_bar, gas_density_kg_m3, "
                "gas_viscosity_pa_s, inflow_mode, superficial_velocity_m_s, u_mf_source, u_mf_m_s");
  return [a] { return run_scene(*a); };
});

}  // namespace
}  // namespace ect::cli
