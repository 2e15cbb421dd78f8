#pragma once
// Sensitivity matrix files (written by `ect sensitivity`), layout in
// data-schema/sensitivity.md. Summary:
//   /                 format="libect-sensitivity", format_version=1, toolkit_version, created
//   /sensor           every geometry::Sensor field as an attribute (enough to rebuild and validate it)
//   /pairs            M x 2 int32, 1-based electrodes, order (1,2),(1,3)..(E-1,E)
//   /mask             n x n uint8, 1 = imaged pixel (rebuilt from /sensor and compared on read)
//   /capacitance/empty_matrix, full_matrix     E x E f64 [F] Maxwell capacitance matrices
//   /capacitance/pair_empty, pair_full, gas_derivative   M f64 [F]
//   /sensitivity/raw         M x n x n f64 [F]  s_m(p)   (row m, pixel p = row*n + col)
//   /sensitivity/normalised  M x n x n f64 [1]  S_m(p), zero outside the mask
//   /solver           attributes spacing_m, refinement, nodes, radial_nodes, angular_nodes
// The equations for s_m(p) and S_m(p) are in ect/data/sensitivity_matrix.hpp.
#include <string>

#include "ect/data/sensitivity_matrix.hpp"

namespace ect::io {

// Writes atomically (temporary + rename). Throws ect::Error if the matrix
// shapes do not match the sensor (E x E, M, M x n*n) or the sensor is invalid.
void write_sensitivity(const std::string& path, const data::SensitivityMatrix& matrix);

// Reads and validates: format, version, every dataset's presence and shape,
// the stored sensor, /pairs and /mask against it, finite values, and a zero
// normalised sensitivity outside the mask. Throws ect::DataError naming the
// file and dataset.
data::SensitivityMatrix read_sensitivity(const std::string& path);

}  // namespace ect::io
