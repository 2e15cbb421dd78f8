#pragma once
// The reference state of the fluidising gas, shared by every module that needs a gas
// permittivity: the calibration (pressure correction, calibration/gas.hpp), the
// concentration models (K_L), the calibration data type and the simulator.
//
// Relative permittivity of air at 1 bar, thesis Table 3.1 (after Verkerk et al. 1986);
// nitrogen (the rig's gas, 78 % of air) is taken equal. The thesis gives no temperature:
// 293.15 K is assumed. calibration::gas_permittivity() scales it to other states.
namespace ect {

inline constexpr double kReferenceGasPermittivity = 1.00056;
inline constexpr double kReferencePressurePa = 1.0e5;     // 1 bar
inline constexpr double kReferenceTemperatureK = 293.15;  // assumed

}  // namespace ect
