// ect umf: minimum fluidisation velocity (Ergun, Wen & Yu) versus pressure and
// the two superficial-velocity series of thesis Tables 6.1/6.2.
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "command.hpp"
#include "ect/analysis/fluidization.hpp"
#include "ect/core/enum_names.hpp"

namespace ect::cli {
namespace {

enum class ParticlePreset { kLldpe, kGlass, kCustom };
constexpr std::array<std::pair<ParticlePreset, std::string_view>, 3> kParticlePresetNames{{
    {ParticlePreset::kLldpe, "lldpe"},
    {ParticlePreset::kGlass, "glass"},
    {ParticlePreset::kCustom, "custom"},
}};

struct UmfArgs {
  std::string particles = "lldpe";
  std::optional<double> diameter_m, density_kg_m3;
  double sphericity = 1.0;
  double voidage_mf = 0.4;
  double temperature_k = 293.15;
  std::vector<double> pressures_bar{1, 2, 4, 8, 16, 20};
  double reference_bar = 1.0;
  double multiple = 3.0;
  std::string correlation = "wen-yu";
  bool json = false;
};

std::string num(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

int run(const UmfArgs& a) {
  const ParticlePreset preset = enum_from_string(kParticlePresetNames, a.particles, "--particles");
  analysis::UmfSeriesOptions o;
  if (preset == ParticlePreset::kLldpe) o.particles = analysis::lldpe_particles();
  if (preset == ParticlePreset::kGlass) o.particles = analysis::glass_particles();
  if (preset == ParticlePreset::kCustom) {
    if (!a.diameter_m || !a.density_kg_m3)
      throw OptionError("--particles custom needs --diameter-m and --density");
    o.particles.name = "custom";
  }
  if (a.diameter_m) o.particles.diameter_m = *a.diameter_m;
  if (a.density_kg_m3) o.particles.density_kg_m3 = *a.density_kg_m3;
  o.particles.sphericity = a.sphericity;
  o.particles.voidage_mf = a.voidage_mf;
  o.gas = analysis::nitrogen(a.temperature_k);
  o.pressures_pa.clear();
  for (double p : a.pressures_bar) o.pressures_pa.push_back(p * analysis::kPascalPerBar);
  o.reference_pressure_pa = a.reference_bar * analysis::kPascalPerBar;
  o.multiple = a.multiple;
  o.correlation = analysis::umf_correlation_from_string(a.correlation);
  const analysis::UmfSeries s = analysis::velocity_series(o);

  // Thesis table for the presets when the particle data were not overridden.
  const analysis::ThesisVelocityRow* thesis = nullptr;
  std::size_t thesis_rows = 0;
  if (!a.diameter_m && !a.density_kg_m3 && a.sphericity == 1.0 && a.voidage_mf == 0.4) {
    if (preset == ParticlePreset::kLldpe) thesis = analysis::kThesisTable61Lldpe.data();
    if (preset == ParticlePreset::kGlass) thesis = analysis::kThesisTable62Glass.data();
    thesis_rows = 6;
  }
  auto thesis_row = [&](double p_bar) -> const analysis::ThesisVelocityRow* {
    for (std::size_t i = 0; thesis && i < thesis_rows; ++i)
      if (std::abs(thesis[i].pressure_bar - p_bar) < 1e-9) return &thesis[i];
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
    j["reference_pressure_bar"] = a.reference_bar;
    j["u_mf_reference_m_s"] = s.u_mf_reference_m_s;
    j["multiple"] = o.multiple;
    j["rows"] = nlohmann::json::array();
    for (const auto& r : s.rows) {
      nlohmann::json row = {{"pressure_bar", r.pressure_pa / analysis::kPascalPerBar},
                            {"gas_density_kg_m3", r.gas_density_kg_m3},
                            {"archimedes", r.archimedes},
                            {"u_mf_ergun_m_s", r.u_mf_ergun_m_s},
                            {"u_mf_wen_yu_m_s", r.u_mf_wen_yu_m_s},
                            {"u_mf_m_s", r.u_mf_m_s},
                            {"u_constant_excess_m_s", r.u_constant_excess_m_s},
                            {"u_multiple_m_s", r.u_multiple_m_s}};
      if (const auto* t = thesis_row(r.pressure_pa / analysis::kPascalPerBar))
        row["thesis"] = {{"u_mf_m_s", t->u_mf_m_s},
                         {"u_constant_excess_m_s", t->u_constant_excess_m_s},
                         {"u_three_umf_m_s", t->u_three_umf_m_s}};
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
            << a.reference_bar << " bar) = " << num(s.u_mf_reference_m_s, 3) << " m/s\n";
  char head[256];
  const std::string mult = num(a.multiple, 1) + "*umf";
  std::snprintf(head, sizeof head, "%6s  %12s  %9s  %9s  %9s  %11s  %6s", "P[bar]", "rho_g[kg/m3]", "Ar", "umf_Ergun",
                "umf_WenYu", "umf+umf_ref", mult.c_str());
  std::cout << head << (thesis ? "  | thesis: umf  umf+umf_1bar  3umf" : "") << "   (velocities in m/s)\n";
  for (const auto& r : s.rows) {
    char line[256];
    std::snprintf(line, sizeof line, "%6.2f  %12.3f  %9.4g  %9.3f  %9.3f  %11.3f  %6.3f", r.pressure_pa / 1e5,
                  r.gas_density_kg_m3, r.archimedes, r.u_mf_ergun_m_s, r.u_mf_wen_yu_m_s, r.u_constant_excess_m_s,
                  r.u_multiple_m_s);
    std::cout << line;
    if (const auto* t = thesis_row(r.pressure_pa / analysis::kPascalPerBar))
      std::cout << "  |        " << num(t->u_mf_m_s, 2) << "          " << num(t->u_constant_excess_m_s, 2) << "  "
                << num(t->u_three_umf_m_s, 2);
    std::cout << "\n";
  }
  if (thesis) std::cout << "thesis values are measured u_mf (Tables 6.1/6.2), not correlation output\n";
  return kExitOk;
}

const CommandRegistrar kRegistrar("umf", [](CLI::App& app) {
  auto a = std::make_shared<UmfArgs>();
  auto* sub = app.add_subcommand(
      "umf", "Minimum fluidisation velocity (Ergun, Wen & Yu) versus pressure, and the constant-excess-velocity "
             "and k*u_mf series of thesis Tables 6.1/6.2");
  sub->add_option("--particles", a->particles, "lldpe (1.1 mm, 750 kg/m^3) | glass (0.5 mm, 2526 kg/m^3) | custom")
      ->capture_default_str();
  sub->add_option("--diameter-m", a->diameter_m, "Particle diameter [m] (required for custom)");
  sub->add_option("--density", a->density_kg_m3, "Particle density [kg/m^3] (required for custom)");
  sub->add_option("--sphericity", a->sphericity, "Particle sphericity (Ergun)")->capture_default_str();
  sub->add_option("--voidage-mf", a->voidage_mf, "Bed voidage at minimum fluidisation (Ergun)")->capture_default_str();
  sub->add_option("--temperature-k", a->temperature_k, "Nitrogen temperature [K]")->capture_default_str();
  sub->add_option("--pressures", a->pressures_bar, "Absolute pressures [bar], comma separated")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--reference-bar", a->reference_bar, "Pressure whose u_mf is the excess velocity [bar]")
      ->capture_default_str();
  sub->add_option("--multiple", a->multiple, "k of the k*u_mf series")->capture_default_str();
  sub->add_option("--correlation", a->correlation, "u_mf used for the series: wen-yu | ergun")->capture_default_str();
  sub->add_flag("--json", a->json, "Print JSON instead of a table");
  return [a] { return run(*a); };
});

}  // namespace
}  // namespace ect::cli
