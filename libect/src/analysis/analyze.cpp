#include "ect/analysis/analyze.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "ect/analysis/format.hpp"
#include "ect/core/error.hpp"
#include "internal.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

namespace {
constexpr const char* kWhere = "analyze options";

void require_finite(double v, const char* field, const char* constraint, bool ok) {
  require(std::isfinite(v) && ok, kWhere, field, v, constraint);
}
}  // namespace

void AnalyzeOptions::validate() const {
  parse_time_window(window);
  require(segment.empty() || window.empty(), kWhere, "segment", segment,
          "not together with window = '" + window + "' (one window: seconds or a named segment)");
  for (double p : pressures_bar) require_finite(p, "pressures_bar", "> 0 (absolute pressure)", p > 0);
  require_finite(bin_width, "bin_width", "> 0", bin_width > 0);
  PdfOptions po;
  po.bin_width = bin_width;
  po.validate();  // the bin count of the nominal range
  require(rings >= 1, kWhere, "rings", rings, ">= 1");
  require(max_lag >= 1, kWhere, "max_lag", max_lag, ">= 1");
  require_finite(min_strength, "min_strength", "finite", true);
  require_finite(min_coefficient, "min_coefficient", "<= 1", min_coefficient <= 1.0);
  require_finite(sliding_s, "sliding_s", ">= 0 (0 = no sliding windows)", sliding_s >= 0);
  require_finite(sliding_step_s, "sliding_step_s", ">= 0 (0 = half the length)", sliding_step_s >= 0);
  if (plane_spacing_m) require_finite(*plane_spacing_m, "plane_spacing_m", "> 0", *plane_spacing_m > 0);
  require(!(!lower_plane.empty() && lower_plane == upper_plane), kWhere, "upper_plane", upper_plane,
          "!= lower_plane (two different planes)");
  require(segment_length >= 8, kWhere, "segment_length", segment_length, ">= 8");
  if (frame_s) require_finite(*frame_s, "frame_s", "finite", true);
  require_finite(slice_s, "slice_s", "> 0", slice_s > 0);
}

TimeWindow parse_time_window(const std::string& text) {
  TimeWindow w;
  if (text.empty()) return w;
  auto bad = [&] {
    return OptionError(std::string(kWhere) + ": window = '" + text +
                       "' violates the form begin:end in seconds (e.g. 30:90)");
  };
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw bad();
  auto side = [&](const std::string& s) -> std::optional<double> {
    if (s.empty()) return std::nullopt;
    try {
      std::size_t used = 0;
      const double v = std::stod(s, &used);
      if (used != s.size() || !std::isfinite(v)) throw bad();
      return v;
    } catch (const std::logic_error&) {  // stod: invalid_argument, out_of_range
      throw bad();
    }
  };
  w.begin_s = side(text.substr(0, colon));
  w.end_s = side(text.substr(colon + 1));
  return w;
}

namespace {
FrameWindow frame_window(const data::Tomogram& tomo, long frames, const TimeWindow& window) {
  if (!window.begin_s && !window.end_s) return {};
  if (frames == 0) throw DataError("window: the tomogram has no frames");
  const double first = frame_time(tomo, 0), last = frame_time(tomo, frames - 1);
  return detail_analysis::window_from_seconds(tomo, frames, window.begin_s.value_or(first),
                                              window.end_s.value_or(last + 1.0 / tomo.frame_rate_hz));
}
}  // namespace

FrameWindow frame_window(const data::Tomogram& tomo, const TimeWindow& window) {
  return frame_window(tomo, frame_count(tomo), window);
}

std::string file_label(const std::string& label) {
  std::string s;
  for (char c : label) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_') ? c : '_';
  return s.empty() ? "run" : s;
}

std::vector<RunSpec> plan_runs(const std::vector<std::string>& files, const AnalyzeOptions& options) {
  const std::string count = "== tomogram count = " + std::to_string(files.size());
  require(!files.empty(), "analyze", "tomogram count", files.size(), ">= 1");
  require(options.labels.empty() || options.labels.size() == files.size(), kWhere, "labels count",
          options.labels.size(), count);
  require(options.pressures_bar.empty() || options.pressures_bar.size() == files.size(), kWhere,
          "pressures_bar count", options.pressures_bar.size(), count);
  std::vector<RunSpec> runs;
  std::set<std::string> used;
  for (std::size_t i = 0; i < files.size(); ++i) {
    RunSpec r;
    r.file = files[i];
    r.label = options.labels.empty() ? std::filesystem::path(files[i]).stem().string() : options.labels[i];
    if (!options.pressures_bar.empty()) r.pressure_pa = options.pressures_bar[i] * 1e5;
    if (!used.insert(file_label(r.label)).second)
      throw OptionError("analyze: two runs share the label '" + r.label +
                        "' (outputs would collide); give one label per file (--label)");
    runs.push_back(std::move(r));
  }
  return runs;
}

RunPlan plan_run(const data::Tomogram& tomo, const RunSpec& spec, AnalysisKind kind, const AnalyzeOptions& options,
                 const geometry::Sensor* sensor) {
  check_tomogram(tomo, spec.file);
  return plan_run(data::InMemoryTomogramSource(tomo), spec, kind, options, sensor);
}

RunPlan plan_run(const data::TomogramSource& source, const RunSpec& spec, AnalysisKind kind,
                 const AnalyzeOptions& options, const geometry::Sensor* sensor) {
  const data::Tomogram& tomo = source.header();
  const long frames = source.frame_count();
  check_tomogram_header(tomo, frames, spec.file);
  RunPlan plan;
  RunOptions& ro = plan.run;
  if (!options.segment.empty()) {
    if (!tomo.has_segment(options.segment)) {
      std::string names;
      for (const auto& g : tomo.segments) names += (names.empty() ? "" : ", ") + g.name;
      throw DataError(spec.file + ": no segment '" + options.segment + "' (segments: " +
                      (names.empty() ? std::string("none; tomograms written before format_version 2 carry none")
                                     : names) +
                      ")");
    }
    const auto& g = tomo.segment(options.segment);
    ro.window.begin = g.begin;
    ro.window.end = g.end;
  } else {
    ro.window = frame_window(tomo, frames, parse_time_window(options.window));
  }
  ro.non_finite = options.non_finite;
  ro.planes = options.planes;
  ro.pdf.bin_width = options.bin_width;
  ro.pdf.packed_porosity = 1.0 - tomo.packing_fraction;
  ro.radial.ring_count = options.rings;
  ro.spectrum = includes(kind, AnalysisKind::kSpectrum);
  ro.spectra.welch.segment_length = options.segment_length;
  ro.spectra.quantity = options.quantity;
  VelocityOptions& vo = ro.velocity;
  vo.ccf.max_lag = options.max_lag;
  vo.ccf.fit = options.peak_fit;
  vo.ccf.peak_on = options.peak_on;
  vo.ccf.min_strength = options.min_strength;
  vo.ccf.min_coefficient = options.min_coefficient;
  vo.sliding_length = std::lround(options.sliding_s * tomo.frame_rate_hz);
  vo.sliding_step = std::lround(options.sliding_step_s * tomo.frame_rate_hz);
  vo.region = options.region;
  vo.ring_count = options.rings;

  if (includes(kind, AnalysisKind::kVelocity)) {
    const bool needed = kind == AnalysisKind::kVelocity;
    if (tomo.planes.size() < 2) {
      if (needed)
        throw DataError(spec.file + ": twin-plane velocity needs two planes; the tomogram has " +
                        std::to_string(tomo.planes.size()) + " plane (" + tomo.planes.front().name + ")");
      plan.notes.push_back(spec.label + ": velocity skipped (single-plane tomogram)");
    } else {
      ro.lower_plane = options.lower_plane.empty() ? tomo.planes[0].name : options.lower_plane;
      ro.upper_plane = options.upper_plane.empty() ? tomo.planes[1].name : options.upper_plane;
      if (options.plane_spacing_m) {
        ro.plane_spacing_m = *options.plane_spacing_m;
      } else if (sensor) {
        if (!tomo.sensor_name.empty() && sensor->name != tomo.sensor_name)
          throw DataError(spec.file + ": tomogram was made with sensor '" + tomo.sensor_name + "', the sensor " +
                          (sensor->source.empty() ? std::string("given") : sensor->source) + " describes '" +
                          sensor->name + "'");
        ro.plane_spacing_m = plane_spacing(*sensor, ro.lower_plane, ro.upper_plane);
      } else if (tomo.sensor) {
        ro.plane_spacing_m = plane_spacing(*tomo.sensor, ro.lower_plane, ro.upper_plane);
      } else if (needed) {
        throw OptionError("velocity needs the plane spacing: give the sensor (--sensor SENSOR.toml; the tomogram "
                          "stores only the sensor name '" + tomo.sensor_name + "', being of format_version 1) or "
                          "plane_spacing_m (--plane-spacing-m)");
      } else {
        plan.notes.push_back(spec.label + ": velocity skipped (no --sensor or --plane-spacing-m, and no sensor in the "
                                          "tomogram)");
      }
    }
  }
  return plan;
}

namespace {

// The frame nearest `t_s`; OptionError if it is more than one frame period away.
long frame_near(const data::Tomogram& tomo, long frames, double t_s) {
  long frame = -1;
  double best = std::numeric_limits<double>::infinity();
  for (long f = 0; f < frames; ++f) {
    const double d = std::abs(frame_time(tomo, f) - t_s);
    if (d < best) {
      best = d;
      frame = f;
    }
  }
  if (!(best <= 1.0 / tomo.frame_rate_hz))
    throw OptionError(std::string(kWhere) + ": frame_s = " + csv_number(t_s) +
                      " violates within one frame period of the tomogram's frame times [" +
                      csv_number(frame_time(tomo, 0)) + ", " + csv_number(frame_time(tomo, frames - 1)) + "] s");
  return frame;
}

// What a plane's pictures collect during the pass.
struct PictureWork {
  std::size_t index;                      // into the header's planes
  PlanePicture pic;
  std::optional<SeriesAccumulator> series;  // plane porosity, for the frame of the biggest bubble
};

}  // namespace

RunReport analyse_source(data::TomogramSource& source, const RunSpec& spec, AnalysisKind kind,
                         const AnalyzeOptions& options, const geometry::Sensor* sensor, std::vector<std::string>& notes,
                         long block_frames) {
  RunPlan plan = plan_run(source, spec, kind, options, sensor);
  const data::Tomogram& tomo = source.header();
  const long frames = source.frame_count();
  const ResolvedWindow w = resolve_window(frames, plan.run.window, spec.file);
  const int n = tomo.grid_size;
  const double fr = tomo.frame_rate_hz;
  // Pictures (kAll): one per analysed plane, in the tomogram's plane order.
  std::vector<PictureWork> pictures;
  if (kind == AnalysisKind::kAll) {
    const std::vector<int> pixels = masked_pixels(tomo);
    for (std::size_t i = 0; i < tomo.planes.size(); ++i) {
      const std::string& name = tomo.planes[i].name;
      const auto& planes = plan.run.planes;
      if (!planes.empty() && std::find(planes.begin(), planes.end(), name) == planes.end()) continue;
      PictureWork pw{i, {}, std::nullopt};
      pw.pic.plane = name;
      if (options.frame_s)
        pw.pic.frame = frame_near(tomo, frames, *options.frame_s);  // before the pass: a bad time fails fast
      else
        pw.series.emplace(name, Quantity::kPorosity, pixels, plan.run.non_finite, w.size());
      pw.pic.slice_begin = w.begin;
      pw.pic.slice_end = std::min(w.end, w.begin + std::max(1L, std::lround(options.slice_s * fr)));
      pw.pic.slice.resize(n, pw.pic.slice_end - pw.pic.slice_begin);
      pictures.push_back(std::move(pw));
    }
  }
  // The pictures' series and slice rows (pixel (row n/2, col) of each frame) from the pass.
  const BlockCallback collect = [&](std::size_t plane, long first, const Eigen::Ref<const Eigen::MatrixXf>&,
                                    const Eigen::Ref<const Eigen::MatrixXf>& porosity) {
    for (auto& pw : pictures) {
      if (pw.index != plane) continue;
      if (pw.series) pw.series->add(porosity, first);
      PlanePicture& pic = pw.pic;
      const long lo = std::max(first, pic.slice_begin), hi = std::min(first + porosity.cols(), pic.slice_end);
      const int row = n / 2;
      for (long f = lo; f < hi; ++f)
        for (int col = 0; col < n; ++col) pic.slice(col, f - pic.slice_begin) = porosity(row * n + col, f - first);
    }
  };

  RunReport r;
  r.spec = spec;
  r.pressure_pa = spec.pressure_pa.value_or(tomo.pressure_pa);
  r.analysis = analyse_run(source, spec.label, r.pressure_pa, plan.run, block_frames,
                           pictures.empty() ? BlockCallback{} : collect);
  for (auto& rp : r.analysis.radial) rp.mean_image.resize(0);  // not reported; keeps the series small
  r.sensor_name = tomo.sensor_name;
  r.frames = frames;
  r.frame_rate_hz = fr;
  r.window = w;
  r.window_begin_s = frame_time(tomo, r.window.begin);
  r.window_end_s = frame_time(tomo, r.window.end - 1) + 1.0 / fr;
  r.grid_size = n;
  r.mask = tomo.mask;
  r.packing_fraction = tomo.packing_fraction;
  for (auto& pw : pictures) {
    PlanePicture& pic = pw.pic;
    if (pw.series) {  // the frame with the highest plane-averaged porosity: the biggest bubble
      const PlaneSeries s = pw.series->finish();
      Eigen::Index k = 0;
      s.values.maxCoeff(&k);
      pic.frame = w.begin + k;
    }
    pic.frame_time_s = frame_time(tomo, pic.frame);
    const data::PlaneBlock one = source.frames(pw.index, pic.frame, pic.frame + 1);  // read again, alone
    pic.frame_porosity.assign(one.porosity, one.porosity + static_cast<std::ptrdiff_t>(n) * n);
    pic.slice_begin_s = frame_time(tomo, pic.slice_begin);
    pic.slice_end_s = frame_time(tomo, pic.slice_end - 1) + 1.0 / fr;
    r.pictures.push_back(std::move(pic));
  }
  if (r.analysis.velocity && r.analysis.velocity->region == CcfRegion::kRing)
    r.velocity_ring_radius = RingPartition(n, tomo.mask, plan.run.velocity.ring_count).mean_radius();
  notes.insert(notes.end(), plan.notes.begin(), plan.notes.end());
  return r;
}

RunReport analyse_tomogram(const data::Tomogram& tomo, const RunSpec& spec, AnalysisKind kind,
                           const AnalyzeOptions& options, const geometry::Sensor* sensor,
                           std::vector<std::string>& notes) {
  check_tomogram(tomo, spec.file);
  data::InMemoryTomogramSource source(tomo);
  return analyse_source(source, spec, kind, options, sensor, notes, std::max(1L, frame_count(tomo)));
}

AnalysisReport analyse_sources(AnalysisKind kind, const AnalyzeOptions& options, const std::vector<std::string>& files,
                               const SourceOpener& open, const geometry::Sensor* sensor, long block_frames) {
  options.validate();
  const std::vector<RunSpec> specs = plan_runs(files, options);
  AnalysisReport report;
  report.kind = kind;
  report.options = options;
  auto electrodes = [&](const geometry::Sensor& s) {
    report.electrode_angles_rad.clear();
    for (int k = 0; k < s.electrode_count; ++k) report.electrode_angles_rad.push_back(s.electrode_angle(k));
    report.electrode_span_rad = s.electrode_span_rad;
  };
  if (sensor) {
    report.pipe_radius_m = sensor->pipe_inner_radius_m;
    electrodes(*sensor);
  }
  for (const auto& spec : specs) {
    const std::unique_ptr<data::TomogramSource> source = open(spec);
    const data::Tomogram& tomo = source->header();
    if (!report.pipe_radius_m && tomo.sensor) {
      report.pipe_radius_m = tomo.sensor->pipe_inner_radius_m;
      electrodes(*tomo.sensor);
    }
    report.runs.push_back(analyse_source(*source, spec, kind, options, sensor, report.notes, block_frames));
  }
  // Planes analysed in every run, in the first run's order.
  std::vector<RunAnalysis> runs;
  for (const auto& r : report.runs) runs.push_back(r.analysis);
  for (const auto& p : runs.front().pdfs) {
    const bool everywhere = std::all_of(runs.begin(), runs.end(), [&](const RunAnalysis& r) {
      return std::any_of(r.pdfs.begin(), r.pdfs.end(), [&](const PorosityPdf& q) { return q.plane == p.plane; });
    });
    if (everywhere) report.series.push_back(compare_runs(runs, p.plane));
  }
  return report;
}

AnalysisReport analyse(AnalysisKind kind, const AnalyzeOptions& options, const std::vector<std::string>& files,
                       const TomogramLoader& load, const geometry::Sensor* sensor) {
  // One block per run: the analyses read the tomogram in place.
  const SourceOpener open = [&](const RunSpec& spec) -> std::unique_ptr<data::TomogramSource> {
    data::Tomogram tomo = load(spec);
    check_tomogram(tomo, spec.file);
    return std::make_unique<data::InMemoryTomogramSource>(std::move(tomo));
  };
  return analyse_sources(kind, options, files, open, sensor, std::numeric_limits<long>::max());
}

nlohmann::json to_json(const RunReport& r, AnalysisKind kind) {
  using nlohmann::json;
  const RunAnalysis& a = r.analysis;
  json j = {{"label", r.spec.label},
            {"file", r.spec.file},
            {"pressure_bar", r.pressure_pa / 1e5},
            {"sensor", r.sensor_name},
            {"frames", r.frames},
            {"frame_rate_hz", r.frame_rate_hz}};
  j["window_frames"] = {r.window.begin, r.window.end};
  j["window_s"] = {r.window_begin_s, r.window_end_s};
  j["planes"] = json::array();
  for (const auto& p : a.pdfs) j["planes"].push_back(p.plane);
  if (includes(kind, AnalysisKind::kPdf))
    for (const auto& p : a.pdfs) j["pdf"].push_back(to_json(p));
  if (includes(kind, AnalysisKind::kRadial))
    for (const auto& p : a.radial) j["radial"].push_back(to_json(p));
  if (includes(kind, AnalysisKind::kFluctuation) || includes(kind, AnalysisKind::kPdf))
    for (const auto& f : a.fluctuation) j["fluctuation"].push_back(to_json(f));
  if (includes(kind, AnalysisKind::kSpectrum))
    for (const auto& s : a.spectra) j["spectrum"].push_back(to_json(s));
  if (includes(kind, AnalysisKind::kVelocity)) j["velocity"] = a.velocity ? to_json(*a.velocity) : json(nullptr);
  for (const auto& p : r.pictures)
    j["pictures"].push_back({{"plane", p.plane}, {"frame", p.frame}, {"slice_frames", {p.slice_begin, p.slice_end}}});
  return j;
}

nlohmann::json to_json(const AnalysisReport& report) {
  using nlohmann::json;
  json j;
  j["command"] = "analyze " + to_string(report.kind);
  j["runs"] = json::array();
  for (const auto& r : report.runs) j["runs"].push_back(to_json(r, report.kind));
  json series;  // null when no plane is common to all runs
  for (const auto& c : report.series) {
    json rows = json::array();
    for (const auto& row : c.rows) rows.push_back(to_json(row));
    series[c.plane] = rows;
  }
  j["series"] = series;
  j["notes"] = report.notes;
  return j;
}

std::string summary_text(const AnalysisReport& report) {
  std::ostringstream os;
  auto rounded = [](double v, double scale) { return csv_number(std::round(v * scale) / scale); };
  for (const auto& run : report.runs) {
    const RunAnalysis& r = run.analysis;
    os << r.label << " (" << r.pressure_pa / 1e5 << " bar)\n";
    for (std::size_t k = 0; k < r.pdfs.size(); ++k) {
      const auto& p = r.pdfs[k];
      const auto& f = r.fluctuation[k];
      os << "  plane " << p.plane << ": gas fraction " << rounded(p.mean, 1e4) << ", std porosity "
         << rounded(f.std_porosity, 1e5) << ", std permittivity " << rounded(f.std_permittivity, 1e5)
         << ", above 1: " << csv_number(std::round(p.fraction_above_one * 1e4) / 100) << "%, frames "
         << p.frames_used << " (skipped " << p.frames_skipped << ")\n";
    }
    if (r.velocity) {
      const auto& o = r.velocity->overall;
      os << "  velocity " << r.velocity->lower_plane << "->" << r.velocity->upper_plane << ": ";
      if (o.valid)
        os << rounded(o.velocity_m_s, 1e4) << " m/s (delay " << csv_number(o.peak_lag) << " frames, CS "
           << csv_number(o.strength) << ")\n";
      else
        os << "not valid: " << o.flag << "\n";
    }
    for (const auto& s : r.spectra) os << "  spectrum " << s.plane << ": peak " << csv_number(s.spectrum.peak_frequency_hz) << " Hz\n";
  }
  for (const auto& n : report.notes) os << "note: " << n << "\n";
  return os.str();
}

}  // namespace ect::analysis
