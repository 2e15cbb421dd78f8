#pragma once
// Heat-map pictures with a colour bar: a tomogram frame (thesis Fig. 6.6:
// porosity 0.4 black to 1.0 white, pixels outside the mask in a neutral
// background colour) or a slice-versus-time view.
//
// Cell (r, c) of the row-major rows x cols value array is drawn with row 0 at
// the TOP and column 0 at the LEFT, i.e. exactly the tomogram pixel order
// p = row*n + col. Axis extents: columns span [x_min, x_max] left to right,
// rows span [y_max, y_min] top to bottom (y_max at the top).
// Colour of a value v: t = (v - value_min) / (value_max - value_min) clamped to
// [0, 1], mapped by the colour map (grey: t = 0 black, t = 1 white). NaN values
// and cells with mask 0 are drawn in `background`.
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/plot/chart.hpp"

namespace ect::plot {

enum class ColourMap {
  kGrey,       // black -> white
  kDiverging,  // blue -> white -> red
};
inline constexpr std::array<std::pair<ColourMap, std::string_view>, 2> kColourMapNames{{
    {ColourMap::kGrey, "grey"},
    {ColourMap::kDiverging, "diverging"},
}};
inline std::string to_string(ColourMap m) { return enum_to_string(kColourMapNames, m); }
inline ColourMap colour_map_from_string(std::string_view s) {
  return enum_from_string(kColourMapNames, s, "colour_map");
}

// Colour of t in [0, 1] (clamped) under the map.
Colour map_colour(ColourMap map, double t);

struct Heatmap {
  std::string title;
  int rows = 0, cols = 0;
  std::vector<double> values;         // rows*cols, row-major, row 0 at the top
  std::vector<unsigned char> mask;    // rows*cols, 0 = outside (background); empty = all cells inside
  double value_min = 0.4, value_max = 1.0;  // colour range
  ColourMap colour_map = ColourMap::kGrey;
  Colour background{0.72, 0.78, 0.86, 1.0};  // light steel blue: not on the grey scale
  Axis x, y;                          // labels with units; min/max ignored (use the extents)
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // data extents of the cell array
  std::string colour_bar_label;       // e.g. "porosity [-]"
  bool equal_aspect = true;           // square cells when the extents allow it (tomogram frames)
  // Throws ect::OptionError: rows/cols < 1, values/mask size, value_min >= value_max, extents.
  void validate() const;
};

struct HeatmapLayout {
  Rect image;       // the cell array
  Rect colour_bar;  // value_min at the bottom edge, value_max at the top edge
};
HeatmapLayout heatmap_layout(const Heatmap& map, Size size);

void write_png(const Heatmap& map, const std::string& path, Size size = {});
void write_svg(const Heatmap& map, const std::string& path, Size size = {});
// Matrix CSV: header "y\x",x_centre_0,...; then one line per row: y_centre,values (NaN/masked as "nan").
void write_csv(const Heatmap& map, const std::string& path);

}  // namespace ect::plot
