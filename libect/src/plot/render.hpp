#pragma once
// Rendering helpers shared by the plot sources (not public API).
#include <cairo.h>

#include <functional>
#include <string>
#include <vector>

#include "ect/plot/chart.hpp"

namespace ect::plot::detail_plot {

inline constexpr const char* kFont = "sans";
inline constexpr double kTitleFont = 16.0;
inline constexpr double kLabelFont = 14.0;
inline constexpr double kTickFont = 12.0;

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
// top/middle/baseline-bottom. `angle` in radians (counter-clockwise on screen).
void draw_text(cairo_t* cr, const std::string& text, double x, double y, double ax, double ay, double size,
               double angle = 0.0, bool bold = false);
double text_width(cairo_t* cr, const std::string& text, double size);
// Tick label text: up to 4 significant digits, -0 and rounding noise removed.
std::string tick_label(double v, double step);

// Draws the frame, ticks, tick labels and axis labels of a plot area.
void draw_axes(cairo_t* cr, const Rect& area, const Scale& sx, const Scale& sy, const Axis& ax, const Axis& ay);

// Renders with `draw(cr)` into a PNG or SVG file of the given size; throws
// ect::Error naming the path on failure.
void render_png(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw);
void render_svg(const std::string& path, Size size, const std::function<void(cairo_t*)>& draw);

// CSV field quoting (RFC 4180).
std::string csv_field(const std::string& s);
std::string csv_number(double v);

void check_size(Size size);

}  // namespace ect::plot::detail_plot
