#include "ect/io/recording_file.hpp"

#include <set>

#include "common.hpp"
#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"

namespace ect::io {

void write_recording(const std::string& path, const data::Recording& rec) {
  const std::string where = "file " + path;
  rec.validate(where);
  std::vector<std::string> names;
  for (const auto& p : rec.planes) names.push_back(p.name);
  detail::check_plane_names(names, where);
  std::set<std::string> seen;
  for (const auto& s : rec.segments)
    if (s.name.empty() || !seen.insert(s.name).second)
      throw DataError(where + ": segment name '" + s.name + "' violates non-empty and unique");
  const hsize_t frames = static_cast<hsize_t>(rec.frame_count());
  const hsize_t m = static_cast<hsize_t>(rec.pair_count());

  h5::write_file_atomic(path, [&](const h5::Node& root) {
    h5::write_format_header(root, kRecordingFormat, kRecordingFormatVersion);
    root.set_attr("sensor_name", rec.sensor_name);
    root.set_attr("sensor_sha256", rec.sensor_sha256);
    root.set_attr_int32("electrode_count", rec.electrode_count);
    root.set_attr("frame_rate_hz", rec.frame_rate_hz);
    root.set_attr("description", rec.description);
    root.set_attr("provenance", rec.provenance);

    const h5::Node cond = root.create_group("conditions");
    cond.set_attr("pressure_pa", rec.conditions.pressure_pa);
    cond.set_attr("temperature_k", rec.conditions.temperature_k);
    cond.set_attr("gas", rec.conditions.gas);
    cond.set_attr("particles", rec.conditions.particles);
    cond.set_attr("superficial_velocity_m_s", rec.conditions.superficial_velocity_m_s);

    detail::write_pairs(root, rec.electrode_count);
    const h5::Node time = detail::write_time(root, rec.time_s);

    const h5::Node planes = root.create_group("planes", true);
    planes.set_attr("plane_names", names);
    for (const auto& p : rec.planes) {
      const h5::Node g = planes.create_group(p.name);
      // pairs x frames column-major == frames x pairs row-major: no copy needed.
      // Six of the eight shuffled byte planes of measured capacitances are noise (deflate
      // leaves them at 0.99-1.0 of their size): stored, only the two high ones compressed.
      h5::Layout layout{{detail::kRecordingChunkFrames, m}, detail::kDeflateLevel};
      layout.stored_low_bytes = detail::kRecordingStoredLowBytes;
      const h5::Node ds = g.write_dataset("capacitance", p.capacitance.data(), {frames, m}, layout);
      ds.set_attr("units", std::string("F"));
      detail::attach_time(ds, time, {"time", "pair"});
    }

    const h5::Node segs = root.create_group("segments", true);
    for (const auto& s : rec.segments) segs.set_attr_int64(s.name, std::vector<long long>{s.begin, s.end});
  });
}

struct RecordingReader::Impl {
  std::string path;
  h5::Node root;
  data::Recording header;
  std::vector<h5::Node> capacitance;  // per plane, frames x M
};

RecordingReader::RecordingReader(const std::string& path) {
  h5::Node root = h5::open_file(path);
  h5::check_format_header(root, kRecordingFormat, kRecordingFormatVersion, "recording");
  data::Recording rec;
  rec.sensor_name = root.attr_string("sensor_name");
  rec.sensor_sha256 = root.attr_string("sensor_sha256");
  rec.electrode_count = static_cast<int>(root.attr_int("electrode_count"));
  if (rec.electrode_count < 3 || rec.electrode_count > 64)
    throw DataError("file " + path + ": / attribute electrode_count = " + std::to_string(rec.electrode_count) +
                    " violates 3 <= electrode_count <= 64");
  rec.frame_rate_hz = root.attr_double("frame_rate_hz");
  rec.description = root.attr_string("description");
  rec.provenance = root.attr_string("provenance");

  const h5::Node cond = root.open_group("conditions");
  rec.conditions.pressure_pa = cond.attr_double("pressure_pa");
  rec.conditions.temperature_k = cond.attr_double("temperature_k");
  rec.conditions.gas = cond.attr_string("gas");
  rec.conditions.particles = cond.attr_string("particles");
  rec.conditions.superficial_velocity_m_s = cond.attr_double("superficial_velocity_m_s");

  detail::check_pairs(root, rec.electrode_count);
  rec.time_s = detail::read_time(root);
  const hsize_t frames = static_cast<hsize_t>(rec.time_s.size());
  const hsize_t m = static_cast<hsize_t>(rec.pair_count());

  std::vector<h5::Node> datasets;
  const h5::Node planes = root.open_group("planes");
  for (const auto& name : detail::read_plane_names(planes)) {
    const h5::Node g = planes.open_group(name);
    datasets.push_back(detail::dataset_with_shape(
        g, "capacitance", {frames, m},
        "frames x pairs, frames from /time, pairs = E(E-1)/2 for E = " + std::to_string(rec.electrode_count)));
    rec.planes.push_back({name, {}});
  }

  const h5::Node segs = root.open_group("segments");
  for (const auto& name : segs.attr_names()) {
    const auto v = segs.attr_ints(name);
    if (v.size() != 2)
      throw DataError(segs.where() + ": attribute '" + name + "' has " + std::to_string(v.size()) +
                      " elements, expected 2 (begin, end)");
    rec.segments.push_back({name, static_cast<long>(v[0]), static_cast<long>(v[1])});
  }
  rec.validate_header("file " + path);
  impl_ = std::make_unique<Impl>(Impl{path, std::move(root), std::move(rec), std::move(datasets)});
}

RecordingReader::~RecordingReader() = default;

const data::Recording& RecordingReader::header() const { return impl_->header; }

const std::string& RecordingReader::path() const { return impl_->path; }

void RecordingReader::read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const {
  const std::string where = "file " + impl_->path;
  data::check_frame_block(impl_->header, plane, begin, out.cols(), out.rows(), where);
  if (out.cols() == 0) return;
  // pairs x count column-major == count x pairs row-major: one hyperslab into the block.
  if (out.outerStride() != out.rows())
    throw Error(where + ": read_frames needs a block with contiguous columns (outer stride " +
                std::to_string(out.outerStride()) + ", rows " + std::to_string(out.rows()) + ")");
  impl_->capacitance[plane].read_rows(static_cast<hsize_t>(begin), static_cast<hsize_t>(out.cols()), out.data());
}

data::Recording read_recording(const std::string& path) {
  const RecordingReader reader(path);
  return data::read_all(reader);
}

}  // namespace ect::io
