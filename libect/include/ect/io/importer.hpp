#pragma once
// Import of vendor capacitance exports into a data::Recording
// (data-schema/csv-import.md).
//
// One file holds one plane: one frame per row, the M = E(E-1)/2 pair
// capacitances in sensor pair order (1,2),(1,3)..(1,E),(2,3)..(E-1,E), optionally
// preceded by a time column [s]. A vendor layout is added by deriving from
// CapacitanceImporter and registering it (register_importer); nothing else
// changes. The built-in importer is "csv" (CsvImporter, csv_importer.hpp).
#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/data/recording.hpp"
#include "ect/geometry/sensor.hpp"

namespace ect::io {

// Unit of the capacitance numbers in the file; values are converted to farads.
enum class CapacitanceUnit { kFarad, kPicofarad, kFemtofarad };
inline constexpr std::array<std::pair<CapacitanceUnit, std::string_view>, 3> kCapacitanceUnitNames{{
    {CapacitanceUnit::kFarad, "F"},
    {CapacitanceUnit::kPicofarad, "pF"},
    {CapacitanceUnit::kFemtofarad, "fF"},
}};
inline std::string to_string(CapacitanceUnit u) { return enum_to_string(kCapacitanceUnitNames, u); }
inline CapacitanceUnit capacitance_unit_from_string(std::string_view s) {
  return enum_from_string(kCapacitanceUnitNames, s, "units");
}
// Farads per unit: 1, 1e-12, 1e-15.
double farads_per(CapacitanceUnit unit);

// Three-way switch for properties that can be detected from the file.
enum class Detect { kAuto, kYes, kNo };
inline constexpr std::array<std::pair<Detect, std::string_view>, 3> kDetectNames{{
    {Detect::kAuto, "auto"},
    {Detect::kYes, "yes"},
    {Detect::kNo, "no"},
}};
inline std::string to_string(Detect d) { return enum_to_string(kDetectNames, d); }
inline Detect detect_from_string(std::string_view s, std::string_view what) {
  return enum_from_string(kDetectNames, s, what);
}

inline constexpr double kDefaultFrameRateHz = 100.0;  // 12-electrode ECT rate (thesis section 3.1)

struct ImportOptions {
  std::string importer = "csv";            // registered importer name
  CapacitanceUnit unit = CapacitanceUnit::kFemtofarad;
  char delimiter = '\0';                   // '\0' = detect among tab, ';' and ','
  char decimal = '.';                      // decimal separator: '.' or ',' (then the delimiter is not ',')
  // Header-named columns that are not data (a frame counter, a status word, a temperature):
  // dropped by name, and named in the provenance. Needs a header line.
  std::vector<std::string> ignore_columns;
  Detect header = Detect::kAuto;           // auto: first line is a header if a field is not a number
  Detect time_column = Detect::kAuto;      // auto: header names the first column time/t/time_s, or a
                                           // header-less file has M + 1 columns
  int pair_count = 0;                      // expected pairs per frame; 0 = any (import_recording sets it)
  // Frame rate [Hz]. 0 = mean rate of the time column (rounded to 1e-6 Hz), or kDefaultFrameRateHz
  // without one. If given together with a time column the two must agree to 1%.
  double rate_hz = 0.0;
  std::vector<data::Segment> segments;     // half-open frame ranges [begin, end)
  data::OperatingConditions conditions;
  std::string description;
  std::string provenance;                  // "" = generated (importer, files and their SHA-256)

  // Throws OptionError naming the field (rate_hz >= 0, pair_count >= 0,
  // delimiter one of '\0', '\t', ';', ',', ' '; decimal '.' or ',' and not the delimiter).
  void validate() const;
};

// One file's content.
struct ImportedPlane {
  Eigen::MatrixXd capacitance;  // pairs x frames [F]
  Eigen::VectorXd time_s;       // frame times [s]; empty if the file had no time column
  std::vector<std::string> header;  // header fields, empty if none
  char delimiter = ',';
  std::vector<std::string> ignored;  // header names of the columns dropped (ImportOptions::ignore_columns)
  long lines = 0;               // physical lines read, including header, comments and blanks
};

class CapacitanceImporter {
 public:
  virtual ~CapacitanceImporter() = default;
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;
  // Reads one file. Throws ect::DataError naming file, line and column for
  // unparsable or non-finite numbers and wrong column counts. Called concurrently for
  // the files of one import (one thread per file): must not modify shared state.
  virtual ImportedPlane read(const std::string& path, const ImportOptions& options) const = 0;
};

// Registry of importers by name; "csv" is always present. Registering a name
// twice replaces the earlier importer.
void register_importer(std::shared_ptr<const CapacitanceImporter> importer);
// Throws OptionError listing the known names.
std::shared_ptr<const CapacitanceImporter> find_importer(const std::string& name);
std::vector<std::string> importer_names();

// Reads files[i] as plane plane_names[i] (plane_names empty: the sensor's
// planes in order) and builds a validated recording for `sensor`. All files
// must have the same number of frames; if several have a time column their
// times must agree (to 1e-9 s). Without any time column, time = frame / rate.
// Throws ect::DataError / ect::OptionError naming the file.
data::Recording import_recording(const std::vector<std::string>& files, const std::vector<std::string>& plane_names,
                                 const geometry::Sensor& sensor, const ImportOptions& options);

// What import_recording does once the planes are read (shared with the layout importer,
// layout_importer.hpp): plane names checked against the sensor, capacitances >= 0, equal
// frame counts, one time axis, the frame rate, segments, conditions and the provenance
// ("<importer> ... of <sources>"). planes[i].first is the plane name, files[i] names its
// source in messages.
data::Recording assemble_recording(std::vector<std::pair<std::string, ImportedPlane>> planes,
                                   const std::vector<std::string>& files, const geometry::Sensor& sensor,
                                   const ImportOptions& options, const std::string& importer,
                                   const std::string& sources);

}  // namespace ect::io
