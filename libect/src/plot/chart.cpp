#include "ect/plot/chart.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>

#include "ect/core/error.hpp"
#include "render.hpp"

namespace ect::plot {

using detail_plot::Scale;

namespace {

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

// Data range of one axis over all series, or the explicit range.
void axis_range(const LineChart& c, bool is_x, double& lo, double& hi) {
  const Axis& a = is_x ? c.x : c.y;
  double dlo = std::numeric_limits<double>::infinity(), dhi = -dlo;
  for (const auto& s : c.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!usable(s.x[i], c.x.log) || !usable(s.y[i], c.y.log)) continue;
      const double v = is_x ? s.x[i] : s.y[i];
      dlo = std::min(dlo, v);
      dhi = std::max(dhi, v);
    }
  if (!std::isfinite(dlo)) {  // no data on this axis: a unit range
    dlo = a.log ? 1.0 : 0.0;
    dhi = a.log ? 10.0 : 1.0;
  }
  if (a.log) {
    if (dhi <= dlo) {
      dlo /= 2.0;
      dhi *= 2.0;
    }
    lo = a.min.value_or(std::pow(10.0, std::floor(std::log10(dlo) + 1e-9)));
    hi = a.max.value_or(std::pow(10.0, std::ceil(std::log10(dhi) - 1e-9)));
    if (hi <= lo) hi = lo * 10.0;
  } else {
    if (dhi <= dlo) {
      const double d = dlo == 0 ? 1.0 : 0.05 * std::abs(dlo);
      dlo -= d;
      dhi += d;
    }
    const double pad = 0.04 * (dhi - dlo);
    lo = a.min.value_or(dlo - pad);
    hi = a.max.value_or(dhi + pad);
    if (hi <= lo) hi = lo + 1.0;
  }
}

void draw_marker(cairo_t* cr, double x, double y, double size) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, x, y, 0.5 * size, 0, 2 * std::numbers::pi);
  cairo_fill(cr);
}

void draw_chart(cairo_t* cr, const LineChart& c, Size size) {
  const Rect area = chart_plot_area(c, size);
  Scale sx, sy;
  axis_range(c, true, sx.lo, sx.hi);
  axis_range(c, false, sy.lo, sy.hi);
  sx.log = c.x.log;
  sy.log = c.y.log;
  sx.p0 = area.x;
  sx.p1 = area.x + area.width;
  sy.p0 = area.y + area.height;
  sy.p1 = area.y;
  detail_plot::draw_text(cr, c.title, 0.5 * size.width, 10, 0.5, 0.0, detail_plot::kTitleFont, 0.0, true);
  detail_plot::draw_axes(cr, area, sx, sy, c.x, c.y);

  cairo_save(cr);
  cairo_rectangle(cr, area.x, area.y, area.width, area.height);
  cairo_clip(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (std::size_t k = 0; k < c.series.size(); ++k) {
    const Series& s = c.series[k];
    detail_plot::set_colour(cr, s.colour.value_or(palette(static_cast<int>(k))));
    if (s.style != SeriesStyle::kMarkers) {
      cairo_set_line_width(cr, s.line_width);
      bool pen_down = false;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!usable(s.x[i], c.x.log) || !usable(s.y[i], c.y.log)) {
          pen_down = false;  // a gap breaks the line
          continue;
        }
        const double px = sx.map(s.x[i]), py = sy.map(s.y[i]);
        if (pen_down)
          cairo_line_to(cr, px, py);
        else
          cairo_move_to(cr, px, py);
        pen_down = true;
      }
      cairo_stroke(cr);
    }
    if (s.style != SeriesStyle::kLine)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (usable(s.x[i], c.x.log) && usable(s.y[i], c.y.log))
          draw_marker(cr, sx.map(s.x[i]), sy.map(s.y[i]), s.marker_size);
  }
  cairo_restore(cr);

  // Legend: top-right corner inside the plot area.
  std::vector<std::size_t> shown;
  for (std::size_t k = 0; k < c.series.size(); ++k)
    if (!c.series[k].label.empty()) shown.push_back(k);
  if (!c.legend || shown.empty()) return;
  double w = 0.0;
  for (std::size_t k : shown) w = std::max(w, detail_plot::text_width(cr, c.series[k].label, detail_plot::kTickFont));
  const double line_h = detail_plot::kTickFont + 6, sample = 24;
  const double bw = w + sample + 20, bh = line_h * shown.size() + 8;
  const double bx = area.x + area.width - bw - 8, by = area.y + 8;
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, bx, by, bw, bh);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (std::size_t j = 0; j < shown.size(); ++j) {
    const Series& s = c.series[shown[j]];
    const double cy = by + 4 + line_h * (j + 0.5);
    detail_plot::set_colour(cr, s.colour.value_or(palette(static_cast<int>(shown[j]))));
    if (s.style != SeriesStyle::kMarkers) {
      cairo_set_line_width(cr, s.line_width);
      cairo_move_to(cr, bx + 6, cy);
      cairo_line_to(cr, bx + 6 + sample, cy);
      cairo_stroke(cr);
    }
    if (s.style != SeriesStyle::kLine) draw_marker(cr, bx + 6 + 0.5 * sample, cy, s.marker_size);
    cairo_set_source_rgb(cr, 0, 0, 0);
    detail_plot::draw_text(cr, s.label, bx + 12 + sample, cy, 0.0, 0.5, detail_plot::kTickFont);
  }
}

}  // namespace

void LineChart::validate() const {
  bool any = false;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    require(s.x.size() == s.y.size(), "line chart '" + title + "'", "series '" + s.label + "' x size", s.x.size(),
            "== y size = " + std::to_string(s.y.size()));
    for (std::size_t i = 0; i < s.x.size(); ++i) any |= usable(s.x[i], x.log) && usable(s.y[i], y.log);
  }
  require(any, "line chart '" + title + "'", "plottable points", 0, "at least one finite point");
  for (const Axis* a : {&x, &y}) {
    if (a->min && a->max)
      require(*a->min < *a->max, "line chart '" + title + "'", "axis '" + a->label + "' min", *a->min,
              "< max = " + detail::to_text(*a->max));
    if (a->log && a->min)
      require(*a->min > 0, "line chart '" + title + "'", "log axis '" + a->label + "' min", *a->min, "> 0");
  }
}

Rect chart_plot_area(const LineChart& chart, Size size) {
  const double left = 84, right = 24, top = chart.title.empty() ? 20 : 40, bottom = 62;
  return {left, top, std::max(10.0, size.width - left - right), std::max(10.0, size.height - top - bottom)};
}

void write_png(const LineChart& chart, const std::string& path, Size size) {
  chart.validate();
  detail_plot::render_png(path, size, [&](cairo_t* cr) { draw_chart(cr, chart, size); });
}

void write_svg(const LineChart& chart, const std::string& path, Size size) {
  chart.validate();
  detail_plot::render_svg(path, size, [&](cairo_t* cr) { draw_chart(cr, chart, size); });
}

void write_csv(const LineChart& chart, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw Error(path + ": cannot open for writing");
  out << "series," << detail_plot::csv_field(chart.x.label.empty() ? "x" : chart.x.label) << ","
      << detail_plot::csv_field(chart.y.label.empty() ? "y" : chart.y.label) << "\n";
  for (const auto& s : chart.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      out << detail_plot::csv_field(s.label) << "," << detail_plot::csv_number(s.x[i]) << ","
          << detail_plot::csv_number(s.y[i]) << "\n";
  if (!out) throw Error(path + ": write failed");
}

}  // namespace ect::plot
