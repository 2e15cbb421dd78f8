#pragma once
// A finished sensitivity matrix with everything needed to use it safely:
// the sensor it was made for, the standing capacitances, and the solver
// resolution. A plain data type: built by ect::sensitivity::build_sensitivity
// (ect/sensitivity/sensitivity.hpp, the FD solver), stored and read by ect::io
// (data-schema/sensitivity.md) without linking the solver.
//
// Field-product sensitivity of pair m = (a, b) to pixel p on the empty sensor:
//   s_m(p) = -eps0 * L * integral_{pixel p ∩ pipe interior} grad(phi_a) . grad(phi_b) dA
// [F per unit relative permittivity], phi_a the potential with electrode a at 1 V
// and every other conductor at 0, L the electrode length. It is the exact
// derivative dC_m/d eps_p of the discrete capacitance (see docs/forward-solver.md).
// Normalised sensitivity (the matrix reconstructions use):
//   S_m(p) = s_m(p) * (eps_full - eps_empty) / (C_m,full - C_m,empty),
// zero outside the mask; by default the in-pipe part of each rim pixel outside the
// mask is attributed to its nearest masked pixel (RimAttribution, sensitivity.hpp), so
// that the masked pixels tile the whole cross-section. Rows = pairs in sensor pair order, columns = all n*n
// pixels in flat order p = row*n + col.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ect/geometry/sensor.hpp"

namespace ect::data {

// Finite-difference resolution that produced a result (stored as provenance).
// An extrapolated result (sensitivity.hpp, ExtrapolationOptions) names its finest level here
// and carries its own error estimate, so that a file says how accurate it is.
struct SolverResolution {
  double spacing_m = 0.0;  // nominal grid spacing at the electrode radius [m]
  int refinement = 1;      // integer refinement factor applied to every segment count
  long nodes = 0;          // total grid nodes
  long radial_nodes = 0;
  long angular_nodes = 0;
  bool extrapolated = false;  // Richardson extrapolation of three nested meshes
  double base_spacing_m = 0.0;  // H of the coarsest level [m] (extrapolated only)
  // Estimated relative capacitance error per pair (sensor pair order), empty and full
  // sensor: |C* - C2| / |C*| (sensitivity.hpp); empty vectors for a single build, which
  // has no estimate of its own.
  Eigen::VectorXd pair_error_empty, pair_error_full;
  // Largest of the two vectors; NaN without an estimate.
  double estimated_error() const;
};

inline double SolverResolution::estimated_error() const {
  if (pair_error_empty.size() == 0 && pair_error_full.size() == 0) return std::numeric_limits<double>::quiet_NaN();
  double e = 0.0;
  for (const auto* v : {&pair_error_empty, &pair_error_full})
    for (Eigen::Index i = 0; i < v->size(); ++i) e = std::max(e, (*v)[i]);
  return e;
}

struct SensitivityMatrix {
  geometry::Sensor sensor;   // including source file name and SHA-256
  SolverResolution resolution;
  std::string toolkit_version;

  Eigen::MatrixXd c_empty;   // E x E Maxwell capacitance matrix, empty sensor [F]
  Eigen::MatrixXd c_full;    // E x E, sensor filled with eps_full [F]
  Eigen::VectorXd pair_empty;  // M inter-electrode capacitances C_ab = -c(a,b), empty [F]
  Eigen::VectorXd pair_full;   // idem, full [F]
  Eigen::VectorXd gas_derivative;  // dC_m/d eps_gas for gas in interior and gap [F]
  Eigen::MatrixXd raw;         // M x n*n, s_m(p) [F], including rim pixels outside the mask
  Eigen::MatrixXd normalised;  // M x n*n, S_m(p), zero outside the mask
  std::string rim_attribution = "nearest";  // RimAttribution name used for `normalised`

  int pair_count() const { return static_cast<int>(pair_empty.size()); }
  int pixel_count() const { return static_cast<int>(raw.cols()); }
};

}  // namespace ect::data
