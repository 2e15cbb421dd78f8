// Output of the reconstruction method study: CSV tables, charts, the image grid and
// the markdown report (method_study.hpp).
#include <cairo/cairo-svg.h>
#include <cairo/cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/plot/chart.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/sim/method_study.hpp"

namespace ect::sim {
namespace {

namespace fs = std::filesystem;
namespace rc = reconstruct;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(double v, const char* f = "%.3g") {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// "0%", "1%", "0.5%".
std::string percent(double level) { return fmt(100.0 * level, "%g") + "%"; }
// File-name form of a noise level: "noise-1pct".
std::string noise_tag(double level) {
  std::string s = fmt(100.0 * level, "%g");
  std::replace(s.begin(), s.end(), '.', 'p');
  return "noise-" + s + "pct";
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path + ": cannot open for writing");
  out << text;
  if (!out) throw Error(path + ": write failed");
}

// Families with an iteration count (semiconvergence charts), in chart order: each
// textbook family followed by its product form when swept.
std::vector<std::string> iterative_families(const StudyResult& r) {
  std::vector<std::string> out;
  const auto swept = r.families();
  for (auto m : {rc::Method::kLandweber, rc::Method::kProjectedLandweber, rc::Method::kIlbp})
    for (const std::string& f : {rc::to_string(m), rc::to_string(m) + "+prior"})
      if (std::find(swept.begin(), swept.end(), f) != swept.end()) out.push_back(f);
  return out;
}

// File-name form of a family: "landweber+prior" -> "landweber-prior".
std::string family_tag(std::string f) {
  std::replace(f.begin(), f.end(), '+', '-');
  return f;
}

// --- CSV tables ---------------------------------------------------------------------

std::string points_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,noise,method,family,product_form,label,iterations,relaxation,tikhonov_t,ilbp_gain,frames,relative_error,relative_error_max,"
        "truncated_error,correlation,mean_porosity_error,pdf_l1";
  for (int t : r.options.thread_counts) os << ",fps_" << t << "thread" << (t > 1 ? "s" : "");
  os << ",setup_s,noise_gain,iterations_mean,diverged,out_of_range_pixels,pareto,pareto_truncated\n";
  for (const auto& p : r.points) {
    const auto& s = p.setting;
    os << p.case_name << ',' << p.noise << ',' << rc::to_string(s.method) << ',' << s.family() << ','
       << (s.secant_rows() ? 1 : 0) << ',' << csv_field(s.label()) << ',' << s.iterations << ',' << s.relaxation << ',' << s.tikhonov_t << ',' << s.ilbp_gain << ',' << p.frames << ','
       << p.relative_error << ',' << p.relative_error_max << ',' << p.truncated_error << ',' << p.correlation << ','
       << p.mean_porosity_error << ',' << p.pdf_l1;
    for (double f : p.frames_per_second) os << ',' << f;
    os << ',' << p.setup_seconds << ',' << p.noise_gain << ',' << p.iterations_mean << ',' << (p.diverged ? 1 : 0)
       << ',' << p.out_of_range_pixels << ',' << (p.pareto ? 1 : 0) << ',' << (p.pareto_truncated ? 1 : 0) << '\n';
  }
  return os.str();
}

std::string phantoms_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,noise,family,label,phantom,relative_error,truncated_error,correlation,mean_porosity_error,pdf_l1\n";
  for (const auto& q : r.phantom_points) {
    const auto& p = r.points[q.point];
    os << p.case_name << ',' << p.noise << ',' << p.setting.family() << ',' << csv_field(p.setting.label()) << ','
       << q.phantom << ','
       << q.relative_error << ',' << q.truncated_error << ',' << q.correlation << ',' << q.mean_porosity_error << ','
       << q.pdf_l1 << '\n';
  }
  return os.str();
}

std::string discrepancy_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,noise,method,optimal_iterations,minimum_error,final_error,discrepancy_iterations_mean,"
        "discrepancy_iterations_min,discrepancy_iterations_max,discrepancy_error\n";
  for (const auto& d : r.discrepancy)
    os << d.case_name << ',' << d.noise << ',' << rc::to_string(d.method) << ',' << d.optimal_iterations << ','
       << d.minimum_error << ',' << d.final_error << ',' << d.iterations_mean << ',' << d.iterations_min << ','
       << d.iterations_max << ',' << d.error << '\n';
  return os.str();
}

std::string concentration_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,phantom,data_rule,model,mean_porosity_error,rms_porosity_error,out_of_range\n";
  for (const auto& c : r.concentration)
    os << c.case_name << ',' << c.phantom << ',' << c.data_rule << ',' << concentration::to_string(c.model) << ','
       << c.mean_porosity_error << ',' << c.rms_porosity_error << ',' << c.out_of_range << '\n';
  return os.str();
}

std::string linearity_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "sensor,contrast,phantom,rms_error,max_error,rms_error_fixed_s,image_error_fd,image_error_linear\n";
  for (const auto& l : r.linearity)
    os << l.sensor_name << ',' << l.contrast << ',' << l.phantom << ',' << l.rms_error << ',' << l.max_error << ','
       << l.rms_error_fixed << ',' << l.image_error_fd << ',' << l.image_error_linear << '\n';
  return os.str();
}

std::string cases_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,sensor,sensor_file,electrodes,pairs,pixels,eps_low,eps_high,packing_fraction,pixel_size_m,"
        "data_spacing_m,data_nodes,data_solves,data_seconds,sensitivity_spacing_m,sensitivity_nodes,"
        "sensitivity_seconds,sigma_max,sigma_min,condition_number\n";
  for (const auto& c : r.cases)
    os << c.name << ',' << c.sensor_name << ',' << csv_field(c.sensor_file) << ',' << c.electrodes << ',' << c.pairs
       << ',' << c.pixels << ',' << c.eps_low << ',' << c.eps_high << ',' << c.packing_fraction << ','
       << c.pixel_size_m << ',' << c.data_spacing_m << ',' << c.data_nodes << ',' << c.data_solves << ','
       << c.data_seconds << ',' << c.sensitivity_spacing_m << ',' << c.sensitivity_nodes << ','
       << c.sensitivity_seconds << ',' << c.sigma_max << ',' << c.sigma_min << ',' << c.condition_number << '\n';
  return os.str();
}

// --- Charts ---------------------------------------------------------------------------

void write_chart(const plot::LineChart& chart, const std::string& stem, std::vector<std::string>& written) {
  plot::write_png(chart, stem + ".png", {900, 620});
  plot::write_svg(chart, stem + ".svg", {900, 620});
  plot::write_csv(chart, stem + ".csv");
  for (const char* ext : {".png", ".svg", ".csv"}) written.push_back(stem + ext);
}

plot::LineChart pareto_chart(const StudyResult& r, const std::string& case_name, double level, bool truncated) {
  plot::LineChart c;
  auto error = [&](const MethodPoint& p) { return truncated ? p.truncated_error : p.relative_error; };
  c.title = case_name + ", noise " + percent(level) + ": " + (truncated ? "error of K truncated to [0,1]" : "relative image error") +
            " vs frames/s";
  c.x = {"reconstruction speed [frames/s, 1 thread]", true, {}, {}};
  c.y = {truncated ? "mean relative error of P(K) [-]" : "mean relative image error [-]", false, {}, {}};
  // The axis shows up to 2.5x the best error: the worst (noise-dominated) settings would
  // otherwise squeeze the interesting part; they are still in the CSV.
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (const auto& p : r.points)
    if (p.case_name == case_name && p.noise == level && std::isfinite(error(p))) {
      lo = std::min(lo, error(p));
      hi = std::max(hi, error(p));
    }
  if (std::isfinite(lo) && hi > lo) {
    c.y.min = 0.0;
    // 40% headroom: the legend sits in the top right corner, above the data.
    c.y.max = 1.4 * std::min(hi * 1.05, 2.5 * lo);
  }
  // One series per family, so that the product forms (+prior) are told apart from the
  // textbook forms of the same method.
  int colour = 0;
  for (const auto& family : r.families()) {
    plot::Series s;
    s.label = family;
    s.style = plot::SeriesStyle::kMarkers;
    s.colour = plot::palette(colour++);
    for (const auto& p : r.points)
      if (p.case_name == case_name && p.noise == level && p.setting.family() == family && std::isfinite(error(p))) {
        s.x.push_back(p.frames_per_second.front());
        s.y.push_back(error(p));
      }
    if (!s.x.empty()) c.series.push_back(s);
  }
  plot::Series front;
  front.label = "Pareto front";
  front.style = plot::SeriesStyle::kLineMarkers;
  front.colour = plot::Colour{0, 0, 0, 1};
  front.marker_size = 3;
  std::vector<std::pair<double, double>> pts;
  for (const auto& p : r.points)
    if (p.case_name == case_name && p.noise == level && (truncated ? p.pareto_truncated : p.pareto))
      pts.emplace_back(p.frames_per_second.front(), error(p));
  std::sort(pts.begin(), pts.end());
  for (const auto& [x, y] : pts) {
    front.x.push_back(x);
    front.y.push_back(y);
  }
  if (!front.x.empty()) c.series.push_back(front);
  return c;
}

plot::LineChart semiconvergence_chart(const StudyResult& r, const std::string& case_name, const std::string& family) {
  plot::LineChart c;
  rc::Method method = rc::Method::kLandweber;
  for (const auto& p : r.points)
    if (p.setting.family() == family) {
      method = p.setting.method;
      break;
    }
  const bool ilbp = method == rc::Method::kIlbp;
  c.title = case_name + ": " + family + " error vs iterations" +
            (ilbp ? "" : " (L = " + fmt(r.options.semiconvergence_relaxation, "%g") + " x 2/sigma_max^2)");
  c.x = {"iterations N [-]", true, {}, {}};
  c.y = {"mean relative image error [-]", false, {}, {}};
  plot::Series minima, stops;
  minima.label = "minimum";
  minima.style = plot::SeriesStyle::kMarkers;
  minima.colour = plot::Colour{0, 0, 0, 1};
  minima.marker_size = 9;
  stops.label = "discrepancy-principle stop";
  stops.style = plot::SeriesStyle::kMarkers;
  stops.colour = plot::Colour{0.85, 0.1, 0.1, 1};
  stops.marker_size = 9;
  int colour = 0;
  for (double level : r.options.noise_levels) {
    plot::Series s;
    s.label = "noise " + percent(level);
    s.style = plot::SeriesStyle::kLineMarkers;
    s.colour = plot::palette(colour++);
    s.marker_size = 4;
    std::vector<std::pair<double, double>> pts;
    for (const auto& p : r.points)
      if (p.case_name == case_name && p.noise == level && p.setting.family() == family &&
          (ilbp || p.setting.relaxation == r.options.semiconvergence_relaxation))
        pts.emplace_back(p.setting.iterations, p.relative_error);
    std::sort(pts.begin(), pts.end());
    if (pts.empty()) continue;
    double best = std::numeric_limits<double>::infinity(), bx = 0;
    for (const auto& [x, y] : pts) {
      s.x.push_back(x);
      s.y.push_back(y);
      if (y < best) best = y, bx = x;
    }
    c.series.push_back(s);
    minima.x.push_back(bx);
    minima.y.push_back(best);
    // Discrepancy stops exist for the textbook forms only (DiscrepancyPoint).
    for (const auto& d : r.discrepancy)
      if (d.case_name == case_name && d.noise == level && rc::to_string(d.method) == family) {
        stops.x.push_back(std::max(1.0, d.iterations_mean));
        stops.y.push_back(d.error);
      }
  }
  if (!minima.x.empty()) c.series.push_back(minima);
  if (!stops.x.empty()) c.series.push_back(stops);
  return c;
}

std::vector<std::string> linearity_sensors(const StudyResult& r) {
  std::vector<std::string> out;
  for (const auto& l : r.linearity)
    if (std::find(out.begin(), out.end(), l.sensor_name) == out.end()) out.push_back(l.sensor_name);
  return out;
}

// Mean (or max) over phantoms of a linearity measure, per contrast, for one sensor.
std::vector<std::pair<double, double>> linearity_curve(const StudyResult& r, const std::string& sensor,
                                                       double LinearityPoint::*field, bool max) {
  std::map<double, std::pair<double, int>> acc;
  for (const auto& l : r.linearity)
    if (l.sensor_name == sensor) {
      auto& a = acc[l.contrast];
      a.first = max ? std::max(a.first, l.*field) : a.first + l.*field;
      a.second++;
    }
  std::vector<std::pair<double, double>> out;
  for (const auto& [k, a] : acc) out.emplace_back(k, max ? a.first : a.first / a.second);
  return out;
}

plot::LineChart linearity_chart(const StudyResult& r) {
  plot::LineChart c;
  c.title = "Linear model S K against the FD solver (normalised capacitance)";
  c.x = {"contrast eps_high / eps_low [-]", true, {}, {}};
  c.y = {"error of S K [normalised units]", true, {}, {}};
  int colour = 0;
  double xmin = 1e300, xmax = -1e300;
  for (const auto& sensor : linearity_sensors(r)) {
    const auto col = plot::palette(colour++);
    plot::Series mean, mx;
    mean.label = sensor + " RMS over pairs (mean of phantoms)";
    mean.style = plot::SeriesStyle::kLineMarkers;
    mean.colour = col;
    mx.label = sensor + " max |error| (worst phantom)";
    mx.style = plot::SeriesStyle::kLine;
    mx.colour = col;
    mx.line_width = 0.8;
    for (const auto& [k, v] : linearity_curve(r, sensor, &LinearityPoint::rms_error, false)) {
      mean.x.push_back(k);
      mean.y.push_back(v);
      xmin = std::min(xmin, k);
      xmax = std::max(xmax, k);
    }
    for (const auto& [k, v] : linearity_curve(r, sensor, &LinearityPoint::max_error, true)) {
      mx.x.push_back(k);
      mx.y.push_back(v);
    }
    c.series.push_back(mean);
    c.series.push_back(mx);
  }
  for (double level : r.options.noise_levels)
    if (level > 0 && xmax > xmin) {
      plot::Series s;
      s.label = "noise " + percent(level);
      s.colour = plot::Colour{0.5, 0.5, 0.5, 1};
      s.line_width = 0.8;
      s.x = {xmin, xmax};
      s.y = {level, level};
      c.series.push_back(s);
    }
  return c;
}

plot::LineChart linearity_image_chart(const StudyResult& r) {
  plot::LineChart c;
  c.title = "Image error from FD data vs from S K data (" + r.options.linear_setting.label() + ")";
  c.x = {"contrast eps_high / eps_low [-]", true, {}, {}};
  c.y = {"mean relative image error [-]", false, {}, {}};
  int colour = 0;
  for (const auto& sensor : linearity_sensors(r)) {
    const auto col = plot::palette(colour++);
    plot::Series fd, lin;
    fd.label = sensor + " FD data";
    fd.style = plot::SeriesStyle::kLineMarkers;
    fd.colour = col;
    lin.label = sensor + " S K data";
    lin.style = plot::SeriesStyle::kLine;
    lin.colour = col;
    for (const auto& [k, v] : linearity_curve(r, sensor, &LinearityPoint::image_error_fd, false)) {
      fd.x.push_back(k);
      fd.y.push_back(v);
    }
    for (const auto& [k, v] : linearity_curve(r, sensor, &LinearityPoint::image_error_linear, false)) {
      lin.x.push_back(k);
      lin.y.push_back(v);
    }
    c.series.push_back(fd);
    c.series.push_back(lin);
  }
  return c;
}

// --- The methods x phantoms image grid (thesis Figure 3.10) ---------------------------

struct GridLayout {
  int columns = 0, rows = 0;
  double panel = 96, column_width = 132, header = 48, row_label = 15, caption = 26, margin = 10;
  double width() const { return 2 * margin + columns * column_width; }
  double height() const { return 2 * margin + header + rows * (row_label + panel + caption); }
};

void draw_grid(cairo_t* cr, const StudyResult& r, const std::vector<const GridPanel*>& panels,
               const std::vector<std::string>& phantoms, const std::vector<std::string>& rows, const GridLayout& L,
               const std::string& title, const std::string& subtitle) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 12);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, L.margin, L.margin + 12);
  cairo_show_text(cr, title.c_str());
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 9);
  cairo_move_to(cr, L.margin, L.margin + 25);
  cairo_show_text(cr, subtitle.c_str());
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 10);
  for (std::size_t j = 0; j < phantoms.size(); ++j) {
    cairo_move_to(cr, L.margin + j * L.column_width, L.margin + L.header - 6);
    cairo_show_text(cr, phantoms[j].c_str());
  }
  const int n = r.grid_n;
  const double cell = L.panel / n;
  const plot::Colour bg{0.72, 0.78, 0.86, 1.0};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double y0 = L.margin + L.header + i * (L.row_label + L.panel + L.caption);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, 10);
    cairo_move_to(cr, L.margin, y0 + 11);
    cairo_show_text(cr, rows[i].c_str());
    cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    for (std::size_t j = 0; j < phantoms.size(); ++j) {
      const GridPanel* g = panels[i * phantoms.size() + j];
      if (!g) continue;
      const double x0 = L.margin + j * L.column_width, py = y0 + L.row_label;
      // One n x n image surface per panel, scaled up without interpolation: compact in SVG
      // (one embedded PNG instead of n*n rectangles) and pixel-exact in PNG.
      cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, n, n);
      cairo_surface_flush(img);
      unsigned char* data = cairo_image_surface_get_data(img);
      const int stride = cairo_image_surface_get_stride(img);
      for (int p = 0; p < n * n; ++p) {
        const double v = g->image[p];
        const plot::Colour c = std::isfinite(v) ? plot::map_colour(plot::ColourMap::kGrey, v) : bg;
        auto byte = [](double x) { return static_cast<std::uint32_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0)); };
        auto* px = reinterpret_cast<std::uint32_t*>(data + (p / n) * stride) + (p % n);
        *px = (0xFFu << 24) | (byte(c.r) << 16) | (byte(c.g) << 8) | byte(c.b);
      }
      cairo_surface_mark_dirty(img);
      cairo_save(cr);
      cairo_translate(cr, x0, py);
      cairo_scale(cr, cell, cell);
      cairo_set_source_surface(cr, img, 0, 0);
      cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
      cairo_rectangle(cr, 0, 0, n, n);
      cairo_fill(cr);
      cairo_restore(cr);
      cairo_surface_destroy(img);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_set_font_size(cr, 9);
      const std::string caption = g->truth ? "truth (X)"
                                           : "e=" + fmt(g->relative_error, "%.2f") + " eP=" + fmt(g->truncated_error, "%.2f") +
                                                 " r=" + fmt(g->correlation, "%.2f");
      cairo_move_to(cr, x0, py + L.panel + 12);
      cairo_show_text(cr, caption.c_str());
    }
  }
}

void write_grid(const StudyResult& r, const std::string& case_name, double level, const std::string& stem,
                std::vector<std::string>& written) {
  std::vector<std::string> phantoms, rows;
  for (const auto& g : r.grid)
    if (g.case_name == case_name && g.noise == level) {
      if (std::find(phantoms.begin(), phantoms.end(), g.phantom) == phantoms.end()) phantoms.push_back(g.phantom);
      if (std::find(rows.begin(), rows.end(), g.row) == rows.end()) rows.push_back(g.row);
    }
  if (phantoms.empty()) return;
  std::vector<const GridPanel*> panels(rows.size() * phantoms.size(), nullptr);
  for (const auto& g : r.grid)
    if (g.case_name == case_name && g.noise == level) {
      const auto i = std::find(rows.begin(), rows.end(), g.row) - rows.begin();
      const auto j = std::find(phantoms.begin(), phantoms.end(), g.phantom) - phantoms.begin();
      panels[static_cast<std::size_t>(i) * phantoms.size() + static_cast<std::size_t>(j)] = &g;
    }
  GridLayout L;
  L.columns = static_cast<int>(phantoms.size());
  L.rows = static_cast<int>(rows.size());
  const std::string title = case_name + ", noise " + percent(level);
  const std::string subtitle =
      "K_EN shown truncated to [0,1]: black 0 = gas, white 1 = packed bed. e = relative error of K, "
      "eP = of the truncated K, r = correlation";
  const int w = static_cast<int>(std::ceil(std::max(L.width(), 720.0))), h = static_cast<int>(std::ceil(L.height()));
  {
    cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
    cairo_t* cr = cairo_create(s);
    draw_grid(cr, r, panels, phantoms, rows, L, title, subtitle);
    cairo_destroy(cr);
    const auto st = cairo_surface_write_to_png(s, (stem + ".png").c_str());
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) throw Error(stem + ".png: cannot write (" + cairo_status_to_string(st) + ")");
  }
  {
    cairo_surface_t* s = cairo_svg_surface_create((stem + ".svg").c_str(), w, h);
    cairo_t* cr = cairo_create(s);
    draw_grid(cr, r, panels, phantoms, rows, L, title, subtitle);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    const auto st = cairo_surface_status(s);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) throw Error(stem + ".svg: cannot write (" + cairo_status_to_string(st) + ")");
  }
  written.push_back(stem + ".png");
  written.push_back(stem + ".svg");
}

// --- Report helpers -------------------------------------------------------------------

const MethodPoint* point_at(const StudyResult& r, long i) {
  return i < 0 ? nullptr : &r.points[static_cast<std::size_t>(i)];
}

// Fastest point (1 thread) whose error is within `factor` of the best of its case/noise.
const MethodPoint* fastest_within(const StudyResult& r, const std::string& c, double level, double factor) {
  const MethodPoint* best = point_at(r, r.best_point(c, level));
  if (!best) return nullptr;
  const MethodPoint* out = nullptr;
  for (const auto& p : r.points)
    if (p.case_name == c && p.noise == level && std::isfinite(p.relative_error) &&
        p.relative_error <= factor * best->relative_error &&
        (!out || p.frames_per_second.front() > out->frames_per_second.front()))
      out = &p;
  return out;
}

std::string fps_text(double fps) {
  if (!std::isfinite(fps)) return "n/a";
  if (fps >= 10000) return fmt(fps / 1000.0, "%.0f") + " k";
  if (fps >= 1000) return fmt(fps / 1000.0, "%.1f") + " k";
  return fmt(fps, "%.0f");
}

std::string fps_cells(const MethodPoint& p) {
  std::string s;
  for (std::size_t t = 0; t < p.frames_per_second.size(); ++t)
    s += (t ? " / " : "") + fps_text(p.frames_per_second[t]);
  return s;
}

// "1 / 2": the thread counts of the timing.
std::string thread_list(const StudyResult& r) {
  std::string s;
  for (std::size_t t = 0; t < r.options.thread_counts.size(); ++t)
    s += (t ? " / " : "") + std::to_string(r.options.thread_counts[t]);
  return s;
}

std::string thread_header(const StudyResult& r) { return "frames/s (" + thread_list(r) + " thr.)"; }

std::string image_link(const std::string& prefix, const std::string& file, const std::string& alt) {
  return "![" + alt + "](" + prefix + "/" + file + ")\n";
}

// Largest contrast whose mean RMS S*K error is below `level` (NaN if none).
double largest_contrast_below(const StudyResult& r, const std::string& sensor, double level) {
  double out = kNaN;
  for (const auto& [k, v] : linearity_curve(r, sensor, &LinearityPoint::rms_error, false)) {
    if (v < level) out = k;
    else break;
  }
  return out;
}

// Signed relative change of `to` against `from`, "-45%".
std::string change_text(double from, double to) {
  if (!(from > 0) || !std::isfinite(to)) return "-";
  return fmt(100.0 * (to / from - 1.0), "%+.0f") + "%";
}

// Range "a to b" of signed percentages (already in %), or "-" if empty.
std::string range_text(const std::vector<double>& v) {
  if (v.empty()) return "-";
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return fmt(*lo, "%+.0f") + "% to " + fmt(*hi, "%+.0f") + "%";
}

// The product form (prior = lbp, secant rows) against the textbook form, and the
// `ect reconstruct` default against the best projected Landweber. Empty without product forms.
std::string product_form_section(const StudyResult& r) {
  const auto& o = r.options;
  const auto fams = r.families();
  auto swept = [&](const std::string& f) { return std::find(fams.begin(), fams.end(), f) != fams.end(); };
  if (!o.product_forms || !swept("landweber+prior")) return "";
  const MethodSetting def = product_default_setting();
  MethodSetting twin = def;
  twin.product_form = false;
  const std::string pl = rc::to_string(rc::Method::kProjectedLandweber);
  std::ostringstream md;
  md << "## Product form against the textbook form\n\n";
  md << "`ect reconstruct` reconstructs by default with `" << def.label()
     << "` (`pipeline::default_run_reconstruction()`: prior = lbp and secant row scaling, docs/reconstruction.md "
        "\"Reference image and row scaling\"). Per case and noise level: the best textbook landweber against the "
        "best landweber+prior of the same grid, the default against its textbook twin `"
     << twin.label() << "`, and the default against the best projected-landweber (the most accurate iterative "
        "method; textbook S). Change = e(second) / e(first) - 1; frames/s on 1 thread.\n\n";
  md << "| case | noise | best landweber | e | best landweber+prior | e | change | " << twin.label() << " e | "
     << def.label() << " e / eP | change | on front | frames/s | best " << pl
     << " | e | frames/s | default e / PL e | default speed / PL speed |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::vector<double> best_change, default_change, vs_pl, speedup;
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, "landweber"));
      const MethodPoint* bp = point_at(r, r.best_point_of_family(c.name, level, "landweber+prior"));
      const MethodPoint* tw = point_at(r, r.find_point(c.name, level, twin));
      const MethodPoint* d = point_at(r, r.find_point(c.name, level, def));
      const MethodPoint* p = point_at(r, r.best_point_of_family(c.name, level, pl));
      if (!bt || !bp) continue;
      auto e = [](const MethodPoint* q) { return q ? fmt(q->relative_error, "%.3f") : std::string("-"); };
      auto f1 = [](const MethodPoint* q) { return q ? fps_text(q->frames_per_second.front()) : std::string("-"); };
      best_change.push_back(100.0 * (bp->relative_error / bt->relative_error - 1.0));
      if (tw && d) default_change.push_back(100.0 * (d->relative_error / tw->relative_error - 1.0));
      if (d && p) {
        vs_pl.push_back(100.0 * (d->relative_error / p->relative_error - 1.0));
        speedup.push_back(d->frames_per_second.front() / p->frames_per_second.front());
      }
      md << "| " << c.name << " | " << percent(level) << " | " << bt->setting.label() << " | " << e(bt) << " | "
         << bp->setting.label() << " | " << e(bp) << " | " << change_text(bt->relative_error, bp->relative_error)
         << " | " << e(tw) << " | " << (d ? e(d) + " / " + fmt(d->truncated_error, "%.3f") : "-") << " | "
         << (tw && d ? change_text(tw->relative_error, d->relative_error) : "-") << " | "
         << (d ? (d->pareto ? "yes" : "no") : "-") << " | " << f1(d) << " | " << (p ? p->setting.label() : "-")
         << " | " << e(p) << " | " << f1(p) << " | "
         << (d && p ? fmt(d->relative_error / p->relative_error, "%.2f") : "-") << " | "
         << (d && p ? fmt(d->frames_per_second.front() / p->frames_per_second.front(), "%.0f") + "x" : "-")
         << " |\n";
    }
  if (swept("tikhonov+prior")) {
    md << "\n| case | noise | best tikhonov | e | best tikhonov+prior | e | change |\n|---|---|---|---|---|---|---|\n";
    for (const auto& c : r.cases)
      for (double level : o.noise_levels) {
        const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, "tikhonov"));
        const MethodPoint* bp = point_at(r, r.best_point_of_family(c.name, level, "tikhonov+prior"));
        if (!bt || !bp) continue;
        md << "| " << c.name << " | " << percent(level) << " | " << bt->setting.label() << " | "
           << fmt(bt->relative_error, "%.3f") << " | " << bp->setting.label() << " | " << fmt(bp->relative_error, "%.3f")
           << " | " << change_text(bt->relative_error, bp->relative_error) << " |\n";
      }
  }
  md << "\nOver all cases and noise levels: best landweber+prior against best textbook landweber "
     << range_text(best_change) << "; the default `" << def.label() << "` against `" << twin.label() << "` "
     << range_text(default_change) << "; the default's error against the best projected-landweber "
     << range_text(vs_pl);
  if (!speedup.empty()) {
    const auto [lo, hi] = std::minmax_element(speedup.begin(), speedup.end());
    md << ", at " << fmt(*lo, "%.0f") << "x to " << fmt(*hi, "%.0f") << "x its frames/s";
  }
  md << ".\n\n";
  return md.str();
}

}  // namespace

std::vector<std::string> write_study(const StudyResult& r, const StudyWriteOptions& o) {
  require(!o.output_dir.empty(), "write_study", "output_dir", "''", "a directory");
  std::vector<std::string> written;
  const fs::path dir(o.output_dir), figs = dir / "figures";
  fs::create_directories(figs);
  auto table = [&](const std::string& name, const std::string& text) {
    const std::string p = (dir / name).string();
    write_file(p, text);
    written.push_back(p);
  };
  table("points.csv", points_csv(r));
  table("phantoms.csv", phantoms_csv(r));
  table("discrepancy.csv", discrepancy_csv(r));
  table("concentration.csv", concentration_csv(r));
  table("linearity.csv", linearity_csv(r));
  table("cases.csv", cases_csv(r));
  for (const auto& c : r.cases) {
    for (double level : r.options.noise_levels) {
      for (bool truncated : {false, true}) {
        const auto chart = pareto_chart(r, c.name, level, truncated);
        const std::string stem = std::string(truncated ? "pareto-truncated-" : "pareto-") + c.name + "-" + noise_tag(level);
        if (!chart.series.empty()) write_chart(chart, (figs / stem).string(), written);
      }
      write_grid(r, c.name, level, (figs / ("grid-" + c.name + "-" + noise_tag(level))).string(), written);
    }
    for (const auto& f : iterative_families(r)) {
      const auto chart = semiconvergence_chart(r, c.name, f);
      if (!chart.series.empty())
        write_chart(chart, (figs / ("semiconvergence-" + c.name + "-" + family_tag(f))).string(), written);
    }
  }
  if (!r.linearity.empty()) {
    write_chart(linearity_chart(r), (figs / "linearity").string(), written);
    write_chart(linearity_image_chart(r), (figs / "linearity-image").string(), written);
  }
  if (!o.report_path.empty()) {
    const fs::path report(o.report_path);
    if (report.has_parent_path()) fs::create_directories(report.parent_path());
    const fs::path base = report.has_parent_path() ? report.parent_path() : fs::path(".");
    const std::string prefix = fs::relative(fs::absolute(figs), fs::absolute(base)).generic_string();
    write_file(o.report_path, study_report(r, o.command, prefix));
    written.push_back(o.report_path);
  }
  return written;
}

std::string study_report(const StudyResult& r, const std::string& command, const std::string& prefix) {
  const auto& o = r.options;
  std::ostringstream md;
  md << "# Reconstruction methods: accuracy, speed and failure modes\n\n";
  md << "Generated by `ect bench` (library: `ect::sim::run_method_study`, `sim/include/ect/sim/method_study.hpp`) "
        "from measured numbers; every table below is recomputed when the command is run again.\n\n";
  md << "* Command: `" << (command.empty() ? "(library call)" : command) << "`\n";
  md << "* Date (UTC): " << r.environment.date_utc << ", libect " << r.environment.toolkit_version << "\n";
  md << "* Machine: " << r.environment.cpu_model << ", " << r.environment.hardware_threads
     << " hardware threads (`nproc`), vector extensions " << r.environment.simd_flags
     << "; shared with other jobs, so speeds are indicative (best of repeated calls)\n";
  md << "* Build: " << r.environment.compiler << "\n";
  md << "* Wall time of the whole study: " << fmt(r.total_seconds, "%.0f") << " s\n";
  md << "* Data: capacitances from the full finite-volume solver on a mesh finer than the pixels "
        "(never from S K), calibrated with FD solves of the empty and packed sensor; noise "
     << [&] {
          std::string s;
          for (std::size_t i = 0; i < o.noise_levels.size(); ++i) s += (i ? ", " : "") + percent(o.noise_levels[i]);
          return s;
        }()
     << " of each pair's C_H - C_L (Gaussian, seeded, " << o.noise_realisations
     << " realisations per phantom and noise level > 0).\n\n";

  // Cases.
  md << "## Cases\n\n| case | sensor | eps gas / packed | pairs x pixels | sigma_max | condition | data mesh | "
        "S mesh | S build [s] | FD data [s] (solves) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.cases)
    md << "| " << c.name << " | " << c.sensor_name << " | " << fmt(c.eps_low, "%.3g") << " / " << fmt(c.eps_high, "%.3g")
       << " | " << c.pairs << " x " << c.pixels << " | " << fmt(c.sigma_max, "%.3g") << " | "
       << fmt(c.condition_number, "%.3g") << " | " << fmt(c.data_spacing_m * 1e3, "%.2f") << " mm, " << c.data_nodes
       << " nodes | " << fmt(c.sensitivity_spacing_m * 1e3, "%.2f") << " mm, " << c.sensitivity_nodes << " nodes | "
       << fmt(c.sensitivity_seconds, "%.2f") << " | " << fmt(c.data_seconds, "%.1f") << " (" << c.data_solves << ") |\n";
  md << "\nPixel size: ";
  for (std::size_t i = 0; i < r.cases.size(); ++i)
    md << (i ? ", " : "") << r.cases[i].name << " " << fmt(r.cases[i].pixel_size_m * 1e3, "%.2f") << " mm";
  md << ". Phantoms (`sim/include/ect/sim/phantoms.hpp`): ";
  const auto labels = phantom_labels(o.phantoms);
  for (std::size_t i = 0; i < o.phantoms.size(); ++i)
    md << (i ? ", " : "") << "`" << labels[i] << "` (" << o.phantoms[i].description() << ")";
  md << ".\n\n";
  md << "Measures (mean over phantoms and noise realisations): **e** = relative image error "
        "||K - X||/||X - mean X|| on the masked pixels (1 = as bad as the flat mean image), **eP** = the same for "
        "P(K) = K truncated to [0, 1] (as the thesis images are shown; equal to e for ilbp and projected-landweber), "
        "**r** = correlation "
        "coefficient, **dP** = error of the plane-mean porosity (porosity 1 - alpha K, parallel model, alpha = "
     << fmt(r.cases.empty() ? 0.6 : r.cases.front().packing_fraction, "%g")
     << "), **PDF** = L1 distance of the porosity histograms (bin " << fmt(o.pdf_bin_width, "%g")
     << ", 0 = equal, 2 = disjoint). Frames/s: one `reconstruct()` call on a block of " << o.timing_frames
     << " frames (iterative methods: " << std::max(64, o.timing_frames / 2)
     << "), best of calls lasting >= " << fmt(o.timing_seconds, "%g")
     << " s. Parameters are relative: L as a fraction of 2/sigma_max^2, t as a multiple of sigma_max^2, ilbp gain "
     << fmt(o.ilbp_gain, "%g") << " of its stability limit.\n\n";

  // How the study is built.
  md << "## How the study is built\n\n";
  md << "1. **Data.** Each phantom X(x, y) (packed-bed fraction, 1 = packed bed) is solved with the finite-volume "
        "forward solver (`forward::ForwardSolver`, polar mesh, each cell averaging the permittivity of its "
        "sub-samples) on the data mesh ("
     << fmt(o.data_spacing_pixels, "%g")
     << " pixel sizes): C [F] per pair. C_L and C_H come from FD solves of the uniform gas and packed bed on the "
        "same mesh; Cn = (C - C_L)/(C_H - C_L) (thesis eq. 3.3). Noise: Cn + level z, z ~ N(0, 1) per pair and frame "
        "(`sim::add_noise`, seeded).\n";
  md << "2. **Reconstruction.** The masked normalised sensitivity matrix is built on a different mesh ("
     << fmt(o.sensitivity_spacing_pixels, "%g")
     << " pixel sizes), so the data are never S K and never share the model's discretisation: the reconstruction "
        "sees the full nonlinear response plus a small mesh difference, as with a real sensor.\n";
  md << "3. **Truth.** The area fraction of packed bed over the in-pipe part of each masked pixel "
        "(`sim::truth_masked`, 16 x 16 samples per pixel); porosity 1 - alpha X.\n";
  md << "4. **Sweeps.** lbp; tikhonov t/sigma_max^2 in {";
  for (std::size_t i = 0; i < o.tikhonov_t.size(); ++i) md << (i ? ", " : "") << fmt(o.tikhonov_t[i], "%g");
  md << "}; landweber and projected-landweber N in {";
  for (std::size_t i = 0; i < o.iterations.size(); ++i) md << (i ? ", " : "") << o.iterations[i];
  md << "} x L/(2/sigma_max^2) in {";
  for (std::size_t i = 0; i < o.relaxations.size(); ++i) md << (i ? ", " : "") << fmt(o.relaxations[i], "%g");
  md << "}; ilbp the same N at gain " << fmt(o.ilbp_gain, "%g")
     << " of its stability limit (clip 0.05). Projected Landweber starts from P(LBP).";
  if (o.product_forms) {
    const MethodSetting d = product_default_setting();
    md << " **Product forms** (`+prior`, the `ect reconstruct` defaults): tikhonov and landweber again over the "
          "same grid";
    if (!o.product_iterations.empty()) {
      md << " (landweber N in {";
      for (std::size_t i = 0; i < o.product_iterations.size(); ++i) md << (i ? ", " : "") << o.product_iterations[i];
      md << "})";
    }
    md << ", with prior = lbp (regularised towards the normalised LBP image, still one compiled matrix) and secant "
          "row scaling of S (each pair's row divided by its sum); plus the product default `"
       << d.label() << "` and its textbook twin if the grid lacks them. Without `+prior`: the textbook forms (S as "
          "stored, prior zero). ilbp and projected-landweber are swept in their textbook form only (stored S).";
  }
  md << "\n";
  md << "5. **Pareto front.** Per case and noise level, the settings that no other setting beats in both mean "
        "error and 1-thread frames/s.\n";
  md << "6. **Concentration models.** See that section; the extrapolation limit of the converter is "
        "min(0.5, 0.5/g) for a model with Moebius parameter g, which keeps the pole of series/maxwell at high K "
        "out of range.\n";
  md << "7. **Linear model.** The normalisation of pair m is a row scale of the raw field-product sensitivity, "
        "(eps_f - eps_e)/(C_f,m - C_e,m), and the raw sensitivity (empty-sensor fields) does not depend on the "
        "contrast, so S for contrast K is S of the sensor file with row m rescaled by "
        "[(K - 1) eps_e / (C_H,m(K) - C_L,m)] / [(eps_f - eps_e) / (C_f,m - C_e,m)] (C_H,m(K) from an FD solve).\n";
  md << "\n**Reading the results.** Wherever the RMS error of S K (last section) exceeds the noise level, the "
        "reconstruction is limited by the linear model rather than by the noise: weaker regularisation or more "
        "iterations then fit the model error and put it into the image, and the discrepancy principle, which "
        "knows only the noise level, cannot see a residual floor set by the model. Compare the error at 0% noise "
        "with the errors at 1% and 5% to see which limit applies.\n";
  md << "\nLimits: 2D cross-sections (no fringe field), static phantoms, white Gaussian noise, one seed per "
        "case and level; speeds measured on a shared 2-core machine (indicative, best of repeated calls).\n\n";

  // Conclusions computed from the numbers.
  const rc::Method lbp = rc::Method::kLbp;
  md << "## Conclusions (computed from the tables below)\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      const MethodPoint* b = point_at(r, r.best_point(c.name, level));
      const MethodPoint* bt = point_at(r, r.best_point(c.name, level, nullptr, true));
      const MethodPoint* f = fastest_within(r, c.name, level, 1.1);
      const MethodPoint* l = point_at(r, r.best_point(c.name, level, &lbp));
      if (!b) continue;
      md << "* **" << c.name << ", noise " << percent(level) << "**: most accurate `" << b->setting.label()
         << "` (e = " << fmt(b->relative_error, "%.3f") << ", " << fps_text(b->frames_per_second.front())
         << " frames/s on 1 thread)";
      if (l) md << ", " << fmt(100.0 * (1.0 - b->relative_error / l->relative_error), "%.0f") << "% below LBP (e = "
                << fmt(l->relative_error, "%.3f") << ")";
      if (f && f != b)
        md << "; within 10% of it and fastest: `" << f->setting.label() << "` (e = " << fmt(f->relative_error, "%.3f")
           << ", " << fps_text(f->frames_per_second.front()) << " frames/s)";
      if (bt && bt->setting.family() != b->setting.family())
        md << "; if the image is truncated to [0, 1] afterwards: `" << bt->setting.label() << "` (e of P(K) = "
           << fmt(bt->truncated_error, "%.3f") << ")";
      md << ".\n";
    }
  // Linear (compiled) methods against LBP on the raw image.
  for (const auto& c : r.cases) {
    const double level = o.noise_levels.front();
    const MethodPoint* l = point_at(r, r.best_point(c.name, level, &lbp));
    for (const std::string f : {"tikhonov", "tikhonov+prior", "landweber", "landweber+prior"}) {
      const MethodPoint* b = point_at(r, r.best_point_of_family(c.name, level, f));
      const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, f, true));
      if (!b || !l || !bt) continue;
      md << "* " << c.name << ", noise " << percent(level) << ": best " << f << " e = "
         << fmt(b->relative_error, "%.3f") << " raw, " << fmt(bt->truncated_error, "%.3f")
         << " truncated to [0, 1], against LBP " << fmt(l->relative_error, "%.3f") << ".\n";
    }
  }
  for (const auto& d : r.discrepancy)
    if (d.method == rc::Method::kProjectedLandweber || d.method == rc::Method::kLandweber)
      md << "* Semiconvergence, " << d.case_name << " " << rc::to_string(d.method) << " noise " << percent(d.noise)
         << ": minimum at N = " << d.optimal_iterations << " (e = " << fmt(d.minimum_error, "%.3f") << "), "
         << fmt(d.final_error / d.minimum_error, "%.2f") << "x at N = " << o.iterations.back()
         << "; the discrepancy principle stopped at N = " << fmt(d.iterations_mean, "%.0f") << " on average with e = "
         << fmt(d.error, "%.3f") << ".\n";
  // Concentration: the model with the lowest RMS porosity error, per case and data rule.
  for (const auto& c : r.cases) {
    std::map<std::string, std::map<std::string, int>> wins;  // data rule -> model -> rows won
    std::map<std::pair<std::string, std::string>, const ConcentrationPoint*> best;
    for (const auto& p : r.concentration) {
      if (p.case_name != c.name) continue;
      auto& b = best[{p.phantom, p.data_rule}];
      if (!b || p.rms_porosity_error < b->rms_porosity_error) b = &p;
    }
    for (const auto& [key, p] : best) wins[key.second][concentration::to_string(p->model)]++;
    for (const auto& [rule, models] : wins) {
      md << "* Concentration, " << c.name << ", data `" << rule << "`: lowest RMS porosity error with ";
      bool first = true;
      for (const auto& [model, n] : models) {
        md << (first ? "" : ", ") << model << " (" << n << " phantom" << (n > 1 ? "s" : "") << ")";
        first = false;
      }
      md << ".\n";
    }
  }
  for (const auto& sensor : linearity_sensors(r))
    for (double level : o.noise_levels)
      if (level > 0) {
        const double k = largest_contrast_below(r, sensor, level);
        md << "* Linear model, " << sensor << ": the RMS error of S K against the FD capacitances is below the "
           << percent(level) << " noise level up to K = "
           << (std::isfinite(k) ? fmt(k, "%g") : std::string("(none of the swept contrasts)")) << ".\n";
      }
  md << "\n";

  md << product_form_section(r);

  // Recommendations.
  md << "## Which method to choose\n\n";
  md << "Most accurate setting per case and noise level (by e), the fastest setting within 10% of that error (the "
        "practical choice on the Pareto front), the most accurate setting if the image is truncated to [0, 1] "
        "afterwards (by eP), and LBP for reference.\n\n";
  md << "| case | noise | most accurate | e | eP | r | dP | PDF | " << thread_header(r)
     << " | fastest within 10% | e | frames/s | best truncated | eP | LBP e |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      const MethodPoint* b = point_at(r, r.best_point(c.name, level));
      if (!b) continue;
      const MethodPoint* f = fastest_within(r, c.name, level, 1.1);
      const MethodPoint* bt = point_at(r, r.best_point(c.name, level, nullptr, true));
      const MethodPoint* l = point_at(r, r.best_point(c.name, level, &lbp));
      md << "| " << c.name << " | " << percent(level) << " | " << b->setting.label() << " | "
         << fmt(b->relative_error, "%.3f") << " | " << fmt(b->truncated_error, "%.3f") << " | "
         << fmt(b->correlation, "%.3f") << " | " << fmt(b->mean_porosity_error, "%.4f") << " | "
         << fmt(b->pdf_l1, "%.2f") << " | " << fps_cells(*b) << " | " << (f ? f->setting.label() : "-") << " | "
         << (f ? fmt(f->relative_error, "%.3f") : "-") << " | " << (f ? fps_text(f->frames_per_second.front()) : "-")
         << " | " << (bt ? bt->setting.label() : "-") << " | " << (bt ? fmt(bt->truncated_error, "%.3f") : "-")
         << " | " << (l ? fmt(l->relative_error, "%.3f") : "-") << " |\n";
    }
  const auto families = r.families();
  md << "\nBest setting of every method family (`+prior`: product form): e / eP (1-thread frames/s), setting by e. "
        "For lbp, tikhonov and landweber, eP is the error after truncating their output to [0, 1]:\n\n| case | noise |";
  for (const auto& f : families) md << " " << f << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < families.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      md << "| " << c.name << " | " << percent(level) << " |";
      for (const auto& f : families) {
        const MethodPoint* b = point_at(r, r.best_point_of_family(c.name, level, f));
        const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, f, true));
        md << " "
           << (b && bt ? fmt(b->relative_error, "%.3f") + " / " + fmt(bt->truncated_error, "%.3f") + " (" +
                             fps_text(b->frames_per_second.front()) + ")<br>" + b->setting.label()
                       : "-")
           << " |";
      }
      md << "\n";
    }

  // Per flow.
  md << "\n### Per flow pattern\n\nBest setting for each phantom (lowest e over the whole sweep; e in brackets), "
        "and the e of the per-noise overall best setting on that phantom for comparison.\n\n";
  for (const auto& c : r.cases) {
    md << "**" << c.name << "**\n\n| phantom |";
    for (double level : o.noise_levels) md << " noise " << percent(level) << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < o.noise_levels.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& label : phantom_labels(o.phantoms)) {
      md << "| " << label << " |";
      for (double level : o.noise_levels) {
        const PhantomPoint* best = nullptr;
        const PhantomPoint* overall = nullptr;
        const long ob = r.best_point(c.name, level);
        for (const auto& q : r.phantom_points) {
          const auto& p = r.points[q.point];
          if (p.case_name != c.name || p.noise != level || q.phantom != label) continue;
          if (std::isfinite(q.relative_error) && (!best || q.relative_error < best->relative_error)) best = &q;
          if (static_cast<long>(q.point) == ob) overall = &q;
        }
        md << " " << (best ? r.points[best->point].setting.label() + " (" + fmt(best->relative_error, "%.3f") + ")" : "-")
           << (overall ? "; overall best " + fmt(overall->relative_error, "%.3f") : "") << " |";
      }
      md << "\n";
    }
    md << "\n";
  }

  // Costs.
  md << "## What each method costs\n\n";
  md << "Frames/s (" << thread_list(r)
     << " threads) and set-up time (`Reconstructor` constructor: SVD and operator). Compiled methods (lbp, tikhonov, "
        "landweber) cost one N x M matrix product per frame whatever their parameter; the iterative ones two products "
        "per update. A product form (`+prior`) is one compiled matrix too: the same frames/s (timed once per "
        "method), a longer set-up.\n\n";
  for (const auto& c : r.cases) {
    md << "**" << c.name << "** (sensitivity matrix build " << fmt(c.sensitivity_seconds, "%.2f") << " s):\n\n";
    md << "| method | setting | " << thread_header(r) << " | set-up [ms] |\n|---|---|---|---|\n";
    std::set<std::string> seen;
    for (const auto& p : r.points) {
      if (p.case_name != c.name || p.noise != o.noise_levels.front()) continue;
      const bool it = p.setting.method == rc::Method::kIlbp || p.setting.method == rc::Method::kProjectedLandweber;
      const std::string key = p.setting.family() + (it ? std::to_string(p.setting.iterations) : "");
      if (!seen.insert(key).second) continue;
      if (it && p.setting.iterations != 1 && p.setting.iterations != 10 && p.setting.iterations != 30 &&
          p.setting.iterations != 100 && p.setting.iterations != 300 && p.setting.iterations != 1000)
        continue;
      md << "| " << p.setting.family() << " | "
         << (it ? "N = " + std::to_string(p.setting.iterations) : std::string("any")) << " | " << fps_cells(p) << " | "
         << fmt(p.setup_seconds * 1e3, "%.1f") << " |\n";
    }
    md << "\n";
  }

  // Pareto charts.
  md << "## Accuracy against speed\n\nOne chart per case and noise level; each marker is one parameter value, the "
        "black line the Pareto front (no other setting is both faster and more accurate). CSV beside each PNG.\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels)
      md << image_link(prefix, "pareto-" + c.name + "-" + noise_tag(level) + ".png",
                       c.name + " noise " + percent(level));
  md << "\nThe same with the error of the image truncated to [0, 1] (`pareto-truncated-*`):\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels)
      md << image_link(prefix, "pareto-truncated-" + c.name + "-" + noise_tag(level) + ".png",
                       c.name + " noise " + percent(level) + " truncated");

  // Semiconvergence.
  md << "\n## Semiconvergence and the discrepancy principle\n\n";
  md << "Error against the iteration count at L = " << fmt(o.semiconvergence_relaxation, "%g")
     << " x 2/sigma_max^2 (ilbp: gain " << fmt(o.ilbp_gain, "%g")
     << " of its limit). With noise the error first falls (resolution is recovered) and then rises "
        "(noise is amplified through the small singular values). The discrepancy principle (noise level known, "
        "tau = "
     << fmt(o.discrepancy_tau, "%g") << ") stops each frame when ||S K - Cn|| <= tau * noise * sqrt(M).\n\n";
  md << "| case | noise | method | best N | e min | e at N max | degradation | discrepancy N mean (min-max) | e "
        "| e / e min |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& d : r.discrepancy)
    md << "| " << d.case_name << " | " << percent(d.noise) << " | " << rc::to_string(d.method) << " | "
       << d.optimal_iterations << " | " << fmt(d.minimum_error, "%.3f") << " | " << fmt(d.final_error, "%.3f") << " | "
       << fmt(d.final_error / d.minimum_error, "%.2f") << "x | " << fmt(d.iterations_mean, "%.1f") << " ("
       << d.iterations_min << "-" << d.iterations_max << ") | " << fmt(d.error, "%.3f") << " | "
       << fmt(d.error / d.minimum_error, "%.3f") << " |\n";
  md << "\nDiscrepancy stops are computed for the textbook forms only; the `+prior` charts show the error "
        "curve of the product form.\n\n";
  for (const auto& c : r.cases)
    for (const auto& f : iterative_families(r))
      md << image_link(prefix, "semiconvergence-" + c.name + "-" + family_tag(f) + ".png", c.name + " " + f);

  // Grid.
  md << "\n## Images (thesis Figure 3.10)\n\nRows: truth and the most accurate setting of each method family "
        "(textbook and `+prior` product forms separately) for that case "
        "and noise level; columns: phantoms (first noise realisation). Under each image: e and r of that frame.\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels)
      md << image_link(prefix, "grid-" + c.name + "-" + noise_tag(level) + ".png", c.name + " noise " + percent(level));

  // Concentration.
  if (!r.concentration.empty()) {
    md << "\n## Concentration models\n\nNoise-free reconstructions with the most accurate "
       << rc::to_string(o.concentration_method)
       << " setting of each case, converted K_EN -> X -> porosity 1 - alpha X with each model (extrapolate policy: "
          "values outside [0, 1] kept and counted). Two-phase phantoms (`sharp`) contain only gas and packed bed, so "
          "their FD data need no mixing rule; partial-fraction phantoms are solved once per mixing rule "
          "(`sim::MixingRule`, the same Moebius family as the models), so the matching model is the consistent "
          "inverse at the pixel scale. Cells: signed error of the plane-mean porosity / RMS pixel porosity error.\n\n";
    for (const auto& c : r.cases) {
      md << "**" << c.name << "** (K = " << fmt(c.eps_high / c.eps_low, "%.3g") << ")\n\n| phantom | data rule |";
      for (const auto& [m, name] : concentration::kConcentrationModelNames) md << " " << name << " |";
      md << " lowest RMS |\n|---|---|";
      for (std::size_t i = 0; i <= concentration::kConcentrationModelNames.size(); ++i) md << "---|";
      md << "\n";
      std::vector<std::pair<std::string, std::string>> rows;
      for (const auto& p : r.concentration)
        if (p.case_name == c.name) {
          const auto key = std::make_pair(p.phantom, p.data_rule);
          if (std::find(rows.begin(), rows.end(), key) == rows.end()) rows.push_back(key);
        }
      for (const auto& [ph, rule] : rows) {
        md << "| " << ph << " | " << rule << " |";
        const ConcentrationPoint* best = nullptr;
        for (const auto& [m, name] : concentration::kConcentrationModelNames)
          for (const auto& p : r.concentration)
            if (p.case_name == c.name && p.phantom == ph && p.data_rule == rule && p.model == m) {
              md << " " << fmt(p.mean_porosity_error, "%+.4f") << " / " << fmt(p.rms_porosity_error, "%.4f") << " |";
              if (!best || p.rms_porosity_error < best->rms_porosity_error) best = &p;
            }
        md << " " << (best ? concentration::to_string(best->model) : "-") << " |\n";
      }
      md << "\n";
    }
  }

  // Linearity.
  if (!r.linearity.empty()) {
    md << "## Linear model against the full solver\n\nFor each contrast K = eps_high/eps_low, Cn_lin = S_K X (S "
          "normalised for that contrast, X the pixel truth) against Cn from FD solves of the same phantoms on the "
          "same mesh ("
       << fmt(o.linear_spacing_pixels, "%g")
       << " pixel spacing). Errors in normalised units (fractions of C_H - C_L, directly comparable with the noise "
          "level). `fixed S`: the sensor file's own S used at every contrast. Image errors: "
       << o.linear_setting.label()
       << " on FD data and on S K data (textbook form only: this sweep tests the stored row scaling).\n\n";
    md << "| sensor | K | RMS S K error (mean) | max error (worst) | RMS, fixed S | image e FD | image e S K |\n"
          "|---|---|---|---|---|---|---|\n";
    for (const auto& sensor : linearity_sensors(r)) {
      const auto rms = linearity_curve(r, sensor, &LinearityPoint::rms_error, false);
      const auto mx = linearity_curve(r, sensor, &LinearityPoint::max_error, true);
      const auto fixed = linearity_curve(r, sensor, &LinearityPoint::rms_error_fixed, false);
      const auto efd = linearity_curve(r, sensor, &LinearityPoint::image_error_fd, false);
      const auto elin = linearity_curve(r, sensor, &LinearityPoint::image_error_linear, false);
      for (std::size_t i = 0; i < rms.size(); ++i)
        md << "| " << sensor << " | " << fmt(rms[i].first, "%g") << " | " << fmt(rms[i].second, "%.4f") << " | "
           << fmt(mx[i].second, "%.4f") << " | " << fmt(fixed[i].second, "%.4f") << " | " << fmt(efd[i].second, "%.3f")
           << " | " << fmt(elin[i].second, "%.3f") << " |\n";
    }
    md << "\n";
    for (const auto& sensor : linearity_sensors(r))
      for (double level : o.noise_levels)
        if (level > 0) {
          const double k = largest_contrast_below(r, sensor, level);
          md << "* " << sensor << ": the linearisation error stays below " << percent(level) << " noise up to K = "
             << (std::isfinite(k) ? fmt(k, "%g") : std::string("(none of the swept contrasts)")) << ".\n";
        }
    md << "\n" << image_link(prefix, "linearity.png", "S K error vs contrast")
       << image_link(prefix, "linearity-image.png", "image error vs contrast");
  }

  md << "\n## Failure tests\n\n`tests/study/test_failure_modes.cpp` (GoogleTest, run as `test_study`):\n\n"
        "* `InvariantDivergence`: relaxation >= 2/sigma_max^2 is refused (OptionError naming `relaxation`) for "
        "landweber and projected-landweber; with `allow_divergent` unprojected Landweber is reported divergent in "
        "every frame, just below the limit it is monotone and not flagged; projection keeps the iterate in [0, 1].\n"
        "* `InvariantNoiseGain`: Tikhonov noise gain ||R|| and the output norm of a fixed noise frame grow strictly as "
        "t falls, bounded by 1/(2 sqrt t) and 1/sigma_min, reaching 1/sigma_min; SVD-Landweber gain grows with N, "
        "bounded by min(1/sigma_min, sqrt(N L)).\n"
        "* `KnownAnswerSemiconvergence`: with 5% noise the error of SVD-Landweber has an interior minimum (both ends "
        ">= 10-20% worse) and the discrepancy principle stops within a factor 4 of the optimal count with an error "
        "within 15% of the minimum.\n"
        "* `InvariantConcentrationEdges`: every model and policy at K_EN = 0, 1, just outside, far outside (+-DBL_MAX), "
        "NaN/inf, and K -> 1: finite in, finite out, out-of-range values counted exactly.\n"
        "* `BadInputSensorMismatch`: a pvc300-12e matrix with lab100-8e-guarded data, and with a copy of the sensor "
        "file numbered clockwise (different SHA-256, also after a round trip through the sensitivity file), is "
        "rejected by `pipeline::check_same_sensor`; a byte-identical copy is accepted.\n";
  return md.str();
}

}  // namespace ect::sim
