#pragma once
// `ect compare`: porosity PDFs of ECT tomograms against the simulation they image
// (design note section 3.5; thesis chapter 7, Figs. 7.1-7.5; docs/compare.md).
//
// Per plane of the tomogram, up to three PDFs on the same bins (width 0.01):
//   simulation  the simulation's cells in the slab and below the bed height
//               (simulation_pdf.hpp: resolution of the simulation grid),
//   truth       optional: a tomogram of the simulation's field averaged to the pixels
//               ("ideal ECT", resolution loss only),
//   tomogram    the reconstructed tomogram (resolution + reconstruction + instrument),
// each with its features (pdf_features) and the distances of every pair.
// Fluctuations (two different quantities, both reported, never compared as numbers):
//   * the std over time of the plane-averaged porosity of the tomogram (thesis
//     section 6.3.2, Figs. 6.13/7.5, dimensionless), with the same quantity of the
//     simulation's slab (the mean gas fraction of its domain cells per frame);
//   * the std of the simulation's pressure drop p_bottom - p_top [Pa] (Fig. 7.4).
// Velocity: the tomogram's twin-plane velocity against the rise velocity of the simulated
// bubbles between the planes (velocity_compare.hpp).
//
// Time axes (TimeAxis):
//   shared       the tomogram was made from the simulation (synthetic chain): it is
//                analysed over the simulation window, [first frame time, last frame time
//                + frame interval) of the simulation's frames; no overlap is an error;
//   independent  a measured tomogram next to a simulation (what the thesis did by hand,
//                Figs. 7.1-7.3): the tomogram uses tomogram_window ("" = all frames).
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ect/analysis/fluctuation.hpp"
#include "ect/analysis/porosity_pdf.hpp"
#include "ect/comparison/simulation_pdf.hpp"
#include "ect/comparison/velocity_compare.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/figures/analysis_figures.hpp"
#include "ect/plot/chart.hpp"

namespace ect::comparison {

enum class TimeAxis { kShared, kIndependent };
inline constexpr std::array<std::pair<TimeAxis, std::string_view>, 2> kTimeAxisNames{{
    {TimeAxis::kShared, "shared"},
    {TimeAxis::kIndependent, "independent"},
}};
inline std::string to_string(TimeAxis t) { return enum_to_string(kTimeAxisNames, t); }
inline TimeAxis time_axis_from_string(std::string_view s) { return enum_from_string(kTimeAxisNames, s, "time_axis"); }

struct CompareOptions {
  SimulationPdfOptions simulation;
  FeatureOptions features;
  std::vector<std::string> planes;   // planes of the tomogram to compare; empty = all
  TimeAxis time_axis = TimeAxis::kShared;
  std::string tomogram_window;       // "begin:end" [s] on the tomogram's axis, kIndependent only; "" = all
  analysis::NonFinitePolicy non_finite = analysis::NonFinitePolicy::kSkip;
  // Twin-plane velocity against the simulated bubbles (velocity_compare.hpp): made when the
  // tomogram has two planes with heights; skipped with a note otherwise.
  bool velocity = true;
  VelocityCompareOptions velocity_options;
  void validate() const;             // throws OptionError naming the field
};

// One PDF of a plane with its features.
struct SourcePdf {
  std::string source;                // "simulation" | "truth" | "tomogram"
  analysis::PorosityPdf pdf;
  PdfFeatures features;
};
struct PairDistance {
  std::string a, b;                  // sources
  PdfDistances distances;
};
struct PlaneComparison {
  std::string plane;
  std::vector<SourcePdf> pdfs;       // simulation, [truth,] tomogram
  std::vector<PairDistance> distances;  // every pair, in the order of pdfs
  analysis::PlaneFluctuation tomogram_fluctuation;
  std::optional<analysis::PlaneFluctuation> truth_fluctuation;
  const SourcePdf& pdf(const std::string& source) const;  // throws Error if absent
};

struct ComparisonReport {
  std::string tomogram_file, simulation_file, truth_file;  // truth_file "" if none
  CompareOptions options;
  SimulationPdf simulation;
  PdfFeatures simulation_features;
  PressureDropStats pressure_drop;
  std::optional<VelocityComparison> velocity;  // see CompareOptions::velocity
  std::string velocity_skipped;                // why there is none ("" when made or not asked for)
  long tomogram_frame_begin = 0, tomogram_frame_end = 0;  // frames of the tomogram used
  double tomogram_window_begin_s = 0.0, tomogram_window_end_s = 0.0;
  std::vector<PlaneComparison> planes;
};

// Reads the files and compares. The tomogram and the simulation may be given in either
// order (their `format` attributes decide; any other kind is a DataError). The truth tomogram (truth_path non-empty) must have
// the compared planes and share the tomogram's time axis. Throws OptionError (options,
// windows, slab, planes) and DataError (files, no overlap of the time axes, missing bed
// height) with a message naming the file and the constraint.
ComparisonReport compare(const std::string& tomogram_path, const std::string& simulation_path,
                         const std::string& truth_path, const CompareOptions& options);
// The same on data in memory (the simulation with all its frames). Names are for messages.
ComparisonReport compare(const data::Tomogram& tomogram, const io::SimulationFile& simulation,
                         const data::Tomogram* truth, const CompareOptions& options,
                         const std::string& tomogram_name = "tomogram",
                         const std::string& simulation_name = "simulation");

// JSON summary: files, options, simulation selection (window, frames, slab, bed-height
// rule, mean bed height, sensitivity), the simulation PDF's scalars and features,
// pressure-drop mean/std [Pa], tomogram window, and per plane: each PDF's scalars and
// features, the pairwise distances, the fluctuation of tomogram and truth.
nlohmann::json to_json(const ComparisonReport& report);
// CSV: plane,source,bin_lower,bin_centre,density (every bin of every PDF).
std::string pdf_csv(const ComparisonReport& report);
// CSV: plane,source,emulsion_peak,emulsion_height,bubble_peak_present,bubble_peak,
// bubble_prominence,bubble_prominence_ratio,fraction_above_one,fraction_below_packed,
// mean,variance,std_plane_porosity (the last: fluctuation of the plane/slab average).
std::string features_csv(const ComparisonReport& report);
// CSV: plane,a,b,l1,hellinger,wasserstein1.
std::string distances_csv(const ComparisonReport& report);
// A few lines for the terminal: one row per plane and source.
std::string summary_text(const ComparisonReport& report);

// Overlay of the PDFs of one plane.
plot::LineChart pdf_overlay_chart(const PlaneComparison& plane);

// Writes DIR/compare.json (to_json plus "files"), pdfs.csv, features.csv, distances.csv
// and pdf_<plane>.{png,svg,csv} (plane names as analysis::file_label), each under a
// temporary name renamed into place; creates DIR. Refuses (OptionError) to write over
// any of `inputs`. Returns the paths written (compare.json last).
std::vector<std::string> write_comparison(const ComparisonReport& report, const std::filesystem::path& dir,
                                          const figures::FigureOptions& figure_options,
                                          const std::vector<std::string>& inputs = {});

}  // namespace ect::comparison
