#include "ect/comparison/compare.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ect/analysis/analyze.hpp"
#include "ect/analysis/format.hpp"
#include "ect/analysis/window.hpp"
#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"
#include "ect/io/tomogram_file.hpp"

namespace ect::comparison {

namespace fs = std::filesystem;
namespace ea = ect::analysis;
using ea::csv_number;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
std::string text(double v) { return detail::to_text(v); }

// Frames of a tomogram with begin <= t < end.
ea::FrameWindow frames_in(const data::Tomogram& t, double begin_s, double end_s, long& first, long& last) {
  const long n = ea::frame_count(t);
  first = n;
  last = 0;
  for (long k = 0; k < n; ++k) {
    const double tk = ea::frame_time(t, k);
    if (tk >= begin_s && tk < end_s) {
      first = std::min(first, k);
      last = std::max(last, k + 1);
    }
  }
  return {first, last};
}

std::string time_range(const data::Tomogram& t) {
  const long n = ea::frame_count(t);
  if (n == 0) return "no frames";
  return "[" + text(ea::frame_time(t, 0)) + ", " + text(ea::frame_time(t, n - 1)) + "] s";
}

void write_text_atomic(const fs::path& path, const std::string& s) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path.string() + ": cannot open for writing");
    out << s;
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error(path.string() + ": write failed");
    }
  }
  fs::rename(tmp, path);
}

}  // namespace

void CompareOptions::validate() const {
  simulation.validate();
  features.validate();
  if (velocity) velocity_options.validate();
  parse_range(tomogram_window, "compare options", "tomogram_window");
  require(time_axis == TimeAxis::kIndependent || tomogram_window.empty(), "compare options", "tomogram_window",
          "'" + tomogram_window + "'",
          "empty unless time_axis = independent (with a shared axis the simulation window applies)");
}

const SourcePdf& PlaneComparison::pdf(const std::string& source) const {
  for (const auto& p : pdfs)
    if (p.source == source) return p;
  throw Error("plane " + plane + ": no " + source + " PDF");
}

ComparisonReport compare(const data::Tomogram& tomo, const io::SimulationFile& sim, const data::Tomogram* truth,
                         const CompareOptions& o, const std::string& tomogram_name, const std::string& simulation_name) {
  o.validate();
  ea::check_tomogram(tomo, tomogram_name);
  if (truth) ea::check_tomogram(*truth, "truth tomogram");
  ComparisonReport r;
  r.options = o;
  r.tomogram_file = tomogram_name;
  r.simulation_file = simulation_name;
  r.simulation = simulation_porosity_pdf(sim, o.simulation, simulation_name);
  r.simulation_features = pdf_features(r.simulation.pdf, o.features);
  const SimulationSelection& sel = r.simulation.selection;
  const double sim_begin = sim.frame_time_s[sel.frame_begin];
  const double sim_end = sim.frame_time_s[sel.frame_end - 1] + sim.header.frame_interval_s;
  r.pressure_drop = pressure_drop_stats(sim, sim_begin, sim_end);

  // The tomogram window.
  double begin_s = -std::numeric_limits<double>::infinity(), end_s = std::numeric_limits<double>::infinity();
  if (o.time_axis == TimeAxis::kShared) {
    begin_s = sim_begin;
    end_s = sim_end;
  } else {
    const Range w = parse_range(o.tomogram_window, "compare options", "tomogram_window");
    if (w.lo) begin_s = *w.lo;
    if (w.hi) end_s = *w.hi;
  }
  long first = 0, last = 0;
  frames_in(tomo, begin_s, end_s, first, last);
  if (last <= first) {
    if (o.time_axis == TimeAxis::kShared)
      throw DataError(tomogram_name + ": frames at " + time_range(tomo) + " do not overlap the simulation window [" +
                      text(sim_begin) + ", " + text(sim_end) + ") s of " + simulation_name +
                      "; for a measured tomogram use time_axis = independent (--time-axis independent)");
    throw OptionError(tomogram_name + ": tomogram_window = '" + o.tomogram_window + "' holds no frame of " +
                      time_range(tomo));
  }
  r.tomogram_frame_begin = first;
  r.tomogram_frame_end = last;
  r.tomogram_window_begin_s = ea::frame_time(tomo, first);
  r.tomogram_window_end_s =
      ea::frame_time(tomo, last - 1) + (tomo.frame_rate_hz > 0 ? 1.0 / tomo.frame_rate_hz : 0.0);
  long truth_first = first;
  if (truth) {
    // The truth holds the same frames of the same simulation at pixel resolution, found by time: a
    // synthetic recording's tomogram has packed segments before them, its truth only these frames.
    const long n = ea::frame_count(*truth);
    const double t0 = ea::frame_time(tomo, first);
    auto same_time = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); };
    truth_first = -1;
    for (long k = 0; k < n && truth_first < 0; ++k)
      if (same_time(ea::frame_time(*truth, k), t0)) truth_first = k;
    if (truth_first < 0 || truth_first + (last - first) > n)
      throw DataError("truth tomogram: " + std::to_string(n) + " frames at " + time_range(*truth) +
                      " do not cover the tomogram's window, frames [" + std::to_string(first) + ", " +
                      std::to_string(last) + ") at " + text(t0) + " s on");
    for (long k : {first, last - 1})
      if (!same_time(ea::frame_time(*truth, truth_first + k - first), ea::frame_time(tomo, k)))
        throw DataError("truth tomogram: frame " + std::to_string(truth_first + k - first) + " at " +
                        text(ea::frame_time(*truth, truth_first + k - first)) + " s, the tomogram's frame " +
                        std::to_string(k) + " at " + text(ea::frame_time(tomo, k)) +
                        " s: the two must share the time axis");
  }

  std::vector<std::string> planes = o.planes;
  if (planes.empty())
    for (const auto& p : tomo.planes) planes.push_back(p.name);
  for (const auto& name : planes) {
    bool found = false;
    std::string names;
    for (const auto& p : tomo.planes) {
      found = found || p.name == name;
      names += (names.empty() ? "" : ", ") + p.name;
    }
    if (!found) throw OptionError(tomogram_name + ": planes = '" + name + "' is not a plane of the tomogram (" + names + ")");
    if (truth) {
      bool t = false;
      for (const auto& p : truth->planes) t = t || p.name == name;
      if (!t) throw DataError("truth tomogram: has no plane '" + name + "' of the tomogram");
    }
  }

  ea::PdfOptions po;
  po.bin_width = o.simulation.bin_width;
  po.packed_porosity = o.simulation.packed_porosity;
  po.window = {first, last};
  po.non_finite = o.non_finite;
  ea::FluctuationOptions fo;
  fo.window = {first, last};
  fo.non_finite = o.non_finite;
  for (const auto& name : planes) {
    PlaneComparison pc;
    pc.plane = name;
    pc.pdfs.push_back({"simulation", r.simulation.pdf, r.simulation_features});
    if (truth) {
      ea::PdfOptions tpo = po;
      tpo.window = {truth_first, truth_first + (last - first)};
      ea::FluctuationOptions tfo = fo;
      tfo.window = tpo.window;
      ea::PorosityPdf p = ea::porosity_pdf(*truth, name, tpo);
      pc.pdfs.push_back({"truth", p, pdf_features(p, o.features)});
      pc.truth_fluctuation = ea::plane_fluctuation(*truth, name, tfo);
    }
    ea::PorosityPdf p = ea::porosity_pdf(tomo, name, po);
    pc.pdfs.push_back({"tomogram", p, pdf_features(p, o.features)});
    pc.tomogram_fluctuation = ea::plane_fluctuation(tomo, name, fo);
    for (std::size_t i = 0; i < pc.pdfs.size(); ++i)
      for (std::size_t j = i + 1; j < pc.pdfs.size(); ++j)
        pc.distances.push_back({pc.pdfs[i].source, pc.pdfs[j].source, pdf_distances(pc.pdfs[i].pdf, pc.pdfs[j].pdf)});
    r.planes.push_back(std::move(pc));
  }
  if (o.velocity) {
    int with_height = 0;
    if (tomo.sensor)
      for (const auto& p : tomo.planes)
        for (const auto& sp : tomo.sensor->planes) with_height += sp.name == p.name;
    if (with_height < 2)
      r.velocity_skipped = tomo.sensor ? "the tomogram has fewer than two planes"
                                       : "the tomogram has no sensor group (plane heights; format_version 1)";
    else
      r.velocity = compare_velocity(tomo, first, last, sim, sel.frame_begin, sel.frame_end, truth, truth_first,
                                    o.velocity_options);
  }
  return r;
}

ComparisonReport compare(const std::string& tomogram_arg, const std::string& simulation_arg,
                         const std::string& truth_path, const CompareOptions& options) {
  options.validate();
  // The two inputs may come in either order: the kinds decide which is which.
  std::string tomogram_path = tomogram_arg, simulation_path = simulation_arg;
  const io::FileKind ka = io::detect_file_kind(tomogram_arg), kb = io::detect_file_kind(simulation_arg);
  if (ka == io::FileKind::kSimulation && kb == io::FileKind::kTomogram) std::swap(tomogram_path, simulation_path);
  else {
    if (ka != io::FileKind::kTomogram)
      throw DataError(tomogram_arg + ": is a " + io::to_string(ka) + " file; compare needs a tomogram file (" +
                      io::format_name(io::FileKind::kTomogram) + ") and a simulation file");
    if (kb != io::FileKind::kSimulation)
      throw DataError(simulation_arg + ": is a " + io::to_string(kb) + " file; compare needs a simulation file (" +
                      io::format_name(io::FileKind::kSimulation) + ")");
  }
  if (!truth_path.empty() && io::detect_file_kind(truth_path) != io::FileKind::kTomogram)
    throw DataError(truth_path + ": is a " + io::to_string(io::detect_file_kind(truth_path)) +
                    " file; the truth must be a tomogram file");
  // The simulation is read whole (the comparison needs its window's frames and its
  // series); the particle snapshots are not used and not read.
  io::SimulationFile sim = io::read_simulation_header(simulation_path);
  const SimulationSelection sel = select_simulation(sim, options.simulation, simulation_path);
  sim.porosity = io::read_porosity_frames(simulation_path, sel.frame_begin, sel.frame_end);
  sim.frame_time_s = Eigen::VectorXd(sim.frame_time_s.segment(sel.frame_begin, sel.frames()));
  const data::Tomogram tomo = io::read_tomogram(tomogram_path);
  std::optional<data::Tomogram> truth;
  if (!truth_path.empty()) truth = io::read_tomogram(truth_path);
  ComparisonReport r = compare(tomo, sim, truth ? &*truth : nullptr, options, tomogram_path, simulation_path);
  r.simulation.selection = sel;  // frame numbers of the file
  r.truth_file = truth_path;
  return r;
}

// ------------------------------------------------------------------ outputs

namespace {

nlohmann::json pdf_json(const SourcePdf& s) {
  nlohmann::json j = ea::to_json(s.pdf);
  j["source"] = s.source;
  j["features"] = to_json(s.features);
  return j;
}

nlohmann::json fluct_json(const ea::PlaneFluctuation& f) {
  return {{"mean_porosity", num(f.mean_porosity)}, {"std_porosity", num(f.std_porosity)},
          {"frames_used", f.frames_used}, {"frames_skipped", f.frames_skipped}};
}

}  // namespace

nlohmann::json to_json(const ComparisonReport& r) {
  const SimulationPdf& s = r.simulation;
  const CompareOptions& o = r.options;
  nlohmann::json sens = nlohmann::json::array();
  for (const auto& e : s.sensitivity)
    sens.push_back({{"solids_quantile", e.solids_quantile},
                    {"mean_bed_height_m", num(e.mean_bed_height_m)},
                    {"mean_porosity", num(e.pdf.mean)},
                    {"emulsion_peak", num(pdf_features(e.pdf, o.features).emulsion_peak)},
                    {"l1_to_main", num(e.l1_to_main)},
                    {"wasserstein1_to_main", num(e.wasserstein1_to_main)}});
  nlohmann::json planes = nlohmann::json::array();
  for (const auto& p : r.planes) {
    nlohmann::json pdfs = nlohmann::json::array(), dist = nlohmann::json::array();
    for (const auto& x : p.pdfs) pdfs.push_back(pdf_json(x));
    for (const auto& d : p.distances) {
      nlohmann::json j = to_json(d.distances);
      j["a"] = d.a;
      j["b"] = d.b;
      dist.push_back(j);
    }
    nlohmann::json j = {{"plane", p.plane}, {"pdfs", pdfs}, {"distances", dist},
                        {"tomogram_fluctuation", fluct_json(p.tomogram_fluctuation)}};
    j["truth_fluctuation"] = p.truth_fluctuation ? fluct_json(*p.truth_fluctuation) : nlohmann::json(nullptr);
    planes.push_back(j);
  }
  const auto& sel = s.selection;
  return {
      {"tomogram_file", r.tomogram_file},
      {"simulation_file", r.simulation_file},
      {"truth_file", r.truth_file},
      {"options",
       {{"window", o.simulation.window},
        {"slab", o.simulation.slab},
        {"relative_slab", o.simulation.relative_slab},
        {"bed_cut", o.simulation.bed_cut},
        {"bed_height", to_string(o.simulation.bed_height)},
        {"solids_quantile", o.simulation.solids_quantile},
        {"bin_width", o.simulation.bin_width},
        {"packed_porosity", o.simulation.packed_porosity},
        {"planes", o.planes},
        {"min_prominence", o.features.min_prominence},
        {"time_axis", to_string(o.time_axis)},
        {"tomogram_window", o.tomogram_window},
        {"non_finite", ea::to_string(o.non_finite)},
        {"velocity", o.velocity},
        {"length_scale", num(o.velocity_options.length_scale)}}},
      {"simulation",
       {{"window_rule", sel.window_rule},
        {"window_s", {num(sel.window_begin_s), num(sel.window_end_s)}},
        {"frames", {sel.frame_begin, sel.frame_end}},
        {"slab_m", {sel.slab_lo_m, sel.slab_hi_m}},
        {"bed_height_rule", s.bed_height_rule},
        {"mean_bed_height_m", num(s.mean_bed_height_m)},
        {"cells_per_frame", num(s.cells_per_frame)},
        {"slab_mean_porosity", num(s.slab_mean_porosity)},
        {"slab_std_porosity", num(s.slab_std_porosity)},
        {"pdf", pdf_json({"simulation", s.pdf, r.simulation_features})},
        {"bed_height_sensitivity", sens},
        {"pressure_drop",
         {{"mean_pa", num(r.pressure_drop.mean_pa)},
          {"std_pa", num(r.pressure_drop.std_pa)},
          {"samples", r.pressure_drop.samples},
          {"note", "std of p_bottom - p_top [Pa] (thesis Fig. 7.4); a different quantity from the plane-average "
                   "porosity std [-] (Fig. 7.5): compare trends, not numbers"}}}}},
      {"tomogram",
       {{"frames", {r.tomogram_frame_begin, r.tomogram_frame_end}},
        {"window_s", {num(r.tomogram_window_begin_s), num(r.tomogram_window_end_s)}}}},
      {"planes", planes},
      {"velocity", r.velocity ? to_json(*r.velocity) : nlohmann::json(nullptr)},
      {"velocity_skipped", r.velocity_skipped},
  };
}

std::string pdf_csv(const ComparisonReport& r) {
  std::ostringstream os;
  os << "plane,source,bin_lower,bin_centre,density\n";
  for (const auto& p : r.planes)
    for (const auto& s : p.pdfs)
      for (int k = 0; k < s.pdf.bin_count(); ++k)
        os << p.plane << ',' << s.source << ',' << csv_number(s.pdf.lower_edge + k * s.pdf.bin_width) << ','
           << csv_number(s.pdf.bin_centre(k)) << ',' << csv_number(s.pdf.density[k]) << '\n';
  return os.str();
}

std::string features_csv(const ComparisonReport& r) {
  std::ostringstream os;
  os << "plane,source,emulsion_peak,emulsion_height,bubble_peak_present,bubble_peak,bubble_prominence,"
        "bubble_prominence_ratio,fraction_above_one,fraction_below_packed,mean,variance,std_plane_porosity\n";
  for (const auto& p : r.planes)
    for (const auto& s : p.pdfs) {
      const PdfFeatures& f = s.features;
      double fl = kNaN;
      if (s.source == "simulation") fl = r.simulation.slab_std_porosity;
      if (s.source == "tomogram") fl = p.tomogram_fluctuation.std_porosity;
      if (s.source == "truth" && p.truth_fluctuation) fl = p.truth_fluctuation->std_porosity;
      os << p.plane << ',' << s.source << ',' << csv_number(f.emulsion_peak) << ',' << csv_number(f.emulsion_height)
         << ',' << (f.bubble_peak_present ? 1 : 0) << ',' << csv_number(f.bubble_peak) << ','
         << csv_number(f.bubble_prominence) << ',' << csv_number(f.bubble_prominence_ratio) << ','
         << csv_number(f.fraction_above_one) << ',' << csv_number(f.fraction_below_packed) << ','
         << csv_number(f.mean) << ',' << csv_number(f.variance) << ',' << csv_number(fl) << '\n';
    }
  return os.str();
}

std::string distances_csv(const ComparisonReport& r) {
  std::ostringstream os;
  os << "plane,a,b,l1,hellinger,wasserstein1\n";
  for (const auto& p : r.planes)
    for (const auto& d : p.distances)
      os << p.plane << ',' << d.a << ',' << d.b << ',' << csv_number(d.distances.l1) << ','
         << csv_number(d.distances.hellinger) << ',' << csv_number(d.distances.wasserstein1) << '\n';
  return os.str();
}

std::string summary_text(const ComparisonReport& r) {
  std::ostringstream os;
  const auto& sel = r.simulation.selection;
  os << "simulation: frames " << sel.frame_begin << ".." << sel.frame_end << " (" << csv_number(sel.window_begin_s)
     << " to " << csv_number(sel.window_end_s) << " s, " << sel.window_rule << "), slab " << csv_number(sel.slab_lo_m)
     << " to " << csv_number(sel.slab_hi_m) << " m, bed height " << r.simulation.bed_height_rule << " (mean "
     << csv_number(r.simulation.mean_bed_height_m) << " m)\n";
  os << "pressure drop std " << csv_number(r.pressure_drop.std_pa) << " Pa (mean " << csv_number(r.pressure_drop.mean_pa)
     << " Pa, " << r.pressure_drop.samples << " samples); slab-average porosity std "
     << csv_number(r.simulation.slab_std_porosity) << " [-]\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %-10s %8s %6s %8s %8s %8s %8s\n", "plane", "source", "emulsion", "bubble",
                "mean", ">1", "std_avg", "W1_sim");
  os << line;
  for (const auto& p : r.planes)
    for (const auto& s : p.pdfs) {
      double w1 = 0.0, fl = r.simulation.slab_std_porosity;
      for (const auto& d : p.distances)
        if (d.a == "simulation" && d.b == s.source) w1 = d.distances.wasserstein1;
      if (s.source == "tomogram") fl = p.tomogram_fluctuation.std_porosity;
      if (s.source == "truth") fl = p.truth_fluctuation ? p.truth_fluctuation->std_porosity : kNaN;
      std::snprintf(line, sizeof line, "%-10s %-10s %8.3f %6s %8.4f %8.4f %8.4f %8.4f\n", p.plane.c_str(),
                    s.source.c_str(), s.features.emulsion_peak, s.features.bubble_peak_present ? "yes" : "no",
                    s.features.mean, s.features.fraction_above_one, fl, w1);
      os << line;
    }
  if (r.velocity) {
    const auto& v = *r.velocity;
    os << "velocity " << v.lower_plane << "->" << v.upper_plane << ": tomogram "
       << csv_number(v.tomogram.overall.velocity_m_s) << " m/s";
    if (v.truth) os << ", truth " << csv_number(v.truth->overall.velocity_m_s) << " m/s";
    os << "; simulated bubbles " << csv_number(v.simulation_rise_velocity_m_s) << " m/s in the bed ("
       << v.simulation_pairs << " pairs between " << csv_number(v.bed_lower_m) << " and " << csv_number(v.bed_upper_m)
       << " m), x s = " << csv_number(v.length_scale) << ": " << csv_number(v.simulation_rise_velocity_sensor_m_s)
       << " m/s; ratio " << csv_number(v.ratio);
    if (!v.note.empty()) os << " (" << v.note << ")";
    os << "\n";
  } else if (!r.velocity_skipped.empty()) {
    os << "velocity skipped: " << r.velocity_skipped << "\n";
  }
  return os.str();
}

plot::LineChart pdf_overlay_chart(const PlaneComparison& p) {
  plot::LineChart c;
  c.title = "plane " + p.plane + ": porosity PDF, simulation vs ECT";
  c.x.label = "porosity [-]";
  c.y.label = "probability density [-]";
  for (const auto& s : p.pdfs) {
    plot::Series se;
    se.label = s.source;
    se.dash = plot::dash_pattern(static_cast<int>(c.series.size()));
    for (int k = 0; k < s.pdf.bin_count(); ++k) {
      se.x.push_back(s.pdf.bin_centre(k));
      se.y.push_back(s.pdf.density[k]);
    }
    c.series.push_back(std::move(se));
  }
  return c;
}

std::vector<std::string> write_comparison(const ComparisonReport& r, const fs::path& dir,
                                          const figures::FigureOptions& fig, const std::vector<std::string>& inputs) {
  fig.validate();
  std::vector<fs::path> outs = {dir / "pdfs.csv", dir / "features.csv", dir / "distances.csv"};
  std::vector<fs::path> stems;
  for (const auto& p : r.planes) {
    stems.push_back(dir / ("pdf_" + ea::file_label(p.plane)));
    for (const char* ext : {".png", ".svg", ".csv"}) outs.push_back(stems.back().string() + ext);
  }
  outs.push_back(dir / "compare.json");
  for (const auto& in : inputs) {
    std::error_code ec;
    for (const auto& o : outs)
      if (fs::exists(o, ec) && fs::equivalent(o, in, ec))
        throw OptionError("compare: output " + o.string() + " is the input " + in + ": choose another output directory");
  }
  fs::create_directories(dir);
  std::vector<std::string> files;
  auto text_file = [&](const fs::path& path, const std::string& s) {
    write_text_atomic(path, s);
    files.push_back(path.string());
  };
  text_file(outs[0], pdf_csv(r));
  text_file(outs[1], features_csv(r));
  text_file(outs[2], distances_csv(r));
  for (std::size_t i = 0; i < r.planes.size(); ++i) {
    // The plot module writes in place: write under a temporary stem, then rename.
    const fs::path tmp = dir / (".tmp-" + std::to_string(::getpid()) + "-" + stems[i].filename().string());
    try {
      plot::LineChart chart = pdf_overlay_chart(r.planes[i]);
      chart.y.log = fig.log_pdf;
      figures::write_figure(chart, tmp, fig);
    } catch (...) {
      std::error_code ec;
      for (const char* ext : {".png", ".svg", ".csv"}) fs::remove(tmp.string() + ext, ec);
      throw;
    }
    for (const char* ext : {".png", ".svg", ".csv"}) {
      fs::rename(tmp.string() + ext, stems[i].string() + ext);
      files.push_back(stems[i].string() + ext);
    }
  }
  nlohmann::json j = to_json(r);
  files.push_back(outs.back().string());
  j["files"] = files;
  write_text_atomic(outs.back(), j.dump(2) + "\n");
  return files;
}

}  // namespace ect::comparison
