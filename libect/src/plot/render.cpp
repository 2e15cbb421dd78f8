#include "render.hpp"

#include <cairo-svg.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::plot {

Colour palette(int index) {
  // Tableau-like qualitative colours, distinguishable on white.
  static constexpr std::array<Colour, 8> kColours{{
      {0.12, 0.47, 0.71, 1},
      {0.84, 0.15, 0.16, 1},
      {0.17, 0.63, 0.17, 1},
      {1.00, 0.50, 0.05, 1},
      {0.58, 0.40, 0.74, 1},
      {0.55, 0.34, 0.29, 1},
      {0.89, 0.47, 0.76, 1},
      {0.09, 0.75, 0.81, 1},
  }};
  const int n = static_cast<int>(kColours.size());
  return kColours[((index % n) + n) % n];
}

std::vector<double> nice_ticks(double lo, double hi, bool log, int target_count) {
  std::vector<double> t;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
  target_count = std::max(2, target_count);
  if (log && lo > 0) {
    const int k0 = static_cast<int>(std::ceil(std::log10(lo) - 1e-9));
    const int k1 = static_cast<int>(std::floor(std::log10(hi) + 1e-9));
    const int decades = k1 - k0 + 1;
    const int every = std::max(1, (decades + target_count - 1) / target_count);
    for (int k = k0; k <= k1; k += every) t.push_back(std::pow(10.0, k));
    if (t.size() < 3) {  // less than ~2 decades: add 2 and 5 multiples
      std::vector<double> more;
      for (int k = k0 - 1; k <= k1; ++k)
        for (double m : {1.0, 2.0, 5.0}) {
          const double v = m * std::pow(10.0, k);
          if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) more.push_back(v);
        }
      if (more.size() >= 2) t = more;
    }
    if (t.size() >= 2) return t;
    t.clear();  // narrower than a factor 2-5: fall back to linear ticks
  }
  const double raw = (hi - lo) / target_count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f < 1.5 ? 1.0 : f < 3.0 ? 2.0 : f < 7.0 ? 5.0 : 10.0) * mag;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-9 * step ? 0.0 : v);
  return t;
}

namespace detail_plot {

double Scale::map(double v) const {
  if (log) {
    const double a = std::log10(lo), b = std::log10(hi);
    return p0 + (std::log10(v) - a) / (b - a) * (p1 - p0);
  }
  return p0 + (v - lo) / (hi - lo) * (p1 - p0);
}

bool Scale::contains(double v) const {
  const double tol = 1e-9 * (hi - lo);
  return v >= lo - tol && v <= hi + tol;
}

void set_colour(cairo_t* cr, const Colour& c) { cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a); }

double text_width(cairo_t* cr, const std::string& text, double size) {
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  return e.x_advance;
}

void draw_text(cairo_t* cr, const std::string& text, double x, double y, double ax, double ay, double size,
               double angle, bool bold) {
  if (text.empty()) return;
  cairo_save(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  cairo_text_extents_t te;
  cairo_text_extents(cr, text.c_str(), &te);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  // Vertical anchor from the font's ascent/descent so labels line up.
  const double h = fe.ascent + fe.descent;
  cairo_move_to(cr, -ax * te.x_advance, fe.ascent - ay * h);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
}

std::string tick_label(double v, double step) {
  if (step > 0 && std::abs(v) < 1e-6 * step) v = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  std::string s = buf;
  if (s == "-0") s = "0";
  return s;
}

void draw_axes(cairo_t* cr, const Rect& area, const Scale& sx, const Scale& sy, const Axis& ax, const Axis& ay) {
  const auto xt = nice_ticks(sx.lo, sx.hi, sx.log);
  const auto yt = nice_ticks(sy.lo, sy.hi, sy.log);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 0.0;
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 0.0;
  // Grid.
  cairo_set_line_width(cr, 1.0);
  set_colour(cr, {0.88, 0.88, 0.88, 1});
  for (double v : xt) {
    const double px = std::round(sx.map(v)) + 0.5;
    cairo_move_to(cr, px, area.y);
    cairo_line_to(cr, px, area.y + area.height);
  }
  for (double v : yt) {
    const double py = std::round(sy.map(v)) + 0.5;
    cairo_move_to(cr, area.x, py);
    cairo_line_to(cr, area.x + area.width, py);
  }
  cairo_stroke(cr);
  // Frame and ticks.
  set_colour(cr, {0, 0, 0, 1});
  cairo_rectangle(cr, std::round(area.x) + 0.5, std::round(area.y) + 0.5, std::round(area.width),
                  std::round(area.height));
  for (double v : xt) {
    const double px = std::round(sx.map(v)) + 0.5;
    cairo_move_to(cr, px, area.y + area.height);
    cairo_line_to(cr, px, area.y + area.height + 5);
  }
  for (double v : yt) {
    const double py = std::round(sy.map(v)) + 0.5;
    cairo_move_to(cr, area.x, py);
    cairo_line_to(cr, area.x - 5, py);
  }
  cairo_stroke(cr);
  double widest = 0.0;
  for (double v : xt)
    draw_text(cr, tick_label(v, sx.log ? 0.0 : xstep), sx.map(v), area.y + area.height + 8, 0.5, 0.0, kTickFont);
  for (double v : yt) {
    const std::string s = tick_label(v, sy.log ? 0.0 : ystep);
    widest = std::max(widest, text_width(cr, s, kTickFont));
    draw_text(cr, s, area.x - 8, sy.map(v), 1.0, 0.5, kTickFont);
  }
  draw_text(cr, ax.label, area.x + 0.5 * area.width, area.y + area.height + 8 + kTickFont + 8, 0.5, 0.0, kLabelFont);
  draw_text(cr, ay.label, area.x - 8 - widest - 10, area.y + 0.5 * area.height, 0.5, 1.0, kLabelFont,
            -0.5 * std::numbers::pi);
}

void check_size(Size size) {
  require(size.width >= 100 && size.width <= 20000, "plot", "width", size.width, "in [100, 20000] px");
  require(size.height >= 100 && size.height <= 20000, "plot", "height", size.height, "in [100, 20000] px");
}

void render_png(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw) {
  check_size(size);
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, size.width, size.height);
  cairo_t* cr = cairo_create(s);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);  // text and frames default to black
  draw(cr);
  const cairo_status_t draw_status = cairo_status(cr);
  cairo_destroy(cr);
  const cairo_status_t st = draw_status == CAIRO_STATUS_SUCCESS ? cairo_surface_write_to_png(s, path.c_str()) : draw_status;
  cairo_surface_destroy(s);
  if (st != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cannot write PNG (" + std::string(cairo_status_to_string(st)) + ")");
}

void render_svg(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw) {
  check_size(size);
  cairo_surface_t* s = cairo_svg_surface_create(path.c_str(), size.width, size.height);
  cairo_status_t st = cairo_surface_status(s);
  if (st == CAIRO_STATUS_SUCCESS) {
    cairo_t* cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);  // text and frames default to black
    draw(cr);
    st = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(s);
  }
  cairo_surface_destroy(s);
  if (st != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cannot write SVG (" + std::string(cairo_status_to_string(st)) + ")");
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csv_number(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace detail_plot
}  // namespace ect::plot
