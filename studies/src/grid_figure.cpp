// The methods x phantoms image grid of the method study (thesis Figure 3.10), drawn by the
// plot module's heat-map renderer (plot::HeatmapGrid), study_charts.hpp.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "ect/core/error.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/studies/study_charts.hpp"
#include "study_text.hpp"

namespace ect::studies {
using text::fmt;
using text::percent;

plot::HeatmapGrid grid_picture(const StudyResult& r, const std::string& case_name, double level,
                               plot::ColourMap colour_map) {
  plot::HeatmapGrid g;
  for (const auto& p : r.grid)
    if (p.case_name == case_name && p.noise == level) {
      if (std::find(g.column_titles.begin(), g.column_titles.end(), p.phantom) == g.column_titles.end())
        g.column_titles.push_back(p.phantom);
      if (std::find(g.row_titles.begin(), g.row_titles.end(), p.row) == g.row_titles.end())
        g.row_titles.push_back(p.row);
    }
  g.panel_rows = static_cast<int>(g.row_titles.size());
  g.panel_cols = static_cast<int>(g.column_titles.size());
  g.cell_rows = g.cell_cols = r.grid_n;
  g.panels.resize(g.row_titles.size() * g.column_titles.size());
  for (const auto& p : r.grid)
    if (p.case_name == case_name && p.noise == level) {
      const auto i = std::find(g.row_titles.begin(), g.row_titles.end(), p.row) - g.row_titles.begin();
      const auto j = std::find(g.column_titles.begin(), g.column_titles.end(), p.phantom) - g.column_titles.begin();
      plot::HeatmapPanel panel;
      panel.values.assign(p.image.data(), p.image.data() + p.image.size());  // NaN outside the mask
      panel.caption = p.truth ? "truth (X)"
                              : "e " + fmt(p.relative_error, "%.2f") + ", eP " + fmt(p.truncated_error, "%.2f") +
                                    "\nr " + fmt(p.correlation, "%.2f");
      g.panels[static_cast<std::size_t>(i) * g.column_titles.size() + static_cast<std::size_t>(j)] = panel;
    }
  g.title = case_name + ", noise " + percent(level);
  // The toolkit's grey convention: gas light, solids dark (K = 0 white, K = 1 black).
  g.subtitle =
      "K_EN on [0, 1], gas (0) light, packed bed (1) dark; triangles: values outside.\n"
      "e = relative error of K, eP = of K truncated to [0, 1], r = correlation";
  g.value_min = 0.0;
  g.value_max = 1.0;
  g.reversed = true;
  g.colour_map = colour_map;
  g.background = plot::no_data_colour(colour_map);
  g.colour_bar_label = "K_EN [-]";
  g.panel_size = 56.0;
  return g;
}

void write_grid_figure(const StudyResult& r, const std::string& case_name, double level, const std::string& stem,
                       std::vector<std::string>& written, plot::ColourMap colour_map) {
  const plot::HeatmapGrid g = grid_picture(r, case_name, level, colour_map);
  if (g.panels.empty()) return;
  plot::write_png(g, stem + ".png.tmp");
  plot::write_svg(g, stem + ".svg.tmp");
  // Written under temporary names and renamed: a failed run leaves no half-written figure.
  for (const char* ext : {".png", ".svg"}) {
    std::error_code ec;
    std::filesystem::rename(stem + ext + ".tmp", stem + ext, ec);
    if (ec) throw Error(stem + ext + ": cannot rename the temporary file into place (" + ec.message() + ")");
    written.push_back(stem + ext);
  }
}

}  // namespace ect::studies
