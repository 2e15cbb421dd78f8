#include "ect/plot/heatmap.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "colour_tables.hpp"
#include "ect/core/error.hpp"
#include "render.hpp"

namespace ect::plot {

using detail_plot::Scale;

namespace {

Colour from_table(const std::array<std::array<float, 3>, 256>& table, double t) {
  const double x = t * 255.0;
  const int i = std::min(254, static_cast<int>(x));
  const double f = x - i;
  const auto& a = table[i];
  const auto& b = table[i + 1];
  return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]), 1};
}

}  // namespace

Colour map_colour(ColourMap map, double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  switch (map) {
    case ColourMap::kGrey: return {t, t, t, 1};
    case ColourMap::kViridis: return from_table(detail_plot::kViridis, t);
    case ColourMap::kCividis: return from_table(detail_plot::kCividis, t);
    case ColourMap::kDiverging: break;
  }
  // Diverging: blue (t = 0) -> white (t = 0.5) -> red (t = 1), linear in RGB.
  const Colour blue{0.23, 0.30, 0.75, 1}, red{0.70, 0.02, 0.15, 1};
  const Colour& end = t < 0.5 ? blue : red;
  const double a = t < 0.5 ? 1.0 - 2.0 * t : 2.0 * t - 1.0;  // 0 at white, 1 at the end colour
  return {1 + a * (end.r - 1), 1 + a * (end.g - 1), 1 + a * (end.b - 1), 1};
}

Colour no_data_colour(ColourMap map) {
  switch (map) {
    case ColourMap::kGrey: return {0.72, 0.78, 0.86, 1.0};
    case ColourMap::kCividis: return {0.96, 0.78, 0.84, 1.0};
    case ColourMap::kViridis:
    case ColourMap::kDiverging: break;
  }
  return {0.84, 0.84, 0.84, 1.0};
}

double lightness(const Colour& c) {
  // sRGB -> linear -> relative luminance Y -> CIE L* (CIE 15:2004).
  auto lin = [](double u) { return u <= 0.04045 ? u / 12.92 : std::pow((u + 0.055) / 1.055, 2.4); };
  const double y = 0.2126 * lin(c.r) + 0.7152 * lin(c.g) + 0.0722 * lin(c.b);
  return y > 216.0 / 24389.0 ? 116.0 * std::cbrt(y) - 16.0 : y * 24389.0 / 27.0;
}

void Heatmap::validate() const {
  const std::string at = "heat map '" + title + "'";
  require(rows >= 1, at, "rows", rows, ">= 1");
  require(cols >= 1, at, "cols", cols, ">= 1");
  const std::size_t n = static_cast<std::size_t>(rows) * cols;
  require(values.size() == n, at, "values size", values.size(), "== rows * cols = " + std::to_string(n));
  require(mask.empty() || mask.size() == n, at, "mask size", mask.size(), "== rows * cols = " + std::to_string(n) +
                                                                                 " or 0");
  require(std::isfinite(value_min) && std::isfinite(value_max) && value_min < value_max, at, "value_min", value_min,
          "< value_max = " + detail::to_text(value_max));
  require(std::isfinite(x_min) && std::isfinite(x_max) && x_min < x_max, at, "x_min", x_min,
          "< x_max = " + detail::to_text(x_max));
  require(std::isfinite(y_min) && std::isfinite(y_max) && y_min < y_max, at, "y_min", y_min,
          "< y_max = " + detail::to_text(y_max));
  require(margin >= 0.0 && margin <= 1.0, at, "margin", margin, "in [0, 1]");
  if (circle_radius) require(*circle_radius > 0, at, "circle_radius", *circle_radius, "> 0");
  require(electrodes.empty() || circle_radius.has_value(), at, "electrodes", electrodes.size(),
          "== 0 without circle_radius (the electrodes sit on the pipe circle)");
}

namespace {

// The one colour scale of every heat map and grid.
struct ColourScale {
  double min = 0, max = 1;
  ColourMap map = ColourMap::kGrey;
  bool reversed = false;
  Colour background;
  Colour of_t(double t) const { return map_colour(map, reversed ? 1.0 - t : t); }
  Colour of(double v) const { return of_t((v - min) / (max - min)); }
};

ColourScale scale_of(const Heatmap& m) { return {m.value_min, m.value_max, m.colour_map, m.reversed, m.background}; }

template <class Visit>
void for_each_shown(const std::vector<double>& values, const std::vector<unsigned char>& mask, Visit&& visit) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if ((mask.empty() || mask[i]) && std::isfinite(values[i])) visit(values[i]);
}

void count_outside(const std::vector<double>& values, const std::vector<unsigned char>& mask, double lo, double hi,
                   OutsideRange& o) {
  for_each_shown(values, mask, [&](double v) {
    o.below += v < lo;
    o.above += v > hi;
  });
}

constexpr double kBarWidth = 8.0;     // colour bar [pt]
constexpr double kTriangle = 7.0;     // extend triangle height [pt]
constexpr double kBarGap = 6.0;       // between the picture and the colour bar [pt]

// Width right of the bar taken by its tick labels and label.
double bar_band(double lo, double hi) {
  detail_plot::Measure m;
  double widest = 0.0;
  for (const auto& s : tick_labels(nice_ticks(lo, hi, false, 5), false))
    widest = std::max(widest, detail_plot::text_width(m.cr, s, detail_plot::kTickFont));
  return kBarWidth + 2.0 + detail_plot::kTickLength + widest + 3.0 + 1.17 * detail_plot::kLabelFont + 3.0;
}

// Paints a cols x rows ARGB image (fill(r, c) -> Colour) into `dst` with
// nearest-neighbour scaling, so cells stay sharp squares (one embedded image in SVG).
template <class Fill>
void paint_cells(cairo_t* cr, int rows, int cols, const Rect& dst, Fill&& fill) {
  // In SVG each cell is k x k image pixels: viewers that smooth scaled images (and ignore
  // image-rendering) then blur only the outer 1/k of a cell's edge.
  const int k = detail_plot::rendering_svg() ? std::clamp(1024 / std::max(rows, cols), 1, 16) : 1;
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, cols * k, rows * k);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int r = 0; r < rows; ++r) {
    auto* px = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(r) * k * stride);
    for (int c = 0; c < cols; ++c) {
      const Colour col = fill(r, c);
      auto byte = [](double v) { return static_cast<std::uint32_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
      const std::uint32_t argb = 0xFF000000u | (byte(col.r) << 16) | (byte(col.g) << 8) | byte(col.b);  // opaque
      for (int j = 0; j < k; ++j) px[c * k + j] = argb;
    }
    for (int i = 1; i < k; ++i)  // repeat the row
      std::memcpy(data + (static_cast<std::ptrdiff_t>(r) * k + i) * stride, px, static_cast<std::size_t>(cols) * k * 4);
  }
  cairo_surface_mark_dirty(img);
  cairo_save(cr);
  cairo_rectangle(cr, dst.x, dst.y, dst.width, dst.height);
  cairo_clip(cr);
  cairo_translate(cr, dst.x, dst.y);
  cairo_scale(cr, dst.width / (cols * k), dst.height / (rows * k));
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

// The cells of one map: masked and NaN cells in the background colour.
void paint_map(cairo_t* cr, const std::vector<double>& values, const std::vector<unsigned char>& mask, int rows,
               int cols, const Rect& dst, const ColourScale& s) {
  paint_cells(cr, rows, cols, dst, [&](int r, int c) {
    const std::size_t i = static_cast<std::size_t>(r) * cols + c;
    const double v = values[i];
    if ((!mask.empty() && !mask[i]) || std::isnan(v)) return s.background;
    return s.of(v);
  });
}

// Colour bar in `bar` (min at the bottom edge, max at the top), extend triangles beyond its
// ends where values lie outside, ticks and labels to the right.
void draw_colour_bar(cairo_t* cr, const Rect& bar, const ColourScale& s, const std::string& label,
                     const OutsideRange& outside) {
  constexpr int kLevels = 256;
  paint_cells(cr, kLevels, 1, bar, [&](int r, int) { return s.of_t(1.0 - static_cast<double>(r) / (kLevels - 1)); });
  const double cx = bar.x + 0.5 * bar.width;
  auto triangle = [&](double base_y, double tip_y, double t) {
    cairo_move_to(cr, bar.x, base_y);
    cairo_line_to(cr, bar.x + bar.width, base_y);
    cairo_line_to(cr, cx, tip_y);
    cairo_close_path(cr);
    detail_plot::set_colour(cr, s.of_t(t));
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, detail_plot::kFrameWidth);
    cairo_stroke(cr);
  };
  if (outside.above > 0) triangle(bar.y, bar.y - kTriangle, 1.0);
  if (outside.below > 0) triangle(bar.y + bar.height, bar.y + bar.height + kTriangle, 0.0);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, detail_plot::kFrameWidth);
  cairo_rectangle(cr, bar.x, bar.y, bar.width, bar.height);
  Scale sb{s.min, s.max, false, bar.y + bar.height, bar.y};
  const auto ticks = nice_ticks(s.min, s.max, false, 5);
  const auto text = tick_labels(ticks, false);
  const double bx = bar.x + bar.width;
  for (double v : ticks) {
    cairo_move_to(cr, bx, sb.map(v));
    cairo_line_to(cr, bx + detail_plot::kTickLength, sb.map(v));
  }
  cairo_stroke(cr);
  double widest = 0.0;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    widest = std::max(widest, detail_plot::text_width(cr, text[i], detail_plot::kTickFont));
    detail_plot::draw_text(cr, text[i], bx + detail_plot::kTickLength + 2.0, sb.map(ticks[i]), 0.0, 0.5,
                           detail_plot::kTickFont);
  }
  detail_plot::draw_text(cr, label, bx + detail_plot::kTickLength + 2.0 + widest + 3.0, bar.y + 0.5 * bar.height,
                         0.5, 0.0, detail_plot::kLabelFont, -0.5 * std::numbers::pi);
}

}  // namespace

OutsideRange outside_range(const Heatmap& m) {
  OutsideRange o;
  count_outside(m.values, m.mask, m.value_min, m.value_max, o);
  return o;
}

std::optional<std::pair<double, double>> data_range(const Heatmap& m) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for_each_shown(m.values, m.mask, [&](double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  });
  if (!std::isfinite(lo)) return std::nullopt;
  return std::make_pair(lo, hi);
}

HeatmapLayout heatmap_layout(const Heatmap& map, Size size) {
  const double mx = map.margin * (map.x_max - map.x_min), my = map.margin * (map.y_max - map.y_min);
  const double top = detail_plot::title_band(map.title, size.width) + 2.0;
  const double bottom = detail_plot::x_axis_band() + 2.0;
  const auto yt = tick_labels(
      detail_plot::axis_ticks(map.y_min - my, map.y_max + my, false, size.height - top - bottom, false), false);
  const double left = detail_plot::y_axis_band(yt) + 2.0;
  const double right = kBarGap + bar_band(map.value_min, map.value_max) + 2.0;
  double w = std::max(10.0, size.width - left - right), h = std::max(10.0, size.height - top - bottom);
  double x = left, y = top;
  if (map.equal_aspect) {
    const double aspect = (map.x_max - map.x_min + 2 * mx) / (map.y_max - map.y_min + 2 * my);  // width / height
    if (w / h > aspect) {
      const double nw = h * aspect;
      x += 0.5 * (w - nw);
      w = nw;
    } else {
      const double nh = w / aspect;
      y += 0.5 * (h - nh);
      h = nh;
    }
  }
  HeatmapLayout l;
  l.axes = {x, y, w, h};
  const double fx = map.margin / (1.0 + 2.0 * map.margin);
  l.image = {x + fx * w, y + fx * h, w * (1.0 - 2.0 * fx), h * (1.0 - 2.0 * fx)};
  // The bar leaves room for the extend triangles at both ends.
  const double tri = std::min(kTriangle + 1.0, 0.2 * h);
  l.colour_bar = {l.axes.x + l.axes.width + kBarGap, l.axes.y + tri, kBarWidth, std::max(4.0, h - 2 * tri)};
  return l;
}

namespace {

void draw_overlay(cairo_t* cr, const Heatmap& m, const Scale& sx, const Scale& sy) {
  if (!m.circle_radius) return;
  const double cx = sx.map(0.0), cy = sy.map(0.0);
  const double r = std::abs(sx.map(*m.circle_radius) - cx);
  cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
  cairo_set_line_width(cr, 0.8);
  cairo_new_sub_path(cr);
  cairo_arc(cr, cx, cy, r, 0, 2 * std::numbers::pi);
  cairo_stroke(cr);
  // Electrodes: arcs just outside the wall; the picture's y is down, so data angle a is -a.
  const double re = r + 2.5;
  cairo_set_source_rgb(cr, 0.72, 0.45, 0.20);  // copper
  cairo_set_line_width(cr, 2.4);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  for (const auto& e : m.electrodes) {
    const double half = std::max(0.5 * e.span_rad, 1.0 / re);  // at least ~2 pt long
    cairo_new_sub_path(cr);
    cairo_arc(cr, cx, cy, re, -e.angle_rad - half, -e.angle_rad + half);
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  const double rl = re + 1.2 + 0.75 * detail_plot::kTickFont;
  for (const auto& e : m.electrodes)
    detail_plot::draw_text(cr, e.label, cx + rl * std::cos(e.angle_rad), cy - rl * std::sin(e.angle_rad), 0.5, 0.5,
                           detail_plot::kTickFont);
}

void draw_heatmap(cairo_t* cr, const Heatmap& m, Size size) {
  const HeatmapLayout l = heatmap_layout(m, size);
  const double mx = m.margin * (m.x_max - m.x_min), my = m.margin * (m.y_max - m.y_min);
  Scale sx{m.x_min - mx, m.x_max + mx, false, l.axes.x, l.axes.x + l.axes.width};
  Scale sy{m.y_min - my, m.y_max + my, false, l.axes.y + l.axes.height, l.axes.y};
  detail_plot::draw_title(cr, m.title, size.width);
  detail_plot::draw_axes(cr, l.axes, sx, sy, m.x, m.y);
  if (m.margin > 0) {  // no grid lines under the margin around the cells
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_rectangle(cr, l.axes.x + 0.5 * detail_plot::kFrameWidth, l.axes.y + 0.5 * detail_plot::kFrameWidth,
                    l.axes.width - detail_plot::kFrameWidth, l.axes.height - detail_plot::kFrameWidth);
    cairo_fill(cr);
  }
  const ColourScale s = scale_of(m);
  cairo_save(cr);
  if (m.circle_radius) {  // a tomogram: the cells inside the pipe, the page around it
    cairo_new_sub_path(cr);
    cairo_arc(cr, sx.map(0.0), sy.map(0.0), std::abs(sx.map(*m.circle_radius) - sx.map(0.0)), 0,
              2 * std::numbers::pi);
    cairo_clip(cr);
  }
  paint_map(cr, m.values, m.mask, m.rows, m.cols, l.image, s);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, detail_plot::kFrameWidth);
  cairo_rectangle(cr, l.axes.x, l.axes.y, l.axes.width, l.axes.height);
  cairo_stroke(cr);
  draw_overlay(cr, m, sx, sy);
  draw_colour_bar(cr, l.colour_bar, s, m.colour_bar_label, outside_range(m));
}

}  // namespace

void write_png(const Heatmap& map, const std::string& path, Size size) {
  map.validate();
  detail_plot::render_png(path, size, [&](cairo_t* cr) { draw_heatmap(cr, map, size); });
}

void write_svg(const Heatmap& map, const std::string& path, Size size) {
  map.validate();
  detail_plot::render_svg(path, size, [&](cairo_t* cr) { draw_heatmap(cr, map, size); });
}

void write_csv(const Heatmap& map, const std::string& path) {
  map.validate();
  std::ofstream out(path);
  if (!out) throw Error(path + ": cannot open for writing");
  const double dx = (map.x_max - map.x_min) / map.cols, dy = (map.y_max - map.y_min) / map.rows;
  out << detail_plot::csv_field((map.y.label.empty() ? "y" : map.y.label) + " \\ " +
                                (map.x.label.empty() ? "x" : map.x.label));
  for (int c = 0; c < map.cols; ++c) out << "," << detail_plot::csv_number(map.x_min + (c + 0.5) * dx);
  out << "\n";
  for (int r = 0; r < map.rows; ++r) {
    out << detail_plot::csv_number(map.y_max - (r + 0.5) * dy);
    for (int c = 0; c < map.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * map.cols + c;
      const bool hidden = !map.mask.empty() && !map.mask[i];
      out << "," << detail_plot::csv_number(hidden ? std::nan("") : map.values[i]);
    }
    out << "\n";
  }
  if (!out) throw Error(path + ": write failed");
}

// ---------------------------------------------------------------- grids of panels

void HeatmapGrid::validate() const {
  const std::string at = "heat-map grid '" + title + "'";
  require(panel_rows >= 1, at, "panel_rows", panel_rows, ">= 1");
  require(panel_cols >= 1, at, "panel_cols", panel_cols, ">= 1");
  require(cell_rows >= 1, at, "cell_rows", cell_rows, ">= 1");
  require(cell_cols >= 1, at, "cell_cols", cell_cols, ">= 1");
  const std::size_t np = static_cast<std::size_t>(panel_rows) * panel_cols;
  require(panels.size() == np, at, "panels size", panels.size(), "== panel_rows * panel_cols = " + std::to_string(np));
  require(row_titles.size() == static_cast<std::size_t>(panel_rows), at, "row_titles size", row_titles.size(),
          "== panel_rows = " + std::to_string(panel_rows));
  require(column_titles.size() == static_cast<std::size_t>(panel_cols), at, "column_titles size",
          column_titles.size(), "== panel_cols = " + std::to_string(panel_cols));
  const std::size_t nc = static_cast<std::size_t>(cell_rows) * cell_cols;
  for (const auto& p : panels)
    if (p) {
      require(p->values.size() == nc, at, "panel values size", p->values.size(),
              "== cell_rows * cell_cols = " + std::to_string(nc));
      require(p->mask.empty() || p->mask.size() == nc, at, "panel mask size", p->mask.size(),
              "== cell_rows * cell_cols = " + std::to_string(nc) + " or 0");
    }
  require(std::isfinite(value_min) && std::isfinite(value_max) && value_min < value_max, at, "value_min", value_min,
          "< value_max = " + detail::to_text(value_max));
  require(panel_size >= 10.0 && panel_size <= 1000.0, at, "panel_size", panel_size, "in [10, 1000] pt");
}

namespace {

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

struct GridLayout {
  double margin = 6.0, line = 1.17 * detail_plot::kLabelFont;
  double header = 0, column_width = 0, row_title = 0, caption = 0, bar_x = 0;
  double width = 0, height = 0;
  double row_height() const { return row_title + panel + caption; }
  double panel = 0;
};

GridLayout grid_layout(const HeatmapGrid& g) {
  detail_plot::Measure m;
  GridLayout L;
  L.panel = g.panel_size;
  std::size_t caption_lines = 0;
  double widest = g.panel_size;
  for (const auto& p : g.panels)
    if (p) {
      const auto lines = lines_of(p->caption);
      caption_lines = std::max(caption_lines, lines.size());
      for (const auto& s : lines) widest = std::max(widest, detail_plot::text_width(m.cr, s, detail_plot::kTickFont));
    }
  for (const auto& s : g.column_titles)
    widest = std::max(widest, detail_plot::text_width(m.cr, s, detail_plot::kLabelFont));
  L.column_width = widest + 8.0;
  const auto sub = lines_of(g.subtitle);
  L.header = (g.title.empty() ? 0.0 : 1.17 * detail_plot::kTitleFont + 2.0) + L.line * sub.size() + 4.0 + L.line + 3.0;
  L.row_title = L.line + 3.0;
  L.caption = caption_lines ? 2.0 + L.line * caption_lines + 2.0 : 4.0;
  L.bar_x = L.margin + g.panel_cols * L.column_width + 4.0;
  double w = L.bar_x + bar_band(g.value_min, g.value_max) + L.margin;
  w = std::max(w, 2 * L.margin + detail_plot::text_width(m.cr, g.title, detail_plot::kTitleFont, true));
  for (const auto& s : sub) w = std::max(w, 2 * L.margin + detail_plot::text_width(m.cr, s, detail_plot::kLabelFont));
  L.width = std::ceil(w);
  L.height = std::ceil(2 * L.margin + L.header + g.panel_rows * L.row_height());
  return L;
}

void draw_grid(cairo_t* cr, const HeatmapGrid& g) {
  const GridLayout L = grid_layout(g);
  double y = L.margin;
  cairo_set_source_rgb(cr, 0, 0, 0);
  if (!g.title.empty()) {
    detail_plot::draw_text(cr, g.title, L.margin, y, 0.0, 0.0, detail_plot::kTitleFont, 0.0, true);
    y += 1.17 * detail_plot::kTitleFont + 2.0;
  }
  for (const auto& s : lines_of(g.subtitle)) {
    detail_plot::draw_text(cr, s, L.margin, y, 0.0, 0.0, detail_plot::kLabelFont);
    y += L.line;
  }
  y += 4.0;
  for (int j = 0; j < g.panel_cols; ++j)
    detail_plot::draw_text(cr, g.column_titles[j], L.margin + j * L.column_width, y, 0.0, 0.0,
                           detail_plot::kLabelFont);
  const double top = L.margin + L.header;
  ColourScale s{g.value_min, g.value_max, g.colour_map, g.reversed, g.background};
  OutsideRange outside;
  for (int i = 0; i < g.panel_rows; ++i) {
    const double y0 = top + i * L.row_height();
    cairo_set_source_rgb(cr, 0, 0, 0);
    detail_plot::draw_text(cr, g.row_titles[i], L.margin, y0, 0.0, 0.0, detail_plot::kLabelFont, 0.0, true);
    for (int j = 0; j < g.panel_cols; ++j) {
      const auto& p = g.panels[static_cast<std::size_t>(i) * g.panel_cols + j];
      if (!p) continue;
      const Rect dst{L.margin + j * L.column_width, y0 + L.row_title, L.panel, L.panel};
      paint_map(cr, p->values, p->mask, g.cell_rows, g.cell_cols, dst, s);
      count_outside(p->values, p->mask, g.value_min, g.value_max, outside);
      // A thin frame: a panel at the white end of the map stays visible on the page.
      cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
      cairo_set_line_width(cr, detail_plot::kGridWidth);
      cairo_rectangle(cr, dst.x, dst.y, dst.width, dst.height);
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      double cy = dst.y + dst.height + 2.0;
      for (const auto& line : lines_of(p->caption)) {
        detail_plot::draw_text(cr, line, dst.x, cy, 0.0, 0.0, detail_plot::kTickFont);
        cy += L.line;
      }
    }
  }
  const double bar_h = std::min(g.panel_rows * L.row_height(), 2.0 * L.panel);
  draw_colour_bar(cr, {L.bar_x, top + L.row_title + kTriangle + 1.0, kBarWidth, bar_h - 2 * (kTriangle + 1.0)}, s,
                  g.colour_bar_label, outside);
}

}  // namespace

Size grid_size(const HeatmapGrid& grid, double dpi) {
  grid.validate();
  const GridLayout L = grid_layout(grid);
  return {L.width, L.height, dpi};
}

void write_png(const HeatmapGrid& grid, const std::string& path, double dpi) {
  const Size size = grid_size(grid, dpi);
  detail_plot::render_png(path, size, [&](cairo_t* cr) { draw_grid(cr, grid); });
}

void write_svg(const HeatmapGrid& grid, const std::string& path) {
  const Size size = grid_size(grid, 300.0);
  detail_plot::render_svg(path, size, [&](cairo_t* cr) { draw_grid(cr, grid); });
}

}  // namespace ect::plot
