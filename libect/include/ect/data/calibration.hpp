#pragma once
// A two-point calibration: low (empty vessel, C_L) and high (packed bed, C_H)
// capacitances per pair and plane, thesis section 3.3, eq. 3.3.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ect/core/gas_reference.hpp"

namespace ect::data {

struct PlaneCalibration {
  std::string name;          // sensor plane name
  Eigen::VectorXd c_low;     // C_L per pair [F] (empty vessel)
  Eigen::VectorXd c_high;    // C_H per pair [F] (packed bed)
  Eigen::VectorXd noise_low;   // std. dev. over calibration frames [F] (0 if unknown)
  Eigen::VectorXd noise_high;  // idem for the packed bed
};

struct Calibration {
  std::string sensor_name;
  std::string sensor_sha256;
  int electrode_count = 0;
  std::vector<PlaneCalibration> planes;
  double low_pressure_pa = 101325.0;   // pressure at which C_L was measured [Pa]
  double high_pressure_pa = 101325.0;  // pressure at which C_H was measured [Pa]
  // Relative permittivity of the gas at low_pressure_pa. The default is the 1 bar value of
  // thesis Table 3.1 (the default pressure 101325 Pa would give 1.000567, docs/calibration.md).
  double low_gas_permittivity = kReferenceGasPermittivity;
  std::string measured_at;             // ISO 8601 time or free text
  std::string provenance;

  const PlaneCalibration& plane(const std::string& name) const;  // throws DataError
  // Throws DataError on shape mismatch, NaN, or C_H <= C_L on any pair (names pair, plane).
  void validate(const std::string& where) const;
};

}  // namespace ect::data
