#pragma once
// Recording files: raw capacitance frames of every plane, layout in
// data-schema/recording.md. Summary:
//   /              format="libect-recording", format_version=1, toolkit_version, created,
//                  sensor_name, sensor_sha256, electrode_count (int32), frame_rate_hz,
//                  description, provenance
//   /conditions    attributes pressure_pa, temperature_k, gas, particles, superficial_velocity_m_s
//   /pairs         M x 2 int32, 1-based electrode numbers, order (1,2),(1,3)..(E-1,E)
//   /time          frames f64 [s], an HDF5 dimension scale ("time")
//   /planes        attribute plane_names (plane order); one group per plane:
//   /planes/<name>/capacitance   frames x M f64 [F], chunked 256 frames, shuffle+deflate 4,
//                                /time attached to dimension 0
//   /segments      one int64[2] attribute per segment, name -> {begin, end}: the
//                  half-open, 0-based frame range [begin, end), in creation order
// In memory (data::Recording) capacitance is pairs x frames column-major, which
// has the same element order as the row-major frames x pairs dataset.
#include <memory>
#include <string>

#include "ect/data/frame_source.hpp"
#include "ect/data/recording.hpp"

namespace ect::io {

// Validates the recording (data::Recording::validate, unique plane and segment
// names) and writes it atomically. Throws ect::DataError for invalid data,
// ect::Error for I/O failures; no file or temporary is left behind on failure.
void write_recording(const std::string& path, const data::Recording& recording);

// Reads and validates (format, version, datasets, shapes, pair order, strictly
// increasing time, segments in range). Throws ect::DataError naming the file
// and the dataset or attribute. = RecordingReader(path) reading every frame.
data::Recording read_recording(const std::string& path);

// A recording file read block by block (the frames x M capacitance datasets read as
// hyperslabs of whole frames), so that a long run needs memory for one block only.
// Opening reads and validates everything but the capacitances, with the checks of
// read_recording: format, version, attributes, /pairs, /time, every plane's dataset
// present with shape frames x M, segments in range. read_frames checks the plane index
// and range (DataError naming the file, plane and frames) and reports damage as
// read_recording does (DamagedFileError: chunk index, Fletcher32 checksums).
// The file stays open while the reader lives; HDF5 is not thread-safe (io/hdf5.hpp).
class RecordingReader final : public data::FrameSource {
 public:
  explicit RecordingReader(const std::string& path);
  ~RecordingReader() override;
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;
  const data::Recording& header() const override;
  void read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const override;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ect::io
