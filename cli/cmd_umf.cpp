// ect umf: minimum fluidisation velocity (Ergun, Wen & Yu) versus pressure, the two
// superficial-velocity series of thesis Tables 6.1/6.2 and the DPM series of Table 4.2.
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "command.hpp"
#include "options.hpp"
#include "ect/analysis/fluidization.hpp"
#include "ect/core/error.hpp"

namespace ect::cli {
namespace {

// The options are bound to the fields of analysis::UmfSeriesOptions (cli/options.hpp), so
// every default (pressures, reference pressure, multiple, DPM excess, temperature,
// correlation, particles) is the library's. The particle overrides have no default of
// their own: unset, the preset's value is kept.
struct UmfArgs {
  analysis::UmfSeriesOptions options;
  std::optional<double> diameter_m, density_kg_m3, sphericity, voidage_mf;
  bool json = false;
};

std::string num(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

constexpr const char* kCustom = "custom";

// --particles: a preset (carrying its eps_mf) or "custom" (d and rho_p from the options).
analysis::Particles parse_particles(const std::string& s) {
  if (s == kCustom) {
    analysis::Particles p;
    p.name = kCustom;
    return p;
  }
  try {
    return analysis::preset_particles(analysis::particle_preset_from_string(s));
  } catch (const OptionError&) {
    std::string names;
    for (const auto& [preset, name] : analysis::kParticlePresetNames) names += std::string(name) + "|";
    throw OptionError("particles = '" + s + "' is not one of " + names + kCustom);
  }
}

int run(const UmfArgs& a) {
  analysis::UmfSeriesOptions o = a.options;
  std::optional<analysis::ParticlePreset> preset;
  if (o.particles.name == kCustom) {
    if (!a.diameter_m || !a.density_kg_m3)
      throw OptionError("--particles custom needs --diameter-m and --density");
  } else {
    preset = analysis::particle_preset_from_string(o.particles.name);
  }
  if (a.diameter_m) o.particles.diameter_m = *a.diameter_m;
  if (a.density_kg_m3) o.particles.density_kg_m3 = *a.density_kg_m3;
  if (a.sphericity) o.particles.sphericity = *a.sphericity;
  if (a.voidage_mf) o.particles.voidage_mf = *a.voidage_mf;
  o.gas = analysis::nitrogen(o.gas.temperature_k);  // viscosity at the chosen temperature
  const analysis::UmfSeries s = analysis::velocity_series(o);

  // Thesis table of a preset as long as the particles themselves (d, rho) are the preset's:
  // overriding eps_mf or phi keeps the columns, so the closure can be compared with them.
  const bool same_particles = preset && !a.diameter_m && !a.density_kg_m3;
  const analysis::ThesisVelocityRow* rig = nullptr;  // Tables 6.1/6.2
  std::size_t rig_rows = 0;
  bool dpm = false;  // Table 4.2
  if (same_particles) {
    if (*preset == analysis::ParticlePreset::kLldpe) rig = analysis::kThesisTable61Lldpe.data();
    if (*preset == analysis::ParticlePreset::kGlass) rig = analysis::kThesisTable62Glass.data();
    if (rig) rig_rows = 6;
    dpm = *preset == analysis::ParticlePreset::kDpmLldpe;
  }
  auto rig_row = [&](double p_bar) -> const analysis::ThesisVelocityRow* {
    for (std::size_t i = 0; rig && i < rig_rows; ++i)
      if (std::abs(rig[i].pressure_bar - p_bar) < 1e-9) return &rig[i];
    return nullptr;
  };
  auto dpm_row = [&](double p_bar) -> const analysis::ThesisDpmVelocityRow* {
    if (!dpm) return nullptr;
    for (const auto& r : analysis::kThesisTable42Dpm)
      if (std::abs(r.pressure_bar - p_bar) < 1e-9) return &r;
    return nullptr;
  };

  if (a.json) {
    nlohmann::json j;
    j["particles"] = {{"name", o.particles.name},
                      {"diameter_m", o.particles.diameter_m},
                      {"density_kg_m3", o.particles.density_kg_m3},
                      {"sphericity", o.particles.sphericity},
                      {"voidage_mf", o.particles.voidage_mf}};
    j["gas"] = {{"name", o.gas.name},
                {"molar_mass_kg_mol", o.gas.molar_mass_kg_mol},
                {"viscosity_pa_s", o.gas.viscosity_pa_s},
                {"temperature_k", o.gas.temperature_k}};
    j["correlation"] = analysis::to_string(s.correlation);
    j["reference_pressure_bar"] = o.reference_pressure_pa / analysis::kPascalPerBar;
    j["u_mf_reference_m_s"] = s.u_mf_reference_m_s;
    j["multiple"] = o.multiple;
    j["dpm_excess_m_s"] = o.dpm_excess_m_s;
    j["rows"] = nlohmann::json::array();
    for (const auto& r : s.rows) {
      nlohmann::json row = {{"pressure_bar", r.pressure_pa / analysis::kPascalPerBar},
                            {"gas_density_kg_m3", r.gas_density_kg_m3},
                            {"archimedes", r.archimedes},
                            {"u_mf_ergun_m_s", r.u_mf_ergun_m_s},
                            {"u_mf_wen_yu_m_s", r.u_mf_wen_yu_m_s},
                            {"u_mf_m_s", r.u_mf_m_s},
                            {"u_constant_excess_m_s", r.u_constant_excess_m_s},
                            {"u_multiple_m_s", r.u_multiple_m_s},
                            {"u_dpm_excess_m_s", r.u_dpm_excess_m_s}};
      const double p_bar = r.pressure_pa / analysis::kPascalPerBar;
      if (const auto* t = rig_row(p_bar))
        row["thesis"] = {{"table", rig == analysis::kThesisTable61Lldpe.data() ? "6.1" : "6.2"},
                         {"u_mf_m_s", t->u_mf_m_s},
                         {"u_constant_excess_m_s", t->u_constant_excess_m_s},
                         {"u_three_umf_m_s", t->u_three_umf_m_s}};
      if (const auto* t = dpm_row(p_bar))
        row["thesis"] = {{"table", "4.2"}, {"u_mf_m_s", t->u_mf_m_s}, {"u_superficial_m_s", t->u_superficial_m_s}};
      j["rows"].push_back(row);
    }
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << "u_mf of " << o.particles.name << " (d = " << o.particles.diameter_m * 1e3
            << " mm, rho_p = " << o.particles.density_kg_m3 << " kg/m^3, phi = " << o.particles.sphericity
            << ", eps_mf = " << o.particles.voidage_mf << ") in " << o.gas.name << " at " << o.gas.temperature_k
            << " K (mu = " << o.gas.viscosity_pa_s << " Pa s)\n"
            << "series use " << analysis::to_string(s.correlation) << "; excess velocity = u_mf("
            << o.reference_pressure_pa / analysis::kPascalPerBar << " bar) = " << num(s.u_mf_reference_m_s, 3) << " m/s; DPM excess velocity "
            << num(o.dpm_excess_m_s, 3) << " m/s\n";
  char head[256];
  const std::string mult = num(o.multiple, 1) + "*umf";
  const std::string dpm_head = "umf+" + num(o.dpm_excess_m_s, 3);
  std::snprintf(head, sizeof head, "%6s  %12s  %9s  %9s  %9s  %11s  %6s  %9s", "P[bar]", "rho_g[kg/m3]", "Ar",
                "umf_Ergun", "umf_WenYu", "umf+umf_ref", mult.c_str(), dpm_head.c_str());
  std::cout << head << (rig ? "  | thesis: umf  umf+umf_1bar  3umf" : "") << (dpm ? "  | thesis: umf  u_sup" : "")
            << "   (velocities in m/s)\n";
  for (const auto& r : s.rows) {
    char line[256];
    std::snprintf(line, sizeof line, "%6.4g  %12.4g  %9.4g  %9.3f  %9.3f  %11.3f  %6.3f  %9.3f", r.pressure_pa / 1e5,
                  r.gas_density_kg_m3, r.archimedes, r.u_mf_ergun_m_s, r.u_mf_wen_yu_m_s, r.u_constant_excess_m_s,
                  r.u_multiple_m_s, r.u_dpm_excess_m_s);
    std::cout << line;
    const double p_bar = r.pressure_pa / analysis::kPascalPerBar;
    if (const auto* t = rig_row(p_bar))
      std::cout << "  |        " << num(t->u_mf_m_s, 2) << "          " << num(t->u_constant_excess_m_s, 2) << "  "
                << num(t->u_three_umf_m_s, 2);
    if (const auto* t = dpm_row(p_bar))
      std::cout << "  |       " << num(t->u_mf_m_s, 3) << "  " << num(t->u_superficial_m_s, 3);
    std::cout << "\n";
  }
  if (rig)
    std::cout << "thesis: Table " << (rig == analysis::kThesisTable61Lldpe.data() ? "6.1" : "6.2")
              << " (rig velocities; the thesis does not say how its u_mf were obtained)\n";
  if (dpm) std::cout << "thesis: Table 4.2 (DPM simulations, u_sup = u_mf + 0.177 m/s)\n";
  return kExitOk;
}

const CommandRegistrar kRegistrar("umf", [](CLI::App& app) {
  auto a = std::make_shared<UmfArgs>();
  auto* sub = app.add_subcommand("umf", "Minimum fluidisation velocity versus pressure; thesis series");
  sub->footer("Minimum fluidisation velocity (Ergun, Wen & Yu) versus pressure, the constant-excess-velocity "
              "and k*u_mf series of thesis Tables 6.1/6.2 and the DPM series of Table 4.2 (u_mf + 0.177 m/s)");
  analysis::UmfSeriesOptions& o = a->options;
  Binder b(sub, "analysis::UmfSeriesOptions");
  std::vector<std::string> particle_names;  // the presets and custom (anything else is a usage error)
  for (const auto& [preset, name] : analysis::kParticlePresetNames) particle_names.emplace_back(name);
  particle_names.emplace_back(kCustom);
  one_of(b.custom<analysis::Particles>(
      "--particles", o.particles, parse_particles, [](const analysis::Particles& p) { return p.name; },
      "particles",
      "lldpe (1.1 mm, 750 kg/m^3, eps_mf 0.42) | glass (0.5 mm, 2526 kg/m^3, eps_mf 0.40) | "
      "dpm-lldpe (0.5 mm, 925 kg/m^3, eps_mf 0.40) | custom"),
         particle_names);
  positive(sub->add_option("--diameter-m", a->diameter_m, "Particle diameter [m] (default: the preset's; required for custom)"), "m");
  positive(sub->add_option("--density", a->density_kg_m3,
                  "Particle density [kg/m^3] (default: the preset's; required for custom)"), "kg/m^3");
  within(sub->add_option("--sphericity", a->sphericity, "Particle sphericity phi (Ergun; default: the preset's)"), 0, 1);
  within(sub->add_option("--eps-mf,--voidage-mf", a->voidage_mf,
                  "Bed voidage at minimum fluidisation (Ergun); default: the preset's (custom: 0.4). The thesis "
                  "comparison columns are kept"), 0, 1, "", true);
  positive(b.value("--temperature-k", o.gas.temperature_k, "gas.temperature_k", "Nitrogen temperature [K]"), "K");
  positive(b.scaled_list("--pressures", o.pressures_pa, analysis::kPascalPerBar, "pressures_pa",
                "Absolute pressures [bar], comma separated"), "bar");
  positive(b.scaled("--reference-bar", o.reference_pressure_pa, analysis::kPascalPerBar, "reference_pressure_pa",
           "Pressure whose u_mf is the excess velocity [bar]"), "bar");
  positive(b.value("--multiple", o.multiple, "multiple", "k of the k*u_mf series"));
  b.value("--dpm-excess-m-s", o.dpm_excess_m_s, "dpm_excess_m_s",
          "Excess velocity of the DPM series [m/s] (thesis Table 4.2)");
  b.choice("--correlation", o.correlation, analysis::kUmfCorrelationNames, "correlation",
           "u_mf used for the series: ergun (with the preset's eps_mf) | wen-yu");
  sub->add_flag("--json", a->json, "Print JSON instead of a table");
  return [a] { return run(*a); };
});

}  // namespace
}  // namespace ect::cli
