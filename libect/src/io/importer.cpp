#include "ect/io/importer.hpp"

#include <algorithm>
#include <exception>
#include <cmath>
#include <map>
#include <mutex>
#include <set>

#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "ect/io/csv_importer.hpp"
#include "ect/version.hpp"

namespace ect::io {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<const CapacitanceImporter>> importers;
};

// Built-ins are added here rather than by static registrars, which a static
// library would drop when no symbol of their translation unit is referenced.
Registry& registry() {
  static Registry r;
  static std::once_flag once;
  std::call_once(once, [] { r.importers["csv"] = std::make_shared<CsvImporter>(); });
  return r;
}

}  // namespace

double farads_per(CapacitanceUnit unit) {
  switch (unit) {
    case CapacitanceUnit::kFarad: return 1.0;
    case CapacitanceUnit::kPicofarad: return 1e-12;
    case CapacitanceUnit::kFemtofarad: return 1e-15;
  }
  throw Error("internal: unknown capacitance unit");
}

void ImportOptions::validate() const {
  require(std::isfinite(rate_hz) && rate_hz >= 0.0, "import", "rate_hz", rate_hz,
          ">= 0 (0 = from the time column)");
  require(pair_count >= 0, "import", "pair_count", pair_count, ">= 0");
  require(delimiter == '\0' || delimiter == '\t' || delimiter == ';' || delimiter == ',' || delimiter == ' ',
          "import", "delimiter", std::string(1, delimiter), "one of tab, ';', ',', ' ' or auto-detect");
  require(decimal == '.' || decimal == ',', "import", "decimal", std::string(1, decimal), "'.' or ','");
  require(!(decimal == ',' && delimiter == ','), "import", "decimal", std::string(1, decimal),
          "a decimal comma needs another delimiter (semicolon, tab or space)");
}

void register_importer(std::shared_ptr<const CapacitanceImporter> importer) {
  if (!importer) throw Error("register_importer: null importer");
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  r.importers[importer->name()] = std::move(importer);
}

std::shared_ptr<const CapacitanceImporter> find_importer(const std::string& name) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  auto it = r.importers.find(name);
  if (it != r.importers.end()) return it->second;
  std::string names;
  for (const auto& [n, imp] : r.importers) names += (names.empty() ? "" : "|") + n;
  throw OptionError("import: importer = '" + name + "' is not one of " + names);
}

std::vector<std::string> importer_names() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [n, imp] : r.importers) names.push_back(n);
  return names;
}

data::Recording import_recording(const std::vector<std::string>& files, const std::vector<std::string>& plane_names,
                                 const geometry::Sensor& sensor, const ImportOptions& options) {
  options.validate();
  if (files.empty()) throw OptionError("import: no input files");
  std::vector<std::string> names = plane_names;
  std::string sensor_planes;
  for (const auto& p : sensor.planes) sensor_planes += (sensor_planes.empty() ? "" : ",") + p.name;
  if (names.empty()) {
    if (files.size() > sensor.planes.size())
      throw OptionError("import: " + std::to_string(files.size()) + " files but sensor " + sensor.name +
                        " has only " + std::to_string(sensor.planes.size()) + " planes (" + sensor_planes + ")");
    for (std::size_t i = 0; i < files.size(); ++i) names.push_back(sensor.planes[i].name);
  }
  if (names.size() != files.size())
    throw OptionError("import: " + std::to_string(files.size()) + " files but " + std::to_string(names.size()) +
                      " plane names; give one plane name per file, in file order");
  std::set<std::string> seen;
  for (const auto& n : names) {
    const bool known = std::any_of(sensor.planes.begin(), sensor.planes.end(), [&](const auto& p) { return p.name == n; });
    if (!known)
      throw OptionError("import: plane = '" + n + "' is not a plane of sensor " + sensor.name + " (" +
                        sensor_planes + ")");
    if (!seen.insert(n).second) throw OptionError("import: plane = '" + n + "' is given twice");
  }

  const auto importer = find_importer(options.importer);
  ImportOptions opts = options;
  opts.pair_count = sensor.pair_count();
  // One file per plane: the files are parsed (and hashed) concurrently, one thread each.
  // The first error in file order is the one reported, as in a serial read.
  const long nfile = static_cast<long>(files.size());
  std::vector<ImportedPlane> read(files.size());
  std::vector<std::string> hashes(files.size());
  std::vector<std::exception_ptr> failure(files.size());
#pragma omp parallel for schedule(dynamic, 1) if (nfile > 1)
  for (long i = 0; i < nfile; ++i) {
    const auto k = static_cast<std::size_t>(i);
    try {
      read[k] = importer->read(files[k], opts);
      hashes[k] = sha256_file_hex(files[k]);
    } catch (...) {
      failure[k] = std::current_exception();
    }
  }
  for (const auto& f : failure)
    if (f) std::rethrow_exception(f);
  std::vector<std::pair<std::string, ImportedPlane>> planes;
  std::string sources;
  for (std::size_t i = 0; i < files.size(); ++i) {
    planes.emplace_back(names[i], std::move(read[i]));
    sources += (sources.empty() ? "" : ", ") + files[i] + " (sha256 " + hashes[i] + ")";
  }
  std::string what = "importer " + importer->name() + ", units " + to_string(options.unit);
  std::vector<std::string> ignored;
  for (const auto& [n, p] : planes)
    for (const auto& c : p.ignored)
      if (std::find(ignored.begin(), ignored.end(), c) == ignored.end()) ignored.push_back(c);
  if (!ignored.empty()) {
    what += ", ignored columns";
    for (const auto& c : ignored) what += " '" + c + "'";
  }
  return assemble_recording(std::move(planes), files, sensor, options, what, sources);
}

data::Recording assemble_recording(std::vector<std::pair<std::string, ImportedPlane>> planes,
                                   const std::vector<std::string>& files, const geometry::Sensor& sensor,
                                   const ImportOptions& options, const std::string& importer,
                                   const std::string& sources) {
  if (planes.empty() || planes.size() != files.size()) throw Error("assemble_recording: one file per plane");
  data::Recording rec;
  rec.sensor_name = sensor.name;
  rec.sensor_sha256 = sensor.source_sha256;
  rec.electrode_count = sensor.electrode_count;
  rec.segments = options.segments;
  rec.conditions = options.conditions;
  rec.description = options.description;

  Eigen::VectorXd time;
  std::string time_file;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    ImportedPlane& plane = planes[i].second;
    const std::string& what = files[i];
    if (plane.capacitance.cols() == 0) throw DataError("import: file " + what + " has no frames");
    if (plane.capacitance.rows() != sensor.pair_count())
      throw DataError("import: file " + what + " has " + std::to_string(plane.capacitance.rows()) +
                      " pairs, sensor " + sensor.name + " has " + std::to_string(sensor.pair_count()));
    // Inter-electrode capacitances are positive; a negative one is an export with the
    // opposite sign convention or a broken channel, never a reading to image.
    for (Eigen::Index k = 0; k < plane.capacitance.cols(); ++k)
      for (Eigen::Index m = 0; m < plane.capacitance.rows(); ++m)
        if (plane.capacitance(m, k) < 0.0) {
          int a = 1, b = 2;
          for (Eigen::Index j = 0; j < m; ++j)
            if (++b > sensor.electrode_count) b = ++a + 1;
          throw DataError("import: file " + what + " frame " + std::to_string(k) + " pair (" + std::to_string(a) +
                          "," + std::to_string(b) + ") = " + ect::detail::to_text(plane.capacitance(m, k)) +
                          " F violates >= 0 (inter-electrode capacitances are positive: an export with the "
                          "opposite sign convention? negate it before importing)");
        }
    if (i > 0 && plane.capacitance.cols() != rec.planes.front().capacitance.cols())
      throw DataError("import: file " + what + " has " + std::to_string(plane.capacitance.cols()) +
                      " frames but " + files[0] + " has " + std::to_string(rec.planes.front().capacitance.cols()) +
                      "; all planes must have the same frames");
    if (plane.time_s.size() > 0) {
      if (time.size() == 0) {
        time = plane.time_s;
        time_file = files[i];
      } else {
        for (Eigen::Index k = 0; k < time.size(); ++k)
          if (std::abs(plane.time_s[k] - time[k]) > 1e-9)
            throw DataError("import: file " + what + " frame " + std::to_string(k) + " has time " +
                            ect::detail::to_text(plane.time_s[k]) + " s but " + time_file + " has " +
                            ect::detail::to_text(time[k]) + " s; planes must share one time axis");
      }
    }
    rec.planes.push_back({planes[i].first, std::move(plane.capacitance)});
  }

  const Eigen::Index frames = rec.planes.front().capacitance.cols();
  std::string rate_note;
  if (time.size() > 0) {
    const double mean_rate = frames > 1 ? (frames - 1) / (time[frames - 1] - time[0]) : 0.0;
    if (options.rate_hz > 0.0) {
      if (frames > 1 && std::abs(mean_rate - options.rate_hz) > 0.01 * options.rate_hz)
        throw DataError("import: rate_hz = " + ect::detail::to_text(options.rate_hz) +
                        " Hz differs by more than 1% from the mean rate of the time column of " + time_file +
                        " = " + ect::detail::to_text(mean_rate) + " Hz");
      rec.frame_rate_hz = options.rate_hz;
      rate_note = "frame rate given";
    } else if (frames > 1) {
      // Rounded to 1 uHz: times exported with a few decimals would otherwise
      // give rates like 99.99999999999999 Hz.
      rec.frame_rate_hz = std::round(mean_rate * 1e6) / 1e6;
      rate_note = "frame rate from the time column";
    } else {
      rec.frame_rate_hz = kDefaultFrameRateHz;
      rate_note = "frame rate assumed";
    }
    rec.time_s = time;
  } else {
    rec.frame_rate_hz = options.rate_hz > 0.0 ? options.rate_hz : kDefaultFrameRateHz;
    rate_note = options.rate_hz > 0.0 ? "frame rate given" : "frame rate assumed (no time column)";
    rec.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, static_cast<double>(frames - 1)) / rec.frame_rate_hz;
  }
  rec.provenance = !options.provenance.empty()
                       ? options.provenance
                       : "libect " + std::string(ect::kVersion) + " import (" + importer + ", " + rate_note + " " +
                             ect::detail::to_text(rec.frame_rate_hz) + " Hz) of " + sources;
  rec.validate("import of " + files[0]);
  return rec;
}

}  // namespace ect::io
