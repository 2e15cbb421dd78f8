#pragma once
// Rendering helpers shared by the plot sources (not public API). All drawing is in
// points (1/72 in): PNG surfaces are scaled by dpi / 72, SVG surfaces are in points.
#include <cairo.h>

#include <functional>
#include <string>
#include <vector>

#include "ect/plot/chart.hpp"

namespace ect::plot::detail_plot {

inline constexpr const char* kFont = "sans";
// The font family written into SVG <text> elements (DejaVu Sans is what "sans" resolves to
// on Debian, so the SVG and the PNG set the same metrics).
inline constexpr const char* kSvgFontFamily = "DejaVu Sans, Arial, Helvetica, sans-serif";
// Journal sizes: 9 pt title, 8 pt labels, ticks and legends.
inline constexpr double kTitleFont = 9.0;
inline constexpr double kLabelFont = 8.0;
inline constexpr double kTickFont = 8.0;
// Stroke widths [pt].
inline constexpr double kFrameWidth = 0.6;
inline constexpr double kGridWidth = 0.4;
inline constexpr double kTickLength = 3.0;

// Maps data values on one axis to picture coordinates (linear or log10).
struct Scale {
  double lo = 0, hi = 1;  // data range
  bool log = false;
  double p0 = 0, p1 = 1;  // picture coordinates of lo and hi
  double map(double v) const;
  bool contains(double v) const;  // within [lo, hi] up to rounding
};

void set_colour(cairo_t* cr, const Colour& c);
// Draws text with its anchor at (x, y): ax, ay in {0, 0.5, 1} = left/centre/right,
// top/middle/baseline-bottom. `angle` in radians (cairo's sense: negative turns the text
// counter-clockwise on screen, -pi/2 reads bottom to top). While an SVG is rendered the text
// is recorded and written as an SVG <text> element instead of glyph outlines.
void draw_text(cairo_t* cr, const std::string& text, double x, double y, double ax, double ay, double size,
               double angle = 0.0, bool bold = false);
double text_width(cairo_t* cr, const std::string& text, double size, bool bold = false);
// True while render_svg draws.
bool rendering_svg();
// Text broken at spaces into lines no wider than `width` (a word longer than that stays whole).
std::vector<std::string> wrap_text(cairo_t* cr, const std::string& text, double size, double width, bool bold);
// The title of a picture, wrapped to its width: band height [pt] above the content, and drawing.
double title_band(const std::string& title, double width);
void draw_title(cairo_t* cr, const std::string& title, double width);
// A cairo context on a 1 x 1 surface, for measuring text before a picture is drawn.
struct Measure {
  cairo_surface_t* surface;
  cairo_t* cr;
  Measure();
  ~Measure();
  Measure(const Measure&) = delete;
  Measure& operator=(const Measure&) = delete;
};

// nice_ticks with as many ticks (6 at most) as leave room between their labels along an axis
// `length` points long (horizontal: label widths; vertical: label heights).
std::vector<double> axis_ticks(double lo, double hi, bool log, double length, bool horizontal);
// Draws the frame, ticks, tick labels and axis labels of a plot area.
void draw_axes(cairo_t* cr, const Rect& area, const Scale& sx, const Scale& sy, const Axis& ax, const Axis& ay);
// Height below the plot area taken by tick labels and the axis label.
double x_axis_band();
// Space left of the plot area taken by tick labels and the axis label of these ticks.
double y_axis_band(const std::vector<std::string>& tick_text);

// Renders with `draw(cr)` into a PNG or SVG file of the given size; throws
// ect::Error naming the path on failure.
void render_png(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw);
void render_svg(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw);

// CSV field quoting (RFC 4180).
std::string csv_field(const std::string& s);
std::string csv_number(double v);

void check_size(Size size);

}  // namespace ect::plot::detail_plot
