#include "ect/calibration/gas.hpp"

#include <cmath>
#include <string>

#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"

namespace ect::calibration {

namespace {
void require_state(double pressure_pa, double temperature_k, const std::string& where) {
  require(std::isfinite(pressure_pa) && pressure_pa > 0.0, where, "pressure_pa", pressure_pa, "finite and > 0 Pa");
  require(std::isfinite(temperature_k) && temperature_k > 0.0, where, "temperature_k", temperature_k,
          "finite and > 0 K");
}
}  // namespace

void GasReference::validate() const {
  require(std::isfinite(permittivity) && permittivity >= 1.0, "gas reference", "permittivity", permittivity,
          "finite and >= 1");
  require_state(pressure_pa, temperature_k, "gas reference");
}

GasReference gas_reference(Gas gas) {
  switch (gas) {
    case Gas::kAir:
    case Gas::kNitrogen:
      return GasReference{kReferenceGasPermittivity, kReferencePressurePa, kReferenceTemperatureK};
  }
  throw Error("internal: unknown gas");
}

double gas_permittivity(const GasReference& reference, double pressure_pa, double temperature_k) {
  reference.validate();
  require_state(pressure_pa, temperature_k, "gas permittivity");
  // eps - 1 is proportional to the number density P / (k_B T).
  return 1.0 + (reference.permittivity - 1.0) * (pressure_pa / reference.pressure_pa) *
                   (reference.temperature_k / temperature_k);
}

double gas_permittivity(Gas gas, double pressure_pa, double temperature_k) {
  return gas_permittivity(gas_reference(gas), pressure_pa, temperature_k);
}

double gas_permittivity(std::string_view gas_name, double pressure_pa, double temperature_k) {
  return gas_permittivity(gas_from_string(gas_name), pressure_pa, temperature_k);
}

double gas_permittivity(double eps_ref_1bar, double pressure_pa, double temperature_k) {
  return gas_permittivity(GasReference{eps_ref_1bar, kReferencePressurePa, kReferenceTemperatureK}, pressure_pa,
                          temperature_k);
}

data::PlaneCalibration shift_for_gas_permittivity(const data::PlaneCalibration& plane,
                                                  const Eigen::VectorXd& gas_derivative_f, double delta_eps_low,
                                                  double delta_eps_high, double packing_fraction) {
  require(packing_fraction > 0.0 && packing_fraction <= 1.0, "pressure correction", "packing_fraction",
          packing_fraction, "0 < packing_fraction <= 1");
  require(std::isfinite(delta_eps_low), "pressure correction", "delta_eps_low", delta_eps_low, "finite");
  require(std::isfinite(delta_eps_high), "pressure correction", "delta_eps_high", delta_eps_high, "finite");
  if (gas_derivative_f.size() != plane.c_low.size() || gas_derivative_f.size() != plane.c_high.size())
    throw DataError("pressure correction of plane '" + plane.name + "': dC/deps_gas has " +
                    std::to_string(gas_derivative_f.size()) + " values, the calibration has " +
                    std::to_string(plane.c_low.size()) + " pairs (sensitivity file for another sensor?)");
  const int e = electrode_count_for_pairs(gas_derivative_f.size());
  for (Eigen::Index m = 0; m < gas_derivative_f.size(); ++m)
    if (!std::isfinite(gas_derivative_f[m]))
      throw DataError("pressure correction of plane '" + plane.name + "' pair " +
                      pair_label(e, static_cast<int>(m)) + ": dC/deps_gas = " +
                      detail::to_text(gas_derivative_f[m]) + " is not finite");
  data::PlaneCalibration out = plane;
  out.c_low += delta_eps_low * gas_derivative_f;
  // Only the gas-filled fraction (1 - alpha) of the packed bed changes (eq. 3.25).
  out.c_high += (1.0 - packing_fraction) * delta_eps_high * gas_derivative_f;
  return out;
}

void PressureCorrectionOptions::validate() const {
  require_state(target_pressure_pa, temperature_k, "pressure correction options");
  require(packing_fraction > 0.0 && packing_fraction <= 1.0, "pressure correction options", "packing_fraction",
          packing_fraction, "0 < packing_fraction <= 1");
  gas.validate();
}

data::Calibration correct_for_pressure(const data::Calibration& calibration, const Eigen::VectorXd& gas_derivative_f,
                                       const PressureCorrectionOptions& options) {
  options.validate();
  require_state(calibration.low_pressure_pa, options.temperature_k, "calibration low_pressure_pa");
  require_state(calibration.high_pressure_pa, options.temperature_k, "calibration high_pressure_pa");
  const double t = options.temperature_k;
  const double eps_target = gas_permittivity(options.gas, options.target_pressure_pa, t);
  const double d_low = eps_target - gas_permittivity(options.gas, calibration.low_pressure_pa, t);
  const double d_high = eps_target - gas_permittivity(options.gas, calibration.high_pressure_pa, t);

  data::Calibration out = calibration;
  for (auto& plane : out.planes)
    plane = shift_for_gas_permittivity(plane, gas_derivative_f, d_low, d_high, options.packing_fraction);
  out.low_pressure_pa = options.target_pressure_pa;
  out.high_pressure_pa = options.target_pressure_pa;
  out.low_gas_permittivity = eps_target;
  out.provenance += (out.provenance.empty() ? "" : "; ") + std::string("pressure-corrected from C_L at ") +
                    detail::to_text(calibration.low_pressure_pa) + " Pa and C_H at " +
                    detail::to_text(calibration.high_pressure_pa) + " Pa to " +
                    detail::to_text(options.target_pressure_pa) + " Pa (eps_gas = " + detail::to_text(eps_target) +
                    ")";
  out.validate("pressure-corrected calibration");
  return out;
}

}  // namespace ect::calibration
