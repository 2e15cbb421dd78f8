#pragma once
// Small charting library on cairo: line charts with several series, a legend,
// axis labels (with units, written by the caller, e.g. "porosity [-]") and tick
// labels; written as PNG (cairo image surface) or SVG (cairo SVG surface), with
// the plotted data as CSV beside it. Text uses cairo's toy font API ("sans").
//
// Geometry conventions: sizes in pixels (PNG) or points (SVG, 1 px = 1 pt);
// the origin of a layout Rect is the top-left corner of the picture, y down.
// Data are drawn in the plot area with x increasing to the right and y upward.
// Non-finite points (and, on a log axis, values <= 0) break a line.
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

struct Rect {
  double x = 0, y = 0, width = 0, height = 0;  // top-left origin, y down
};

struct Size {
  int width = 800;
  int height = 600;
};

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
  double line_width = 1.5;
  double marker_size = 6.0;    // marker diameter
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

// Where the plot area lies in a picture of the given size.
Rect chart_plot_area(const LineChart& chart, Size size);

// Renders the chart. Throws ect::Error naming the path if it cannot be written.
void write_png(const LineChart& chart, const std::string& path, Size size = {});
void write_svg(const LineChart& chart, const std::string& path, Size size = {});
// Data as CSV, long format: header  series,"<x label>","<y label>"  then one
// line per point: label,x,y (labels quoted if they contain , or ").
void write_csv(const LineChart& chart, const std::string& path);

// "Nice" tick positions (1, 2, 5 x 10^k steps; decades on log axes) within [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, bool log, int target_count = 6);

}  // namespace ect::plot
