#pragma once
// Small charting library on cairo: line charts with several series, a legend,
// axis labels (with units, written by the caller, e.g. "porosity [-]") and tick
// labels; written as PNG (cairo image surface) or SVG (cairo SVG surface, the text as
// real <text> elements), with the plotted data as CSV beside it.
//
// Sizes for print: a picture is laid out in points (1 pt = 1/72 in); the default is one
// journal column, 8.5 cm x 6.5 cm, with 9 pt titles and 8 pt labels, ticks and legends.
// The SVG has that size (width="...pt"); the PNG has round(size * dpi / 72) pixels
// (300 dpi: 1004 x 768 px).
//
// Geometry conventions: the origin of a layout Rect is the top-left corner of the
// picture, y down, in points. Data are drawn in the plot area with x increasing to the
// right and y upward. Non-finite points (and, on a log axis, values <= 0) break a line.
//
// Legends hide no data: the legend goes into the corner of the plot area with the fewest
// data (points and line samples) under it, and below the plot area when every corner
// would hide some. Tick labels share one format per axis: the same number of decimals on
// linear axes (a common x10^n factor for very large or small values), 10^n on log axes
// whose ticks are decades.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::plot {

struct Colour {
  double r = 0, g = 0, b = 0, a = 1;  // components in [0, 1]
};
// Distinct series colours, cycling after 8.
Colour palette(int index);
// Distinct dash patterns (on/off lengths [pt]; index 0 = solid), cycling after 6, so that
// series stay apart in grey print and for colour-blind readers.
std::vector<double> dash_pattern(int index);

struct Rect {
  double x = 0, y = 0, width = 0, height = 0;  // top-left origin, y down
};

inline constexpr double kPointsPerCm = 72.0 / 2.54;
inline constexpr double kColumnWidthPt = 8.5 * kPointsPerCm;   // one journal column, 240.9 pt
inline constexpr double kColumnHeightPt = 6.5 * kPointsPerCm;  // 184.3 pt

struct Size {
  double width = kColumnWidthPt;    // [pt]
  double height = kColumnHeightPt;  // [pt]
  double dpi = 300.0;               // PNG resolution [pixels per inch]
};
struct PixelSize {
  int width = 0, height = 0;
};
// Pixels of the PNG of a picture of this size: round(width * dpi / 72) x round(height * dpi / 72).
PixelSize png_pixels(Size size);

enum class SeriesStyle { kLine, kMarkers, kLineMarkers };
inline constexpr std::array<std::pair<SeriesStyle, std::string_view>, 3> kSeriesStyleNames{{
    {SeriesStyle::kLine, "line"},
    {SeriesStyle::kMarkers, "markers"},
    {SeriesStyle::kLineMarkers, "line-markers"},
}};
inline std::string to_string(SeriesStyle s) { return enum_to_string(kSeriesStyleNames, s); }
inline SeriesStyle series_style_from_string(std::string_view s) {
  return enum_from_string(kSeriesStyleNames, s, "style");
}

struct Series {
  std::string label;           // legend text ("" = not in the legend)
  std::vector<double> x, y;    // same length
  SeriesStyle style = SeriesStyle::kLine;
  std::optional<Colour> colour;  // default palette(series index)
  double line_width = 1.0;     // [pt]
  double marker_size = 3.5;    // marker diameter [pt]
  std::vector<double> dash;    // dash pattern of the line [pt] (empty = solid), e.g. dash_pattern(k)
  bool label_points = false;   // write each point's y value beside its marker (a chart of one point)
};

struct Axis {
  std::string label;           // with unit, e.g. "time [s]"
  bool log = false;            // logarithmic (base 10) axis
  std::optional<double> min, max;  // default: data range (linear axes padded by 4%)
};

struct LineChart {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  bool legend = true;
  // Throws ect::OptionError for series with x/y of different length, no finite
  // point at all, or an explicit axis range with min >= max (or <= 0 on log axes).
  void validate() const;
};

struct ChartLayout {
  Rect plot;                        // the plot area
  Rect legend;                      // the legend box (width 0: no legend)
  bool legend_outside = false;      // below the plot area (every inside corner would hide data)
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;  // axis ranges (data units)
};
// Where the plot area and the legend lie in a picture of the given size.
ChartLayout chart_layout(const LineChart& chart, Size size);
inline Rect chart_plot_area(const LineChart& chart, Size size) { return chart_layout(chart, size).plot; }

// Renders the chart. Throws ect::Error naming the path if it cannot be written.
void write_png(const LineChart& chart, const std::string& path, Size size = {});
void write_svg(const LineChart& chart, const std::string& path, Size size = {});
// Data as CSV, long format: header  series,"<x label>","<y label>"  then one
// line per point: label,x,y (labels quoted if they contain , or ").
void write_csv(const LineChart& chart, const std::string& path);

// "Nice" tick positions (1, 2, 5 x 10^k steps; decades on log axes) within [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, bool log, int target_count = 6);
// The labels of one axis's ticks (UTF-8, U+2212 minus, superscript exponents): linear
// axes with the decimals of the step (0.0 0.5 1.0), values >= 1e5 or < 1e-3 in units of
// a common x10^n; log axes 10^n when every tick is a decade, else plain numbers.
std::vector<std::string> tick_labels(const std::vector<double>& ticks, bool log);

}  // namespace ect::plot
