#include "common.hpp"

#include <hdf5_hl.h>

#include <cmath>
#include <cstdint>
#include <set>

#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"

namespace ect::io {

std::string format_name(FileKind kind) {
  switch (kind) {
    case FileKind::kSensitivity: return kSensitivityFormat;
    case FileKind::kRecording: return kRecordingFormat;
    case FileKind::kCalibration: return kCalibrationFormat;
    case FileKind::kTomogram: return kTomogramFormat;
    case FileKind::kSimulation: return kSimulationFormat;
    default: return "";
  }
}

FileKind kind_from_format(const std::string& format) {
  for (FileKind k : {FileKind::kSensitivity, FileKind::kRecording, FileKind::kCalibration, FileKind::kTomogram,
                     FileKind::kSimulation})
    if (format == format_name(k)) return k;
  return FileKind::kUnknown;
}

FileKind detect_file_kind(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  if (!root.has_attr("format")) return FileKind::kUnknown;
  try {
    return kind_from_format(root.attr_string("format"));
  } catch (const DataError&) {
    return FileKind::kUnknown;
  }
}

}  // namespace ect::io

namespace ect::io::detail {

std::string shape_text(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return "scalar";
  std::string s;
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? "x" : "") + std::to_string(dims[i]);
  return s;
}

h5::Node dataset_with_shape(const h5::Node& parent, const std::string& rel, const std::vector<hsize_t>& expected,
                            const std::string& meaning) {
  h5::Node ds = parent.open_dataset(rel);
  const auto dims = ds.shape();
  if (dims != expected)
    throw DataError(ds.where() + ": shape " + shape_text(dims) + ", expected " + shape_text(expected) + " (" +
                    meaning + ")");
  return ds;
}

void write_pairs(const h5::Node& root, int electrode_count) {
  std::vector<std::int32_t> pairs;
  for (int a = 1; a <= electrode_count; ++a)
    for (int b = a + 1; b <= electrode_count; ++b) {
      pairs.push_back(a);
      pairs.push_back(b);
    }
  const hsize_t m = pairs.size() / 2;
  h5::Node ds = root.write_dataset("pairs", pairs.data(), {m, 2});
  ds.set_attr("order", std::string("(1,2),(1,3)..(1,E),(2,3)..(E-1,E); 1-based electrode numbers"));
  ds.set_attr("units", std::string("1"));
}

void check_pairs(const h5::Node& root, int electrode_count) {
  const hsize_t m = static_cast<hsize_t>(electrode_count) * (electrode_count - 1) / 2;
  h5::Node ds = dataset_with_shape(root, "pairs", {m, 2},
                                   "pairs x 2 for " + std::to_string(electrode_count) + " electrodes");
  const auto v = ds.read_all<std::int32_t>();
  std::size_t i = 0;
  for (int a = 1; a <= electrode_count; ++a)
    for (int b = a + 1; b <= electrode_count; ++b, i += 2)
      if (v[i] != a || v[i + 1] != b)
        throw DataError(ds.where() + ": row " + std::to_string(i / 2) + " = (" + std::to_string(v[i]) + "," +
                        std::to_string(v[i + 1]) + "), expected (" + std::to_string(a) + "," + std::to_string(b) +
                        ") (pairs must be in the order (1,2),(1,3)..(E-1,E))");
}

h5::Node write_time(const h5::Node& root, const Eigen::VectorXd& time_s) {
  h5::Node ds = root.write_dataset("time", time_s.data(), {static_cast<hsize_t>(time_s.size())},
                                   {{kRecordingChunkFrames}, kDeflateLevel});
  ds.set_attr("units", std::string("s"));
  if (H5DSset_scale(ds.id(), "time") < 0) throw Error(ds.where() + ": cannot make /time a dimension scale");
  return ds;
}

Eigen::VectorXd read_time(const h5::Node& root) {
  h5::Node ds = root.open_dataset("time");
  const auto dims = ds.shape();
  if (dims.size() != 1) throw DataError(ds.where() + ": shape " + shape_text(dims) + ", expected (frames)");
  Eigen::VectorXd t(static_cast<Eigen::Index>(dims[0]));
  ds.read_all_into(t.data());
  require_finite(t.data(), t.size(), ds.where());
  for (Eigen::Index i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1]))
      throw DataError(ds.where() + ": time[" + std::to_string(i) + "] = " + ect::detail::to_text(t[i]) +
                      " s violates strictly increasing (time[" + std::to_string(i - 1) +
                      "] = " + ect::detail::to_text(t[i - 1]) + " s)");
  return t;
}

void attach_time(const h5::Node& ds, const h5::Node& time, const std::vector<std::string>& labels) {
  if (H5DSattach_scale(ds.id(), time.id(), 0) < 0) throw Error(ds.where() + ": cannot attach dimension scale /time");
  for (std::size_t i = 0; i < labels.size(); ++i)
    H5DSset_label(ds.id(), static_cast<unsigned>(i), labels[i].c_str());
}

void check_plane_names(const std::vector<std::string>& names, const std::string& where) {
  if (names.empty()) throw DataError(where + ": no planes");
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (n.empty() || n == "." || n.find('/') != std::string::npos)
      throw DataError(where + ": plane name '" + h5::escape_controls(n) + "' violates non-empty, not '.', no '/'");
    if (!seen.insert(n).second) throw DataError(where + ": plane name '" + h5::escape_controls(n) + "' appears twice");
  }
}

std::vector<std::string> read_plane_names(const h5::Node& planes_group) {
  auto names = planes_group.attr_strings("plane_names");
  check_plane_names(names, planes_group.where());
  for (const auto& n : names)
    if (!planes_group.has_group(n))
      throw DataError("file " + planes_group.file() + ": missing group " + planes_group.child_path(n) +
                      " (listed in attribute plane_names of " + planes_group.path() + ")");
  return names;
}

void write_sensor_attrs(const h5::Node& g, const geometry::Sensor& s) {
  g.set_attr("name", s.name);
  g.set_attr("description", s.description);
  g.set_attr("source", s.source);
  g.set_attr("source_sha256", s.source_sha256);
  g.set_attr_int32("electrode_count", s.electrode_count);
  g.set_attr("electrode_span_rad", s.electrode_span_rad);
  g.set_attr("first_electrode_angle_rad", s.first_electrode_angle_rad);
  g.set_attr("numbering", geometry::to_string(s.numbering));
  std::vector<double> angles;
  for (int k = 0; k < s.electrode_count; ++k) angles.push_back(s.electrode_angle(k));
  g.set_attr("electrode_angles_rad", angles);
  g.set_attr("electrode_radius_m", s.electrode_radius_m);
  g.set_attr("electrode_length_m", s.electrode_length_m);
  g.set_attr("pipe_inner_radius_m", s.pipe_inner_radius_m);
  g.set_attr("pipe_outer_radius_m", s.pipe_outer_radius_m);
  g.set_attr("wall_permittivity", s.wall_permittivity);
  g.set_attr("screen_radius_m", s.screen_radius_m);
  g.set_attr("gap_permittivity", s.gap_permittivity);
  g.set_attr_int32("radial_guards", s.radial_guards ? 1 : 0);
  g.set_attr("guard_inner_radius_m", s.guard_inner_radius_m);
  g.set_attr("guard_outer_radius_m", s.guard_outer_radius_m);
  std::vector<std::string> names;
  std::vector<double> z;
  for (const auto& p : s.planes) {
    names.push_back(p.name);
    z.push_back(p.z_m);
  }
  g.set_attr("plane_names", names);
  g.set_attr("plane_z_m", z);
  g.set_attr_int32("grid_size", s.grid_size);
  g.set_attr("pixel_rule", geometry::to_string(s.pixel_rule));
  g.set_attr("empty_permittivity", s.empty_permittivity);
  g.set_attr("particle_name", s.particle_name);
  g.set_attr("particle_permittivity", s.particle_permittivity);
  g.set_attr("packing_fraction", s.packing_fraction);
}

geometry::Sensor read_sensor_attrs(const h5::Node& g) {
  geometry::Sensor s;
  s.name = g.attr_string("name");
  s.description = g.attr_string("description");
  s.source = g.attr_string("source");
  s.source_sha256 = g.attr_string("source_sha256");
  s.electrode_count = static_cast<int>(g.attr_int("electrode_count"));
  s.electrode_span_rad = g.attr_double("electrode_span_rad");
  s.first_electrode_angle_rad = g.attr_double("first_electrode_angle_rad");
  try {
    s.numbering = geometry::numbering_from_string(g.attr_string("numbering"));
    s.pixel_rule = geometry::pixel_rule_from_string(g.attr_string("pixel_rule"));
  } catch (const OptionError& e) {
    throw DataError(g.where() + ": " + e.what());
  }
  s.electrode_radius_m = g.attr_double("electrode_radius_m");
  s.electrode_length_m = g.attr_double("electrode_length_m");
  s.pipe_inner_radius_m = g.attr_double("pipe_inner_radius_m");
  s.pipe_outer_radius_m = g.attr_double("pipe_outer_radius_m");
  s.wall_permittivity = g.attr_double("wall_permittivity");
  s.screen_radius_m = g.attr_double("screen_radius_m");
  s.gap_permittivity = g.attr_double("gap_permittivity");
  s.radial_guards = g.attr_int("radial_guards") != 0;
  s.guard_inner_radius_m = g.attr_double("guard_inner_radius_m");
  s.guard_outer_radius_m = g.attr_double("guard_outer_radius_m");
  const auto names = g.attr_strings("plane_names");
  const auto z = g.attr_doubles("plane_z_m");
  if (names.size() != z.size())
    throw DataError(g.where() + ": " + std::to_string(names.size()) + " plane_names but " +
                    std::to_string(z.size()) + " plane_z_m values");
  for (std::size_t i = 0; i < names.size(); ++i) s.planes.push_back({names[i], z[i]});
  s.grid_size = static_cast<int>(g.attr_int("grid_size"));
  s.empty_permittivity = g.attr_double("empty_permittivity");
  s.particle_name = g.attr_string("particle_name");
  s.particle_permittivity = g.attr_double("particle_permittivity");
  s.packing_fraction = g.attr_double("packing_fraction");
  try {
    s.validate();
  } catch (const Error& e) {
    throw DataError(g.where() + ": stored sensor is invalid: " + e.what());
  }
  return s;
}

void require_finite(const double* v, long n, const std::string& where) {
  for (long i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw DataError(where + ": element " + std::to_string(i) + " = " + ect::detail::to_text(v[i]) +
                      " violates finite (no NaN/inf)");
}

}  // namespace ect::io::detail
