#include "ect/analysis/fluidization.hpp"

#include <cmath>

#include "ect/core/error.hpp"

namespace ect::analysis {

double Gas::density(double pressure_pa) const { return pressure_pa * molar_mass_kg_mol / (kGasConstant * temperature_k); }

void Gas::validate() const {
  const std::string at = "gas " + name;
  require(molar_mass_kg_mol > 0 && std::isfinite(molar_mass_kg_mol), at, "molar_mass_kg_mol", molar_mass_kg_mol, "> 0");
  require(viscosity_pa_s > 0 && std::isfinite(viscosity_pa_s), at, "viscosity_pa_s", viscosity_pa_s, "> 0");
  require(temperature_k > 0 && std::isfinite(temperature_k), at, "temperature_k", temperature_k, "> 0");
}

Gas nitrogen(double temperature_k) {
  require(temperature_k > 0 && std::isfinite(temperature_k), "nitrogen", "temperature_k", temperature_k, "> 0");
  constexpr double kMu0 = 1.781e-5, kT0 = 300.55, kS = 111.0;  // Sutherland constants for N2
  Gas g;
  g.name = "nitrogen";
  g.molar_mass_kg_mol = 0.0280134;
  g.temperature_k = temperature_k;
  g.viscosity_pa_s = kMu0 * std::pow(temperature_k / kT0, 1.5) * (kT0 + kS) / (temperature_k + kS);
  return g;
}

void Particles::validate() const {
  const std::string at = "particles " + name;
  require(diameter_m > 0 && std::isfinite(diameter_m), at, "diameter_m", diameter_m, "> 0");
  require(density_kg_m3 > 0 && std::isfinite(density_kg_m3), at, "density_kg_m3", density_kg_m3, "> 0");
  require(sphericity > 0 && sphericity <= 1, at, "sphericity", sphericity, "in (0, 1]");
  require(voidage_mf > 0 && voidage_mf < 1, at, "voidage_mf", voidage_mf, "in (0, 1)");
}

Particles lldpe_particles() { return {"lldpe", 1.1e-3, 750.0, 1.0, 0.42}; }
Particles glass_particles() { return {"glass", 0.5e-3, 2526.0, 1.0, 0.40}; }
Particles dpm_lldpe_particles() { return {"dpm-lldpe", 0.5e-3, 925.0, 1.0, 0.40}; }

Particles preset_particles(ParticlePreset preset) {
  switch (preset) {
    case ParticlePreset::kLldpe: return lldpe_particles();
    case ParticlePreset::kGlass: return glass_particles();
    case ParticlePreset::kDpmLldpe: return dpm_lldpe_particles();
  }
  throw Error("internal: unknown particle preset");
}

UmfResult minimum_fluidization(const Particles& particles, const Gas& gas, double pressure_pa,
                               UmfCorrelation correlation, double gravity_m_s2) {
  particles.validate();
  gas.validate();
  require(pressure_pa > 0 && std::isfinite(pressure_pa), "u_mf", "pressure_pa", pressure_pa, "> 0");
  require(gravity_m_s2 > 0 && std::isfinite(gravity_m_s2), "u_mf", "gravity_m_s2", gravity_m_s2, "> 0");
  UmfResult r;
  r.pressure_pa = pressure_pa;
  r.gas_density_kg_m3 = gas.density(pressure_pa);
  require(particles.density_kg_m3 > r.gas_density_kg_m3, "u_mf", "particles.density_kg_m3", particles.density_kg_m3,
          "> gas density = " + detail::to_text(r.gas_density_kg_m3) + " kg/m^3");
  const double d = particles.diameter_m, mu = gas.viscosity_pa_s, rg = r.gas_density_kg_m3;
  r.archimedes = d * d * d * rg * (particles.density_kg_m3 - rg) * gravity_m_s2 / (mu * mu);
  if (correlation == UmfCorrelation::kWenYu) {
    r.reynolds_mf = std::sqrt(33.7 * 33.7 + 0.0408 * r.archimedes) - 33.7;
  } else {
    const double e = particles.voidage_mf, phi = particles.sphericity;
    const double b = 150.0 * (1.0 - e) / (phi * phi * e * e * e);  // viscous term
    const double a = 1.75 / (phi * e * e * e);                      // inertial term
    // Positive root of a Re^2 + b Re - Ar = 0 in the cancellation-free form.
    r.reynolds_mf = 2.0 * r.archimedes / (b + std::sqrt(b * b + 4.0 * a * r.archimedes));
  }
  r.u_mf_m_s = r.reynolds_mf * mu / (rg * d);
  return r;
}

void UmfSeriesOptions::validate() const {
  particles.validate();
  gas.validate();
  require(!pressures_pa.empty(), "u_mf series", "pressures", 0, "at least one pressure");
  for (double p : pressures_pa) require(p > 0 && std::isfinite(p), "u_mf series", "pressure_pa", p, "> 0");
  require(reference_pressure_pa > 0, "u_mf series", "reference_pressure_pa", reference_pressure_pa, "> 0");
  require(multiple > 0 && std::isfinite(multiple), "u_mf series", "multiple", multiple, "> 0");
  require(dpm_excess_m_s >= 0 && std::isfinite(dpm_excess_m_s), "u_mf series", "dpm_excess_m_s", dpm_excess_m_s,
          ">= 0 m/s");
}

UmfSeries velocity_series(const UmfSeriesOptions& o) {
  o.validate();
  UmfSeries s;
  s.correlation = o.correlation;
  s.u_mf_reference_m_s =
      minimum_fluidization(o.particles, o.gas, o.reference_pressure_pa, o.correlation, o.gravity_m_s2).u_mf_m_s;
  for (double p : o.pressures_pa) {
    const UmfResult er = minimum_fluidization(o.particles, o.gas, p, UmfCorrelation::kErgun, o.gravity_m_s2);
    const UmfResult wy = minimum_fluidization(o.particles, o.gas, p, UmfCorrelation::kWenYu, o.gravity_m_s2);
    UmfSeriesRow row;
    row.pressure_pa = p;
    row.gas_density_kg_m3 = er.gas_density_kg_m3;
    row.archimedes = er.archimedes;
    row.u_mf_ergun_m_s = er.u_mf_m_s;
    row.u_mf_wen_yu_m_s = wy.u_mf_m_s;
    row.u_mf_m_s = o.correlation == UmfCorrelation::kErgun ? er.u_mf_m_s : wy.u_mf_m_s;
    row.u_constant_excess_m_s = row.u_mf_m_s + s.u_mf_reference_m_s;
    row.u_multiple_m_s = o.multiple * row.u_mf_m_s;
    row.u_dpm_excess_m_s = row.u_mf_m_s + o.dpm_excess_m_s;
    s.rows.push_back(row);
  }
  return s;
}

}  // namespace ect::analysis
