#include "ect/plot/chart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

constexpr double kSample = 16.0;  // legend line sample length [pt]
constexpr double kLegendLine = 1.25 * detail_plot::kTickFont;

std::vector<std::size_t> legend_entries(const LineChart& c) {
  std::vector<std::size_t> shown;
  if (!c.legend) return shown;
  for (std::size_t k = 0; k < c.series.size(); ++k)
    if (!c.series[k].label.empty()) shown.push_back(k);
  return shown;
}

struct Scales {
  Scale x, y;
};
Scales scales(const ChartLayout& l, const LineChart& c) {
  return {{l.x_lo, l.x_hi, c.x.log, l.plot.x, l.plot.x + l.plot.width},
          {l.y_lo, l.y_hi, c.y.log, l.plot.y + l.plot.height, l.plot.y}};
}

// Data under `r`: points (with their marker radius) and samples along the lines every
// 1.5 pt, in the plot area.
long data_under(const LineChart& c, const Scales& s, const Rect& r, const Rect& area) {
  long n = 0;
  auto inside = [&](double px, double py, double pad) {
    if (px < area.x || px > area.x + area.width || py < area.y || py > area.y + area.height) return false;
    return px >= r.x - pad && px <= r.x + r.width + pad && py >= r.y - pad && py <= r.y + r.height + pad;
  };
  for (const auto& ser : c.series) {
    const bool markers = ser.style != SeriesStyle::kLine, lines = ser.style != SeriesStyle::kMarkers;
    double qx = 0, qy = 0;
    bool prev = false;
    for (std::size_t i = 0; i < ser.x.size(); ++i) {
      if (!usable(ser.x[i], c.x.log) || !usable(ser.y[i], c.y.log)) {
        prev = false;
        continue;
      }
      const double px = s.x.map(ser.x[i]), py = s.y.map(ser.y[i]);
      if (markers && inside(px, py, 0.5 * ser.marker_size + 1.0)) ++n;
      if (lines && prev) {
        const double len = std::hypot(px - qx, py - qy);
        const int steps = std::min(4000, static_cast<int>(std::ceil(len / 1.5)));
        for (int k = 0; k <= steps; ++k) {
          const double f = steps ? static_cast<double>(k) / steps : 0.0;
          n += inside(qx + f * (px - qx), qy + f * (py - qy), 1.0);
        }
      } else if (lines && inside(px, py, 1.0)) {
        ++n;
      }
      qx = px;
      qy = py;
      prev = true;
    }
  }
  return n;
}

std::string point_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  std::string s = buf;
  if (s[0] == '-') s = "\u2212" + s.substr(1);
  return s;
}

void draw_marker(cairo_t* cr, double x, double y, double size) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, x, y, 0.5 * size, 0, 2 * std::numbers::pi);
  cairo_fill(cr);
}

void set_line(cairo_t* cr, const Series& s) {
  cairo_set_line_width(cr, s.line_width);
  if (s.dash.empty())
    cairo_set_dash(cr, nullptr, 0, 0.0);
  else
    cairo_set_dash(cr, s.dash.data(), static_cast<int>(s.dash.size()), 0.0);
}

void draw_chart(cairo_t* cr, const LineChart& c, Size size) {
  const ChartLayout l = chart_layout(c, size);
  const Rect& area = l.plot;
  const Scales sc = scales(l, c);
  const Scale &sx = sc.x, &sy = sc.y;
  detail_plot::draw_title(cr, c.title, size.width);
  detail_plot::draw_axes(cr, area, sx, sy, c.x, c.y);

  cairo_save(cr);
  cairo_rectangle(cr, area.x, area.y, area.width, area.height);
  cairo_clip(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (std::size_t k = 0; k < c.series.size(); ++k) {
    const Series& s = c.series[k];
    detail_plot::set_colour(cr, s.colour.value_or(palette(static_cast<int>(k))));
    if (s.style != SeriesStyle::kMarkers) {
      set_line(cr, s);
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
      cairo_set_dash(cr, nullptr, 0, 0.0);
    }
    if (s.style != SeriesStyle::kLine)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (usable(s.x[i], c.x.log) && usable(s.y[i], c.y.log))
          draw_marker(cr, sx.map(s.x[i]), sy.map(s.y[i]), s.marker_size);
  }
  cairo_restore(cr);
  // Value labels of single points, right of the marker (left of it near the right edge).
  for (const auto& s : c.series) {
    if (!s.label_points) continue;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!usable(s.x[i], c.x.log) || !usable(s.y[i], c.y.log)) continue;
      const double px = sx.map(s.x[i]), py = sy.map(s.y[i]);
      const bool right = px < area.x + 0.7 * area.width;
      cairo_set_source_rgb(cr, 0, 0, 0);
      detail_plot::draw_text(cr, point_label(s.y[i]), px + (right ? 1 : -1) * (0.5 * s.marker_size + 2.0), py,
                             right ? 0.0 : 1.0, 0.5, detail_plot::kTickFont);
    }
  }

  const std::vector<std::size_t> shown = legend_entries(c);
  if (shown.empty() || l.legend.width <= 0) return;
  const Rect& b = l.legend;
  if (!l.legend_outside) {
    cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    cairo_rectangle(cr, b.x, b.y, b.width, b.height);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, detail_plot::kGridWidth);
    cairo_stroke(cr);
  }
  const int rows = static_cast<int>(std::round((b.height - 4.0) / kLegendLine));
  const int cols = std::max(1, static_cast<int>((shown.size() + rows - 1) / std::max(1, rows)));
  const double col_w = b.width / cols;
  for (std::size_t j = 0; j < shown.size(); ++j) {
    const Series& s = c.series[shown[j]];
    const double x0 = b.x + (static_cast<int>(j) % cols) * col_w + 3.0;
    const double cy = b.y + 2.0 + kLegendLine * (static_cast<int>(j) / cols + 0.5);
    detail_plot::set_colour(cr, s.colour.value_or(palette(static_cast<int>(shown[j]))));
    if (s.style != SeriesStyle::kMarkers) {
      set_line(cr, s);
      cairo_move_to(cr, x0, cy);
      cairo_line_to(cr, x0 + kSample, cy);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0.0);
    }
    if (s.style != SeriesStyle::kLine) draw_marker(cr, x0 + 0.5 * kSample, cy, s.marker_size);
    cairo_set_source_rgb(cr, 0, 0, 0);
    detail_plot::draw_text(cr, s.label, x0 + kSample + 3.0, cy, 0.0, 0.5, detail_plot::kTickFont);
  }
}

}  // namespace

ChartLayout chart_layout(const LineChart& c, Size size) {
  ChartLayout l;
  axis_range(c, true, l.x_lo, l.x_hi);
  axis_range(c, false, l.y_lo, l.y_hi);
  const double top = detail_plot::title_band(c.title, size.width);
  const double bottom = detail_plot::x_axis_band() + 2.0;
  const auto yt = tick_labels(detail_plot::axis_ticks(l.y_lo, l.y_hi, c.y.log, size.height - top - bottom, false),
                              c.y.log);
  const auto xt = tick_labels(detail_plot::axis_ticks(l.x_lo, l.x_hi, c.x.log, 0.8 * size.width, true), c.x.log);
  detail_plot::Measure m;
  // Room right of the plot area for half of the last x tick label.
  const double right = std::max(6.0, 0.5 * (xt.empty() ? 0.0 : detail_plot::text_width(m.cr, xt.back(),
                                                                                        detail_plot::kTickFont)) + 2.0);
  const double left = detail_plot::y_axis_band(yt) + 2.0;
  l.plot = {left, top, std::max(10.0, size.width - left - right), std::max(10.0, size.height - top - bottom)};

  const std::vector<std::size_t> shown = legend_entries(c);
  if (shown.empty()) return l;
  double text_w = 0.0;
  for (std::size_t k : shown)
    text_w = std::max(text_w, detail_plot::text_width(m.cr, c.series[k].label, detail_plot::kTickFont));
  const double entry_w = 3.0 + kSample + 3.0 + text_w + 4.0;
  const double box_h = kLegendLine * shown.size() + 4.0;
  // Inside: the corner with the least data under it (top right, top left, bottom right, bottom left).
  if (entry_w <= 0.9 * l.plot.width && box_h <= 0.9 * l.plot.height) {
    const Scales sc = scales(l, c);
    const double in = 3.0;
    const Rect& a = l.plot;
    const std::array<Rect, 4> corners{{
        {a.x + a.width - entry_w - in, a.y + in, entry_w, box_h},
        {a.x + in, a.y + in, entry_w, box_h},
        {a.x + a.width - entry_w - in, a.y + a.height - box_h - in, entry_w, box_h},
        {a.x + in, a.y + a.height - box_h - in, entry_w, box_h},
    }};
    long best = -1;
    for (const Rect& r : corners) {
      const long n = data_under(c, sc, r, a);
      if (best < 0 || n < best) {
        best = n;
        l.legend = r;
      }
    }
    if (best == 0) return l;
  }
  // Outside: below the x axis label, in as many columns as fit.
  const int cols = std::clamp(static_cast<int>((size.width - 8.0) / entry_w), 1, static_cast<int>(shown.size()));
  const int rows = static_cast<int>((shown.size() + cols - 1) / cols);
  const double h = kLegendLine * rows + 4.0;
  l.plot.height = std::max(10.0, l.plot.height - h - 2.0);
  l.legend = {0.5 * (size.width - cols * entry_w), l.plot.y + l.plot.height + detail_plot::x_axis_band() + 1.0,
              cols * entry_w, h};
  l.legend_outside = true;
  return l;
}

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
