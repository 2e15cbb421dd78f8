#pragma once
// The analytics of chapters 4 and 5 on a simulation file (io/simulation_file.hpp): what
// `ect analyze bubbles|pressure|granular|mixing` run. Each reads the file, applies the
// time window, runs the library analysis (analysis/bubbles.hpp, analysis/pressure_spectrum.hpp,
// sim/analytics/granular.hpp, sim/analytics/mixing.hpp) and returns a JSON summary and
// CSV tables (file name -> text) for the caller to write.
//
// Window: "begin:end" [s] on the file's time axis, either side may be empty; "" = from the
// scene's start-up time ([time] startup_s of the stored scene TOML, 0 without one) to the end.
// Frames, pressure samples and snapshots with begin <= t < end (end open = +inf) enter.
//
// File facts used: the grid and mask, and the bed-height series (bubbles: cells above the
// bed height, linearly interpolated to the frame time, are not bubble cells; the particle
// snapshot taken at a frame's time, within 1e-6 s, gives the slip velocity of eq. 4.8), the pressure series (pressure), the particle
// snapshots aligned by id (granular, mixing: every snapshot of a mixing window must hold the
// same ids), particle_diameter_m (mixing), [particles] packed_height_m of the scene (the
// passage plane at passage_relative_height x H0 when bubbles.passage_height_m is NaN: the
// thesis's 0.03 m in a 0.05 m bed is 0.6 H0).
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/analysis/bubbles.hpp"
#include "ect/analysis/pressure_spectrum.hpp"
#include "ect/core/enum_names.hpp"
#include "ect/sim/analytics/granular.hpp"
#include "ect/sim/analytics/mixing.hpp"

namespace ect::sim::analytics {

enum class SimulationAnalysisKind { kBubbles, kPressure, kGranular, kMixing };
inline constexpr std::array<std::pair<SimulationAnalysisKind, std::string_view>, 4> kSimulationAnalysisKindNames{{
    {SimulationAnalysisKind::kBubbles, "bubbles"},
    {SimulationAnalysisKind::kPressure, "pressure"},
    {SimulationAnalysisKind::kGranular, "granular"},
    {SimulationAnalysisKind::kMixing, "mixing"},
}};
inline std::string to_string(SimulationAnalysisKind k) { return enum_to_string(kSimulationAnalysisKindNames, k); }
inline SimulationAnalysisKind simulation_analysis_kind_from_string(std::string_view s) {
  return enum_from_string(kSimulationAnalysisKindNames, s, "analysis");
}

struct SimulationAnalysisOptions {
  std::string window;                      // see above
  analysis::BubbleOptions bubbles;
  double passage_relative_height = 0.6;    // x H0, when bubbles.passage_height_m is NaN; > 0
  analysis::PressureSpectrumOptions pressure;  // its window fields are set from `window`
  GranularOptions granular;
  MixingOptions mixing;                    // particle_diameter_m 0 = the file's
  int mixing_windows = 8;                  // >= 1
  void validate() const;                   // OptionError naming the field
};

// A chart of an analysis as plain data (the caller draws it, e.g. with ect::plot).
struct ChartSeries {
  std::string label;
  std::vector<double> x, y;
  bool markers = false;  // markers instead of a line
  int colour = -1;       // palette index; -1 = by series order
};
struct ChartSpec {
  std::string name;  // file stem, e.g. "bubble_size_pdf"
  std::string title, x_label, y_label;  // labels with units
  bool log_x = false, log_y = false;
  std::vector<ChartSeries> series;
};

struct SimulationAnalysis {
  nlohmann::json summary;  // an object: file, analysis, window_s, and the analysis' results
  std::vector<std::pair<std::string, std::string>> tables;  // CSV file name -> content
  std::vector<ChartSpec> charts;  // bubble size PDF, velocities against eq. 4.9, spectra, ...
};

// Throws OptionError (bad options, a window without data) and DataError (unreadable file,
// missing snapshots or series, snapshots whose ids differ within a mixing window).
SimulationAnalysis analyse_simulation(SimulationAnalysisKind kind, const std::string& path,
                                      const SimulationAnalysisOptions& options);

// Several runs (e.g. one per pressure, thesis chapters 4-5): the four analyses of each run
// (`runs`, in the order given; an analysis the run cannot give, e.g. mixing without
// snapshots, is left out with a note naming the error) and the series of their main
// figures against the operating pressure: the table series.csv and charts of the bubble
// radius and velocities, the passage and spectral frequencies, the std of dp, the mean
// granular temperature, its anisotropy and the t95 of each mixing index (with the 2 sigma
// margins in the table). `labels` empty = the file stems; else one per path (OptionError).
struct SimulationSeries {
  std::vector<std::string> labels;
  std::vector<std::vector<std::pair<SimulationAnalysisKind, SimulationAnalysis>>> runs;
  SimulationAnalysis series;  // summary {"runs": [...], "notes": [...]}, series.csv, charts
};
SimulationSeries analyse_simulation_series(const std::vector<std::string>& paths,
                                           const std::vector<std::string>& labels,
                                           const SimulationAnalysisOptions& options);

}  // namespace ect::sim::analytics
