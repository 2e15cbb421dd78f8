#pragma once
// Minimum fluidisation velocity u_mf and the superficial-velocity series of the
// thesis (section 6.3, Tables 6.1 and 6.2; chapter 7 gives the particles:
// LLDPE d = 1.1 mm, rho = 750 kg/m^3; glass d = 0.5 mm, rho = 2526 kg/m^3; and the
// DPM simulations of chapter 4, Tables 4.1/4.2: d = 0.5 mm, rho = 925 kg/m^3).
//
// Gas density (ideal gas):  rho_g = P M / (R T).
// Archimedes number:        Ar = d^3 rho_g (rho_p - rho_g) g / mu^2.
// Ergun (1952) at minimum fluidisation (Kunii & Levenspiel, Fluidization
// Engineering, 2nd ed., eq. 3.19), with Re_mf = rho_g u_mf d / mu:
//     Ar = 150 (1 - eps_mf) / (phi^2 eps_mf^3) Re_mf + 1.75 / (phi eps_mf^3) Re_mf^2,
//     solved as the positive root of the quadratic.
// Wen & Yu (1966):          Re_mf = sqrt(33.7^2 + 0.0408 Ar) - 33.7
//     (does not use eps_mf or phi; it replaces them by Wen & Yu's fitted constants).
// Series (Table 6.1/6.2):   constant excess velocity u = u_mf(P) + u_mf(P_ref = 1 bar),
//                           multiple series           u = k u_mf(P), k = 3.
// DPM series (Table 4.2):   constant excess velocity u = u_mf(P) + 0.177 m/s.
// Pressures are absolute, in Pa (1 bar = 1e5 Pa). The thesis does not say how the
// u_mf of Tables 6.1/6.2 were obtained (measured or computed, and with which eps_mf);
// they are rounded to 0.01 m/s. Wen & Yu does not reproduce them (19 % low for LLDPE
// at 1 bar); Ergun with the presets' eps_mf (0.42 LLDPE, 0.40 glass, chosen to match)
// does within 4.6 % and 6.0 % (docs/analysis.md gives the row-by-row comparison).
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::analysis {

inline constexpr double kGasConstant = 8.314462618;  // molar gas constant [J/(mol K)]
inline constexpr double kStandardGravity = 9.80665;  // [m/s^2]
inline constexpr double kPascalPerBar = 1e5;

struct Gas {
  std::string name = "nitrogen";
  double molar_mass_kg_mol = 0.0280134;  // [kg/mol]
  double viscosity_pa_s = 1.747e-5;      // dynamic viscosity at temperature_k [Pa s], taken pressure-independent
  double temperature_k = 293.15;
  double density(double pressure_pa) const;  // ideal gas [kg/m^3]
  void validate() const;
};

// Nitrogen at temperature_k, viscosity from Sutherland's law
// mu = mu0 (T/T0)^1.5 (T0 + S)/(T + S), mu0 = 1.781e-5 Pa s, T0 = 300.55 K, S = 111 K.
Gas nitrogen(double temperature_k = 293.15);

struct Particles {
  std::string name;
  double diameter_m = 0.0;
  double density_kg_m3 = 0.0;
  double sphericity = 1.0;   // phi in (0, 1]; not given in the thesis, 1 assumed
  // eps_mf (Ergun only). Not given in the thesis; 0.4 = 1 - the packing fraction 0.6 of
  // its porosity conversion. The presets carry their own value (below).
  double voidage_mf = 0.4;
  void validate() const;
};
// Presets. eps_mf is not in the thesis: it is the value with which Ergun reproduces the
// thesis' u_mf tables (LLDPE Table 6.1, glass Table 6.2, DPM Table 4.2).
Particles lldpe_particles();      // 1.1 mm, 750 kg/m^3 (thesis ch. 7), eps_mf 0.42
Particles glass_particles();      // 0.5 mm, 2526 kg/m^3 (thesis ch. 7), eps_mf 0.40
Particles dpm_lldpe_particles();  // 0.5 mm, 925 kg/m^3 (thesis Table 4.1, DPM), eps_mf 0.40

enum class ParticlePreset { kLldpe, kGlass, kDpmLldpe };
inline constexpr std::array<std::pair<ParticlePreset, std::string_view>, 3> kParticlePresetNames{{
    {ParticlePreset::kLldpe, "lldpe"},
    {ParticlePreset::kGlass, "glass"},
    {ParticlePreset::kDpmLldpe, "dpm-lldpe"},
}};
inline std::string to_string(ParticlePreset p) { return enum_to_string(kParticlePresetNames, p); }
inline ParticlePreset particle_preset_from_string(std::string_view s) {
  return enum_from_string(kParticlePresetNames, s, "particles");
}
Particles preset_particles(ParticlePreset preset);

enum class UmfCorrelation { kErgun, kWenYu };
inline constexpr std::array<std::pair<UmfCorrelation, std::string_view>, 2> kUmfCorrelationNames{{
    {UmfCorrelation::kErgun, "ergun"},
    {UmfCorrelation::kWenYu, "wen-yu"},
}};
inline std::string to_string(UmfCorrelation c) { return enum_to_string(kUmfCorrelationNames, c); }
inline UmfCorrelation umf_correlation_from_string(std::string_view s) {
  return enum_from_string(kUmfCorrelationNames, s, "correlation");
}

struct UmfResult {
  double pressure_pa = 0.0;
  double gas_density_kg_m3 = 0.0;
  double archimedes = 0.0;
  double reynolds_mf = 0.0;
  double u_mf_m_s = 0.0;
};

// Throws OptionError for invalid particles/gas, pressure <= 0, or particles not
// denser than the gas.
UmfResult minimum_fluidization(const Particles& particles, const Gas& gas, double pressure_pa,
                               UmfCorrelation correlation, double gravity_m_s2 = kStandardGravity);

struct UmfSeriesOptions {
  Particles particles = lldpe_particles();
  Gas gas = nitrogen();
  std::vector<double> pressures_pa{1e5, 2e5, 4e5, 8e5, 16e5, 20e5};
  // u_mf used for the series. Ergun: with the presets' eps_mf it reproduces the thesis
  // tables within 6 %, where Wen & Yu is 19 % low for LLDPE at 1 bar (file comment).
  UmfCorrelation correlation = UmfCorrelation::kErgun;
  double reference_pressure_pa = 1e5;  // excess velocity = u_mf at this pressure
  double multiple = 3.0;               // k of the k * u_mf series
  double dpm_excess_m_s = 0.177;       // excess velocity of the DPM series [m/s] (thesis Table 4.2)
  double gravity_m_s2 = kStandardGravity;
  void validate() const;
};

struct UmfSeriesRow {
  double pressure_pa = 0.0;
  double gas_density_kg_m3 = 0.0;
  double archimedes = 0.0;
  double u_mf_ergun_m_s = 0.0;
  double u_mf_wen_yu_m_s = 0.0;
  double u_mf_m_s = 0.0;               // of the chosen correlation
  double u_constant_excess_m_s = 0.0;  // u_mf(P) + u_mf(P_ref)
  double u_multiple_m_s = 0.0;         // multiple * u_mf(P)
  double u_dpm_excess_m_s = 0.0;       // u_mf(P) + dpm_excess_m_s
};

struct UmfSeries {
  UmfCorrelation correlation = UmfCorrelation::kErgun;
  double u_mf_reference_m_s = 0.0;  // u_mf(P_ref), the excess velocity
  std::vector<UmfSeriesRow> rows;   // in the order of pressures_pa
};

UmfSeries velocity_series(const UmfSeriesOptions& options);

// The thesis' tables for comparison. Tables 6.1/6.2 (rig; u_mf rounded to 0.01 m/s, the
// thesis does not say how they were obtained) and Table 4.2 (DPM simulations, 0.001 m/s).
struct ThesisVelocityRow {
  double pressure_bar;
  double u_mf_m_s;
  double u_constant_excess_m_s;
  double u_three_umf_m_s;
};
inline constexpr std::array<ThesisVelocityRow, 6> kThesisTable61Lldpe{{
    {1, 0.30, 0.59, 0.89},
    {2, 0.25, 0.54, 0.74},
    {4, 0.20, 0.49, 0.59},
    {8, 0.15, 0.45, 0.45},
    {16, 0.11, 0.41, 0.34},
    {20, 0.10, 0.40, 0.30},
}};
inline constexpr std::array<ThesisVelocityRow, 6> kThesisTable62Glass{{
    {1, 0.21, 0.42, 0.63},
    {2, 0.19, 0.40, 0.57},
    {4, 0.17, 0.38, 0.50},
    {8, 0.14, 0.35, 0.41},
    {16, 0.11, 0.32, 0.33},
    {20, 0.10, 0.31, 0.30},
}};
struct ThesisDpmVelocityRow {
  double pressure_bar;
  double u_mf_m_s;
  double u_superficial_m_s;  // u_mf + 0.177 m/s
};
inline constexpr std::array<ThesisDpmVelocityRow, 7> kThesisTable42Dpm{{
    {1, 0.088, 0.265},
    {2, 0.084, 0.261},
    {4, 0.077, 0.253},
    {8, 0.067, 0.244},
    {16, 0.056, 0.233},
    {32, 0.044, 0.221},
    {64, 0.033, 0.210},
}};

}  // namespace ect::analysis
