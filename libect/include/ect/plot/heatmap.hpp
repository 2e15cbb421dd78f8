#pragma once
// Heat-map pictures with a colour bar: a tomogram frame (thesis Fig. 6.6), a
// slice-versus-time view, a per-pixel map, and grids of small panels (the method
// study's methods x phantoms figure, thesis Fig. 3.10). One renderer paints the cells
// and the colour bar of all of them.
//
// Cell (r, c) of the row-major rows x cols value array is drawn with row 0 at
// the TOP and column 0 at the LEFT, i.e. exactly the tomogram pixel order
// p = row*n + col. Axis extents: columns span [x_min, x_max] left to right,
// rows span [y_max, y_min] top to bottom (y_max at the top).
//
// Colour of a value v: t = (v - value_min) / (value_max - value_min), clamped to [0, 1],
// reversed to 1 - t if `reversed`, mapped by the colour map. Nothing is clipped
// silently: when values lie below value_min (above value_max) the colour bar gets a
// triangle at that end in the end colour (matplotlib's "extend"), and data_range()
// gives the range that follows the data. NaN values and cells with mask 0 are drawn in
// `background`.
//
// Grey convention of the toolkit: light = gas, dark = solids. Porosity maps (gas at 1)
// use the maps as they are (porosity 1 white, the packed bed black); solids-concentration
// maps (K, gas at 0) set `reversed`. With viridis and cividis the same holds: gas is the
// light (yellow) end.
//
// Colour maps: grey (black -> white, linear in sRGB); viridis and cividis, the
// perceptually uniform maps of matplotlib (256-entry tables, linear interpolation;
// van der Walt & Smith 2015; Nunez, Anderton & Renslow, PLoS ONE 13 e0199239, 2018), whose
// lightness rises monotonically and which stay readable in grey print and for
// colour-blind readers (cividis also for red-green deficiency); diverging (blue -> white
// -> red) for signed quantities.
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/plot/chart.hpp"

namespace ect::plot {

enum class ColourMap {
  kGrey,       // black -> white
  kViridis,    // dark purple -> blue-green -> yellow
  kCividis,    // dark blue -> grey -> yellow
  kDiverging,  // blue -> white -> red
};
inline constexpr std::array<std::pair<ColourMap, std::string_view>, 4> kColourMapNames{{
    {ColourMap::kGrey, "grey"},
    {ColourMap::kViridis, "viridis"},
    {ColourMap::kCividis, "cividis"},
    {ColourMap::kDiverging, "diverging"},
}};
inline std::string to_string(ColourMap m) { return enum_to_string(kColourMapNames, m); }
inline ColourMap colour_map_from_string(std::string_view s) {
  return enum_from_string(kColourMapNames, s, "colour_map");
}

// Colour of t in [0, 1] (clamped; NaN -> 0) under the map.
Colour map_colour(ColourMap map, double t);
// The colour of NaN and masked cells that lies on none of the map's colours: light steel
// blue beside grey, light grey beside viridis and diverging, light pink beside cividis.
Colour no_data_colour(ColourMap map);
// CIE L* (D65 white) of an sRGB colour, in [0, 100]: the lightness the maps are judged by.
double lightness(const Colour& c);

// The pipe wall and the electrodes drawn over a tomogram (axis units, centred at 0).
struct ElectrodeMark {
  double angle_rad = 0.0;  // centre, counter-clockwise from +x
  double span_rad = 0.0;   // angular width (0: a short tick)
  std::string label;       // e.g. "1" ("" = none)
};

struct Heatmap {
  std::string title;
  int rows = 0, cols = 0;
  std::vector<double> values;         // rows*cols, row-major, row 0 at the top
  std::vector<unsigned char> mask;    // rows*cols, 0 = outside (background); empty = all cells inside
  double value_min = 0.4, value_max = 1.0;  // colour range
  ColourMap colour_map = ColourMap::kGrey;
  bool reversed = false;              // value_max dark (solids concentration: gas light)
  Colour background{0.72, 0.78, 0.86, 1.0};  // light steel blue: not on the grey scale
  Axis x, y;                          // labels with units; min/max ignored (use the extents)
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // data extents of the cell array
  std::string colour_bar_label;       // e.g. "porosity [-]"
  bool equal_aspect = true;           // square cells when the extents allow it (tomogram frames)
  // Overlay of a tomogram: the pipe circle of this radius around (0, 0) and electrode
  // arcs just outside it, with their labels; `margin` widens the axes by this fraction of
  // the extents on each side so that the electrodes lie inside the picture.
  std::optional<double> circle_radius;
  std::vector<ElectrodeMark> electrodes;
  double margin = 0.0;
  // Throws ect::OptionError: rows/cols < 1, values/mask size, value_min >= value_max, extents,
  // margin outside [0, 1], electrodes without circle_radius.
  void validate() const;
};

// Finite values inside the mask below value_min and above value_max (the extend triangles).
struct OutsideRange {
  long below = 0, above = 0;
};
OutsideRange outside_range(const Heatmap& map);
// Smallest and largest finite value inside the mask (nullopt: none), the range that
// follows the data; equal ends are widened to a unit range around them by the caller.
std::optional<std::pair<double, double>> data_range(const Heatmap& map);

struct HeatmapLayout {
  Rect image;       // the cell array
  Rect colour_bar;  // value_min at the bottom edge, value_max at the top edge (triangles outside it)
  Rect axes;        // the axes frame (the image widened by the margin)
};
HeatmapLayout heatmap_layout(const Heatmap& map, Size size);

void write_png(const Heatmap& map, const std::string& path, Size size = {});
void write_svg(const Heatmap& map, const std::string& path, Size size = {});
// Matrix CSV: header "y\x",x_centre_0,...; then one line per row: y_centre,values (NaN/masked as "nan").
void write_csv(const Heatmap& map, const std::string& path);

// A grid of small heat maps with a shared colour scale (row and column titles, a caption
// under each panel, one colour bar). Panels are square, panel_size points wide; the
// picture's size follows from the grid (grid_size).
struct HeatmapPanel {
  std::vector<double> values;       // cell_rows*cell_cols, row 0 at the top
  std::vector<unsigned char> mask;  // empty = all inside
  std::string caption;              // lines separated by '\n'
};
struct HeatmapGrid {
  std::string title;
  std::string subtitle;  // lines separated by '\n'
  int panel_rows = 0, panel_cols = 0;
  int cell_rows = 0, cell_cols = 0;
  std::vector<std::string> row_titles;     // panel_rows
  std::vector<std::string> column_titles;  // panel_cols
  std::vector<std::optional<HeatmapPanel>> panels;  // panel_rows*panel_cols, row-major; nullopt = empty
  double value_min = 0.0, value_max = 1.0;
  ColourMap colour_map = ColourMap::kGrey;
  bool reversed = false;
  Colour background{0.72, 0.78, 0.86, 1.0};
  std::string colour_bar_label;
  double panel_size = 60.0;  // [pt]
  // Throws ect::OptionError: sizes, titles, value range.
  void validate() const;
};
// The picture size the grid needs [pt], at `dpi`.
Size grid_size(const HeatmapGrid& grid, double dpi = 300.0);
void write_png(const HeatmapGrid& grid, const std::string& path, double dpi = 300.0);
void write_svg(const HeatmapGrid& grid, const std::string& path);

}  // namespace ect::plot
