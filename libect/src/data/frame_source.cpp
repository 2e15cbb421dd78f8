#include "ect/data/frame_source.hpp"

#include "ect/core/error.hpp"

namespace ect::data {

Recording header_of(const Recording& recording) {
  Recording h;
  h.sensor_name = recording.sensor_name;
  h.sensor_sha256 = recording.sensor_sha256;
  h.electrode_count = recording.electrode_count;
  h.frame_rate_hz = recording.frame_rate_hz;
  h.time_s = recording.time_s;
  for (const auto& p : recording.planes) h.planes.push_back({p.name, {}});
  h.segments = recording.segments;
  h.conditions = recording.conditions;
  h.description = recording.description;
  h.provenance = recording.provenance;
  return h;
}

void check_frame_block(const Recording& header, std::size_t plane, long begin, long count, long out_rows,
                       const std::string& where) {
  if (plane >= header.planes.size())
    throw DataError(where + ": plane index " + std::to_string(plane) + " violates < planes = " +
                    std::to_string(header.planes.size()));
  const long f = header.frame_count();
  if (begin < 0 || count < 0 || begin + count > f)
    throw DataError(where + ": plane " + header.planes[plane].name + ": frames [" + std::to_string(begin) + ", " +
                    std::to_string(begin + count) + ") violate 0 <= begin <= end <= frames = " + std::to_string(f));
  if (out_rows != header.pair_count())
    throw DataError(where + ": plane " + header.planes[plane].name + ": block of " + std::to_string(out_rows) +
                    " rows, expected pairs = " + std::to_string(header.pair_count()));
}

RecordingFrames::RecordingFrames(const Recording& recording, const std::string& where) : recording_(recording) {
  recording.validate(where);
  header_ = header_of(recording);
}

void RecordingFrames::read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const {
  check_frame_block(header_, plane, begin, out.cols(), out.rows(), "recording");
  out = recording_.planes[plane].capacitance.middleCols(begin, out.cols());
}

Recording read_all(const FrameSource& source) {
  Recording r = source.header();
  for (std::size_t p = 0; p < r.planes.size(); ++p) {
    r.planes[p].capacitance.resize(r.pair_count(), r.frame_count());
    source.read_frames(p, 0, r.planes[p].capacitance);
  }
  return r;
}

}  // namespace ect::data
