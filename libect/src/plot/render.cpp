#include "render.hpp"

#include <cairo-svg.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>

#include "ect/core/xml.hpp"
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

std::vector<double> dash_pattern(int index) {
  static const std::array<std::vector<double>, 6> kDashes{{
      {},                          // solid
      {4.0, 2.0},                  // dashed
      {1.0, 1.5},                  // dotted
      {4.0, 1.5, 1.0, 1.5},        // dash-dot
      {7.0, 2.0},                  // long dash
      {4.0, 1.5, 1.0, 1.5, 1.0, 1.5},  // dash-dot-dot
  }};
  const int n = static_cast<int>(kDashes.size());
  return kDashes[((index % n) + n) % n];
}

PixelSize png_pixels(Size size) {
  const double f = size.dpi / 72.0;
  return {static_cast<int>(std::lround(size.width * f)), static_cast<int>(std::lround(size.height * f))};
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

namespace {

constexpr const char* kMinus = "\u2212";

std::string superscript(int k) {
  static constexpr const char* kDigits[10] = {"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                              "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
  std::string s = k < 0 ? "\u207b" : "";
  for (char c : std::to_string(std::abs(k))) s += kDigits[c - '0'];
  return s;
}

// printf-formatted number with U+2212 for the minus sign.
std::string number(double v, const char* format) {
  char buf[48];
  std::snprintf(buf, sizeof buf, format, v);
  std::string s = buf;
  if (s[0] == '-') s = (s.find_first_not_of("-0.") == std::string::npos ? "" : kMinus) + s.substr(1);
  return s;
}

bool is_decade(double v) {
  if (!(v > 0)) return false;
  const double k = std::round(std::log10(v));
  return std::abs(v / std::pow(10.0, k) - 1.0) < 1e-6;
}

}  // namespace

std::vector<std::string> tick_labels(const std::vector<double>& ticks, bool log) {
  std::vector<std::string> out;
  if (ticks.empty()) return out;
  if (log && std::all_of(ticks.begin(), ticks.end(), is_decade)) {
    for (double v : ticks) out.push_back("10" + superscript(static_cast<int>(std::lround(std::log10(v)))));
    return out;
  }
  if (log) {  // 1, 2, 5 multiples of a narrow log axis: plain numbers
    for (double v : ticks) out.push_back(number(v, "%.4g"));
    return out;
  }
  double step = 0.0, big = 0.0;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    big = std::max(big, std::abs(ticks[i]));
    if (i > 0) step = step > 0 ? std::min(step, ticks[i] - ticks[i - 1]) : ticks[i] - ticks[i - 1];
  }
  if (!(step > 0)) step = big > 0 ? big : 1.0;
  // A common factor 10^e for very large or small values.
  int e = 0;
  if (big >= 1e5 || big < 1e-3) e = static_cast<int>(std::floor(std::log10(big > 0 ? big : 1.0) + 1e-9));
  const double scale = std::pow(10.0, e);
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step / scale) + 1e-9)), 0, 12);
  char format[16];
  std::snprintf(format, sizeof format, "%%.%df", decimals);
  for (double v : ticks) {
    const bool zero = std::abs(v) < 1e-9 * step;
    std::string s = number(zero ? 0.0 : v / scale, format);
    if (e != 0) s = zero ? "0" : s + "\u00d710" + superscript(e);
    out.push_back(s);
  }
  return out;
}

namespace detail_plot {

namespace {
// SVG <text> elements recorded while render_svg draws (one picture at a time per thread).
thread_local std::vector<std::string>* g_svg_text = nullptr;


std::string fixed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}
}  // namespace

bool rendering_svg() { return g_svg_text != nullptr; }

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

double text_width(cairo_t* cr, const std::string& text, double size, bool bold) {
  cairo_save(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  cairo_restore(cr);
  return e.x_advance;
}

std::vector<std::string> wrap_text(cairo_t* cr, const std::string& text, double size, double width, bool bold) {
  std::vector<std::string> lines;
  std::string line, word;
  std::istringstream in(text);
  while (in >> word) {
    const std::string longer = line.empty() ? word : line + " " + word;
    if (!line.empty() && text_width(cr, longer, size, bold) > width) {
      lines.push_back(line);
      line = word;
    } else {
      line = longer;
    }
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

double title_band(const std::string& title, double width) {
  if (title.empty()) return 6.0;
  Measure m;
  const auto lines = wrap_text(m.cr, title, kTitleFont, width - 8.0, true);
  return 4.0 + 1.17 * kTitleFont * lines.size() + 4.0;
}

void draw_title(cairo_t* cr, const std::string& title, double width) {
  if (title.empty()) return;
  const auto lines = wrap_text(cr, title, kTitleFont, width - 8.0, true);
  for (std::size_t i = 0; i < lines.size(); ++i)
    draw_text(cr, lines[i], 0.5 * width, 4.0 + 1.17 * kTitleFont * i, 0.5, 0.0, kTitleFont, 0.0, true);
}

Measure::Measure()
    : surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1)), cr(cairo_create(surface)) {}
Measure::~Measure() {
  cairo_destroy(cr);
  cairo_surface_destroy(surface);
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
  // Vertical anchor from the font's ascent/descent so labels line up.
  const double h = fe.ascent + fe.descent;
  const double baseline = fe.ascent - ay * h;
  if (g_svg_text) {
    double r = 0, g = 0, b = 0, a = 1;
    cairo_pattern_get_rgba(cairo_get_source(cr), &r, &g, &b, &a);
    char colour[16];
    std::snprintf(colour, sizeof colour, "#%02x%02x%02x", static_cast<int>(std::lround(r * 255)),
                  static_cast<int>(std::lround(g * 255)), static_cast<int>(std::lround(b * 255)));
    const char* anchor = ax < 0.25 ? "start" : ax > 0.75 ? "end" : "middle";
    std::string e = "<text transform=\"translate(" + fixed(x) + " " + fixed(y) + ")";
    if (angle != 0.0) e += " rotate(" + fixed(angle * 180.0 / std::numbers::pi) + ")";
    e += "\" x=\"0\" y=\"" + fixed(baseline) + "\" font-family=\"" + kSvgFontFamily + "\" font-size=\"" +
         fixed(size) + "\"" + (bold ? " font-weight=\"bold\"" : "") + " text-anchor=\"" + anchor + "\" fill=\"" +
         colour + "\">" + xml_escape(text) + "</text>";
    g_svg_text->push_back(e);
  } else {
    cairo_translate(cr, x, y);
    cairo_rotate(cr, angle);
    cairo_move_to(cr, -ax * te.x_advance, baseline);
    cairo_show_text(cr, text.c_str());
  }
  cairo_restore(cr);
}

double x_axis_band() {
  // tick, gap, tick labels, gap, axis label, gap (font heights ~1.17 x size for DejaVu Sans).
  return kTickLength + 2.0 + 1.17 * kTickFont + 2.5 + 1.17 * kLabelFont + 2.0;
}

double y_axis_band(const std::vector<std::string>& tick_text) {
  Measure m;
  double widest = 0.0;
  for (const auto& s : tick_text) widest = std::max(widest, text_width(m.cr, s, kTickFont));
  return kTickLength + 2.0 + widest + 3.0 + 1.17 * kLabelFont + 2.0;
}

std::vector<double> axis_ticks(double lo, double hi, bool log, double length, bool horizontal) {
  Measure m;
  std::vector<double> t;
  for (int target = 6; target >= 2; --target) {
    t = nice_ticks(lo, hi, log, target);
    if (t.size() <= 2) return t;
    double need = 0.0;
    if (horizontal) {
      double widest = 0.0;
      for (const auto& s : tick_labels(t, log)) widest = std::max(widest, text_width(m.cr, s, kTickFont));
      need = t.size() * (widest + 5.0);
    } else {
      need = t.size() * 1.6 * 1.17 * kTickFont;
    }
    if (need <= length) return t;
  }
  return t;
}

void draw_axes(cairo_t* cr, const Rect& area, const Scale& sx, const Scale& sy, const Axis& ax, const Axis& ay) {
  const auto xt = axis_ticks(sx.lo, sx.hi, sx.log, area.width, true);
  const auto yt = axis_ticks(sy.lo, sy.hi, sy.log, area.height, false);
  const auto xs = tick_labels(xt, sx.log), ys = tick_labels(yt, sy.log);
  // Grid.
  cairo_set_line_width(cr, kGridWidth);
  set_colour(cr, {0.88, 0.88, 0.88, 1});
  for (double v : xt) {
    cairo_move_to(cr, sx.map(v), area.y);
    cairo_line_to(cr, sx.map(v), area.y + area.height);
  }
  for (double v : yt) {
    cairo_move_to(cr, area.x, sy.map(v));
    cairo_line_to(cr, area.x + area.width, sy.map(v));
  }
  cairo_stroke(cr);
  // Frame and ticks.
  set_colour(cr, {0, 0, 0, 1});
  cairo_set_line_width(cr, kFrameWidth);
  cairo_rectangle(cr, area.x, area.y, area.width, area.height);
  for (double v : xt) {
    cairo_move_to(cr, sx.map(v), area.y + area.height);
    cairo_line_to(cr, sx.map(v), area.y + area.height + kTickLength);
  }
  for (double v : yt) {
    cairo_move_to(cr, area.x, sy.map(v));
    cairo_line_to(cr, area.x - kTickLength, sy.map(v));
  }
  cairo_stroke(cr);
  double widest = 0.0;
  for (std::size_t i = 0; i < xt.size(); ++i)
    draw_text(cr, xs[i], sx.map(xt[i]), area.y + area.height + kTickLength + 2.0, 0.5, 0.0, kTickFont);
  for (std::size_t i = 0; i < yt.size(); ++i) {
    widest = std::max(widest, text_width(cr, ys[i], kTickFont));
    draw_text(cr, ys[i], area.x - kTickLength - 2.0, sy.map(yt[i]), 1.0, 0.5, kTickFont);
  }
  draw_text(cr, ax.label, area.x + 0.5 * area.width,
            area.y + area.height + kTickLength + 2.0 + 1.17 * kTickFont + 2.5, 0.5, 0.0, kLabelFont);
  draw_text(cr, ay.label, area.x - kTickLength - 2.0 - widest - 3.0, area.y + 0.5 * area.height, 0.5, 1.0,
            kLabelFont, -0.5 * std::numbers::pi);
}

void check_size(Size size) {
  require(std::isfinite(size.width) && size.width >= 36 && size.width <= 14400, "plot", "width", size.width,
          "in [36, 14400] pt (0.5 to 200 in)");
  require(std::isfinite(size.height) && size.height >= 36 && size.height <= 14400, "plot", "height", size.height,
          "in [36, 14400] pt (0.5 to 200 in)");
  require(std::isfinite(size.dpi) && size.dpi >= 36 && size.dpi <= 2400, "plot", "dpi", size.dpi, "in [36, 2400]");
  const PixelSize px = png_pixels(size);
  require(px.width <= 20000 && px.height <= 20000, "plot", "PNG pixels", std::max(px.width, px.height),
          "<= 20000 per side (width, height [pt] x dpi / 72)");
}

namespace {

// Writes the ARGB32 surface as an 8-bit RGB PNG with its resolution (pHYs), so that a
// document imports it at the picture's size.
cairo_status_t write_png_with_dpi(cairo_surface_t* s, const std::string& path, double dpi) {
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  std::vector<unsigned char> rgb(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride);
    for (int x = 0; x < w; ++x) {
      const std::uint32_t p = row[x];  // premultiplied ARGB on an opaque white page: alpha is 255
      unsigned char* o = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      o[0] = static_cast<unsigned char>((p >> 16) & 0xFF);
      o[1] = static_cast<unsigned char>((p >> 8) & 0xFF);
      o[2] = static_cast<unsigned char>(p & 0xFF);
    }
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return CAIRO_STATUS_WRITE_ERROR;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return CAIRO_STATUS_NO_MEMORY;
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y) rows[y] = &rgb[static_cast<std::size_t>(y) * w * 3];
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return CAIRO_STATUS_WRITE_ERROR;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  const auto ppm = static_cast<png_uint_32>(std::lround(dpi / 0.0254));  // pixels per metre
  png_set_pHYs(png, info, ppm, ppm, PNG_RESOLUTION_METER);
  // Charts are flat colours and antialiased edges: the "up" filter alone and zlib level 3
  // write them 35 % faster than libpng's defaults (every filter tried per row, level 6)
  // for 16 % more bytes (`ect analyze all` of the demo, docs/benchmarks.md).
  png_set_compression_level(png, 3);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return std::fclose(f) == 0 ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

}  // namespace

void render_png(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw) {
  check_size(size);
  const PixelSize px = png_pixels(size);
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, px.width, px.height);
  cairo_t* cr = cairo_create(s);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_scale(cr, size.dpi / 72.0, size.dpi / 72.0);  // draw in points
  cairo_set_source_rgb(cr, 0, 0, 0);  // text and frames default to black
  draw(cr);
  const cairo_status_t draw_status = cairo_status(cr);
  cairo_destroy(cr);
  const cairo_status_t st = draw_status == CAIRO_STATUS_SUCCESS ? write_png_with_dpi(s, path, size.dpi) : draw_status;
  cairo_surface_destroy(s);
  if (st != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cannot write PNG (" + std::string(cairo_status_to_string(st)) + ")");
}

void render_svg(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw) {
  check_size(size);
  cairo_surface_t* s = cairo_svg_surface_create(path.c_str(), size.width, size.height);
  cairo_svg_surface_restrict_to_version(s, CAIRO_SVG_VERSION_1_1);
  std::vector<std::string> text;
  cairo_status_t st = cairo_surface_status(s);
  if (st == CAIRO_STATUS_SUCCESS) {
    cairo_t* cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);  // text and frames default to black
    g_svg_text = &text;
    draw(cr);
    g_svg_text = nullptr;
    st = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(s);
  }
  cairo_surface_destroy(s);
  if (st != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cannot write SVG (" + std::string(cairo_status_to_string(st)) + ")");
  // The text as <text> elements on top (selectable, searchable, editable in a journal's
  // production), inserted before the closing tag cairo wrote.
  std::string svg;
  {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    svg = ss.str();
  }
  const std::size_t end = svg.rfind("</svg>");
  if (end == std::string::npos) throw Error(path + ": cannot write SVG (no closing </svg> tag)");
  std::string block = "<g id=\"text\">\n";
  for (const auto& t : text) block += t + "\n";
  block += "</g>\n";
  svg.insert(end, block);
  // Cells stay sharp squares in viewers too (cairo paints them with a nearest-neighbour filter).
  for (std::size_t at = svg.find("<image "); at != std::string::npos; at = svg.find("<image ", at + 7))
    svg.insert(at + 7, "image-rendering=\"optimizeSpeed\" style=\"image-rendering:pixelated\" ");
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << svg;
  if (!out) throw Error(path + ": cannot write SVG (write failed)");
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
