#pragma once
// Charts of the tomogram analyses (thesis section 6.3, Figs. 6.6, 6.9-6.20),
// built from the results of ect::analysis with the ect::plot module, and the
// writer of all outputs of an `ect analyze` run.
//
// Conventions of the pictures (sizes, fonts and colour maps: plot/chart.hpp, plot/heatmap.hpp):
//  * Tomogram frame (Fig. 6.6): porosity from 1 - packing fraction (black) to 1
//    (white: gas light, solids dark, as everywhere in the toolkit); values outside that
//    range are marked by extend triangles on the colour bar; row 0 of the picture is the
//    top row of the tomogram's grid; axes x, y in metres when the pipe radius is known,
//    else in units of R. The pipe circle is drawn, and the electrodes (numbered from 1,
//    at the sensor's angles) when the sensor is known (--sensor or the tomogram's /sensor).
//  * Velocity per pixel: the colour range follows the valid pixels' velocities.
//  * Slice versus time: image row n/2 of each frame as one column, time to the
//    right, x along the row upward (picture row 0 = largest x).
//  * Every picture is written as PNG and SVG with its plotted data as CSV beside
//    it (plot::write_csv): "<stem>.png", "<stem>.svg", "<stem>.csv".
//
// Output layout of write_analysis (file names are those of docs/analysis.md):
//   DIR/<file_label(run label)>/  pdf, radial, fluctuation.csv, spectrum, ccf,
//       ccf_raw, velocity_sliding, velocity_rings | velocity_pixels,
//       frame_<plane>, slice_<plane>  (each only for the kinds that make it)
//   DIR/series/  pdf_<plane>, radial_<plane>, fluctuation_<plane>,
//       gas_fraction_<plane>, velocity_<plane>, strength_<plane>, table_<plane>.csv
// Charts without a finite point (velocity_sliding without a valid window,
// velocity_rings without a valid ring, a versus-pressure chart without values)
// are not written.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ect/analysis/analyze.hpp"
#include "ect/plot/chart.hpp"
#include "ect/plot/heatmap.hpp"

namespace ect::figures {

struct FigureOptions {
  // Picture size [pt] and PNG resolution: default one journal column, 8.5 cm x 6.5 cm, at
  // 300 dpi (PNG 1004 x 768 px). The CLI takes --width-cm, --height-cm, --dpi.
  plot::Size size;
  plot::ColourMap colour_map = plot::ColourMap::kGrey;  // frames, slices and the velocity-per-pixel map
  bool log_pdf = false;  // porosity PDF charts on a log density axis (the tails)
  // Throws OptionError unless width and height are in [2, 100] cm, dpi in [72, 1200] and
  // the PNG at most 20000 px per side.
  void validate() const;
};

// Axes of the tomogram pictures: radius R in axis units and the unit suffix, and the
// electrodes drawn on the pipe circle (none when the sensor is unknown).
struct ImageAxes {
  double radius = 1.0;            // R [m], or 1 (axes in units of R)
  std::string unit = "/R [-]";    // axis label suffix: "x/R [-]" or "x [m]"
  std::vector<double> electrode_angles_rad;  // centre of electrode k+1, counter-clockwise from +x
  double electrode_span_rad = 0.0;
  std::string axis(const char* name) const { return std::string(name) + unit; }
};
// Metres when the pipe radius is known, else units of R; no electrodes.
ImageAxes image_axes(const std::optional<double>& pipe_radius_m);
// The report's pipe radius and electrodes.
ImageAxes image_axes(const analysis::AnalysisReport& report);

// --- one run (title prefix: the run label)
plot::LineChart pdf_chart(const analysis::RunReport& run, bool log_density = false);
plot::LineChart radial_chart(const analysis::RunReport& run, int ring_count);
plot::LineChart spectrum_chart(const analysis::RunReport& run, analysis::Quantity quantity);
// The searched CCF (normalised or raw, per peak_on) with the fitted peak marked.
plot::LineChart ccf_chart(const analysis::RunReport& run, const analysis::VelocityAnalysis& v,
                          analysis::CcfKind peak_on);
plot::LineChart ccf_raw_chart(const analysis::RunReport& run, const analysis::VelocityAnalysis& v);
plot::LineChart velocity_sliding_chart(const analysis::RunReport& run, const analysis::VelocityAnalysis& v);
plot::LineChart velocity_rings_chart(const analysis::RunReport& run, const analysis::VelocityAnalysis& v);
plot::Heatmap velocity_pixels_heatmap(const analysis::RunReport& run, const analysis::VelocityAnalysis& v,
                                      const ImageAxes& axes);
plot::Heatmap frame_heatmap(const analysis::RunReport& run, const analysis::PlanePicture& picture,
                            const ImageAxes& axes);
plot::Heatmap slice_heatmap(const analysis::RunReport& run, const analysis::PlanePicture& picture,
                            const ImageAxes& axes);

// --- a series of runs, one plane
plot::LineChart series_pdf_chart(const analysis::SeriesComparison& c, bool log_density = false);
plot::LineChart series_radial_chart(const analysis::SeriesComparison& c);
// `value` of each row versus pressure [bar] (NaN rows break the line); a single finite
// value (one run) is a marker labelled with its value, not a lone dot.
plot::LineChart versus_pressure_chart(const analysis::SeriesComparison& c, const std::string& title,
                                      const std::string& y_label, double (*value)(const analysis::SeriesRow&));

// Writes PNG + SVG + CSV of `chart` / `map` as DIR/<stem>.* and returns the paths.
std::vector<std::string> write_figure(const plot::LineChart& chart, const std::filesystem::path& stem,
                                      const FigureOptions& options);
std::vector<std::string> write_figure(const plot::Heatmap& map, const std::filesystem::path& stem,
                                      const FigureOptions& options);

// Writes every output of `report` under `dir` (layout above; creates the
// folders) and returns the paths written, in order. Text tables are written
// under a temporary name and renamed.
std::vector<std::string> write_analysis(const analysis::AnalysisReport& report, const std::filesystem::path& dir,
                                        const FigureOptions& options);

}  // namespace ect::figures
