// ect analyze: thesis section 6.3 analyses of one or more tomograms (porosity
// PDF, radial profile, plane fluctuation, twin-plane velocity, spectra), written
// to OUTDIR as JSON + CSV + PNG/SVG, plus series overlays across the runs.
// The analyses live in ect::analysis and the charts in ect::plot; this file only
// turns results into charts, tables and JSON.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "command.hpp"
#include "ect/analysis/series.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/plot/chart.hpp"
#include "ect/plot/heatmap.hpp"

namespace ect::cli {
namespace {

namespace fs = std::filesystem;
namespace ea = ect::analysis;
using nlohmann::json;

enum class What { kPdf, kRadial, kFluctuation, kVelocity, kSpectrum, kAll };
constexpr std::array<std::pair<What, std::string_view>, 6> kWhatNames{{
    {What::kPdf, "pdf"},
    {What::kRadial, "radial"},
    {What::kFluctuation, "fluctuation"},
    {What::kVelocity, "velocity"},
    {What::kSpectrum, "spectrum"},
    {What::kAll, "all"},
}};

struct AnalyzeArgs {
  std::vector<std::string> tomograms;
  std::vector<std::string> planes;
  std::string window;
  double bin_width = 0.01;
  int rings = 14;
  int max_lag = 50;
  std::string peak_fit = "parabolic";
  std::string peak_on = "normalised";
  double min_strength = 0.0;
  double min_coefficient = 0.1;
  double sliding_s = 0.0;
  double sliding_step_s = 0.0;
  std::string region = "plane";
  int segment_length = 512;
  std::string quantity = "permittivity";
  std::string sensor;
  std::optional<double> plane_spacing_m;
  std::string lower_plane, upper_plane;
  std::vector<std::string> labels;
  std::vector<double> pressures_bar;
  std::string non_finite = "skip";
  std::optional<double> frame_s;
  double slice_s = 10.0;
  int width = 800, height = 600;
  std::string out_dir;
  bool json = false;
};

// ---------------------------------------------------------------- helpers

bool does(What what, What part) { return what == What::kAll || what == part; }

std::string file_label(const std::string& label) {
  std::string s;
  for (char c : label) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_') ? c : '_';
  return s.empty() ? "run" : s;
}

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec(const Eigen::VectorXd& v) {
  json j = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(num(v[i]));
  return j;
}

// Parses "begin:end" in seconds; either side may be empty (start / end of the tomogram).
ea::FrameWindow parse_window(const std::string& text, const data::Tomogram& tomo) {
  if (text.empty()) return {};
  const auto colon = text.find(':');
  if (colon == std::string::npos)
    throw OptionError("--window = '" + text + "' violates the form begin:end in seconds (e.g. 30:90)");
  auto side = [&](const std::string& s, double dflt) {
    if (s.empty()) return dflt;
    try {
      std::size_t used = 0;
      const double v = std::stod(s, &used);
      if (used != s.size()) throw std::invalid_argument(s);
      return v;
    } catch (const std::exception&) {
      throw OptionError("--window = '" + text + "' violates the form begin:end in seconds (e.g. 30:90)");
    }
  };
  const long frames = ea::frame_count(tomo);
  const double first = ea::frame_time(tomo, 0), last = ea::frame_time(tomo, frames - 1);
  return ea::window_from_seconds(tomo, side(text.substr(0, colon), first),
                                 side(text.substr(colon + 1), last + 1.0 / tomo.frame_rate_hz));
}

struct Outputs {
  std::vector<std::string> files;
  plot::Size size;
  void chart(const plot::LineChart& c, const fs::path& stem) {
    plot::write_png(c, stem.string() + ".png", size);
    plot::write_svg(c, stem.string() + ".svg", size);
    plot::write_csv(c, stem.string() + ".csv");
    files.insert(files.end(), {stem.string() + ".png", stem.string() + ".svg", stem.string() + ".csv"});
  }
  void heatmap(const plot::Heatmap& m, const fs::path& stem) {
    plot::write_png(m, stem.string() + ".png", size);
    plot::write_svg(m, stem.string() + ".svg", size);
    plot::write_csv(m, stem.string() + ".csv");
    files.insert(files.end(), {stem.string() + ".png", stem.string() + ".svg", stem.string() + ".csv"});
  }
  void text(const std::string& s, const fs::path& path) {
    write_text_file_atomic(path.string(), s);
    files.push_back(path.string());
  }
};

std::string csv_num(double v) {
  if (!std::isfinite(v)) return "nan";
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

plot::Series make_series(std::string label, std::vector<double> x, std::vector<double> y,
                         plot::SeriesStyle style = plot::SeriesStyle::kLine) {
  plot::Series s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  s.style = style;
  return s;
}

// ---------------------------------------------------------------- JSON of results

json pdf_json(const ea::PorosityPdf& p) {
  return {{"plane", p.plane},
          {"bin_width", p.bin_width},
          {"lower_edge", p.lower_edge},
          {"bins", p.bin_count()},
          {"total_count", p.total_count},
          {"below_range", p.below_range},
          {"above_range", p.above_range},
          {"mean_porosity", p.mean},
          {"variance", p.variance},
          {"min", p.min_value},
          {"max", p.max_value},
          {"fraction_above_one", p.fraction_above_one},
          {"fraction_below_packed", p.fraction_below_packed},
          {"frames_used", p.frames_used},
          {"frames_skipped", p.frames_skipped}};
}

json radial_json(const ea::RadialProfile& r) {
  return {{"plane", r.plane},           {"rings", r.porosity.size()},       {"mean_radius_r_over_R", vec(r.mean_radius)},
          {"porosity", vec(r.porosity)}, {"porosity_std", vec(r.porosity_std)}, {"pixel_count", r.pixel_count},
          {"frames_used", r.frames_used}, {"frames_skipped", r.frames_skipped}};
}

json fluctuation_json(const ea::PlaneFluctuation& f) {
  return {{"plane", f.plane},
          {"mean_porosity", f.mean_porosity},
          {"std_porosity", f.std_porosity},
          {"mean_permittivity", f.mean_permittivity},
          {"std_permittivity", f.std_permittivity},
          {"frames_used", f.frames_used},
          {"frames_skipped", f.frames_skipped}};
}

json ccf_json(const ea::CcfResult& c) {
  return {{"valid", c.valid},
          {"flag", c.flag},
          {"frames", c.frames},
          {"peak_lag_frames", num(c.peak_lag)},
          {"delay_s", num(c.delay_s)},
          {"velocity_m_s", num(c.velocity_m_s)},
          {"correlation_strength", num(c.strength)},
          {"peak_coefficient", num(c.peak_coefficient)},
          {"raw_max", num(c.raw_max)},
          {"raw_min", num(c.raw_min)},
          {"fit", ea::to_string(c.fit_used)}};
}

json velocity_json(const ea::VelocityAnalysis& v) {
  json j = {{"lower_plane", v.lower_plane},
            {"upper_plane", v.upper_plane},
            {"plane_spacing_m", v.plane_spacing_m},
            {"frame_rate_hz", v.frame_rate_hz},
            {"window_frames", {v.window.begin, v.window.end}},
            {"non_finite_frames", {v.non_finite_frames_lower, v.non_finite_frames_upper}},
            {"overall", ccf_json(v.overall)},
            {"sliding_windows", v.sliding.size()},
            {"sliding_valid", v.sliding_valid},
            {"sliding_median_velocity_m_s", num(v.sliding_median_velocity_m_s)},
            {"region", ea::to_string(v.region)}};
  if (v.region == ea::CcfRegion::kRing) {
    json rings = json::array();
    for (std::size_t k = 0; k < v.regions.size(); ++k) {
      json r = ccf_json(v.regions[k]);
      r["ring"] = v.region_ids[k];
      rings.push_back(r);
    }
    j["rings"] = rings;
  } else if (v.region == ea::CcfRegion::kPixel) {
    long valid = 0;
    for (const auto& r : v.regions) valid += r.valid;
    j["pixels"] = v.regions.size();
    j["pixels_valid"] = valid;
  }
  return j;
}

json spectrum_json(const ea::PlaneSpectrum& s) {
  return {{"plane", s.plane},
          {"quantity", ea::to_string(s.quantity)},
          {"segment_length", s.spectrum.segment_length},
          {"segments", s.spectrum.segments},
          {"df_hz", s.spectrum.df_hz},
          {"variance", s.spectrum.variance},
          {"total_power", s.spectrum.total_power},
          {"peak_frequency_hz", s.spectrum.peak_frequency_hz},
          {"non_finite_frames", s.non_finite_frames}};
}

// ---------------------------------------------------------------- pictures

struct ImageGeometry {
  double radius = 1.0;        // R in axis units
  std::string unit = "/R [-]";  // axis label suffix: "x/R [-]" or "x [m]"
  std::string axis(const char* name) const { return std::string(name) + unit; }
};

// Tomogram frame like thesis Fig. 6.6: porosity 1-alpha (black) .. 1 (white).
plot::Heatmap frame_heatmap(const data::Tomogram& t, const data::PlaneTomogram& p, long frame, const ImageGeometry& g) {
  plot::Heatmap m;
  const int n = t.grid_size;
  m.title = "plane " + p.name + ", frame " + std::to_string(frame) + ", t = " + csv_num(ea::frame_time(t, frame)) + " s";
  m.rows = m.cols = n;
  m.values.resize(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n * n; ++i) m.values[i] = p.porosity(i, frame);
  m.mask = t.mask;
  m.value_min = 1.0 - t.packing_fraction;
  m.value_max = 1.0;
  m.x_min = m.y_min = -g.radius;
  m.x_max = m.y_max = g.radius;
  m.x.label = g.axis("x");
  m.y.label = g.axis("y");
  m.colour_bar_label = "porosity [-]";
  return m;
}

// Centre row (row n/2) of every frame of [begin, end): time to the right,
// position x along the row upward.
plot::Heatmap slice_heatmap(const data::Tomogram& t, const data::PlaneTomogram& p, long begin, long end,
                            const ImageGeometry& g) {
  plot::Heatmap m;
  const int n = t.grid_size, row = n / 2;
  m.title = "plane " + p.name + ": image row " + std::to_string(row) + " versus time";
  m.rows = n;
  m.cols = static_cast<int>(end - begin);
  m.values.resize(static_cast<std::size_t>(m.rows) * m.cols);
  m.mask.resize(m.values.size());
  for (int i = 0; i < n; ++i) {
    const int col = n - 1 - i;  // picture row 0 (top) = largest x
    const int px = row * n + col;
    for (long f = begin; f < end; ++f) {
      const std::size_t k = static_cast<std::size_t>(i) * m.cols + (f - begin);
      m.values[k] = p.porosity(px, f);
      m.mask[k] = t.mask[px];
    }
  }
  m.value_min = 1.0 - t.packing_fraction;
  m.value_max = 1.0;
  const double dt = 1.0 / t.frame_rate_hz;
  m.x_min = ea::frame_time(t, begin);
  m.x_max = ea::frame_time(t, end - 1) + dt;
  m.y_min = -g.radius;
  m.y_max = g.radius;
  m.equal_aspect = false;
  m.x.label = "time [s]";
  m.y.label = g.axis("x");
  m.colour_bar_label = "porosity [-]";
  return m;
}

// ---------------------------------------------------------------- per-run output

void write_run(const AnalyzeArgs& a, What what, const data::Tomogram& tomo, const ea::RunAnalysis& run,
               const ea::RunOptions& ro, const ImageGeometry& geom, const fs::path& dir, Outputs& out, json& j) {
  fs::create_directories(dir);
  const std::string tag = run.label;
  j["planes"] = json::array();
  for (const auto& p : run.pdfs) j["planes"].push_back(p.plane);
  if (does(what, What::kPdf)) {
    plot::LineChart c;
    c.title = tag + ": porosity PDF";
    c.x.label = "porosity [-]";
    c.y.label = "probability density [-]";
    for (const auto& p : run.pdfs) c.series.push_back(make_series(p.plane, to_std(p.centres()), to_std(p.density)));
    out.chart(c, dir / "pdf");
    for (const auto& p : run.pdfs) j["pdf"].push_back(pdf_json(p));
  }
  if (does(what, What::kRadial)) {
    plot::LineChart c;
    c.title = tag + ": radial porosity profile (" + std::to_string(a.rings) + " equal-area rings)";
    c.x.label = "ring mean radius r/R [-]";
    c.y.label = "time-averaged porosity [-]";
    c.x.min = 0.0;
    c.x.max = 1.0;
    for (const auto& r : run.radial)
      c.series.push_back(make_series(r.plane, to_std(r.mean_radius), to_std(r.porosity), plot::SeriesStyle::kLineMarkers));
    out.chart(c, dir / "radial");
    for (const auto& r : run.radial) j["radial"].push_back(radial_json(r));
  }
  if (does(what, What::kFluctuation) || does(what, What::kPdf)) {
    std::string csv = "plane,mean_porosity,std_porosity,mean_permittivity,std_permittivity,frames_used,frames_skipped\n";
    for (const auto& f : run.fluctuation)
      csv += f.plane + "," + csv_num(f.mean_porosity) + "," + csv_num(f.std_porosity) + "," +
             csv_num(f.mean_permittivity) + "," + csv_num(f.std_permittivity) + "," + std::to_string(f.frames_used) +
             "," + std::to_string(f.frames_skipped) + "\n";
    out.text(csv, dir / "fluctuation.csv");
    for (const auto& f : run.fluctuation) j["fluctuation"].push_back(fluctuation_json(f));
  }
  if (does(what, What::kSpectrum)) {
    plot::LineChart c;
    c.title = tag + ": power spectrum of the plane-averaged " + ea::to_string(ro.spectra.quantity);
    c.x.label = "frequency [Hz]";
    c.y.label = "one-sided PSD [1/Hz]";
    c.y.log = true;
    for (const auto& s : run.spectra)
      c.series.push_back(make_series(s.plane, to_std(s.spectrum.frequency_hz), to_std(s.spectrum.psd)));
    out.chart(c, dir / "spectrum");
    for (const auto& s : run.spectra) j["spectrum"].push_back(spectrum_json(s));
  }
  if (does(what, What::kVelocity)) {
    if (!run.velocity) {
      j["velocity"] = nullptr;
    } else {
      const auto& v = *run.velocity;
      j["velocity"] = velocity_json(v);
      const auto& o = v.overall;
      const bool norm = ro.velocity.ccf.peak_on == ea::CcfKind::kNormalised;
      const Eigen::VectorXd lag_s = o.lags.cast<double>() / v.frame_rate_hz;
      plot::LineChart c;
      c.title = tag + ": cross-correlation " + v.lower_plane + " -> " + v.upper_plane +
                (o.valid ? ", v = " + csv_num(std::round(o.velocity_m_s * 1000) / 1000) + " m/s" : ", " + o.flag);
      c.x.label = "delay [s]";
      c.y.label = norm ? "normalised CCF [-]" : "CCF (eq. 6.1) [-]";
      c.series.push_back(make_series(norm ? "normalised CCF" : "CCF", to_std(lag_s), to_std(norm ? o.normalised : o.raw),
                          plot::SeriesStyle::kLineMarkers));
      c.series.back().marker_size = 3.0;
      if (std::isfinite(o.peak_lag))
        c.series.push_back(make_series("fitted peak (" + ea::to_string(o.fit_used) + ", " + csv_num(o.peak_lag) + " frames)",
                            {o.peak_lag / v.frame_rate_hz}, {o.peak_value}, plot::SeriesStyle::kMarkers));
      if (!c.series.back().x.empty()) c.series.back().marker_size = 10.0;
      out.chart(c, dir / "ccf");
      plot::LineChart r;
      r.title = tag + ": raw CCF (eq. 6.1), CS = " + csv_num(o.strength);
      r.x.label = "delay [s]";
      r.y.label = "CCF of f = 1 - x [-]";
      r.series.push_back(make_series("CCF", to_std(lag_s), to_std(o.raw)));
      out.chart(r, dir / "ccf_raw");
      if (!v.sliding.empty()) {
        plot::LineChart s;
        s.title = tag + ": velocity in sliding windows (valid ones)";
        s.x.label = "window centre time [s]";
        s.y.label = "bubble velocity [m/s]";
        plot::Series ser = make_series("valid windows", {}, {}, plot::SeriesStyle::kLineMarkers);
        for (const auto& w : v.sliding) {
          ser.x.push_back(w.centre_time_s);
          ser.y.push_back(w.ccf.valid ? w.ccf.velocity_m_s : std::numeric_limits<double>::quiet_NaN());
        }
        s.series.push_back(ser);
        if (v.sliding_valid > 0) out.chart(s, dir / "velocity_sliding");
      }
      if (v.region == ea::CcfRegion::kRing) {
        const ea::RingPartition rings(tomo.grid_size, tomo.mask, ro.velocity.ring_count);
        plot::LineChart s;
        s.title = tag + ": velocity per ring";
        s.x.label = "ring mean radius r/R [-]";
        s.y.label = "bubble velocity [m/s]";
        plot::Series ser = make_series("valid rings", {}, {}, plot::SeriesStyle::kLineMarkers);
        for (std::size_t k = 0; k < v.regions.size(); ++k) {
          ser.x.push_back(rings.mean_radius()[v.region_ids[k]]);
          ser.y.push_back(v.regions[k].valid ? v.regions[k].velocity_m_s : std::numeric_limits<double>::quiet_NaN());
        }
        s.series.push_back(ser);
        bool any = false;
        for (double y : ser.y) any |= std::isfinite(y);
        if (any) out.chart(s, dir / "velocity_rings");
      } else if (v.region == ea::CcfRegion::kPixel) {
        plot::Heatmap m;
        const int n = tomo.grid_size;
        m.title = tag + ": velocity per pixel [m/s]";
        m.rows = m.cols = n;
        m.values.assign(static_cast<std::size_t>(n) * n, std::numeric_limits<double>::quiet_NaN());
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (std::size_t k = 0; k < v.regions.size(); ++k)
          if (v.regions[k].valid) {
            m.values[v.region_ids[k]] = v.regions[k].velocity_m_s;
            lo = std::min(lo, v.regions[k].velocity_m_s);
            hi = std::max(hi, v.regions[k].velocity_m_s);
          }
        m.mask = tomo.mask;
        m.colour_map = plot::ColourMap::kDiverging;
        m.background = {0.85, 0.85, 0.85, 1.0};  // grey: the diverging map uses blue
        m.value_min = std::isfinite(lo) ? lo : 0.0;
        m.value_max = std::isfinite(hi) && hi > m.value_min ? hi : m.value_min + 1.0;
        m.x_min = m.y_min = -geom.radius;
        m.x_max = m.y_max = geom.radius;
        m.x.label = geom.axis("x");
        m.y.label = geom.axis("y");
        m.colour_bar_label = "bubble velocity [m/s]";
        out.heatmap(m, dir / "velocity_pixels");
      }
    }
  }
  if (what == What::kAll) {
    const ea::ResolvedWindow w = ea::resolve_window(tomo, ro.window, "picture");
    for (const auto& p : tomo.planes) {
      if (std::find(j["planes"].begin(), j["planes"].end(), p.name) == j["planes"].end()) continue;
      long frame = -1;
      if (a.frame_s) {
        double best = std::numeric_limits<double>::infinity();
        for (long f = 0; f < ea::frame_count(tomo); ++f) {
          const double d = std::abs(ea::frame_time(tomo, f) - *a.frame_s);
          if (d < best) {
            best = d;
            frame = f;
          }
        }
        if (best > 1.0 / tomo.frame_rate_hz)
          throw OptionError("--frame-s = " + csv_num(*a.frame_s) + " violates within the tomogram's frame times");
      } else {  // the frame with the highest plane-averaged porosity: the biggest bubble
        const auto s = ea::plane_series(tomo, p.name, ea::Quantity::kPorosity, ro.window, ro.non_finite);
        Eigen::Index k = 0;
        s.values.maxCoeff(&k);
        frame = w.begin + k;
      }
      out.heatmap(frame_heatmap(tomo, p, frame, geom), dir / ("frame_" + file_label(p.name)));
      const long end = std::min(w.end, w.begin + std::max(1L, std::lround(a.slice_s * tomo.frame_rate_hz)));
      out.heatmap(slice_heatmap(tomo, p, w.begin, end, geom), dir / ("slice_" + file_label(p.name)));
      j["pictures"].push_back({{"plane", p.name}, {"frame", frame}, {"slice_frames", {w.begin, end}}});
    }
  }
}

// ---------------------------------------------------------------- series output

void write_series(What what, const std::vector<ea::RunAnalysis>& runs, const fs::path& dir, Outputs& out, json& j) {
  // Planes analysed in every run.
  std::vector<std::string> planes;
  for (const auto& p : runs.front().pdfs) {
    bool everywhere = true;
    for (const auto& r : runs) {
      bool has = false;
      for (const auto& q : r.pdfs) has |= q.plane == p.plane;
      everywhere &= has;
    }
    if (everywhere) planes.push_back(p.plane);
  }
  fs::create_directories(dir);
  for (const auto& plane : planes) {
    const ea::SeriesComparison c = ea::compare_runs(runs, plane);
    std::vector<double> bar;
    for (double p : c.pressures_pa) bar.push_back(p / 1e5);
    const std::string fp = file_label(plane);
    if (does(what, What::kPdf)) {
      plot::LineChart ch;
      ch.title = "porosity PDF, plane " + plane;
      ch.x.label = "porosity [-]";
      ch.y.label = "probability density [-]";
      for (std::size_t k = 0; k < c.labels.size(); ++k)
        ch.series.push_back(make_series(c.labels[k], to_std(c.pdf_centres), to_std(c.pdf_density.col(k))));
      out.chart(ch, dir / ("pdf_" + fp));
    }
    if (does(what, What::kRadial)) {
      plot::LineChart ch;
      ch.title = "radial porosity profile, plane " + plane;
      ch.x.label = "ring mean radius r/R [-]";
      ch.y.label = "time-averaged porosity [-]";
      ch.x.min = 0.0;
      ch.x.max = 1.0;
      for (std::size_t k = 0; k < c.labels.size(); ++k)
        ch.series.push_back(make_series(c.labels[k], to_std(c.radial_radius.col(k)), to_std(c.radial_porosity.col(k)),
                             plot::SeriesStyle::kLineMarkers));
      out.chart(ch, dir / ("radial_" + fp));
    }
    auto versus_pressure = [&](const std::string& title, const std::string& ylabel, auto value, const std::string& stem) {
      plot::LineChart ch;
      ch.title = title + ", plane " + plane;
      ch.x.label = "pressure [bar]";
      ch.y.label = ylabel;
      plot::Series s = make_series(plane, bar, {}, plot::SeriesStyle::kLineMarkers);
      for (const auto& r : c.rows) s.y.push_back(value(r));
      ch.series.push_back(s);
      bool any = false;
      for (double y : s.y) any |= std::isfinite(y);
      if (any) out.chart(ch, dir / (stem + "_" + fp));
    };
    if (does(what, What::kFluctuation)) {
      versus_pressure("porosity fluctuation", "std of plane-averaged porosity [-]",
                      [](const ea::SeriesRow& r) { return r.std_porosity; }, "fluctuation");
      versus_pressure("average gas fraction", "average gas fraction [-]",
                      [](const ea::SeriesRow& r) { return r.mean_porosity; }, "gas_fraction");
    }
    if (does(what, What::kVelocity) && plane == planes.front()) {  // one velocity per run, not per plane
      versus_pressure("bubble velocity (overall cross-correlation)", "bubble velocity [m/s]",
                      [](const ea::SeriesRow& r) { return r.velocity_valid ? r.velocity_m_s : std::nan(""); }, "velocity");
      versus_pressure("correlation strength (eq. 6.2)", "CS [-]",
                      [](const ea::SeriesRow& r) { return r.correlation_strength; }, "strength");
    }
    std::string csv =
        "label,pressure_bar,mean_porosity,std_porosity,std_permittivity,fraction_above_one,pdf_l1_to_first,"
        "velocity_m_s,correlation_strength,velocity_valid,velocity_flag\n";
    json rows = json::array();
    for (const auto& r : c.rows) {
      csv += "\"" + r.label + "\"," + csv_num(r.pressure_pa / 1e5) + "," + csv_num(r.mean_porosity) + "," +
             csv_num(r.std_porosity) + "," + csv_num(r.std_permittivity) + "," + csv_num(r.fraction_above_one) + "," +
             csv_num(r.pdf_l1_to_first) + "," + csv_num(r.velocity_m_s) + "," + csv_num(r.correlation_strength) + "," +
             (r.has_velocity ? (r.velocity_valid ? "1" : "0") : "") + ",\"" + r.velocity_flag + "\"\n";
      rows.push_back({{"label", r.label},
                      {"pressure_bar", r.pressure_pa / 1e5},
                      {"mean_porosity", r.mean_porosity},
                      {"std_porosity", r.std_porosity},
                      {"std_permittivity", r.std_permittivity},
                      {"fraction_above_one", r.fraction_above_one},
                      {"pdf_l1_to_first", r.pdf_l1_to_first},
                      {"velocity_m_s", num(r.velocity_m_s)},
                      {"correlation_strength", num(r.correlation_strength)},
                      {"velocity_valid", r.velocity_valid},
                      {"velocity_flag", r.velocity_flag}});
    }
    out.text(csv, dir / ("table_" + fp + ".csv"));
    j[plane] = rows;
  }
}

// ---------------------------------------------------------------- command

int run(What what, const AnalyzeArgs& a) {
  require(a.labels.empty() || a.labels.size() == a.tomograms.size(), "analyze", "--label count", a.labels.size(),
          "== tomogram count = " + std::to_string(a.tomograms.size()));
  require(a.pressures_bar.empty() || a.pressures_bar.size() == a.tomograms.size(), "analyze", "--pressure-bar count",
          a.pressures_bar.size(), "== tomogram count = " + std::to_string(a.tomograms.size()));
  require(a.slice_s > 0, "analyze", "--slice-s", a.slice_s, "> 0");
  const fs::path out_dir = a.out_dir;
  fs::create_directories(out_dir);
  std::optional<geometry::Sensor> sensor;
  if (!a.sensor.empty()) sensor = geometry::load_sensor(a.sensor);

  Outputs out;
  out.size = {a.width, a.height};
  json report;
  report["command"] = "analyze " + std::string(enum_to_string(kWhatNames, what));
  report["runs"] = json::array();
  std::vector<ea::RunAnalysis> runs;
  std::set<std::string> used_labels;
  std::vector<std::string> notes;

  for (std::size_t i = 0; i < a.tomograms.size(); ++i) {
    const std::string& path = a.tomograms[i];
    const data::Tomogram tomo = io::read_tomogram(path);
    const std::string label = a.labels.empty() ? fs::path(path).stem().string() : a.labels[i];
    if (!used_labels.insert(file_label(label)).second)
      throw OptionError("--label: two runs share the label '" + label + "' (outputs would collide); pass --label per file");
    const double pressure_pa = a.pressures_bar.empty() ? tomo.pressure_pa : a.pressures_bar[i] * 1e5;

    ea::RunOptions ro;
    ro.window = parse_window(a.window, tomo);
    ro.non_finite = ea::non_finite_policy_from_string(a.non_finite);
    ro.planes = a.planes;
    ro.pdf.bin_width = a.bin_width;
    ro.pdf.packed_porosity = 1.0 - tomo.packing_fraction;
    ro.radial.ring_count = a.rings;
    ro.spectrum = does(what, What::kSpectrum);
    ro.spectra.welch.segment_length = a.segment_length;
    ro.spectra.quantity = ea::quantity_from_string(a.quantity);
    auto& vo = ro.velocity;
    vo.ccf.max_lag = a.max_lag;
    vo.ccf.fit = ea::peak_fit_from_string(a.peak_fit);
    vo.ccf.peak_on = ea::ccf_kind_from_string(a.peak_on);
    vo.ccf.min_strength = a.min_strength;
    vo.ccf.min_coefficient = a.min_coefficient;
    vo.sliding_length = std::lround(a.sliding_s * tomo.frame_rate_hz);
    vo.sliding_step = std::lround(a.sliding_step_s * tomo.frame_rate_hz);
    vo.region = ea::ccf_region_from_string(a.region);
    vo.ring_count = a.rings;

    if (does(what, What::kVelocity)) {
      const bool needed = what == What::kVelocity;
      if (tomo.planes.size() < 2) {
        if (needed)
          throw DataError(path + ": twin-plane velocity needs two planes; the tomogram has " +
                          std::to_string(tomo.planes.size()) + " plane (" + tomo.planes.front().name + ")");
        notes.push_back(label + ": velocity skipped (single-plane tomogram)");
      } else {
        ro.lower_plane = a.lower_plane.empty() ? tomo.planes[0].name : a.lower_plane;
        ro.upper_plane = a.upper_plane.empty() ? tomo.planes[1].name : a.upper_plane;
        if (a.plane_spacing_m) {
          ro.plane_spacing_m = *a.plane_spacing_m;
        } else if (sensor) {
          if (!tomo.sensor_name.empty() && sensor->name != tomo.sensor_name)
            throw DataError(path + ": tomogram was made with sensor '" + tomo.sensor_name + "', --sensor " + a.sensor +
                            " describes '" + sensor->name + "'");
          ro.plane_spacing_m = ea::plane_spacing(*sensor, ro.lower_plane, ro.upper_plane);
        } else if (needed) {
          throw OptionError("velocity needs the plane spacing: pass --sensor SENSOR.toml (the tomogram stores only "
                            "the sensor name '" + tomo.sensor_name + "') or --plane-spacing-m");
        } else {
          notes.push_back(label + ": velocity skipped (no --sensor or --plane-spacing-m)");
        }
      }
    }

    ea::RunAnalysis run = ea::analyse_run(tomo, label, pressure_pa, ro);
    ImageGeometry geom;
    if (sensor) {
      geom.radius = sensor->pipe_inner_radius_m;
      geom.unit = " [m]";
    }
    json j = {{"label", label},
              {"file", path},
              {"pressure_bar", pressure_pa / 1e5},
              {"sensor", tomo.sensor_name},
              {"frames", ea::frame_count(tomo)},
              {"frame_rate_hz", tomo.frame_rate_hz}};
    const ea::ResolvedWindow w = ea::resolve_window(tomo, ro.window, path);
    j["window_frames"] = {w.begin, w.end};
    j["window_s"] = {ea::frame_time(tomo, w.begin), ea::frame_time(tomo, w.end - 1) + 1.0 / tomo.frame_rate_hz};
    write_run(a, what, tomo, run, ro, geom, out_dir / file_label(label), out, j);
    report["runs"].push_back(j);
    for (auto& r : run.radial) r.mean_image.resize(0);  // keep the series' memory small
    runs.push_back(std::move(run));
  }
  json series;
  write_series(what, runs, out_dir / "series", out, series);
  report["series"] = series;
  report["notes"] = notes;
  report["files"] = out.files;
  const std::string json_path = (out_dir / "analysis.json").string();
  write_text_file_atomic(json_path, report.dump(2) + "\n");

  if (a.json) {
    std::cout << report.dump(2) << "\n";
    return kExitOk;
  }
  for (const auto& r : runs) {
    std::cout << r.label << " (" << r.pressure_pa / 1e5 << " bar)\n";
    for (std::size_t k = 0; k < r.pdfs.size(); ++k) {
      const auto& p = r.pdfs[k];
      const auto& f = r.fluctuation[k];
      std::cout << "  plane " << p.plane << ": gas fraction " << csv_num(std::round(p.mean * 1e4) / 1e4)
                << ", std porosity " << csv_num(std::round(f.std_porosity * 1e5) / 1e5) << ", std permittivity "
                << csv_num(std::round(f.std_permittivity * 1e5) / 1e5) << ", above 1: "
                << csv_num(std::round(p.fraction_above_one * 1e4) / 100) << "%, frames " << p.frames_used
                << " (skipped " << p.frames_skipped << ")\n";
    }
    if (r.velocity) {
      const auto& o = r.velocity->overall;
      std::cout << "  velocity " << r.velocity->lower_plane << "->" << r.velocity->upper_plane << ": ";
      if (o.valid)
        std::cout << csv_num(std::round(o.velocity_m_s * 1e4) / 1e4) << " m/s (delay " << csv_num(o.peak_lag)
                  << " frames, CS " << csv_num(o.strength) << ")\n";
      else
        std::cout << "not valid: " << o.flag << "\n";
    }
    for (const auto& s : r.spectra)
      std::cout << "  spectrum " << s.plane << ": peak " << csv_num(s.spectrum.peak_frequency_hz) << " Hz\n";
  }
  for (const auto& n : notes) std::cout << "note: " << n << "\n";
  std::cout << "wrote " << out.files.size() + 1 << " files to " << out_dir.string() << " (summary: analysis.json)\n";
  return kExitOk;
}

void add_common(CLI::App* sub, AnalyzeArgs& a) {
  sub->add_option("tomograms", a.tomograms, "Tomogram files (HDF5), one run each")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a.out_dir, "Output directory (JSON, CSV, PNG, SVG)")->required();
  sub->add_option("--plane", a.planes, "Planes to analyse (repeat or comma separated; default all)")->delimiter(',');
  sub->add_option("--window", a.window, "Analysis window begin:end in seconds of the tomogram's time axis (e.g. 30:90)");
  sub->add_option("--bin-width", a.bin_width, "Porosity PDF bin width")->capture_default_str();
  sub->add_option("--rings", a.rings, "Equal-area rings of the radial profile")->capture_default_str();
  sub->add_option("--max-lag", a.max_lag, "Cross-correlation lag range +- [frames]")->capture_default_str();
  sub->add_option("--peak-fit", a.peak_fit, "Sub-frame peak fit: parabolic | gaussian")->capture_default_str();
  sub->add_option("--peak-on", a.peak_on, "CCF searched for the peak: normalised | raw")->capture_default_str();
  sub->add_option("--min-strength", a.min_strength, "Flag peaks with CS (eq. 6.2) <= this")->capture_default_str();
  sub->add_option("--min-coefficient", a.min_coefficient, "Flag peaks whose normalised CCF is below this")
      ->capture_default_str();
  sub->add_option("--sliding-s", a.sliding_s, "Sliding-window length [s] (0 = whole window only)")
      ->capture_default_str();
  sub->add_option("--sliding-step-s", a.sliding_step_s, "Sliding-window step [s] (0 = half the length)")
      ->capture_default_str();
  sub->add_option("--region", a.region, "Also correlate per: plane | ring | pixel")->capture_default_str();
  sub->add_option("--lower-plane", a.lower_plane, "Lower plane for the velocity (default: first plane)");
  sub->add_option("--upper-plane", a.upper_plane, "Upper plane for the velocity (default: second plane)");
  sub->add_option("--sensor", a.sensor, "Sensor file (TOML): plane spacing for the velocity, pipe radius for axes")
      ->check(CLI::ExistingFile);
  sub->add_option("--plane-spacing-m", a.plane_spacing_m, "Plane spacing [m] (instead of --sensor)");
  sub->add_option("--segment-length", a.segment_length, "Welch segment length [frames]")->capture_default_str();
  sub->add_option("--quantity", a.quantity, "Spectrum of the plane-averaged permittivity | porosity")
      ->capture_default_str();
  sub->add_option("--label", a.labels, "Run label per tomogram (default: file stem)");
  sub->add_option("--pressure-bar", a.pressures_bar,
                  "Absolute pressure per tomogram [bar], repeat or comma separated (default: from the file)")
      ->delimiter(',');
  sub->add_option("--non-finite", a.non_finite, "Frames with NaN/inf pixels: skip | error")->capture_default_str();
  sub->add_option("--frame-s", a.frame_s, "Time of the frame picture [s] (default: highest plane porosity)");
  sub->add_option("--slice-s", a.slice_s, "Duration of the slice-versus-time picture [s]")->capture_default_str();
  sub->add_option("--width", a.width, "Picture width [px]")->capture_default_str();
  sub->add_option("--height", a.height, "Picture height [px]")->capture_default_str();
  sub->add_flag("--json", a.json, "Print the JSON summary on stdout");
}

const CommandRegistrar kRegistrar("analyze", [](CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto* cmd = app.add_subcommand("analyze", "Porosity PDF, radial profiles, fluctuation, twin-plane velocity and "
                                            "spectra of tomograms (thesis section 6.3)");
  cmd->require_subcommand(1);
  static const std::array<std::pair<What, const char*>, 6> kHelp{{
      {What::kPdf, "Porosity PDF per plane (bin width 0.01, values above 1 kept) and series overlay"},
      {What::kRadial, "Time-averaged porosity on equal-area rings (14 x 58 pixels) and series overlay"},
      {What::kFluctuation, "Std over time of the plane-averaged porosity / permittivity, versus pressure"},
      {What::kVelocity, "Twin-plane cross-correlation (eqs. 6.1, 6.2): bubble velocity; needs --sensor"},
      {What::kSpectrum, "Welch power spectrum of the plane-averaged signal"},
      {What::kAll, "All of the above plus frame and slice-versus-time pictures"},
  }};
  auto subs = std::make_shared<std::vector<std::pair<What, CLI::App*>>>();
  for (const auto& [what, help] : kHelp) {
    auto* sub = cmd->add_subcommand(std::string(enum_to_string(kWhatNames, what)), help);
    add_common(sub, *a);
    subs->emplace_back(what, sub);
  }
  return [a, subs] {
    for (const auto& [what, sub] : *subs)
      if (sub->parsed()) return run(what, *a);
    return kExitUsage;
  };
});

}  // namespace
}  // namespace ect::cli
