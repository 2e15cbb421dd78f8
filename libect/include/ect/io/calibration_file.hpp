#pragma once
// Calibration files: the two-point calibration C_L (empty) and C_H (packed bed)
// per pair and plane (thesis section 3.3, eq. 3.3: normalised capacitance
// lambda = (C - C_L) / (C_H - C_L)). Layout in data-schema/calibration.md:
//   /           format="libect-calibration", format_version=1, toolkit_version, created,
//               sensor_name, sensor_sha256, electrode_count (int32), low_pressure_pa,
//               high_pressure_pa, low_gas_permittivity, measured_at, provenance
//   /pairs      M x 2 int32, 1-based electrode numbers, order (1,2),(1,3)..(E-1,E)
//   /planes     attribute plane_names (plane order); per plane group:
//   /planes/<name>/c_low, c_high, noise_low, noise_high   M f64 [F]
// An empty noise vector in memory is written as zeros (the struct's "unknown").
#include <string>

#include "ect/data/calibration.hpp"

namespace ect::io {

// Validates (data::Calibration::validate, unique plane names, noise vectors of
// size 0 or M) and writes atomically. Throws ect::DataError / ect::Error.
void write_calibration(const std::string& path, const data::Calibration& calibration);

// Reads and validates (format, version, shapes, pair order, C_H > C_L on every
// pair). Throws ect::DataError naming the file and dataset.
data::Calibration read_calibration(const std::string& path);

}  // namespace ect::io
