#include "ect/io/tomogram_file.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>

#include "common.hpp"
#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"

namespace ect::io {
namespace {

constexpr hsize_t kFlagChunkFrames = 4096;

void validate_tomogram(const data::Tomogram& t, const std::string& where) {
  const int n = t.grid_size;
  if (n < 4 || n > 256) throw DataError(where + ": grid_size = " + std::to_string(n) + " violates 4 <= n <= 256");
  const long np = static_cast<long>(n) * n;
  if (static_cast<long>(t.mask.size()) != np)
    throw DataError(where + ": mask has " + std::to_string(t.mask.size()) + " pixels, expected n*n = " +
                    std::to_string(np));
  for (std::size_t p = 0; p < t.mask.size(); ++p)
    if (t.mask[p] > 1)
      throw DataError(where + ": mask[" + std::to_string(p) + "] = " + std::to_string(t.mask[p]) + " violates 0 or 1");
  if (!(t.frame_rate_hz > 0)) throw DataError(where + ": frame_rate_hz = " + ect::detail::to_text(t.frame_rate_hz) + " violates > 0");
  const long frames = t.time_s.size();
  std::vector<std::string> names;
  for (const auto& p : t.planes) {
    names.push_back(p.name);
    for (const auto* m : {&p.permittivity, &p.porosity})
      if (m->rows() != np || m->cols() != frames)
        throw DataError(where + ": plane " + p.name + " has a " + std::to_string(m->rows()) + "x" +
                        std::to_string(m->cols()) + " image block, expected " + std::to_string(np) + "x" +
                        std::to_string(frames) + " (n*n pixels x frames of time_s)");
    if (!p.frame_flags.empty() && static_cast<long>(p.frame_flags.size()) != frames)
      throw DataError(where + ": plane " + p.name + " has " + std::to_string(p.frame_flags.size()) +
                      " frame flags, expected 0 or " + std::to_string(frames));
    if (p.clamped_pixels < 0)
      throw DataError(where + ": plane " + p.name + " clamped_pixels = " + std::to_string(p.clamped_pixels) +
                      " violates >= 0");
  }
  detail::check_plane_names(names, where);
  if (!t.parameters_json.empty()) {
    try {
      const auto parsed = nlohmann::json::parse(t.parameters_json);
      (void)parsed;
    } catch (const nlohmann::json::parse_error& e) {
      throw DataError(where + ": parameters_json is not valid JSON: " + e.what());
    }
  }
}

// Writes an image block frame-chunk by frame-chunk, putting NaN outside the mask.
void write_images(const h5::Node& g, const std::string& name, const Eigen::MatrixXf& images,
                  const std::vector<unsigned char>& mask, int n, const h5::Node& time) {
  const hsize_t frames = static_cast<hsize_t>(images.cols());
  const hsize_t un = static_cast<hsize_t>(n);
  const h5::Node ds = g.write_dataset<float>(name, nullptr, {frames, un, un},
                                             {{detail::kTomogramChunkFrames, un, un}, detail::kDeflateLevel});
  const Eigen::Index np = images.rows();
  Eigen::MatrixXf block(np, static_cast<Eigen::Index>(std::min<hsize_t>(frames, detail::kTomogramChunkFrames)));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (hsize_t f0 = 0; f0 < frames; f0 += detail::kTomogramChunkFrames) {
    const hsize_t count = std::min<hsize_t>(detail::kTomogramChunkFrames, frames - f0);
    block.leftCols(static_cast<Eigen::Index>(count)) = images.middleCols(static_cast<Eigen::Index>(f0),
                                                                         static_cast<Eigen::Index>(count));
    for (Eigen::Index p = 0; p < np; ++p)
      if (!mask[static_cast<std::size_t>(p)]) block.row(p).head(static_cast<Eigen::Index>(count)).setConstant(nan);
    ds.write_rows(f0, count, block.data());
  }
  ds.set_attr("units", std::string("1"));
  detail::attach_time(ds, time, {"time", "row", "col"});
}

data::Tomogram read_header(const h5::Node& root) {
  h5::check_format_header(root, kTomogramFormat, kTomogramFormatVersion, "tomogram");
  data::Tomogram t;
  t.sensor_name = root.attr_string("sensor_name");
  t.sensor_sha256 = root.attr_string("sensor_sha256");
  t.grid_size = static_cast<int>(root.attr_int("grid_size"));
  if (t.grid_size < 4 || t.grid_size > 256)
    throw DataError("file " + root.file() + ": / attribute grid_size = " + std::to_string(t.grid_size) +
                    " violates 4 <= grid_size <= 256");
  t.frame_rate_hz = root.attr_double("frame_rate_hz");
  t.method = root.attr_string("method");
  t.parameters_json = root.attr_string("parameters");
  t.model = root.attr_string("model");
  t.packing_fraction = root.attr_double("packing_fraction");
  t.calibration_source = root.attr_string("calibration_source");
  t.sensitivity_source = root.attr_string("sensitivity_source");
  t.recording_source = root.attr_string("recording_source");
  t.pressure_pa = root.attr_double("pressure_pa");
  t.provenance = root.attr_string("provenance");
  const hsize_t n = static_cast<hsize_t>(t.grid_size);
  const h5::Node mds = detail::dataset_with_shape(root, "mask", {n, n}, "n x n, n = grid_size");
  const auto mask = mds.read_all<std::uint8_t>();
  for (std::size_t p = 0; p < mask.size(); ++p)
    if (mask[p] > 1)
      throw DataError(mds.where() + ": element " + std::to_string(p) + " = " + std::to_string(mask[p]) +
                      " violates 0 or 1");
  t.mask.assign(mask.begin(), mask.end());
  t.time_s = detail::read_time(root);
  const h5::Node planes = root.open_group("planes");
  for (const auto& name : detail::read_plane_names(planes)) {
    data::PlaneTomogram p;
    p.name = name;
    p.clamped_pixels = static_cast<long>(planes.open_group(name).attr_int("clamped_pixels"));
    t.planes.push_back(std::move(p));
  }
  return t;
}

// Opens the three per-plane datasets, checking their shapes against the header.
struct PlaneDatasets {
  h5::Node permittivity, porosity, flags;
};

PlaneDatasets open_plane(const h5::Node& root, const data::Tomogram& t, const std::string& name) {
  const hsize_t frames = static_cast<hsize_t>(t.time_s.size());
  const hsize_t n = static_cast<hsize_t>(t.grid_size);
  const h5::Node g = root.open_group("planes").open_group(name);
  const std::string meaning = "frames x n x n, frames from /time, n = grid_size";
  return {detail::dataset_with_shape(g, "permittivity", {frames, n, n}, meaning),
          detail::dataset_with_shape(g, "porosity", {frames, n, n}, meaning),
          detail::dataset_with_shape(g, "frame_flags", {frames}, "frames")};
}

}  // namespace

void write_tomogram(const std::string& path, const data::Tomogram& t) {
  validate_tomogram(t, "file " + path);
  const hsize_t frames = static_cast<hsize_t>(t.time_s.size());
  const hsize_t n = static_cast<hsize_t>(t.grid_size);
  h5::write_file_atomic(path, [&](const h5::Node& root) {
    h5::write_format_header(root, kTomogramFormat, kTomogramFormatVersion);
    root.set_attr("sensor_name", t.sensor_name);
    root.set_attr("sensor_sha256", t.sensor_sha256);
    root.set_attr_int32("grid_size", t.grid_size);
    root.set_attr("frame_rate_hz", t.frame_rate_hz);
    root.set_attr("method", t.method);
    root.set_attr("parameters", t.parameters_json);
    root.set_attr("model", t.model);
    root.set_attr("packing_fraction", t.packing_fraction);
    root.set_attr("calibration_source", t.calibration_source);
    root.set_attr("sensitivity_source", t.sensitivity_source);
    root.set_attr("recording_source", t.recording_source);
    root.set_attr("pressure_pa", t.pressure_pa);
    root.set_attr("provenance", t.provenance);
    std::vector<std::uint8_t> mask(t.mask.begin(), t.mask.end());
    const h5::Node mds = root.write_dataset("mask", mask.data(), {n, n});
    mds.set_attr("units", std::string("1"));
    mds.set_attr("pixel_order", std::string("p = row*n + col, row 0 at y = +R, col 0 at x = -R"));
    const h5::Node time = detail::write_time(root, t.time_s);
    const h5::Node planes = root.create_group("planes", true);
    std::vector<std::string> names;
    for (const auto& p : t.planes) names.push_back(p.name);
    planes.set_attr("plane_names", names);
    for (const auto& p : t.planes) {
      const h5::Node g = planes.create_group(p.name);
      g.set_attr_int64("clamped_pixels", p.clamped_pixels);
      write_images(g, "permittivity", p.permittivity, t.mask, t.grid_size, time);
      write_images(g, "porosity", p.porosity, t.mask, t.grid_size, time);
      std::vector<std::uint8_t> flags(frames, 0);
      std::copy(p.frame_flags.begin(), p.frame_flags.end(), flags.begin());
      const h5::Node fds = g.write_dataset("frame_flags", flags.data(), {frames}, {{kFlagChunkFrames}, detail::kDeflateLevel});
      fds.set_attr("units", std::string("1"));
      fds.set_attr("bits", std::string("0 = ok; bit value 1: input had NaN/inf; bit value 2: saturated"));
      detail::attach_time(fds, time, {"time"});
    }
  });
}

data::Tomogram read_tomogram_header(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  return read_header(root);
}

data::Tomogram read_tomogram(const std::string& path) {
  const h5::Node root = h5::open_file(path);
  data::Tomogram t = read_header(root);
  const Eigen::Index frames = t.time_s.size();
  const Eigen::Index np = static_cast<Eigen::Index>(t.grid_size) * t.grid_size;
  for (auto& p : t.planes) {
    const PlaneDatasets ds = open_plane(root, t, p.name);
    p.permittivity.resize(np, frames);
    p.porosity.resize(np, frames);
    ds.permittivity.read_all_into(p.permittivity.data());
    ds.porosity.read_all_into(p.porosity.data());
    const auto flags = ds.flags.read_all<std::uint8_t>();
    p.frame_flags.assign(flags.begin(), flags.end());
  }
  return t;
}

data::Tomogram read_tomogram_frames(const std::string& path, const std::string& plane, long begin, long end) {
  const h5::Node root = h5::open_file(path);
  data::Tomogram t = read_header(root);
  const long frames = t.time_s.size();
  require(0 <= begin && begin < end && end <= frames, "file " + path, "frame range",
          "[" + std::to_string(begin) + ", " + std::to_string(end) + ")",
          "0 <= begin < end <= frames = " + std::to_string(frames));
  auto it = std::find_if(t.planes.begin(), t.planes.end(), [&](const auto& p) { return p.name == plane; });
  if (it == t.planes.end()) {
    std::string names;
    for (const auto& p : t.planes) names += (names.empty() ? "" : ",") + p.name;
    throw DataError("file " + path + ": no plane '" + plane + "' (planes: " + names + ")");
  }
  data::PlaneTomogram p = std::move(*it);
  const PlaneDatasets ds = open_plane(root, t, plane);
  const hsize_t b = static_cast<hsize_t>(begin), count = static_cast<hsize_t>(end - begin);
  const Eigen::Index np = static_cast<Eigen::Index>(t.grid_size) * t.grid_size;
  p.permittivity.resize(np, static_cast<Eigen::Index>(count));
  p.porosity.resize(np, static_cast<Eigen::Index>(count));
  ds.permittivity.read_rows(b, count, p.permittivity.data());
  ds.porosity.read_rows(b, count, p.porosity.data());
  std::vector<std::uint8_t> flags(count);
  ds.flags.read_rows(b, count, flags.data());
  p.frame_flags.assign(flags.begin(), flags.end());
  t.time_s = Eigen::VectorXd(t.time_s.segment(begin, end - begin));
  t.planes.clear();
  t.planes.push_back(std::move(p));
  return t;
}

}  // namespace ect::io
