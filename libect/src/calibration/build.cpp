#include "ect/calibration/build.hpp"

#include <cmath>
#include <string>

#include "ect/calibration/gas.hpp"
#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"

namespace ect::calibration {

namespace {

struct Stats {
  Eigen::VectorXd mean;
  Eigen::VectorXd std;
};

// Mean and sample standard deviation per pair over the frames [begin, end) of one plane.
Stats pair_stats(const data::PlaneRecording& plane, long begin, long end, int electrode_count,
                 const std::string& which) {
  const auto block = plane.capacitance.middleCols(begin, end - begin);
  for (Eigen::Index j = 0; j < block.cols(); ++j)
    for (Eigen::Index m = 0; m < block.rows(); ++m)
      if (!std::isfinite(block(m, j)))
        throw DataError(which + " recording, plane '" + plane.name + "' pair " +
                        pair_label(electrode_count, static_cast<int>(m)) + ": non-finite capacitance " +
                        detail::to_text(block(m, j)) + " at frame " + std::to_string(begin + j));
  Stats s;
  s.mean = block.rowwise().mean();
  const long n = block.cols();
  if (n > 1)
    s.std = ((block.colwise() - s.mean).array().square().rowwise().sum() / static_cast<double>(n - 1)).sqrt();
  else
    s.std = Eigen::VectorXd::Zero(block.rows());
  return s;
}

std::pair<long, long> frame_range(const data::Recording& r, const std::string& segment, const std::string& which) {
  if (segment.empty()) return {0, r.frame_count()};
  try {
    const data::Segment& s = r.segment(segment);
    return {s.begin, s.end};
  } catch (const DataError& e) {
    throw DataError(which + " recording: " + e.what());
  }
}

}  // namespace

void CalibrationBuildOptions::validate() const {
  require(low_gas_permittivity == 0.0 || (std::isfinite(low_gas_permittivity) && low_gas_permittivity >= 1.0),
          "calibration options", "low_gas_permittivity", low_gas_permittivity,
          "0 (derive from the empty recording's gas) or finite and >= 1");
}

data::Calibration calibration_from_recordings(const data::Recording& empty, const data::Recording& full,
                                              const CalibrationBuildOptions& options) {
  options.validate();
  empty.validate("empty recording");
  full.validate("full recording");
  if (empty.electrode_count != full.electrode_count)
    throw DataError("calibration: empty recording has " + std::to_string(empty.electrode_count) +
                    " electrodes, full recording has " + std::to_string(full.electrode_count));
  if (!empty.sensor_sha256.empty() && !full.sensor_sha256.empty() && empty.sensor_sha256 != full.sensor_sha256)
    throw DataError("calibration: empty recording (sensor '" + empty.sensor_name + "', sha256 " +
                    empty.sensor_sha256 + ") and full recording (sensor '" + full.sensor_name + "', sha256 " +
                    full.sensor_sha256 + ") are from different sensors");
  if (empty.planes.size() != full.planes.size())
    throw DataError("calibration: empty recording has " + std::to_string(empty.planes.size()) +
                    " planes, full recording has " + std::to_string(full.planes.size()));
  const auto [e_begin, e_end] = frame_range(empty, options.segment, "empty");
  const auto [f_begin, f_end] = frame_range(full, options.segment, "full");
  const int e = empty.electrode_count;

  data::Calibration cal;
  cal.sensor_name = empty.sensor_name;
  cal.sensor_sha256 = empty.sensor_sha256.empty() ? full.sensor_sha256 : empty.sensor_sha256;
  cal.electrode_count = e;
  cal.low_pressure_pa = empty.conditions.pressure_pa;
  cal.high_pressure_pa = full.conditions.pressure_pa;
  if (options.low_gas_permittivity > 0.0) {
    cal.low_gas_permittivity = options.low_gas_permittivity;
  } else {
    try {
      cal.low_gas_permittivity =
          gas_permittivity(empty.conditions.gas, empty.conditions.pressure_pa, empty.conditions.temperature_k);
    } catch (const OptionError& ex) {
      throw OptionError(std::string("calibration: gas permittivity of the empty recording: ") + ex.what() +
                        " (or give low_gas_permittivity explicitly)");
    }
  }
  cal.measured_at = options.measured_at;
  for (const auto& ep : empty.planes) {
    const data::PlaneRecording* fp = nullptr;
    for (const auto& p : full.planes)
      if (p.name == ep.name) fp = &p;
    if (!fp) throw DataError("calibration: plane '" + ep.name + "' of the empty recording is not in the full recording");
    const Stats lo = pair_stats(ep, e_begin, e_end, e, "empty");
    const Stats hi = pair_stats(*fp, f_begin, f_end, e, "full");
    for (Eigen::Index m = 0; m < lo.mean.size(); ++m)
      if (!(hi.mean[m] - lo.mean[m] > 0.0))
        throw DataError("calibration: plane '" + ep.name + "' pair " + pair_label(e, static_cast<int>(m)) +
                        ": C_H = " + detail::to_text(hi.mean[m]) + " F violates C_H > C_L = " +
                        detail::to_text(lo.mean[m]) +
                        " F (dead or saturated channel, or empty/full recordings swapped)");
    data::PlaneCalibration pc;
    pc.name = ep.name;
    pc.c_low = lo.mean;
    pc.c_high = hi.mean;
    pc.noise_low = lo.std;
    pc.noise_high = hi.std;
    cal.planes.push_back(std::move(pc));
  }
  cal.provenance = "two-point calibration (thesis eq. 3.3): mean of " + std::to_string(e_end - e_begin) +
                   " frames of empty recording '" + empty.description + "' and " + std::to_string(f_end - f_begin) +
                   " frames of full recording '" + full.description + "'" +
                   (options.segment.empty() ? "" : " (segment '" + options.segment + "')");
  cal.validate("calibration from recordings");
  return cal;
}

}  // namespace ect::calibration
