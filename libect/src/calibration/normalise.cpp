#include "ect/calibration/normalise.hpp"

#include <cmath>
#include <string>

#include "ect/core/error.hpp"

namespace ect::calibration {

int electrode_count_for_pairs(long pair_count) {
  if (pair_count < 1) return -1;
  const long e = std::lround((1.0 + std::sqrt(1.0 + 8.0 * static_cast<double>(pair_count))) / 2.0);
  return e * (e - 1) / 2 == pair_count ? static_cast<int>(e) : -1;
}

std::pair<int, int> pair_electrodes(int electrode_count, int pair_index) {
  if (electrode_count < 2 || pair_index < 0 || pair_index >= electrode_count * (electrode_count - 1) / 2)
    throw Error("pair index " + std::to_string(pair_index) + " is not a pair of " + std::to_string(electrode_count) +
                " electrodes");
  int m = pair_index;
  for (int a = 0;; ++a) {
    const int n = electrode_count - 1 - a;  // pairs (a, a+1) .. (a, E-1)
    if (m < n) return {a, a + 1 + m};
    m -= n;
  }
}

std::string pair_label(int electrode_count, int pair_index) {
  if (electrode_count < 2 || pair_index < 0 || pair_index >= electrode_count * (electrode_count - 1) / 2)
    return std::string("#").append(std::to_string(pair_index));
  const auto [a, b] = pair_electrodes(electrode_count, pair_index);
  std::string label("(");
  label.append(std::to_string(a + 1)).append(",").append(std::to_string(b + 1)).append(")");
  return label;
}

Normaliser::Normaliser(const data::PlaneCalibration& plane) : plane_name_(plane.name) {
  const std::string where = "calibration plane '" + plane.name + "'";
  if (plane.c_low.size() != plane.c_high.size() || plane.c_low.size() == 0)
    throw DataError(where + ": C_L has " + std::to_string(plane.c_low.size()) + " values and C_H has " +
                    std::to_string(plane.c_high.size()) + "; both need one value per pair");
  const int e = electrode_count_for_pairs(plane.c_low.size());
  offset_ = plane.c_low;
  scale_.resize(plane.c_low.size());
  for (Eigen::Index m = 0; m < plane.c_low.size(); ++m) {
    const double lo = plane.c_low[m];
    const double hi = plane.c_high[m];
    const std::string pair = pair_label(e, static_cast<int>(m));
    if (!std::isfinite(lo) || !std::isfinite(hi))
      throw DataError(where + " pair " + pair + ": C_L = " + detail::to_text(lo) + " F, C_H = " +
                      detail::to_text(hi) + " F must be finite");
    if (!(hi > lo))
      throw DataError(where + " pair " + pair + ": C_H = " + detail::to_text(hi) + " F violates C_H > C_L = " +
                      detail::to_text(lo) + " F (swapped, dead or saturated channel?)");
    scale_[m] = 1.0 / (hi - lo);
  }
}

void Normaliser::check_shape(Eigen::Index raw_rows, Eigen::Index raw_cols, Eigen::Index out_rows,
                             Eigen::Index out_cols) const {
  if (raw_rows != offset_.size())
    throw DataError("normalisation with calibration plane '" + plane_name_ + "': block has " +
                    std::to_string(raw_rows) + " rows, the calibration has " + std::to_string(offset_.size()) +
                    " pairs");
  if (out_rows != raw_rows || out_cols != raw_cols)
    throw DataError("normalisation with calibration plane '" + plane_name_ + "': output block is " +
                    std::to_string(out_rows) + " x " + std::to_string(out_cols) + ", input is " +
                    std::to_string(raw_rows) + " x " + std::to_string(raw_cols) + "; shapes must be equal");
}

void Normaliser::apply(Eigen::Ref<Eigen::MatrixXd> block) const {
  check_shape(block.rows(), block.cols(), block.rows(), block.cols());
  block.array() = (block.array().colwise() - offset_.array()).colwise() * scale_.array();
}

void Normaliser::apply(const Eigen::Ref<const Eigen::MatrixXd>& raw, Eigen::Ref<Eigen::MatrixXd> out) const {
  check_shape(raw.rows(), raw.cols(), out.rows(), out.cols());
  out.array() = (raw.array().colwise() - offset_.array()).colwise() * scale_.array();
}

void Normaliser::apply(const Eigen::Ref<const Eigen::MatrixXd>& raw, Eigen::Ref<Eigen::MatrixXf> out) const {
  check_shape(raw.rows(), raw.cols(), out.rows(), out.cols());
  out.array() = ((raw.array().colwise() - offset_.array()).colwise() * scale_.array()).cast<float>();
}

void check_compatible(const data::Recording& recording, const data::Calibration& calibration,
                      const std::string& where) {
  if (recording.electrode_count != calibration.electrode_count)
    throw DataError(where + ": recording has " + std::to_string(recording.electrode_count) +
                    " electrodes, calibration has " + std::to_string(calibration.electrode_count));
  if (!recording.sensor_sha256.empty() && !calibration.sensor_sha256.empty() &&
      recording.sensor_sha256 != calibration.sensor_sha256)
    throw DataError(where + ": recording belongs to sensor '" + recording.sensor_name + "' (sha256 " +
                    recording.sensor_sha256 + ") but the calibration to sensor '" + calibration.sensor_name +
                    "' (sha256 " + calibration.sensor_sha256 + ")");
  // Without a hash on one side, the names must at least agree.
  if ((recording.sensor_sha256.empty() || calibration.sensor_sha256.empty()) &&
      recording.sensor_name != calibration.sensor_name)
    throw DataError(where + ": recording belongs to sensor '" + recording.sensor_name + "' but the calibration to '" +
                    calibration.sensor_name + "', and " +
                    (recording.sensor_sha256.empty() ? "the recording" : "the calibration") +
                    " has no sensor sha256 to tell them apart");
  for (const auto& p : recording.planes) {
    try {
      calibration.plane(p.name);
    } catch (const DataError& e) {
      throw DataError(where + ": recording plane '" + p.name + "' cannot be normalised: " + e.what());
    }
  }
}

}  // namespace ect::calibration
