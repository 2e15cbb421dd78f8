#pragma once
// Validation of any libect file against its schema (data-schema/*.md), for
// `ect check`. Unlike the readers, which stop at the first violation, the
// checker lists every structural problem it finds (missing attributes, wrong
// attribute types, missing datasets, /time not a dimension scale, time scale not
// attached), then runs the kind's reader for the semantic checks (shapes, pair
// order, value constraints) and adds kind-specific data checks (tomogram pixels
// outside the mask must be NaN, parameters must be valid JSON; simulation files: the
// reader's field, series and particle checks, scene hash and summary JSON).
#include <nlohmann/json.hpp>
#include <limits>
#include <string>
#include <vector>

#include "ect/data/recording.hpp"
#include "ect/io/formats.hpp"

namespace ect::io {

// What the file holds (fields that do not apply to its kind stay 0 / empty).
struct CheckSummary {
  std::string format;
  int format_version = 0;
  std::string toolkit_version;
  std::string created;
  std::string sensor_name;
  std::string sensor_sha256;
  int electrode_count = 0;
  int pair_count = 0;
  std::vector<std::string> planes;
  long frames = 0;
  double frame_rate_hz = 0.0;
  double duration_s = 0.0;            // last minus first frame time [s]
  std::vector<data::Segment> segments;
  int grid_size = 0;
  int mask_pixels = 0;
  long nonfinite_values = 0;          // NaN/inf in data (tomograms: inside the mask only)
  long flagged_frames = 0;            // tomograms: frames with non-zero frame_flags, all planes
  // Sensitivity files: the FD solve ("single" or "extrapolated"; spacing / refinement of the
  // (finest) mesh [m]) and,
  // for extrapolated files, the stored estimate of the relative capacitance error (else NaN).
  std::string solver_mode;
  double solver_spacing_m = 0.0;
  double estimated_error = std::numeric_limits<double>::quiet_NaN();
  // Simulation files (frames, frame_rate_hz = 1 / frame_interval_s and duration_s above
  // describe the porosity frames).
  std::string model;                  // "dpm" | "tfm"
  std::string scene_hash;             // FNV-1a 64 of the stored scene text
  std::vector<long> cells;            // nx, ny, nz
  long pressure_samples = 0;
  long bed_height_samples = 0;
  long particle_snapshots = 0;
  long particle_rows = 0;             // particles summed over the snapshots
};

struct CheckReport {
  std::string path;
  FileKind kind = FileKind::kUnknown;
  bool ok = false;                    // true iff problems is empty
  bool damaged = false;               // a read failed HDF5's checksums or structure checks
  std::vector<std::string> problems;  // schema violations: consumers will reject the file
  std::vector<std::string> warnings;  // valid but suspicious (e.g. rate disagrees with /time)
  CheckSummary summary;
};

// Checks `path`. Throws ect::DataError only if the file cannot be opened at all
// (missing, not HDF5; DamagedFileError if HDF5 refuses its superblock, e.g. truncated);
// everything else is reported, damage found after opening with damaged = true. Files written without checksums (before libect wrote them) get a
// warning, since damage to them can go unnoticed.
CheckReport check_file(const std::string& path);

// {"path", "kind", "ok", "problems": [...], "warnings": [...], "summary": {...}}
nlohmann::json to_json(const CheckReport& report);
// Human-readable multi-line report (what `ect check` prints).
std::string to_text(const CheckReport& report);

}  // namespace ect::io
