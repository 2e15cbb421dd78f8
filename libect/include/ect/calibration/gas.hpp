#pragma once
// Gas permittivity versus pressure and temperature, and the pressure correction of a
// calibration measured at another pressure (see docs/calibration.md).
//
// For a dilute gas the polarisation per molecule is constant, so eps_g - 1 is
// proportional to the number density n = P / (k_B T) (ideal gas, Clausius-Mossotti
// to first order in eps_g - 1):
//   eps_g(P, T) = 1 + (eps_ref - 1) * (P / P_ref) * (T_ref / T).
// Reference: thesis Table 3.1, air at 1 bar: 1.00056, and "air (20 bar): 1.0112 =
// 20 (eps_air,1bar - 1) + 1". The thesis gives no temperature; T_ref = 293.15 K is
// assumed. Nitrogen uses the same value (it is 78 % of air; the thesis rig runs on N2).
//
// Pressure correction of a calibration (first order in the permittivity change):
//   C_L(P2) = C_L(P1) + (eps_g(P2) - eps_g(P1)) * dC/deps_gas
//   C_H(P2) = C_H(P1) + (1 - alpha) * (eps_g(P2) - eps_g(P1')) * dC/deps_gas
// dC/deps_gas [F] per pair is SensitivityMatrix::gas_derivative (gas in the pipe interior
// and in the wall-screen gap). The packed-bed factor (1 - alpha) follows from eq. 3.25,
// dK_H/deps_gas = 1 - alpha; applying it also to the gap part and using the empty-sensor
// derivative for the packed bed are approximations, documented in docs/calibration.md.
#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"
#include "ect/core/gas_reference.hpp"
#include "ect/data/calibration.hpp"

namespace ect::calibration {

enum class Gas { kAir, kNitrogen };
inline constexpr std::array<std::pair<Gas, std::string_view>, 2> kGasNames{{
    {Gas::kAir, "air"},
    {Gas::kNitrogen, "nitrogen"},
}};
inline std::string to_string(Gas g) { return enum_to_string(kGasNames, g); }
inline Gas gas_from_string(std::string_view s) { return enum_from_string(kGasNames, s, "gas"); }

struct GasReference {
  double permittivity = kReferenceGasPermittivity;  // relative permittivity at the reference state
  double pressure_pa = kReferencePressurePa;
  double temperature_k = kReferenceTemperatureK;
  void validate() const;  // permittivity >= 1, pressure and temperature > 0, all finite
};

GasReference gas_reference(Gas gas);

// eps_g(P, T); throws OptionError for non-finite or non-positive P or T.
double gas_permittivity(const GasReference& reference, double pressure_pa, double temperature_k);
double gas_permittivity(Gas gas, double pressure_pa, double temperature_k = kReferenceTemperatureK);
// Gas by name ("air", "nitrogen"); OptionError listing the known names otherwise.
double gas_permittivity(std::string_view gas_name, double pressure_pa, double temperature_k = kReferenceTemperatureK);
// From a relative permittivity eps_ref measured at 1 bar and 293.15 K.
double gas_permittivity(double eps_ref_1bar, double pressure_pa, double temperature_k = kReferenceTemperatureK);

// Plane-level correction for given gas permittivity changes:
//   C_L += delta_eps_low * dC,  C_H += (1 - alpha) * delta_eps_high * dC.
// Throws DataError on size mismatch or non-finite derivative; OptionError on alpha.
data::PlaneCalibration shift_for_gas_permittivity(const data::PlaneCalibration& plane,
                                                  const Eigen::VectorXd& gas_derivative_f, double delta_eps_low,
                                                  double delta_eps_high, double packing_fraction);

struct PressureCorrectionOptions {
  double target_pressure_pa = 101325.0;  // P2
  double temperature_k = kReferenceTemperatureK;  // of calibration and run (assumed equal)
  double packing_fraction = 0.6;         // alpha
  GasReference gas;                      // defaults to air/nitrogen
  void validate() const;
};

// Moves every plane of `calibration` from its recorded pressures (low_pressure_pa for
// C_L, high_pressure_pa for C_H) to options.target_pressure_pa; the result records the
// new pressures, low_gas_permittivity = eps_g(P2) and a provenance note. The same
// dC/deps_gas applies to every plane (identical plane geometry). Throws DataError if the
// corrected calibration is invalid (C_H <= C_L).
data::Calibration correct_for_pressure(const data::Calibration& calibration, const Eigen::VectorXd& gas_derivative_f,
                                       const PressureCorrectionOptions& options);

}  // namespace ect::calibration
