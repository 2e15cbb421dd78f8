#pragma once
// The libect HDF5 file kinds and their identifiers. Every file carries the root
// attributes `format` (one of the names below) and `format_version` (int32);
// readers refuse other formats and versions. Layouts: data-schema/*.md.
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"
#include "ect/core/error.hpp"

namespace ect::io {

// A file whose bytes fail HDF5's checksums (Fletcher32 on datasets, metadata
// checksums of the 1.8+ format) or its structure checks: the message reads
// "file <path> is damaged: <object>: <what failed>". Distinct from a DataError
// about a sound file with unacceptable content, so that `ect check` can say which.
class DamagedFileError : public DataError {
 public:
  using DataError::DataError;
};

enum class FileKind { kUnknown, kSensitivity, kRecording, kCalibration, kTomogram, kSimulation };
inline constexpr std::array<std::pair<FileKind, std::string_view>, 6> kFileKindNames{{
    {FileKind::kUnknown, "unknown"},
    {FileKind::kSensitivity, "sensitivity"},
    {FileKind::kRecording, "recording"},
    {FileKind::kCalibration, "calibration"},
    {FileKind::kTomogram, "tomogram"},
    {FileKind::kSimulation, "simulation"},
}};
inline std::string to_string(FileKind k) { return enum_to_string(kFileKindNames, k); }
inline FileKind file_kind_from_string(std::string_view s) { return enum_from_string(kFileKindNames, s, "kind"); }

inline constexpr const char* kSensitivityFormat = "libect-sensitivity";
inline constexpr const char* kRecordingFormat = "libect-recording";
inline constexpr const char* kCalibrationFormat = "libect-calibration";
inline constexpr const char* kTomogramFormat = "libect-tomogram";
inline constexpr const char* kSimulationFormat = "libect-simulation";
inline constexpr int kSensitivityFormatVersion = 1;
inline constexpr int kRecordingFormatVersion = 1;
inline constexpr int kCalibrationFormatVersion = 1;
// Tomograms: version 2 added the sensor, pixel coordinates, conditions, segments, NeXus
// attributes and the range counts that replaced `clamped_pixels`; readers still read 1.
inline constexpr int kTomogramFormatVersion = 2;
inline constexpr int kTomogramOldestFormatVersion = 1;
inline constexpr int kSimulationFormatVersion = 1;

// Value of the `format` attribute for a kind ("" for kUnknown).
std::string format_name(FileKind kind);
// Kind named by a `format` attribute value; kUnknown if it is not a libect format.
FileKind kind_from_format(const std::string& format);

// Kind of an existing file from its `format` attribute; kUnknown if the file is
// HDF5 but not a libect file. Throws DataError if the file is missing or not
// readable as HDF5.
FileKind detect_file_kind(const std::string& path);

}  // namespace ect::io
