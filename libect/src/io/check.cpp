#include "ect/io/check.hpp"

#include <hdf5_hl.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "common.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/calibration_file.hpp"
#include "hdf5.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/io/tomogram_file.hpp"

namespace ect::io {
namespace {

// Is `scale` attached to dimension `dim` of `ds`? Read from the scale's REFERENCE_LIST
// (fixed-size records in its object header, which the 1.8+ formats checksum), not with
// H5DSis_attached, which also reads the dataset's DIMENSION_LIST: variable-length
// references in the global heap, which has no checksum and which HDF5 walks on trust.
bool is_attached(const h5::Node& ds, const h5::Node& scale, unsigned dim) {
  struct Entry {
    hobj_ref_t ref;
    int dim;
  };
  if (!scale.has_attr("REFERENCE_LIST")) return false;
  h5::Id attr(H5Aopen(scale.id(), "REFERENCE_LIST", H5P_DEFAULT));
  h5::Id space(H5Aget_space(attr.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (!attr.valid() || n < 0 || n > (1 << 20))
    h5::throw_damaged(scale.file(), scale.path() + ": cannot read attribute 'REFERENCE_LIST'");
  h5::Id type(H5Tcreate(H5T_COMPOUND, sizeof(Entry)));
  H5Tinsert(type.get(), "dataset", HOFFSET(Entry, ref), H5T_STD_REF_OBJ);
  H5Tinsert(type.get(), "dimension", HOFFSET(Entry, dim), H5T_NATIVE_INT);
  std::vector<Entry> entries(static_cast<std::size_t>(n));
  if (n > 0 && H5Aread(attr.get(), type.get(), entries.data()) < 0) return false;  // not the HDF5 HL layout
  H5O_info_t target;
  if (H5Oget_info2(ds.id(), &target, H5O_INFO_BASIC) < 0)
    h5::throw_damaged(ds.file(), ds.path() + ": cannot read its object header");
  for (const auto& e : entries) {
    if (e.dim != static_cast<int>(dim)) continue;
    h5::Id obj(H5Rdereference2(scale.id(), H5P_DEFAULT, H5R_OBJECT, &e.ref));
    H5O_info_t info;
    if (obj.valid() && H5Oget_info2(obj.get(), &info, H5O_INFO_BASIC) >= 0 && info.fileno == target.fileno &&
        info.addr == target.addr)
      return true;
  }
  return false;
}

enum class AttrType { kString, kNumber, kInteger, kStrings, kNumbers };

struct AttrSpec {
  const char* name;
  AttrType type;
};

struct Checker {
  CheckReport& report;

  void problem(std::string msg) { report.problems.push_back(std::move(msg)); }
  // A reader's error as a problem; a damaged file also marks the report.
  void failed(const DataError& e) {
    if (dynamic_cast<const DamagedFileError*>(&e)) report.damaged = true;
    problem(strip_file(e.what()));
  }
  void warning(std::string msg) { report.warnings.push_back(std::move(msg)); }

  // Checks presence and type class of attributes of `node`.
  void attrs(const h5::Node& node, std::initializer_list<AttrSpec> specs) {
    for (const auto& s : specs) {
      if (!node.has_attr(s.name)) {
        problem(node.path() + ": missing attribute '" + s.name + "'");
        continue;
      }
      try {
        switch (s.type) {
          case AttrType::kString: (void)node.attr_string(s.name); break;
          case AttrType::kNumber: (void)node.attr_double(s.name); break;
          case AttrType::kInteger: (void)node.attr_int(s.name); break;
          case AttrType::kStrings: (void)node.attr_strings(s.name); break;
          case AttrType::kNumbers: (void)node.attr_doubles(s.name); break;
        }
      } catch (const DataError& e) {
        failed(e);
      }
    }
  }

  bool group(const h5::Node& root, const std::string& rel) {
    if (root.has_group(rel)) return true;
    problem(root.child_path(rel) + ": missing group");
    return false;
  }

  bool dataset(const h5::Node& root, const std::string& rel) {
    if (root.has_dataset(rel)) return true;
    problem(root.child_path(rel) + ": missing dataset");
    return false;
  }

  // "file X: " prefixes are redundant in a report about file X.
  std::string strip_file(const std::string& msg) const {
    const std::string prefix = "file " + report.path + ": ";
    return msg.rfind(prefix, 0) == 0 ? msg.substr(prefix.size()) : msg;
  }

  // /time must be a dimension scale attached to dimension 0 of `rel` datasets.
  void time_scale(const h5::Node& root, const std::vector<std::string>& frame_datasets) {
    if (!root.has_dataset("time")) return;
    const h5::Node time = root.open_dataset("time");
    if (H5DSis_scale(time.id()) <= 0) problem("/time: not an HDF5 dimension scale (H5DSset_scale)");
    for (const auto& rel : frame_datasets) {
      if (!root.has_dataset(rel)) {
        problem(root.child_path(rel) + ": missing dataset");
        continue;
      }
      const h5::Node ds = root.open_dataset(rel);
      if (!is_attached(ds, time, 0))
        problem(ds.path() + ": /time is not attached to dimension 0 (H5DSattach_scale)");
    }
  }

  // Plane groups listed in /planes@plane_names, with the given per-plane datasets.
  std::vector<std::string> planes(const h5::Node& root, std::initializer_list<const char*> per_plane) {
    std::vector<std::string> out;
    if (!root.has_group("planes")) return out;
    const h5::Node planes = root.open_group("planes");
    if (!planes.has_attr("plane_names")) {
      problem("/planes: missing attribute 'plane_names'");
      return out;
    }
    std::vector<std::string> names;
    try {
      names = planes.attr_strings("plane_names");
      detail::check_plane_names(names, "/planes");
    } catch (const DataError& e) {
      problem(strip_file(e.what()));
      return out;
    }
    for (const auto& n : names) {
      if (!planes.has_group(n)) {
        problem("/planes/" + n + ": missing group (listed in /planes@plane_names)");
        continue;
      }
      for (const char* d : per_plane) out.push_back("planes/" + n + "/" + d);
    }
    for (const auto& child : planes.children())
      if (std::find(names.begin(), names.end(), child) == names.end())
        warning("/planes/" + child + ": not listed in /planes@plane_names; ignored by readers");
    return out;
  }
};

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

void count_nonfinite(const Eigen::Ref<const Eigen::MatrixXd>& m, long& count) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j))) ++count;
}

// The sensor group of sensitivity and tomogram files (data-schema/sensitivity.md).
void check_sensor_group(const h5::Node& g, Checker& c) {
  c.attrs(g, {{"name", AttrType::kString}, {"description", AttrType::kString}, {"source", AttrType::kString},
          {"source_sha256", AttrType::kString}, {"electrode_count", AttrType::kInteger},
          {"electrode_span_rad", AttrType::kNumber}, {"first_electrode_angle_rad", AttrType::kNumber},
          {"numbering", AttrType::kString}, {"electrode_radius_m", AttrType::kNumber},
          {"electrode_length_m", AttrType::kNumber}, {"pipe_inner_radius_m", AttrType::kNumber},
          {"pipe_outer_radius_m", AttrType::kNumber}, {"wall_permittivity", AttrType::kNumber},
          {"screen_radius_m", AttrType::kNumber}, {"gap_permittivity", AttrType::kNumber},
          {"radial_guards", AttrType::kInteger}, {"guard_inner_radius_m", AttrType::kNumber},
          {"guard_outer_radius_m", AttrType::kNumber}, {"plane_names", AttrType::kStrings},
          {"plane_z_m", AttrType::kNumbers}, {"grid_size", AttrType::kInteger},
          {"pixel_rule", AttrType::kString}, {"empty_permittivity", AttrType::kNumber},
          {"particle_name", AttrType::kString}, {"particle_permittivity", AttrType::kNumber},
          {"packing_fraction", AttrType::kNumber}});
}

void check_sensitivity(const h5::Node& root, Checker& c) {
  for (const char* g : {"sensor", "capacitance", "sensitivity", "solver"}) c.group(root, g);
  for (const char* d : {"pairs", "mask", "capacitance/empty_matrix", "capacitance/full_matrix",
                        "capacitance/pair_empty", "capacitance/pair_full", "capacitance/gas_derivative",
                        "sensitivity/raw", "sensitivity/normalised"})
    c.dataset(root, d);
  if (root.has_group("sensor")) check_sensor_group(root.open_group("sensor"), c);
  if (root.has_group("solver"))
    c.attrs(root.open_group("solver"), {{"spacing_m", AttrType::kNumber}, {"refinement", AttrType::kInteger},
                                        {"nodes", AttrType::kInteger}, {"radial_nodes", AttrType::kInteger},
                                        {"angular_nodes", AttrType::kInteger}});
}

void check_recording(const h5::Node& root, Checker& c) {
  c.attrs(root, {{"sensor_name", AttrType::kString}, {"sensor_sha256", AttrType::kString},
                 {"electrode_count", AttrType::kInteger}, {"frame_rate_hz", AttrType::kNumber},
                 {"description", AttrType::kString}, {"provenance", AttrType::kString}});
  if (c.group(root, "conditions"))
    c.attrs(root.open_group("conditions"), {{"pressure_pa", AttrType::kNumber}, {"temperature_k", AttrType::kNumber},
                                            {"gas", AttrType::kString}, {"particles", AttrType::kString},
                                            {"superficial_velocity_m_s", AttrType::kNumber}});
  c.group(root, "segments");
  c.dataset(root, "pairs");
  c.dataset(root, "time");
  if (c.group(root, "planes")) c.time_scale(root, c.planes(root, {"capacitance"}));
}

void check_calibration(const h5::Node& root, Checker& c) {
  c.attrs(root, {{"sensor_name", AttrType::kString}, {"sensor_sha256", AttrType::kString},
                 {"electrode_count", AttrType::kInteger}, {"low_pressure_pa", AttrType::kNumber},
                 {"high_pressure_pa", AttrType::kNumber}, {"low_gas_permittivity", AttrType::kNumber},
                 {"measured_at", AttrType::kString}, {"provenance", AttrType::kString}});
  c.dataset(root, "pairs");
  if (c.group(root, "planes"))
    for (const auto& d : c.planes(root, {"c_low", "c_high", "noise_low", "noise_high"})) c.dataset(root, d);
}

// `scale` (absolute path) is a dimension scale attached to dimension `dim` of `ds`.
void scale_attached(const h5::Node& root, const h5::Node& ds, const std::string& scale, unsigned dim, Checker& c) {
  if (!root.has_dataset(scale.substr(1))) return;  // reported as missing
  const h5::Node sc = root.open_dataset(scale.substr(1));
  if (H5DSis_scale(sc.id()) <= 0) return;  // reported once for the scale
  if (!is_attached(ds, sc, dim))
    c.problem(ds.path() + ": " + scale + " is not attached to dimension " + std::to_string(dim) + " (H5DSattach_scale)");
}

void string_attr_is(const h5::Node& node, const char* name, const std::string& want, Checker& c) {
  if (!node.has_attr(name)) {
    c.problem(node.path() + ": missing attribute '" + name + "'");
    return;
  }
  try {
    const std::string v = node.attr_string(name);
    if (v != want) c.problem(node.path() + ": attribute " + name + " = '" + h5::escape_controls(v) + "', expected '" + want + "'");
  } catch (const DataError& e) {
    c.failed(e);
  }
}

// Format version 2: coordinates, sensor, conditions, segments, NeXus attributes,
// long names, NaN fill values, range counts.
void check_tomogram_v2(const h5::Node& root, Checker& c) {
  c.attrs(root, {{"range_policy", AttrType::kString}});
  string_attr_is(root, "NX_class", "NXroot", c);
  string_attr_is(root, "default", "planes", c);
  const bool sensor = root.has_group("sensor");
  if (sensor) {
    check_sensor_group(root.open_group("sensor"), c);
    for (const char* d : {"x", "y"})
      if (c.dataset(root, d)) {
        const h5::Node ds = root.open_dataset(d);
        c.attrs(ds, {{"units", AttrType::kString}, {"long_name", AttrType::kString},
                     {"description", AttrType::kString}});
        if (H5DSis_scale(ds.id()) <= 0) c.problem(ds.path() + ": not an HDF5 dimension scale (H5DSset_scale)");
      }
    if (root.has_dataset("mask")) {
      const h5::Node mds = root.open_dataset("mask");
      scale_attached(root, mds, "/y", 0, c);
      scale_attached(root, mds, "/x", 1, c);
    }
  } else {
    c.warning("/sensor: missing; the images have no coordinates in metres (/x, /y) and the velocity needs a sensor "
              "file or a plane spacing");
  }
  if (root.has_group("conditions"))
    c.attrs(root.open_group("conditions"), {{"pressure_pa", AttrType::kNumber}, {"temperature_k", AttrType::kNumber},
                                            {"gas", AttrType::kString}, {"particles", AttrType::kString},
                                            {"superficial_velocity_m_s", AttrType::kNumber}});
  else
    c.warning("/conditions: missing (operating conditions not known, e.g. truth images)");
  c.group(root, "segments");
  for (const char* d : {"mask", "time"})
    if (root.has_dataset(d)) c.attrs(root.open_dataset(d), {{"long_name", AttrType::kString}});
  if (!root.has_group("planes")) return;
  const h5::Node planes = root.open_group("planes");
  string_attr_is(planes, "NX_class", "NXentry", c);
  if (planes.has_attr("plane_names")) try {
      const auto names = planes.attr_strings("plane_names");
      if (!names.empty()) string_attr_is(planes, "default", names.front(), c);
    } catch (const DataError&) {  // reported by planes()
    }
  for (const auto& name : planes.children()) {
    if (!planes.has_group(name)) continue;
    const h5::Node g = planes.open_group(name);
    c.attrs(g, {{"converted_values", AttrType::kInteger}, {"below_range_values", AttrType::kInteger},
                {"above_range_values", AttrType::kInteger}, {"out_of_range_values", AttrType::kInteger},
                {"non_finite_values", AttrType::kInteger}, {"description", AttrType::kString},
                {"title", AttrType::kString}, {"axes", AttrType::kStrings}});
    string_attr_is(g, "NX_class", "NXdata", c);
    string_attr_is(g, "signal", "porosity", c);
    if (g.has_attr("axes")) try {
        const auto axes = g.attr_strings("axes");
        const std::vector<std::string> want = {"time", sensor ? "y" : ".", sensor ? "x" : "."};
        if (axes != want)
          c.problem(g.path() + ": attribute axes = [" + join(axes, ", ") + "], expected [" + join(want, ", ") + "]");
        for (const auto& a : axes)
          if (a != "." && !g.has_dataset(a)) c.problem(g.path() + ": axis '" + a + "' is not a dataset of the group");
      } catch (const DataError& e) {
        c.failed(e);
      }
    for (const char* d : {"permittivity", "porosity", "frame_flags"}) {
      if (!g.has_dataset(d)) continue;
      const h5::Node ds = g.open_dataset(d);
      c.attrs(ds, {{"units", AttrType::kString}, {"long_name", AttrType::kString}});
      if (std::string(d) == "frame_flags") continue;
      c.attrs(ds, {{"description", AttrType::kString}});
      if (sensor) {
        scale_attached(root, ds, "/y", 1, c);
        scale_attached(root, ds, "/x", 2, c);
      }
      h5::Id dcpl(H5Dget_create_plist(ds.id()));
      H5D_fill_value_t defined = H5D_FILL_VALUE_UNDEFINED;
      float fill = 0.0f;
      if (H5Pfill_value_defined(dcpl.get(), &defined) < 0 || defined != H5D_FILL_VALUE_USER_DEFINED ||
          H5Pget_fill_value(dcpl.get(), H5T_NATIVE_FLOAT, &fill) < 0 || !std::isnan(fill))
        c.problem(ds.path() + ": fill value is not NaN (pixels never written must read as NaN)");
    }
  }
}

void check_tomogram(const h5::Node& root, Checker& c, int version) {
  c.attrs(root, {{"sensor_name", AttrType::kString}, {"sensor_sha256", AttrType::kString},
                 {"grid_size", AttrType::kInteger}, {"frame_rate_hz", AttrType::kNumber},
                 {"method", AttrType::kString}, {"parameters", AttrType::kString}, {"model", AttrType::kString},
                 {"packing_fraction", AttrType::kNumber}, {"calibration_source", AttrType::kString},
                 {"sensitivity_source", AttrType::kString}, {"recording_source", AttrType::kString},
                 {"pressure_pa", AttrType::kNumber}, {"provenance", AttrType::kString}});
  c.dataset(root, "mask");
  c.dataset(root, "time");
  if (version >= 2) check_tomogram_v2(root, c);
  else
    c.warning("format_version 1: no sensor, pixel coordinates, conditions or segments, and one count "
              "'clamped_pixels' that counts values outside [0, 1] whether clamped or not; image the recording again "
              "with this libect for a self-describing tomogram");
  if (!c.group(root, "planes")) return;
  const auto datasets = c.planes(root, {"permittivity", "porosity", "frame_flags"});
  c.time_scale(root, datasets);
  const h5::Node planes = root.open_group("planes");
  for (const auto& name : planes.children()) {
    if (!planes.has_group(name)) continue;
    const h5::Node g = planes.open_group(name);
    if (version == 1 && !g.has_attr("clamped_pixels"))
      c.problem(g.path() + ": missing attribute 'clamped_pixels'");
    for (const char* d : {"permittivity", "porosity"}) {
      if (!g.has_dataset(d)) continue;
      const h5::Node ds = g.open_dataset(d);
      h5::Id dcpl(H5Dget_create_plist(ds.id()));
      if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED)
        c.warning(ds.path() + ": not chunked; partial frame reads will be slow");
      else if (H5Pget_nfilters(dcpl.get()) == 0)
        c.warning(ds.path() + ": not compressed");
    }
  }
}

void check_simulation(const h5::Node& root, Checker& c) {
  c.attrs(root, {{"model", AttrType::kString}, {"scene_hash", AttrType::kString},
                 {"scene_hash_algorithm", AttrType::kString}, {"pressure_pa", AttrType::kNumber},
                 {"temperature_k", AttrType::kNumber}, {"gas_density_kg_m3", AttrType::kNumber},
                 {"gas_viscosity_pa_s", AttrType::kNumber}, {"superficial_velocity_m_s", AttrType::kNumber},
                 {"particle_diameter_m", AttrType::kNumber}, {"particle_density_kg_m3", AttrType::kNumber},
                 {"particle_count", AttrType::kInteger}, {"frame_interval_s", AttrType::kNumber},
                 {"pressure_interval_s", AttrType::kNumber}, {"provenance", AttrType::kString}});
  for (const char* d : {"scene", "summary", "grid/mask", "time", "fields/porosity", "pressure/time", "pressure/bottom_pa",
                        "pressure/top_pa", "bed_height/time", "bed_height/height_m", "particles/time", "particles/count",
                        "particles/id", "particles/position", "particles/velocity", "particles/diameter"})
    c.dataset(root, d);
  if (c.group(root, "grid"))
    c.attrs(root.open_group("grid"), {{"cells", AttrType::kNumbers}, {"lo_m", AttrType::kNumbers},
                                      {"hi_m", AttrType::kNumbers}, {"cell_order", AttrType::kString}});
  c.time_scale(root, {"fields/porosity"});
  for (const auto& [field, name] : kCellFieldNames)  // optional cell fields share the frames' time axis
    if (const std::string rel = "fields/" + std::string(name); root.has_dataset(rel)) c.time_scale(root, {rel});
  // The other time axes are dimension scales of their own series.
  const std::pair<const char*, std::vector<const char*>> scales[] = {
      {"pressure/time", {"pressure/bottom_pa", "pressure/top_pa"}},
      {"bed_height/time", {"bed_height/height_m"}},
      {"particles/time", {"particles/count"}}};
  for (const auto& [scale, series] : scales) {
    if (!root.has_dataset(scale)) continue;
    const h5::Node t = root.open_dataset(scale);
    if (H5DSis_scale(t.id()) <= 0) c.problem(t.path() + ": not an HDF5 dimension scale (H5DSset_scale)");
    for (const char* rel : series) {
      if (!root.has_dataset(rel)) continue;
      const h5::Node ds = root.open_dataset(rel);
      if (!is_attached(ds, t, 0))
        c.problem(ds.path() + ": " + t.path() + " is not attached to dimension 0 (H5DSattach_scale)");
    }
  }
}

// Kind-specific data checks and summary, on successfully read objects.
void summarise_sensitivity(const std::string& path, CheckReport& r) {
  const auto s = read_sensitivity(path);
  auto& m = r.summary;
  m.sensor_name = s.sensor.name;
  m.sensor_sha256 = s.sensor.source_sha256;
  m.electrode_count = s.sensor.electrode_count;
  m.pair_count = s.pair_count();
  for (const auto& p : s.sensor.planes) m.planes.push_back(p.name);
  m.grid_size = s.sensor.grid_size;
  const geometry::PixelGrid grid(s.sensor);
  m.mask_pixels = grid.mask_count();
  m.solver_mode = s.resolution.extrapolated ? "extrapolated" : "single";
  m.solver_spacing_m = s.resolution.spacing_m / std::max(1, s.resolution.refinement);
  m.estimated_error = s.resolution.estimated_error();
  if (s.sensor.source_sha256.empty()) r.warnings.push_back("/sensor: empty source_sha256 (sensor built in code)");
}

void summarise_recording(const std::string& path, CheckReport& r) {
  // Read block by block: memory does not grow with the run's length.
  const RecordingReader reader(path);
  const data::Recording& rec = reader.header();
  auto& m = r.summary;
  m.sensor_name = rec.sensor_name;
  m.sensor_sha256 = rec.sensor_sha256;
  m.electrode_count = rec.electrode_count;
  m.pair_count = rec.pair_count();
  constexpr long kBlock = 4096;
  Eigen::MatrixXd block(rec.pair_count(), std::min<long>(kBlock, std::max<long>(rec.frame_count(), 1)));
  for (std::size_t p = 0; p < rec.planes.size(); ++p) {
    m.planes.push_back(rec.planes[p].name);
    for (long b = 0; b < rec.frame_count(); b += kBlock) {
      const long n = std::min(kBlock, rec.frame_count() - b);
      auto cols = block.leftCols(n);
      reader.read_frames(p, b, cols);
      count_nonfinite(cols, m.nonfinite_values);
    }
  }
  m.frames = rec.frame_count();
  m.frame_rate_hz = rec.frame_rate_hz;
  if (m.frames > 1) m.duration_s = rec.time_s[m.frames - 1] - rec.time_s[0];
  m.segments = rec.segments;
  if (m.nonfinite_values > 0)
    r.warnings.push_back(std::to_string(m.nonfinite_values) + " capacitance values are NaN/inf");
  if (m.frames > 1) {
    const double mean_rate = (m.frames - 1) / m.duration_s;
    if (std::abs(mean_rate - rec.frame_rate_hz) > 0.01 * rec.frame_rate_hz)
      r.warnings.push_back("frame_rate_hz = " + ect::detail::to_text(rec.frame_rate_hz) +
                           " differs by more than 1% from the mean rate of /time = " +
                           ect::detail::to_text(mean_rate) + " Hz");
  }
  if (rec.segments.empty()) r.warnings.push_back("/segments: no segments (calibration validation needs them)");
  if (rec.sensor_sha256.empty()) r.warnings.push_back("/: empty sensor_sha256 (cannot be matched to a sensor file)");
}

void summarise_calibration(const std::string& path, CheckReport& r) {
  const auto cal = read_calibration(path);
  auto& m = r.summary;
  m.sensor_name = cal.sensor_name;
  m.sensor_sha256 = cal.sensor_sha256;
  m.electrode_count = cal.electrode_count;
  m.pair_count = cal.electrode_count * (cal.electrode_count - 1) / 2;
  for (const auto& p : cal.planes) m.planes.push_back(p.name);
}

void summarise_tomogram(const std::string& path, CheckReport& r) {
  const auto t = read_tomogram(path);
  auto& m = r.summary;
  m.sensor_name = t.sensor_name;
  m.sensor_sha256 = t.sensor_sha256;
  m.grid_size = t.grid_size;
  for (auto v : t.mask) m.mask_pixels += v ? 1 : 0;
  m.frames = t.time_s.size();
  m.frame_rate_hz = t.frame_rate_hz;
  if (m.frames > 1) m.duration_s = t.time_s[m.frames - 1] - t.time_s[0];
  m.segments = t.segments;
  if (t.conditions && std::abs(t.conditions->pressure_pa - t.pressure_pa) > 1e-9 * t.pressure_pa)
    r.problems.push_back("/conditions: pressure_pa = " + ect::detail::to_text(t.conditions->pressure_pa) +
                         " differs from /@pressure_pa = " + ect::detail::to_text(t.pressure_pa));
  if (t.sensor && !t.sensor_name.empty() && t.sensor->name != t.sensor_name)
    r.problems.push_back("/sensor: name '" + t.sensor->name + "' differs from /@sensor_name '" + t.sensor_name + "'");
  if (!t.parameters_json.empty()) {
    try {
      const auto parsed = nlohmann::json::parse(t.parameters_json);
      (void)parsed;
    } catch (const nlohmann::json::parse_error& e) {
      r.problems.push_back("/: attribute 'parameters' is not valid JSON: " + std::string(e.what()));
    }
  }
  const Eigen::Index np = static_cast<Eigen::Index>(t.mask.size());
  for (const auto& p : t.planes) {
    m.planes.push_back(p.name);
    long outside_not_nan = 0;
    for (const auto* block : {&p.permittivity, &p.porosity})
      for (Eigen::Index f = 0; f < block->cols(); ++f)
        for (Eigen::Index q = 0; q < np; ++q) {
          const float v = (*block)(q, f);
          if (!t.mask[static_cast<std::size_t>(q)]) {
            if (!std::isnan(v)) ++outside_not_nan;
          } else if (!std::isfinite(v)) {
            ++m.nonfinite_values;
          }
        }
    if (outside_not_nan > 0)
      r.problems.push_back("/planes/" + p.name + ": " + std::to_string(outside_not_nan) +
                           " pixel values outside the mask are not NaN");
    for (auto flag : p.frame_flags) m.flagged_frames += flag ? 1 : 0;
  }
  if (m.nonfinite_values > 0)
    r.warnings.push_back(std::to_string(m.nonfinite_values) + " pixel values inside the mask are NaN/inf");
}

void summarise_simulation(const std::string& path, CheckReport& r) {
  const auto s = read_simulation_file(path);  // all value checks: fields, series, particles, hash, summary
  const auto& h = s.header;
  auto& m = r.summary;
  m.model = to_string(h.model);
  m.scene_hash = h.scene_hash;
  m.cells = {h.grid.cells[0], h.grid.cells[1], h.grid.cells[2]};
  m.frames = s.frame_count();
  m.frame_rate_hz = 1.0 / h.frame_interval_s;
  if (m.frames > 1) m.duration_s = s.frame_time_s[m.frames - 1] - s.frame_time_s[0];
  m.pressure_samples = static_cast<long>(s.pressure_time_s.size());
  m.bed_height_samples = static_cast<long>(s.bed_height_time_s.size());
  m.particle_snapshots = static_cast<long>(s.snapshot_sizes.size());
  for (long n : s.snapshot_sizes) m.particle_rows += n;
  // Mean spacing of a series against its nominal interval (1% as for recordings).
  const auto spacing = [&](const Eigen::VectorXd& t, double nominal, const std::string& what, const char* field) {
    if (t.size() < 2) return;
    const double mean = (t[t.size() - 1] - t[0]) / static_cast<double>(t.size() - 1);
    if (std::abs(mean - nominal) > 0.01 * nominal)
      r.warnings.push_back(std::string(field) + " = " + ect::detail::to_text(nominal) + " s differs by more than 1% " +
                           "from the mean interval of " + what + " = " + ect::detail::to_text(mean) + " s");
  };
  spacing(s.frame_time_s, h.frame_interval_s, "/time", "frame_interval_s");
  spacing(s.pressure_time_s, h.pressure_interval_s, "/pressure/time", "pressure_interval_s");
  if (m.frames == 0) r.warnings.push_back("/fields/porosity: no frames");
  if (m.pressure_samples == 0) r.warnings.push_back("/pressure: no samples");
  if (h.model == SimulationModel::kDpm) {
    for (std::size_t k = 0; k < s.snapshot_sizes.size(); ++k)
      if (s.snapshot_sizes[k] != h.particle_count) {
        r.warnings.push_back("/particles: snapshot " + std::to_string(k) + " has " +
                             std::to_string(s.snapshot_sizes[k]) + " particles, particle_count = " +
                             std::to_string(h.particle_count));
        break;
      }
  }
  for (Eigen::Index i = 0; i < s.p_bottom_pa.size(); ++i)
    if (!(s.p_bottom_pa[i] > 0.0) || !(s.p_top_pa[i] > 0.0)) {
      r.warnings.push_back("/pressure: sample " + std::to_string(i) +
                           " is not positive (pressures are absolute, Pa)");
      break;
    }
  if (s.summary.empty()) r.warnings.push_back("/summary: empty JSON object (no speed or accuracy figures)");
}

// Datasets with at least one element, outside the object header, but without the
// Fletcher32 filter (files written before libect added checksums, or by other tools).
herr_t count_unchecked(hid_t obj, const char* name, const H5O_info_t* info, void* data) {
  if (info->type != H5O_TYPE_DATASET) return 0;
  h5::Id ds(H5Dopen2(obj, name, H5P_DEFAULT));
  if (!ds.valid()) return -1;
  h5::Id space(H5Dget_space(ds.get()));
  if (H5Sget_simple_extent_npoints(space.get()) <= 0) return 0;
  h5::Id dcpl(H5Dget_create_plist(ds.get()));
  if (H5Pget_layout(dcpl.get()) == H5D_COMPACT) return 0;  // stored in the (checksummed) object header
  unsigned flags = 0;
  std::size_t ncd = 0;
  if (H5Pget_filter_by_id2(dcpl.get(), H5Z_FILTER_FLETCHER32, &flags, &ncd, nullptr, 0, nullptr, nullptr) < 0)
    ++*static_cast<long*>(data);
  return 0;
}

void check_checksums(const h5::Node& root, Checker& c) {
  H5F_info2_t info;
  if (H5Fget_info2(root.id(), &info) >= 0 && info.super.version < 3)
    c.warning("superblock version " + std::to_string(info.super.version) +
              " (file format before HDF5 1.10): not all of its metadata has checksums, damage can go unnoticed");
  long unchecked = 0;
  if (H5Ovisit2(root.id(), H5_INDEX_NAME, H5_ITER_INC, count_unchecked, &unchecked, H5O_INFO_BASIC) < 0)
    h5::throw_damaged(root.file(), "cannot list the objects of the file");
  if (unchecked > 0)
    c.warning(std::to_string(unchecked) +
              " datasets have no Fletcher32 checksum (written before libect stored checksums?): damage to their "
              "data can go unnoticed; rewrite the file to protect it");
}


}  // namespace

CheckReport check_file(const std::string& path) {
  CheckReport report;
  report.path = path;
  Checker c{report};
  // Throws if unreadable: missing, not HDF5, or damaged so that HDF5 cannot open it.
  const std::optional<h5::Node> opened(h5::open_file(path));
  try {
    const h5::Node& root = *opened;
    auto& m = report.summary;
    if (!root.has_attr("format")) {
      c.problem("/: no 'format' attribute: not a libect file");
      return report;
    }
    try {
      m.format = root.attr_string("format");
    } catch (const DamagedFileError&) {
      throw;
    } catch (const DataError& e) {
      c.problem(c.strip_file(e.what()));
      return report;
    }
    report.kind = kind_from_format(m.format);
    if (report.kind == FileKind::kUnknown) {
      c.problem("/: format = '" + h5::escape_controls(m.format) +
                "' is not a libect format (libect-sensitivity|libect-recording|libect-calibration|libect-tomogram|"
                "libect-simulation)");
      return report;
    }
    c.attrs(root, {{"format_version", AttrType::kInteger}, {"toolkit_version", AttrType::kString},
                   {"created", AttrType::kString}});
    if (root.has_attr("format_version")) {
      try {
        m.format_version = static_cast<int>(root.attr_int("format_version"));
      } catch (const DataError&) {
      }
    }
    if (root.has_attr("toolkit_version")) try {
        m.toolkit_version = root.attr_string("toolkit_version");
      } catch (const DataError&) {
      }
    if (root.has_attr("created")) try {
        m.created = root.attr_string("created");
      } catch (const DataError&) {
      }
    if (!report.problems.empty()) return report;
    const int supported = report.kind == FileKind::kSensitivity ? kSensitivityFormatVersion
                          : report.kind == FileKind::kRecording ? kRecordingFormatVersion
                          : report.kind == FileKind::kCalibration ? kCalibrationFormatVersion
                          : report.kind == FileKind::kSimulation  ? kSimulationFormatVersion
                                                                  : kTomogramFormatVersion;
    const int oldest = report.kind == FileKind::kTomogram ? kTomogramOldestFormatVersion : supported;
    if (m.format_version < oldest || m.format_version > supported) {
      std::string versions;
      for (int k = oldest; k <= supported; ++k) versions += (versions.empty() ? "" : ", ") + std::to_string(k);
      c.problem("/: format_version = " + std::to_string(m.format_version) + " is not supported (supported: " +
                versions + ")");
      return report;
    }
    switch (report.kind) {
      case FileKind::kSensitivity: check_sensitivity(root, c); break;
      case FileKind::kRecording: check_recording(root, c); break;
      case FileKind::kCalibration: check_calibration(root, c); break;
      case FileKind::kTomogram: check_tomogram(root, c, m.format_version); break;
      case FileKind::kSimulation: check_simulation(root, c); break;
      default: break;
    }
    check_checksums(root, c);
  } catch (const DamagedFileError& e) {
    c.failed(e);
    report.ok = false;
    return report;  // nothing more of the file can be trusted
  }
  // Structure is sound: the reader does the semantic checks (shapes, values).
  if (report.problems.empty()) {
    try {
      switch (report.kind) {
        case FileKind::kSensitivity: summarise_sensitivity(path, report); break;
        case FileKind::kRecording: summarise_recording(path, report); break;
        case FileKind::kCalibration: summarise_calibration(path, report); break;
        case FileKind::kTomogram: summarise_tomogram(path, report); break;
        case FileKind::kSimulation: summarise_simulation(path, report); break;
        default: break;
      }
    } catch (const DataError& e) {
      c.failed(e);
    } catch (const Error& e) {
      c.problem(c.strip_file(e.what()));
    } catch (const std::exception& e) {
      c.problem(std::string("cannot read: ") + e.what());
    }
  }
  report.ok = report.problems.empty();
  return report;
}

nlohmann::json to_json(const CheckReport& r) {
  const auto& m = r.summary;
  nlohmann::json segs = nlohmann::json::array();
  for (const auto& s : m.segments) segs.push_back({{"name", s.name}, {"begin", s.begin}, {"end", s.end}});
  return {{"path", r.path},
          {"kind", to_string(r.kind)},
          {"ok", r.ok},
          {"damaged", r.damaged},
          {"problems", r.problems},
          {"warnings", r.warnings},
          {"summary",
           {{"format", m.format},
            {"format_version", m.format_version},
            {"toolkit_version", m.toolkit_version},
            {"created", m.created},
            {"sensor_name", m.sensor_name},
            {"sensor_sha256", m.sensor_sha256},
            {"electrode_count", m.electrode_count},
            {"pair_count", m.pair_count},
            {"planes", m.planes},
            {"frames", m.frames},
            {"frame_rate_hz", m.frame_rate_hz},
            {"duration_s", m.duration_s},
            {"segments", segs},
            {"grid_size", m.grid_size},
            {"mask_pixels", m.mask_pixels},
            {"nonfinite_values", m.nonfinite_values},
            {"flagged_frames", m.flagged_frames},
            {"solver_mode", m.solver_mode},
            {"solver_spacing_m", m.solver_spacing_m},
            {"estimated_error", std::isfinite(m.estimated_error) ? nlohmann::json(m.estimated_error) : nlohmann::json()},
            {"model", m.model},
            {"scene_hash", m.scene_hash},
            {"cells", m.cells},
            {"pressure_samples", m.pressure_samples},
            {"bed_height_samples", m.bed_height_samples},
            {"particle_snapshots", m.particle_snapshots},
            {"particle_rows", m.particle_rows}}}};
}

std::string to_text(const CheckReport& r) {
  const auto& m = r.summary;
  std::ostringstream os;
  os << r.path << ": " << to_string(r.kind) << ", " << (r.ok ? "valid" : r.damaged ? "DAMAGED" : "INVALID") << "\n";
  if (!m.format.empty())
    os << "  format " << m.format << " v" << m.format_version << ", written by libect " << m.toolkit_version
       << (m.created.empty() ? "" : " at " + m.created) << "\n";
  if (!m.sensor_name.empty())
    os << "  sensor " << m.sensor_name << (m.sensor_sha256.empty() ? "" : " (sha256 " + m.sensor_sha256 + ")")
       << "\n";
  if (m.electrode_count > 0) os << "  " << m.electrode_count << " electrodes, " << m.pair_count << " pairs\n";
  if (!m.planes.empty()) os << "  planes " << join(m.planes, ", ") << "\n";
  if (m.grid_size > 0) os << "  image " << m.grid_size << "x" << m.grid_size << ", " << m.mask_pixels << " pixels in the mask\n";
  if (!m.solver_mode.empty()) {
    std::ostringstream line;
    line.precision(3);
    line << "  FD solve " << m.solver_mode << ", spacing " << m.solver_spacing_m * 1e3 << " mm";
    if (std::isfinite(m.estimated_error)) line << ", estimated capacitance error " << 100 * m.estimated_error << " %";
    os << line.str();
    os << "\n";
  }
  if (m.frames > 0)
    os << "  " << m.frames << " frames at " << m.frame_rate_hz << " Hz, spanning " << m.duration_s << " s\n";
  for (const auto& s : m.segments) os << "  segment " << s.name << " [" << s.begin << ", " << s.end << ")\n";
  if (m.flagged_frames > 0) os << "  " << m.flagged_frames << " flagged frames\n";
  if (!m.model.empty()) {
    os << "  " << m.model << " simulation, scene hash " << m.scene_hash << "\n";
    if (m.cells.size() == 3)
      os << "  grid " << m.cells[0] << "x" << m.cells[1] << "x" << m.cells[2] << " cells (x, y, z)\n";
    os << "  " << m.pressure_samples << " pressure samples, " << m.bed_height_samples << " bed heights, "
       << m.particle_snapshots << " particle snapshots (" << m.particle_rows << " particle rows)\n";
  }
  for (const auto& p : r.problems) os << "  problem: " << p << "\n";
  for (const auto& w : r.warnings) os << "  warning: " << w << "\n";
  return os.str();
}

}  // namespace ect::io
