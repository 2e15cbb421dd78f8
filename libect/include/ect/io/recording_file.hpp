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
#include <string>

#include "ect/data/recording.hpp"

namespace ect::io {

// Validates the recording (data::Recording::validate, unique plane and segment
// names) and writes it atomically. Throws ect::DataError for invalid data,
// ect::Error for I/O failures; no file or temporary is left behind on failure.
void write_recording(const std::string& path, const data::Recording& recording);

// Reads and validates (format, version, datasets, shapes, pair order, strictly
// increasing time, segments in range). Throws ect::DataError naming the file
// and the dataset or attribute.
data::Recording read_recording(const std::string& path);

}  // namespace ect::io
