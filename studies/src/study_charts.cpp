// Line charts of the method study (study_charts.hpp); the image grid is in grid_figure.cpp.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "ect/studies/study_charts.hpp"
#include "study_text.hpp"

namespace ect::studies {
namespace rc = reconstruct;
using text::fmt;
using text::percent;

namespace {

// Two journal columns wide (17 cm x 11 cm): the study charts carry many series.
constexpr plot::Size kStudyChartSize{17.0 * plot::kPointsPerCm, 11.0 * plot::kPointsPerCm, 300.0};

void write_chart(const plot::LineChart& chart, const std::string& stem, std::vector<std::string>& written) {
  plot::write_png(chart, stem + ".png", kStudyChartSize);
  plot::write_svg(chart, stem + ".svg", kStudyChartSize);
  plot::write_csv(chart, stem + ".csv");
  for (const char* ext : {".png", ".svg", ".csv"}) written.push_back(stem + ext);
}

}  // namespace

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
    c.y.max = std::min(hi * 1.05, 2.5 * lo);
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
  front.marker_size = 2.0;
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
  minima.marker_size = 5.0;
  stops.label = "discrepancy-principle stop";
  stops.style = plot::SeriesStyle::kMarkers;
  stops.colour = plot::Colour{0.85, 0.1, 0.1, 1};
  stops.marker_size = 5.0;
  int colour = 0;
  for (double level : r.options.noise_levels) {
    plot::Series s;
    s.label = "noise " + percent(level);
    s.style = plot::SeriesStyle::kLineMarkers;
    s.dash = plot::dash_pattern(colour);
    s.colour = plot::palette(colour++);
    s.marker_size = 2.5;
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

plot::LineChart linearity_chart(const StudyResult& r) {
  plot::LineChart c;
  c.title = "Linear model S K against the FD solver (normalised capacitance)";
  c.x = {"contrast eps_high / eps_low [-]", true, {}, {}};
  c.y = {"error of S K [normalised units]", true, {}, {}};
  int colour = 0;
  double xmin = 1e300, xmax = -1e300;
  for (const auto& sensor : text::linearity_sensors(r)) {
    const auto col = plot::palette(colour++);
    plot::Series mean, mx;
    mean.label = sensor + " RMS over pairs (mean of phantoms)";
    mean.style = plot::SeriesStyle::kLineMarkers;
    mean.colour = col;
    mx.label = sensor + " max |error| (worst phantom)";
    mx.style = plot::SeriesStyle::kLine;
    mx.colour = col;
    mx.line_width = 0.6;
    mx.dash = plot::dash_pattern(1);
    for (const auto& [k, v] : text::linearity_curve(r, sensor, &LinearityPoint::rms_error, false)) {
      mean.x.push_back(k);
      mean.y.push_back(v);
      xmin = std::min(xmin, k);
      xmax = std::max(xmax, k);
    }
    for (const auto& [k, v] : text::linearity_curve(r, sensor, &LinearityPoint::max_error, true)) {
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
      s.line_width = 0.6;
      s.dash = plot::dash_pattern(2);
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
  for (const auto& sensor : text::linearity_sensors(r)) {
    const auto col = plot::palette(colour++);
    plot::Series fd, lin;
    fd.label = sensor + " FD data";
    fd.style = plot::SeriesStyle::kLineMarkers;
    fd.colour = col;
    lin.label = sensor + " S K data";
    lin.style = plot::SeriesStyle::kLine;
    lin.colour = col;
    lin.dash = plot::dash_pattern(1);
    for (const auto& [k, v] : text::linearity_curve(r, sensor, &LinearityPoint::image_error_fd, false)) {
      fd.x.push_back(k);
      fd.y.push_back(v);
    }
    for (const auto& [k, v] : text::linearity_curve(r, sensor, &LinearityPoint::image_error_linear, false)) {
      lin.x.push_back(k);
      lin.y.push_back(v);
    }
    c.series.push_back(fd);
    c.series.push_back(lin);
  }
  return c;
}

std::string pareto_figure(const std::string& case_name, double level, bool truncated) {
  return std::string(truncated ? "pareto-truncated-" : "pareto-") + case_name + "-" + text::noise_tag(level);
}

std::string semiconvergence_figure(const std::string& case_name, const std::string& family) {
  return "semiconvergence-" + case_name + "-" + text::family_tag(family);
}

std::string grid_figure(const std::string& case_name, double level) {
  return "grid-" + case_name + "-" + text::noise_tag(level);
}

std::vector<std::string> write_study_figures(const StudyResult& r, const std::string& figures_dir,
                                             plot::ColourMap colour_map) {
  namespace fs = std::filesystem;
  std::vector<std::string> written;
  const fs::path figs(figures_dir);
  for (const auto& c : r.cases) {
    for (double level : r.options.noise_levels) {
      for (bool truncated : {false, true}) {
        const auto chart = pareto_chart(r, c.name, level, truncated);
        if (!chart.series.empty()) write_chart(chart, (figs / pareto_figure(c.name, level, truncated)).string(), written);
      }
      write_grid_figure(r, c.name, level, (figs / grid_figure(c.name, level)).string(), written, colour_map);
    }
    for (const auto& f : text::iterative_families(r)) {
      const auto chart = semiconvergence_chart(r, c.name, f);
      if (!chart.series.empty()) write_chart(chart, (figs / semiconvergence_figure(c.name, f)).string(), written);
    }
  }
  if (!r.linearity.empty()) {
    write_chart(linearity_chart(r), (figs / "linearity").string(), written);
    write_chart(linearity_image_chart(r), (figs / "linearity-image").string(), written);
  }
  return written;
}

}  // namespace ect::studies
