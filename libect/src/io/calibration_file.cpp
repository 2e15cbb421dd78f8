#include "ect/io/calibration_file.hpp"

#include "common.hpp"
#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"

namespace ect::io {
namespace {

Eigen::VectorXd read_pair_vector(const h5::Node& g, const std::string& name, hsize_t m) {
  const h5::Node ds = detail::dataset_with_shape(g, name, {m}, "pairs");
  Eigen::VectorXd v(static_cast<Eigen::Index>(m));
  ds.read_all_into(v.data());
  detail::require_finite(v.data(), static_cast<long>(v.size()), ds.where());
  return v;
}

}  // namespace

void write_calibration(const std::string& path, const data::Calibration& cal) {
  const std::string where = "file " + path;
  if (cal.electrode_count < 3)
    throw DataError(where + ": electrode_count = " + std::to_string(cal.electrode_count) + " violates >= 3");
  cal.validate(where);
  const Eigen::Index m = cal.electrode_count * (cal.electrode_count - 1) / 2;
  std::vector<std::string> names;
  for (const auto& p : cal.planes) {
    names.push_back(p.name);
    for (const auto* v : {&p.noise_low, &p.noise_high})
      if (v->size() != 0 && v->size() != m)
        throw DataError(where + ": plane " + p.name + " has a noise vector of " + std::to_string(v->size()) +
                        " values, expected 0 (unknown) or " + std::to_string(m));
  }
  detail::check_plane_names(names, where);

  h5::write_file_atomic(path, [&](const h5::Node& root) {
    h5::write_format_header(root, kCalibrationFormat, kCalibrationFormatVersion);
    root.set_attr("sensor_name", cal.sensor_name);
    root.set_attr("sensor_sha256", cal.sensor_sha256);
    root.set_attr_int32("electrode_count", cal.electrode_count);
    root.set_attr("low_pressure_pa", cal.low_pressure_pa);
    root.set_attr("high_pressure_pa", cal.high_pressure_pa);
    root.set_attr("low_gas_permittivity", cal.low_gas_permittivity);
    root.set_attr("measured_at", cal.measured_at);
    root.set_attr("provenance", cal.provenance);
    detail::write_pairs(root, cal.electrode_count);
    const h5::Node planes = root.create_group("planes", true);
    planes.set_attr("plane_names", names);
    const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(m);
    for (const auto& p : cal.planes) {
      const h5::Node g = planes.create_group(p.name);
      auto put = [&](const char* name, const Eigen::VectorXd& v) {
        const Eigen::VectorXd& data = v.size() == m ? v : zeros;
        g.write_dataset(name, data.data(), {hsize_t(m)}).set_attr("units", std::string("F"));
      };
      put("c_low", p.c_low);
      put("c_high", p.c_high);
      put("noise_low", p.noise_low);
      put("noise_high", p.noise_high);
    }
  });
}

data::Calibration read_calibration(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  h5::check_format_header(root, kCalibrationFormat, kCalibrationFormatVersion, "calibration");
  data::Calibration cal;
  cal.sensor_name = root.attr_string("sensor_name");
  cal.sensor_sha256 = root.attr_string("sensor_sha256");
  cal.electrode_count = static_cast<int>(root.attr_int("electrode_count"));
  if (cal.electrode_count < 3 || cal.electrode_count > 64)
    throw DataError("file " + path + ": / attribute electrode_count = " + std::to_string(cal.electrode_count) +
                    " violates 3 <= electrode_count <= 64");
  cal.low_pressure_pa = root.attr_double("low_pressure_pa");
  cal.high_pressure_pa = root.attr_double("high_pressure_pa");
  cal.low_gas_permittivity = root.attr_double("low_gas_permittivity");
  cal.measured_at = root.attr_string("measured_at");
  cal.provenance = root.attr_string("provenance");
  detail::check_pairs(root, cal.electrode_count);
  const hsize_t m = static_cast<hsize_t>(cal.electrode_count) * (cal.electrode_count - 1) / 2;
  const h5::Node planes = root.open_group("planes");
  for (const auto& name : detail::read_plane_names(planes)) {
    const h5::Node g = planes.open_group(name);
    data::PlaneCalibration p;
    p.name = name;
    p.c_low = read_pair_vector(g, "c_low", m);
    p.c_high = read_pair_vector(g, "c_high", m);
    p.noise_low = read_pair_vector(g, "noise_low", m);
    p.noise_high = read_pair_vector(g, "noise_high", m);
    cal.planes.push_back(std::move(p));
  }
  cal.validate("file " + path);
  return cal;
}

}  // namespace ect::io
