#pragma once
// Reconstructed images. One COLUMN PER FRAME; rows are the n*n pixels in flat
// order p = row*n + col (row 0 at the top, y = +R; see geometry/pixel_grid.hpp).
// Pixels outside the mask hold NaN in files and are never used in statistics.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ect::data {

struct PlaneTomogram {
  std::string name;
  Eigen::MatrixXf permittivity;  // normalised permittivity K_EN, (n*n) x frames
  Eigen::MatrixXf porosity;      // gas fraction eps = 1 - alpha * X, (n*n) x frames
  std::vector<unsigned char> frame_flags;  // per frame: 0 ok, bit 1 = input had NaN/inf, bit 2 = saturated
  long clamped_pixels = 0;       // pixel values outside [0,1] handled by the concentration policy
};

struct Tomogram {
  std::string sensor_name;
  std::string sensor_sha256;
  int grid_size = 32;
  std::vector<unsigned char> mask;  // n*n, 1 = imaged
  Eigen::VectorXd time_s;           // frame times [s]
  double frame_rate_hz = 100.0;
  std::vector<PlaneTomogram> planes;
  std::string method;          // reconstruction method name (enum string)
  std::string parameters_json; // method and model parameters, as JSON text
  std::string model;           // concentration model name
  double packing_fraction = 0.6;
  std::string calibration_source;   // file + hash
  std::string sensitivity_source;   // file + hash
  std::string recording_source;     // file + hash
  double pressure_pa = 101325.0;
  std::string provenance;

  const PlaneTomogram& plane(const std::string& name) const;  // throws DataError
};

}  // namespace ect::data
