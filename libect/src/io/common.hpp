#pragma once
// Pieces shared by the libect file formats (private to the io module).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ect/geometry/sensor.hpp"
#include "hdf5.hpp"

namespace ect::io::detail {

// Frames per chunk of the frame-indexed datasets (recording capacitance: 256 x 66
// doubles = 135 kB; tomogram images: 64 x 32 x 32 floats = 256 kB; both fit the
// default 1 MB chunk cache, so sequential reads decompress each chunk once).
inline constexpr hsize_t kRecordingChunkFrames = 256;
// Low-order byte planes of the f64 capacitances stored uncompressed (hdf5.hpp, Layout).
inline constexpr int kRecordingStoredLowBytes = 6;
inline constexpr hsize_t kTomogramChunkFrames = 64;
inline constexpr int kDeflateLevel = 1;  // shuffle + gzip 1: ~same ratio on float noise as 4, 2x faster

// "66x2" for messages.
std::string shape_text(const std::vector<hsize_t>& dims);

// Opens dataset `rel` under `parent` and checks its shape; `meaning` describes
// the expected dimensions in the message ("pairs x 2").
h5::Node dataset_with_shape(const h5::Node& parent, const std::string& rel, const std::vector<hsize_t>& expected,
                            const std::string& meaning);

// /pairs: M x 2 int32, 1-based electrode numbers in sensor pair order.
void write_pairs(const h5::Node& root, int electrode_count);
// Checks /pairs against the pair order of `electrode_count` electrodes.
void check_pairs(const h5::Node& root, int electrode_count);

// /time: frames f64 [s], made a dimension scale named "time".
h5::Node write_time(const h5::Node& root, const Eigen::VectorXd& time_s);
Eigen::VectorXd read_time(const h5::Node& root);
// Attaches /time to dimension 0 of `ds` and labels the dimensions.
void attach_time(const h5::Node& ds, const h5::Node& time, const std::vector<std::string>& labels);

// Plane order is kept in the attribute plane_names of /planes (groups are
// listed by name in HDF5, which would put P10 before P2).
std::vector<std::string> read_plane_names(const h5::Node& planes_group);
// Throws if names are empty, duplicated or contain '/' or '.'.
void check_plane_names(const std::vector<std::string>& names, const std::string& where);

// Sensor description as attributes of a group (data-schema/sensitivity.md).
void write_sensor_attrs(const h5::Node& group, const geometry::Sensor& sensor);
geometry::Sensor read_sensor_attrs(const h5::Node& group);

// Throws DataError if any value is NaN or infinite.
void require_finite(const double* v, long n, const std::string& where);

}  // namespace ect::io::detail
