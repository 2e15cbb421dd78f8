#pragma once
// The picture options of the commands that draw (ect analyze, ect compare), bound to
// figures::FigureOptions: size in centimetres (a journal column by default), PNG
// resolution, the colour map of the heat maps and the log density axis of the PDFs.
#include <string>

#include "ect/figures/analysis_figures.hpp"
#include "options.hpp"

namespace ect::cli {

inline std::string colour_map_names() {
  std::string out;
  for (const auto& [m, name] : plot::kColourMapNames) out += (out.empty() ? "" : " | ") + std::string(name);
  return out;
}

// `pdf`: the command draws porosity PDFs (--log-pdf); `heat_maps`: it draws heat maps (--colour-map).
inline void add_figure_options(Binder& f, figures::FigureOptions& fig, bool pdf, bool heat_maps) {
  f.scaled("--width-cm", fig.size.width, plot::kPointsPerCm, "size.width",
           "Picture width [cm] (8.5 = one journal column; SVG in points, PNG at --dpi)");
  f.scaled("--height-cm", fig.size.height, plot::kPointsPerCm, "size.height", "Picture height [cm]");
  f.value("--dpi", fig.size.dpi, "size.dpi", "PNG resolution [dots per inch]");
  if (heat_maps)
    f.choice("--colour-map", fig.colour_map, plot::kColourMapNames, "colour_map",
             "Colour map of the heat maps: " + colour_map_names() + " (grey: gas white, solids black)");
  if (pdf) f.flag("--log-pdf", fig.log_pdf, "log_pdf", "Porosity PDFs on a log density axis");
}

}  // namespace ect::cli
