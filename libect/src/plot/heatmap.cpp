#include "ect/plot/heatmap.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <numbers>

#include "ect/core/error.hpp"
#include "render.hpp"

namespace ect::plot {

using detail_plot::Scale;

Colour map_colour(ColourMap map, double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  if (map == ColourMap::kGrey) return {t, t, t, 1};
  // Diverging: blue (t = 0) -> white (t = 0.5) -> red (t = 1), linear in RGB.
  const Colour blue{0.23, 0.30, 0.75, 1}, red{0.70, 0.02, 0.15, 1};
  const Colour& end = t < 0.5 ? blue : red;
  const double a = t < 0.5 ? 1.0 - 2.0 * t : 2.0 * t - 1.0;  // 0 at white, 1 at the end colour
  return {1 + a * (end.r - 1), 1 + a * (end.g - 1), 1 + a * (end.b - 1), 1};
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
}

HeatmapLayout heatmap_layout(const Heatmap& map, Size size) {
  const double left = 84, right = 130, top = map.title.empty() ? 20 : 40, bottom = 62;
  double w = std::max(10.0, size.width - left - right), h = std::max(10.0, size.height - top - bottom);
  double x = left, y = top;
  if (map.equal_aspect) {
    const double aspect = (map.x_max - map.x_min) / (map.y_max - map.y_min);  // width / height in data units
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
  // Whole pixels keep the colour-bar ends exactly where the layout says.
  HeatmapLayout l;
  l.image = {std::round(x), std::round(y), std::round(w), std::round(h)};
  l.colour_bar = {l.image.x + l.image.width + 20, l.image.y, 20, l.image.height};
  return l;
}

namespace {

// Paints a cols x rows ARGB image (fill(r, c) -> Colour) into `dst` with
// nearest-neighbour scaling, so cells stay sharp squares.
template <class Fill>
void paint_cells(cairo_t* cr, int rows, int cols, const Rect& dst, Fill&& fill) {
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, cols, rows);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int r = 0; r < rows; ++r) {
    auto* px = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(r) * stride);
    for (int c = 0; c < cols; ++c) {
      const Colour col = fill(r, c);
      auto byte = [](double v) { return static_cast<std::uint32_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
      px[c] = 0xFF000000u | (byte(col.r) << 16) | (byte(col.g) << 8) | byte(col.b);  // opaque, native-endian ARGB
    }
  }
  cairo_surface_mark_dirty(img);
  cairo_save(cr);
  cairo_rectangle(cr, dst.x, dst.y, dst.width, dst.height);
  cairo_clip(cr);
  cairo_translate(cr, dst.x, dst.y);
  cairo_scale(cr, dst.width / cols, dst.height / rows);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

void draw_heatmap(cairo_t* cr, const Heatmap& m, Size size) {
  const HeatmapLayout l = heatmap_layout(m, size);
  Scale sx{m.x_min, m.x_max, false, l.image.x, l.image.x + l.image.width};
  Scale sy{m.y_min, m.y_max, false, l.image.y + l.image.height, l.image.y};
  detail_plot::draw_text(cr, m.title, 0.5 * size.width, 10, 0.5, 0.0, detail_plot::kTitleFont, 0.0, true);
  detail_plot::draw_axes(cr, l.image, sx, sy, m.x, m.y);
  const double span = m.value_max - m.value_min;
  paint_cells(cr, m.rows, m.cols, l.image, [&](int r, int c) {
    const std::size_t i = static_cast<std::size_t>(r) * m.cols + c;
    const double v = m.values[i];
    if ((!m.mask.empty() && !m.mask[i]) || std::isnan(v)) return m.background;
    return map_colour(m.colour_map, (v - m.value_min) / span);
  });
  // Colour bar: 256 levels, top row = value_max, bottom row = value_min.
  constexpr int kLevels = 256;
  paint_cells(cr, kLevels, 1, l.colour_bar,
              [&](int r, int) { return map_colour(m.colour_map, 1.0 - static_cast<double>(r) / (kLevels - 1)); });
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, l.image.x + 0.5, l.image.y + 0.5, l.image.width, l.image.height);
  cairo_rectangle(cr, l.colour_bar.x - 0.5, l.colour_bar.y - 0.5, l.colour_bar.width + 1, l.colour_bar.height + 1);
  Scale sb{m.value_min, m.value_max, false, l.colour_bar.y + l.colour_bar.height, l.colour_bar.y};
  const auto ticks = nice_ticks(m.value_min, m.value_max, false, 6);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 0.0;
  const double bx = l.colour_bar.x + l.colour_bar.width;
  for (double v : ticks) {
    const double py = std::round(sb.map(v)) + 0.5;
    cairo_move_to(cr, bx, py);
    cairo_line_to(cr, bx + 4, py);
  }
  cairo_stroke(cr);
  double widest = 0.0;
  for (double v : ticks) {
    const std::string s = detail_plot::tick_label(v, step);
    widest = std::max(widest, detail_plot::text_width(cr, s, detail_plot::kTickFont));
    detail_plot::draw_text(cr, s, bx + 7, sb.map(v), 0.0, 0.5, detail_plot::kTickFont);
  }
  detail_plot::draw_text(cr, m.colour_bar_label, bx + 7 + widest + 8, l.colour_bar.y + 0.5 * l.colour_bar.height,
                         0.5, 0.0, detail_plot::kLabelFont, -0.5 * std::numbers::pi);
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

}  // namespace ect::plot
