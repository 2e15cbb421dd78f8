#pragma once
// Tomogram files: reconstructed images of every plane, layout in
// data-schema/tomogram.md. Summary:
//   /              format="libect-tomogram", format_version=1, toolkit_version, created,
//                  sensor_name, sensor_sha256, grid_size (int32), frame_rate_hz, method,
//                  parameters (JSON text), model, packing_fraction, calibration_source,
//                  sensitivity_source, recording_source, pressure_pa, provenance
//   /mask          n x n uint8, 1 = imaged pixel; pixel (row, col), row 0 at y = +R
//   /time          frames f64 [s], an HDF5 dimension scale ("time")
//   /planes        attribute plane_names (plane order); per plane group (attribute
//                  clamped_pixels, int64):
//   /planes/<name>/permittivity   frames x n x n f32 [1], normalised permittivity K_EN
//   /planes/<name>/porosity       frames x n x n f32 [1], gas fraction eps
//   /planes/<name>/frame_flags    frames uint8 (0 ok, bit 1 input NaN/inf, bit 2 saturated)
// Image datasets are chunked 64 x n x n (one chunk = 64 consecutive frames),
// shuffle + deflate 4, NaN outside the mask, /time attached to dimension 0.
// In memory (data::Tomogram) images are (n*n) x frames column-major: the same
// element order as the row-major frames x n x n dataset.
#include <string>

#include "ect/data/tomogram.hpp"

namespace ect::io {

// Validates shapes (mask n*n of 0/1, images n*n x frames, frame_flags of size
// frames or 0 = all ok, unique plane names, parameters valid JSON if not empty)
// and writes atomically. Pixels outside the mask are written as NaN whatever
// their value in memory. Throws ect::DataError / ect::Error.
void write_tomogram(const std::string& path, const data::Tomogram& tomogram);

// Reads everything. Pixels outside the mask are NaN. Throws ect::DataError.
data::Tomogram read_tomogram(const std::string& path);

// Reads the metadata, mask and time axis only: planes carry their name and
// clamped_pixels, with empty images and flags. For planning partial reads.
data::Tomogram read_tomogram_header(const std::string& path);

// Reads frames [begin, end) of one plane (hyperslab; other frames are not read,
// nor decompressed beyond their chunks). time_s holds the selected frames'
// times; planes has one entry; its clamped_pixels is the whole-run count.
// Throws ect::OptionError unless 0 <= begin < end <= frames, DataError if the
// plane is missing.
data::Tomogram read_tomogram_frames(const std::string& path, const std::string& plane, long begin, long end);

}  // namespace ect::io
