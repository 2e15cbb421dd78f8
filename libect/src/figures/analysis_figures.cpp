#include "ect/figures/analysis_figures.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <memory>

#include "ect/analysis/format.hpp"
#include "ect/core/error.hpp"

namespace ect::figures {

namespace ea = ect::analysis;
namespace fs = std::filesystem;
using ea::csv_number;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

bool any_finite(const std::vector<double>& v) {
  return std::any_of(v.begin(), v.end(), [](double y) { return std::isfinite(y); });
}

void write_text_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path.string() + ": cannot open for writing");
    out << text;
    if (!out) throw Error(path.string() + ": write failed");
  }
  fs::rename(tmp, path);
}

}  // namespace

void FigureOptions::validate() const {
  const double cm = plot::kPointsPerCm;
  require(size.width >= 2 * cm && size.width <= 100 * cm, "figure options", "width [cm]", size.width / cm,
          "in [2, 100] cm");
  require(size.height >= 2 * cm && size.height <= 100 * cm, "figure options", "height [cm]", size.height / cm,
          "in [2, 100] cm");
  require(size.dpi >= 72 && size.dpi <= 1200, "figure options", "dpi", size.dpi, "in [72, 1200]");
  const plot::PixelSize px = plot::png_pixels(size);
  require(px.width <= 20000 && px.height <= 20000, "figure options", "PNG pixels", std::max(px.width, px.height),
          "<= 20000 per side (size [cm] / 2.54 x dpi)");
}

ImageAxes image_axes(const std::optional<double>& pipe_radius_m) {
  ImageAxes a;
  if (pipe_radius_m) {
    a.radius = *pipe_radius_m;
    a.unit = " [m]";
  }
  return a;
}

ImageAxes image_axes(const ea::AnalysisReport& report) {
  ImageAxes a = image_axes(report.pipe_radius_m);
  a.electrode_angles_rad = report.electrode_angles_rad;
  a.electrode_span_rad = report.electrode_span_rad;
  return a;
}

namespace {
// The pipe circle and the electrodes over a tomogram picture.
void add_pipe(plot::Heatmap& m, const ImageAxes& g) {
  m.circle_radius = g.radius;
  for (std::size_t k = 0; k < g.electrode_angles_rad.size(); ++k)
    m.electrodes.push_back({g.electrode_angles_rad[k], g.electrode_span_rad, std::to_string(k + 1)});
  m.margin = m.electrodes.empty() ? 0.03 : 0.17;  // room for the electrode numbers (0.34 R)
}
}  // namespace

// ---------------------------------------------------------------- one run

plot::LineChart pdf_chart(const ea::RunReport& run, bool log_density) {
  plot::LineChart c;
  c.title = run.spec.label + ": porosity PDF";
  c.x.label = "porosity [-]";
  c.y.label = "probability density [-]";
  c.y.log = log_density;
  for (const auto& p : run.analysis.pdfs) {
    c.series.push_back(make_series(p.plane, to_std(p.centres()), to_std(p.density)));
    c.series.back().dash = plot::dash_pattern(static_cast<int>(c.series.size()) - 1);
  }
  return c;
}

plot::LineChart radial_chart(const ea::RunReport& run, int ring_count) {
  plot::LineChart c;
  c.title = run.spec.label + ": radial porosity profile (" + std::to_string(ring_count) + " equal-area rings)";
  c.x.label = "ring mean radius r/R [-]";
  c.y.label = "time-averaged porosity [-]";
  c.x.min = 0.0;
  c.x.max = 1.0;
  for (const auto& r : run.analysis.radial)
  {
    c.series.push_back(make_series(r.plane, to_std(r.mean_radius), to_std(r.porosity), plot::SeriesStyle::kLineMarkers));
    c.series.back().dash = plot::dash_pattern(static_cast<int>(c.series.size()) - 1);
  }
  return c;
}

plot::LineChart spectrum_chart(const ea::RunReport& run, ea::Quantity quantity) {
  plot::LineChart c;
  c.title = run.spec.label + ": power spectrum of the plane-averaged " + ea::to_string(quantity);
  c.x.label = "frequency [Hz]";
  c.y.label = "one-sided PSD [1/Hz]";
  c.y.log = true;
  for (const auto& s : run.analysis.spectra) {
    c.series.push_back(make_series(s.plane, to_std(s.spectrum.frequency_hz), to_std(s.spectrum.psd)));
    c.series.back().dash = plot::dash_pattern(static_cast<int>(c.series.size()) - 1);
  }
  return c;
}

plot::LineChart ccf_chart(const ea::RunReport& run, const ea::VelocityAnalysis& v, ea::CcfKind peak_on) {
  const auto& o = v.overall;
  const bool norm = peak_on == ea::CcfKind::kNormalised;
  const Eigen::VectorXd lag_s = o.lags.cast<double>() / v.frame_rate_hz;
  plot::LineChart c;
  c.title = run.spec.label + ": cross-correlation " + v.lower_plane + " -> " + v.upper_plane +
            (o.valid ? ", v = " + csv_number(std::round(o.velocity_m_s * 1000) / 1000) + " m/s" : ", " + o.flag);
  c.x.label = "delay [s]";
  c.y.label = norm ? "normalised CCF [-]" : "CCF (eq. 6.1) [-]";
  c.series.push_back(make_series(norm ? "normalised CCF" : "CCF", to_std(lag_s), to_std(norm ? o.normalised : o.raw),
                                 plot::SeriesStyle::kLineMarkers));
  c.series.back().marker_size = 1.5;
  if (std::isfinite(o.peak_lag)) {
    char lag[32];
    std::snprintf(lag, sizeof lag, "%.3g", o.peak_lag);
    c.series.push_back(make_series("fitted peak (" + ea::to_string(o.fit_used) + ", " + lag + " frames)",
                                   {o.peak_lag / v.frame_rate_hz}, {o.peak_value}, plot::SeriesStyle::kMarkers));
    c.series.back().marker_size = 5.0;
  }
  return c;
}

plot::LineChart ccf_raw_chart(const ea::RunReport& run, const ea::VelocityAnalysis& v) {
  const auto& o = v.overall;
  const Eigen::VectorXd lag_s = o.lags.cast<double>() / v.frame_rate_hz;
  plot::LineChart r;
  r.title = run.spec.label + ": raw CCF (eq. 6.1), CS = " + csv_number(o.strength);
  r.x.label = "delay [s]";
  r.y.label = "CCF of f = 1 - x [-]";
  r.series.push_back(make_series("CCF", to_std(lag_s), to_std(o.raw)));
  return r;
}

plot::LineChart velocity_sliding_chart(const ea::RunReport& run, const ea::VelocityAnalysis& v) {
  plot::LineChart s;
  s.title = run.spec.label + ": velocity in sliding windows (valid ones)";
  s.x.label = "window centre time [s]";
  s.y.label = "bubble velocity [m/s]";
  plot::Series ser = make_series("valid windows", {}, {}, plot::SeriesStyle::kLineMarkers);
  for (const auto& w : v.sliding) {
    ser.x.push_back(w.centre_time_s);
    ser.y.push_back(w.ccf.valid ? w.ccf.velocity_m_s : kNaN);
  }
  s.series.push_back(ser);
  return s;
}

plot::LineChart velocity_rings_chart(const ea::RunReport& run, const ea::VelocityAnalysis& v) {
  plot::LineChart s;
  s.title = run.spec.label + ": velocity per ring";
  s.x.label = "ring mean radius r/R [-]";
  s.y.label = "bubble velocity [m/s]";
  plot::Series ser = make_series("valid rings", {}, {}, plot::SeriesStyle::kLineMarkers);
  for (std::size_t k = 0; k < v.regions.size(); ++k) {
    const int ring = v.region_ids[k];
    if (ring < 0 || ring >= run.velocity_ring_radius.size())
      throw DataError("velocity per ring: ring " + std::to_string(ring) + " has no radius in the run report");
    ser.x.push_back(run.velocity_ring_radius[ring]);
    ser.y.push_back(v.regions[k].valid ? v.regions[k].velocity_m_s : kNaN);
  }
  s.series.push_back(ser);
  return s;
}

plot::Heatmap velocity_pixels_heatmap(const ea::RunReport& run, const ea::VelocityAnalysis& v, const ImageAxes& g) {
  plot::Heatmap m;
  const int n = run.grid_size;
  m.title = run.spec.label + ": velocity per pixel [m/s]";
  m.rows = m.cols = n;
  m.values.assign(static_cast<std::size_t>(n) * n, kNaN);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < v.regions.size(); ++k)
    if (v.regions[k].valid) {
      m.values[v.region_ids[k]] = v.regions[k].velocity_m_s;
      lo = std::min(lo, v.regions[k].velocity_m_s);
      hi = std::max(hi, v.regions[k].velocity_m_s);
    }
  m.mask = run.mask;
  // The colour range follows the data (a unit range when no pixel is valid or all are equal).
  m.value_min = std::isfinite(lo) ? lo : 0.0;
  m.value_max = std::isfinite(hi) && hi > m.value_min ? hi : m.value_min + 1.0;
  m.x_min = m.y_min = -g.radius;
  m.x_max = m.y_max = g.radius;
  m.x.label = g.axis("x");
  m.y.label = g.axis("y");
  m.colour_bar_label = "bubble velocity [m/s]";
  add_pipe(m, g);
  return m;
}

plot::Heatmap frame_heatmap(const ea::RunReport& run, const ea::PlanePicture& pic, const ImageAxes& g) {
  plot::Heatmap m;
  const int n = run.grid_size;
  m.title = "plane " + pic.plane + ", frame " + std::to_string(pic.frame) + ", t = " + csv_number(pic.frame_time_s) + " s";
  m.rows = m.cols = n;
  m.values = pic.frame_porosity;
  m.mask = run.mask;
  m.value_min = 1.0 - run.packing_fraction;
  m.value_max = 1.0;
  m.x_min = m.y_min = -g.radius;
  m.x_max = m.y_max = g.radius;
  m.x.label = g.axis("x");
  m.y.label = g.axis("y");
  m.colour_bar_label = "porosity [-]";
  add_pipe(m, g);
  return m;
}

plot::Heatmap slice_heatmap(const ea::RunReport& run, const ea::PlanePicture& pic, const ImageAxes& g) {
  plot::Heatmap m;
  const int n = run.grid_size, row = n / 2;
  m.title = "plane " + pic.plane + ": image row " + std::to_string(row) + " versus time";
  m.rows = n;
  m.cols = static_cast<int>(pic.slice.cols());
  m.values.resize(static_cast<std::size_t>(m.rows) * m.cols);
  m.mask.resize(m.values.size());
  for (int i = 0; i < n; ++i) {
    const int col = n - 1 - i;  // picture row 0 (top) = largest x
    const int px = row * n + col;
    for (int f = 0; f < m.cols; ++f) {
      const std::size_t k = static_cast<std::size_t>(i) * m.cols + f;
      m.values[k] = pic.slice(col, f);
      m.mask[k] = run.mask[px];
    }
  }
  m.value_min = 1.0 - run.packing_fraction;
  m.value_max = 1.0;
  m.x_min = pic.slice_begin_s;
  m.x_max = pic.slice_end_s;
  m.y_min = -g.radius;
  m.y_max = g.radius;
  m.equal_aspect = false;
  m.x.label = "time [s]";
  m.y.label = g.axis("x");
  m.colour_bar_label = "porosity [-]";
  return m;
}

// ---------------------------------------------------------------- series

plot::LineChart series_pdf_chart(const ea::SeriesComparison& c, bool log_density) {
  plot::LineChart ch;
  ch.title = "porosity PDF, plane " + c.plane;
  ch.x.label = "porosity [-]";
  ch.y.label = "probability density [-]";
  ch.y.log = log_density;
  for (std::size_t k = 0; k < c.labels.size(); ++k) {
    ch.series.push_back(make_series(c.labels[k], to_std(c.pdf_centres), to_std(c.pdf_density.col(k))));
    ch.series.back().dash = plot::dash_pattern(static_cast<int>(k));
  }
  return ch;
}

plot::LineChart series_radial_chart(const ea::SeriesComparison& c) {
  plot::LineChart ch;
  ch.title = "radial porosity profile, plane " + c.plane;
  ch.x.label = "ring mean radius r/R [-]";
  ch.y.label = "time-averaged porosity [-]";
  ch.x.min = 0.0;
  ch.x.max = 1.0;
  for (std::size_t k = 0; k < c.labels.size(); ++k) {
    ch.series.push_back(make_series(c.labels[k], to_std(c.radial_radius.col(k)), to_std(c.radial_porosity.col(k)),
                                    plot::SeriesStyle::kLineMarkers));
    ch.series.back().dash = plot::dash_pattern(static_cast<int>(k));
  }
  return ch;
}

plot::LineChart versus_pressure_chart(const ea::SeriesComparison& c, const std::string& title,
                                      const std::string& y_label, double (*value)(const ea::SeriesRow&)) {
  std::vector<double> bar;
  for (double p : c.pressures_pa) bar.push_back(p / 1e5);
  plot::LineChart ch;
  ch.title = title + ", plane " + c.plane;
  ch.x.label = "pressure [bar]";
  ch.y.label = y_label;
  plot::Series s = make_series(c.plane, bar, {}, plot::SeriesStyle::kLineMarkers);
  for (const auto& r : c.rows) s.y.push_back(value(r));
  const auto finite = std::count_if(s.y.begin(), s.y.end(), [](double y) { return std::isfinite(y); });
  if (finite == 1) {  // one run: a labelled marker, no line to nowhere
    s.style = plot::SeriesStyle::kMarkers;
    s.marker_size = 5.0;
    s.label_points = true;
    // From zero: the one value's size reads off the axis (the quantities here are >= 0).
    for (double y : s.y)
      if (std::isfinite(y) && y > 0) {
        ch.y.min = 0.0;
        ch.y.max = 1.25 * y;  // room for the legend above the marker
      }
  }
  ch.series.push_back(s);
  return ch;
}

// ---------------------------------------------------------------- writing

namespace {
// Each file of a figure under "<file>.tmp-<pid>" first, renamed when complete: an error or
// a signal never leaves a partial (0-byte) PNG.
template <class Picture>
std::vector<std::string> write_figure_files(const Picture& p, const fs::path& stem, const FigureOptions& o,
                                            std::initializer_list<const char*> extensions = {".png", ".svg", ".csv"}) {
  const std::string tmp = ".tmp-" + std::to_string(::getpid());
  std::vector<std::string> files;
  for (const char* ext : extensions) {
    const std::string target = stem.string() + ext, staged = target + tmp;
    try {
      if (ext[1] == 'p')
        plot::write_png(p, staged, o.size);
      else if (ext[1] == 's')
        plot::write_svg(p, staged, o.size);
      else
        plot::write_csv(p, staged);
      fs::rename(staged, target);
    } catch (...) {
      std::error_code ec;
      fs::remove(staged, ec);
      throw;
    }
    files.push_back(target);
  }
  return files;
}
}  // namespace

std::vector<std::string> write_figure(const plot::LineChart& chart, const fs::path& stem, const FigureOptions& o) {
  return write_figure_files(chart, stem, o);
}

std::vector<std::string> write_figure(const plot::Heatmap& map, const fs::path& stem, const FigureOptions& o) {
  return write_figure_files(map, stem, o);
}

namespace {

// Collects the files to write (each picture built here, serially), then writes the PNG and
// CSV files on all cores (rendering and PNG compression are most of `ect analyze all`'s
// time; every file has a cairo surface of its own) and the SVG files after them, in order:
// cairo numbers its surfaces process-wide and writes the number into the SVG, so SVGs
// made concurrently would differ from run to run. The list of files keeps the order of
// the figures (png, svg, csv each); the first error in that order is thrown.
struct Writer {
  const FigureOptions& options;
  struct Entry {
    std::function<void()> parallel, serial;  // serial may be empty
    std::vector<std::string> files;
  };
  std::vector<Entry> entries;
  template <class Picture>
  void figure(Picture p, const fs::path& stem) {
    auto shared = std::make_shared<const Picture>(std::move(p));
    const FigureOptions& o = options;
    entries.push_back({[shared, stem, &o] { (void)write_figure_files(*shared, stem, o, {".png", ".csv"}); },
                       [shared, stem, &o] { (void)write_figure_files(*shared, stem, o, {".svg"}); },
                       {stem.string() + ".png", stem.string() + ".svg", stem.string() + ".csv"}});
  }
  void text(std::string s, const fs::path& path) {
    entries.push_back({[s = std::move(s), path] { write_text_atomic(path, s); }, {}, {path.string()}});
  }
  std::vector<std::string> run() {
    const long n = static_cast<long>(entries.size());
    std::vector<std::exception_ptr> failure(entries.size());
#pragma omp parallel for schedule(dynamic, 1)
    for (long k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      try {
        entries[i].parallel();
      } catch (...) {
        failure[i] = std::current_exception();
      }
    }
    for (const auto& f : failure)
      if (f) std::rethrow_exception(f);
    std::vector<std::string> files;
    for (auto& e : entries) {
      if (e.serial) e.serial();
      files.insert(files.end(), e.files.begin(), e.files.end());
    }
    return files;
  }
};

void write_run(const ea::AnalysisReport& report, const ea::RunReport& run, const fs::path& dir, Writer& out) {
  using K = ea::AnalysisKind;
  const K kind = report.kind;
  const ea::AnalyzeOptions& opt = report.options;
  const ImageAxes axes = image_axes(report);
  const FigureOptions& fo = out.options;
  auto coloured = [&](plot::Heatmap m) {
    m.colour_map = fo.colour_map;
    m.background = plot::no_data_colour(fo.colour_map);
    return m;
  };
  fs::create_directories(dir);
  if (ea::includes(kind, K::kPdf)) out.figure(pdf_chart(run, fo.log_pdf), dir / "pdf");
  if (ea::includes(kind, K::kRadial)) out.figure(radial_chart(run, opt.rings), dir / "radial");
  if (ea::includes(kind, K::kFluctuation) || ea::includes(kind, K::kPdf))
    out.text(ea::fluctuation_csv(run.analysis.fluctuation), dir / "fluctuation.csv");
  if (ea::includes(kind, K::kSpectrum)) out.figure(spectrum_chart(run, opt.quantity), dir / "spectrum");
  if (ea::includes(kind, K::kVelocity) && run.analysis.velocity) {
    const auto& v = *run.analysis.velocity;
    out.figure(ccf_chart(run, v, opt.peak_on), dir / "ccf");
    out.figure(ccf_raw_chart(run, v), dir / "ccf_raw");
    if (!v.sliding.empty() && v.sliding_valid > 0) out.figure(velocity_sliding_chart(run, v), dir / "velocity_sliding");
    if (v.region == ea::CcfRegion::kRing) {
      const plot::LineChart c = velocity_rings_chart(run, v);
      if (any_finite(c.series.front().y)) out.figure(c, dir / "velocity_rings");
    } else if (v.region == ea::CcfRegion::kPixel) {
      out.figure(coloured(velocity_pixels_heatmap(run, v, axes)), dir / "velocity_pixels");
    }
  }
  for (const auto& pic : run.pictures) {
    out.figure(coloured(frame_heatmap(run, pic, axes)), dir / ("frame_" + ea::file_label(pic.plane)));
    out.figure(coloured(slice_heatmap(run, pic, axes)), dir / ("slice_" + ea::file_label(pic.plane)));
  }
}

void write_series(const ea::AnalysisReport& report, const fs::path& dir, Writer& out) {
  using K = ea::AnalysisKind;
  const K kind = report.kind;
  fs::create_directories(dir);
  const std::string first_plane = report.series.empty() ? "" : report.series.front().plane;
  for (const auto& c : report.series) {
    const std::string fp = ea::file_label(c.plane);
    if (ea::includes(kind, K::kPdf)) out.figure(series_pdf_chart(c, out.options.log_pdf), dir / ("pdf_" + fp));
    if (ea::includes(kind, K::kRadial)) out.figure(series_radial_chart(c), dir / ("radial_" + fp));
    auto versus = [&](const std::string& title, const std::string& ylabel, double (*value)(const ea::SeriesRow&),
                      const std::string& stem) {
      const plot::LineChart ch = versus_pressure_chart(c, title, ylabel, value);
      if (any_finite(ch.series.front().y)) out.figure(ch, dir / (stem + "_" + fp));
    };
    if (ea::includes(kind, K::kFluctuation)) {
      versus("porosity fluctuation", "std of plane-averaged porosity [-]",
             [](const ea::SeriesRow& r) { return r.std_porosity; }, "fluctuation");
      versus("average gas fraction", "average gas fraction [-]", [](const ea::SeriesRow& r) { return r.mean_porosity; },
             "gas_fraction");
    }
    if (ea::includes(kind, K::kVelocity) && c.plane == first_plane) {  // one velocity per run, not per plane
      versus("bubble velocity (overall cross-correlation)", "bubble velocity [m/s]",
             [](const ea::SeriesRow& r) { return r.velocity_valid ? r.velocity_m_s : kNaN; }, "velocity");
      versus("correlation strength (eq. 6.2)", "CS [-]", [](const ea::SeriesRow& r) { return r.correlation_strength; },
             "strength");
    }
    out.text(ea::series_table_csv(c), dir / ("table_" + fp + ".csv"));
  }
}

}  // namespace

std::vector<std::string> write_analysis(const ea::AnalysisReport& report, const fs::path& dir,
                                        const FigureOptions& options) {
  options.validate();
  Writer out{options, {}};
  fs::create_directories(dir);
  for (const auto& run : report.runs) write_run(report, run, dir / ea::file_label(run.spec.label), out);
  write_series(report, dir / "series", out);
  return out.run();
}

}  // namespace ect::figures
