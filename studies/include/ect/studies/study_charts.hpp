#pragma once
// Figures of the method study (method_study.hpp): line charts with the plot module
// (PNG, SVG and the CSV of the plotted series) and the methods x phantoms image grid
// (thesis Figure 3.10, PNG and SVG). File names are those the report links.
#include <string>
#include <vector>

#include "ect/plot/chart.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/studies/method_study.hpp"

namespace ect::studies {

// Mean relative error (or the error of P(K) if `truncated`) against 1-thread frames/s of
// every setting of a case and noise level, one series per family, plus the Pareto front.
plot::LineChart pareto_chart(const StudyResult& r, const std::string& case_name, double level, bool truncated);
// Error against iterations of one iterative family at StudyOptions::semiconvergence_relaxation,
// one curve per noise level, with the minima and the discrepancy-principle stops.
plot::LineChart semiconvergence_chart(const StudyResult& r, const std::string& case_name, const std::string& family);
// RMS and max error of S K against the FD capacitances per contrast, with the noise levels.
plot::LineChart linearity_chart(const StudyResult& r);
// Image error of StudyOptions::linear_setting from FD data and from S K data per contrast.
plot::LineChart linearity_image_chart(const StudyResult& r);

// Figure stems (file name without extension, relative to the figures directory).
std::string pareto_figure(const std::string& case_name, double level, bool truncated);  // pareto[-truncated]-<case>-noise-<l>pct
std::string semiconvergence_figure(const std::string& case_name, const std::string& family);
std::string grid_figure(const std::string& case_name, double level);

// The image grid of a case and noise level (rows: truth and the settings, columns: the
// phantoms), K_EN on [0, 1] in the toolkit's grey convention (gas light: reversed map).
plot::HeatmapGrid grid_picture(const StudyResult& r, const std::string& case_name, double level,
                               plot::ColourMap colour_map = plot::ColourMap::kGrey);
// The image grid as <stem>.png (300 dpi) and <stem>.svg (nothing if the result has no
// panels for it); appends the paths written.
void write_grid_figure(const StudyResult& r, const std::string& case_name, double level, const std::string& stem,
                       std::vector<std::string>& written, plot::ColourMap colour_map = plot::ColourMap::kGrey);

// Writes every figure into `figures_dir` (which must exist):
//   pareto-<case>-noise-<l>pct.{png,svg,csv}             accuracy vs frames/s, Pareto front
//   pareto-truncated-<case>-noise-<l>pct.{png,svg,csv}   the same for the truncated error
//   semiconvergence-<case>-<family>.{png,svg,csv}        error vs iterations per noise level
//   grid-<case>-noise-<l>pct.{png,svg}                   methods x phantoms (thesis Fig. 3.10)
//   linearity.{png,svg,csv}, linearity-image.{png,svg,csv}  S K error / image error vs contrast
// Returns the paths written.
// `colour_map`: that of the image grids.
std::vector<std::string> write_study_figures(const StudyResult& r, const std::string& figures_dir,
                                             plot::ColourMap colour_map = plot::ColourMap::kGrey);

}  // namespace ect::studies
