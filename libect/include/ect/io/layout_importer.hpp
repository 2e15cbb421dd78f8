#pragma once
// Import of a delimited-text export described by a layout file (TOML,
// data-schema/csv-import.md "Layout files"): the honest route to vendor exports, whose
// layouts are not public. A layout names, for one kind of export file, the delimiter and
// the decimal separator, the metadata lines before the column names, the time column and
// its unit, the unit and scale of the capacitances, the columns to ignore, and for each
// sensor plane which columns hold its pairs. So one file may hold both planes in a row.
//
// Every column of a file with a header must be claimed: the time column, a pair of a
// plane, or a name in `ignore`; any other column is an error naming it (a metadata column
// is never read as a pair). Unknown keys are rejected, as in sensor files.
//
// Normalised values (`normalised = true`): lambda = (C - C_L) / (C_H - C_L) per pair
// (thesis eq. 3.3). libect's drift check and reconstruction work on capacitances with a
// calibration, so a normalised export is imported only with the calibration it was
// normalised with: C = C_L + lambda (C_H - C_L), per plane and pair. Reconstructing the
// recording with that same calibration then uses exactly the exported lambda
// (import_with_layout refuses normalised values without a calibration).
#include <string>
#include <vector>

#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/io/importer.hpp"

namespace ect::io {

struct LayoutPlane {
  std::string name;     // sensor plane
  // Pair columns by header name: a pattern with {a} and {b} for the electrodes (1-based,
  // a < b), e.g. "P1 {a}-{b}" names columns "P1 1-2", "P1 1-3", ...
  std::string pattern;
  // Or by position: the 1-based column of pair (1,2), the others following in pair order.
  int first_column = 0;
};

struct ImportLayout {
  std::string source;          // the layout file (messages)
  char delimiter = '\0';       // '\0' = detect as the csv importer does
  char decimal = '.';          // '.' or ','
  int skip_lines = 0;          // physical lines before the column names (a metadata block)
  bool header = true;          // a line of column names follows the skipped lines
  CapacitanceUnit unit = CapacitanceUnit::kFemtofarad;
  double scale = 1.0;          // file value * scale = value in `unit`
  bool normalised = false;     // values are normalised (lambda), not capacitances
  std::string time_column;     // header name of the time column ("" = by index or none)
  int time_index = 0;          // 1-based column of the time (0 = none or by name)
  double time_scale_s = 1.0;   // seconds per unit of the time column (1e-3 for ms)
  std::vector<std::string> ignore;  // header names of columns that are not data
  std::vector<LayoutPlane> planes;
  bool has_time() const { return !time_column.empty() || time_index > 0; }
};

// Reads and checks a layout file. Throws OptionError naming the file and key for a missing
// or unknown key, a wrong type or a value out of range.
ImportLayout load_import_layout(const std::string& path);

// Reads `file` with `layout` into a validated recording of `sensor` (planes in layout
// order). `options` gives the frame rate, segments, conditions and description, as for
// import_recording (its unit, delimiter, header and time-column fields are the layout's).
// `normalised_with` must be given if and only if layout.normalised (see above).
// Throws DataError naming file, line and column for malformed rows, OptionError for a
// layout that does not fit the file (a column it names is missing, a column it does not
// claim, a plane the sensor lacks).
data::Recording import_with_layout(const std::string& file, const ImportLayout& layout,
                                   const geometry::Sensor& sensor, const ImportOptions& options,
                                   const data::Calibration* normalised_with = nullptr);

}  // namespace ect::io
