#pragma once
// The analysis of a set of tomograms as `ect analyze` runs it (thesis section
// 6.3): which analyses a subcommand makes, how its options become the
// per-analysis options of each run (window in seconds -> frames, sliding window
// in seconds -> frames, plane spacing from a sensor, packed porosity from the
// packing fraction), which frame is pictured, the run labels and the series of
// all runs. The result (AnalysisReport) holds everything the outputs are made
// of, so that writing them (ect::figures) needs no tomogram, and nothing is
// written before every run has been analysed.
//
// Decisions:
//  * Every kind computes PDF, radial profile and fluctuation of the analysed
//    planes (the series table needs them); spectra only for kSpectrum/kAll, the
//    velocity only for kVelocity/kAll. kAll skips the velocity with a note when
//    the tomogram has one plane or no plane spacing is known; kVelocity throws.
//  * Plane spacing: AnalyzeOptions::plane_spacing_m, else the given sensor's
//    z_upper - z_lower (the sensor must carry the tomogram's sensor name), else
//    that of the sensor stored in the tomogram (format_version >= 2).
//  * Window: AnalyzeOptions::window in seconds, or AnalyzeOptions::segment, a named
//    segment of the tomogram (DataError naming the segments it has if missing).
//  * Pictured frame (kAll): the frame nearest frame_s if set (it must lie
//    within one frame period of a frame time), else the frame of the window with
//    the highest plane-averaged porosity (the biggest bubble, thesis Fig. 6.6).
//    The slice picture shows image row n/2 for the first slice_s seconds of the
//    window.
//  * Run label: AnalyzeOptions::labels[i], else the file stem; labels must give
//    distinct file names (file_label). Pressure: pressures_bar[i], else the
//    tomogram's pressure_pa.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ect/analysis/cross_correlation.hpp"
#include "ect/analysis/porosity_pdf.hpp"
#include "ect/analysis/radial_profile.hpp"
#include "ect/analysis/series.hpp"
#include "ect/analysis/spectrum.hpp"
#include "ect/analysis/window.hpp"
#include "ect/core/enum_names.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/data/tomogram_source.hpp"
#include "ect/geometry/sensor.hpp"

namespace ect::analysis {

// What an `ect analyze` subcommand produces.
enum class AnalysisKind { kPdf, kRadial, kFluctuation, kVelocity, kSpectrum, kAll };
inline constexpr std::array<std::pair<AnalysisKind, std::string_view>, 6> kAnalysisKindNames{{
    {AnalysisKind::kPdf, "pdf"},
    {AnalysisKind::kRadial, "radial"},
    {AnalysisKind::kFluctuation, "fluctuation"},
    {AnalysisKind::kVelocity, "velocity"},
    {AnalysisKind::kSpectrum, "spectrum"},
    {AnalysisKind::kAll, "all"},
}};
inline std::string to_string(AnalysisKind k) { return enum_to_string(kAnalysisKindNames, k); }
inline AnalysisKind analysis_kind_from_string(std::string_view s) {
  return enum_from_string(kAnalysisKindNames, s, "analysis");
}
// True if `kind` makes the outputs of `part` (kAll makes all of them).
inline bool includes(AnalysisKind kind, AnalysisKind part) { return kind == AnalysisKind::kAll || kind == part; }

// The options of `ect analyze`, in the units of the command line (seconds, bar).
// Defaults are those of the per-analysis options.
struct AnalyzeOptions {
  std::vector<std::string> planes;  // planes for PDF/radial/fluctuation/spectrum/pictures; empty = all
  std::string window;               // "begin:end" [s] on the tomogram's time axis, either side may be empty; "" = all
  // Named segment of the tomogram (carried over from the recording, e.g. "analysis")
  // as the window; "" = none. Not together with `window`.
  std::string segment;
  NonFinitePolicy non_finite = NonFinitePolicy::kSkip;
  std::vector<std::string> labels;   // one per tomogram, or empty (file stems)
  std::vector<double> pressures_bar; // absolute pressure per tomogram [bar], or empty (from the files)
  // PDF, radial profile
  double bin_width = PdfOptions{}.bin_width;      // porosity bin width [-]
  int rings = RadialProfileOptions{}.ring_count;  // equal-area rings (also for region = ring)
  // Velocity (cross-correlation)
  int max_lag = CcfOptions{}.max_lag;  // [frames]
  PeakFit peak_fit = CcfOptions{}.fit;
  CcfKind peak_on = CcfOptions{}.peak_on;
  double min_strength = CcfOptions{}.min_strength;
  double min_coefficient = CcfOptions{}.min_coefficient;
  double sliding_s = 0.0;       // sliding-window length [s]; 0 = whole window only
  double sliding_step_s = 0.0;  // sliding-window step [s]; 0 = half the length
  CcfRegion region = VelocityOptions{}.region;
  std::string lower_plane, upper_plane;   // "" = the tomogram's first / second plane
  std::optional<double> plane_spacing_m;  // [m]; unset = from the sensor
  // Spectrum
  int segment_length = WelchOptions{}.segment_length;  // Welch segment [frames]
  Quantity quantity = SpectrumOptions{}.quantity;
  // Pictures (kAll)
  std::optional<double> frame_s;  // time of the frame picture [s]; unset = highest plane porosity
  double slice_s = 10.0;          // duration of the slice-versus-time picture [s]

  // Throws OptionError naming the field, its value and the constraint. Checks
  // everything that does not need a tomogram (the window form, not its frames).
  void validate() const;
};

// "begin:end" in seconds; either side may be empty (start / end of the tomogram).
struct TimeWindow {
  std::optional<double> begin_s, end_s;
};
// "" gives an open window. Throws OptionError for any other form.
TimeWindow parse_time_window(const std::string& text);
// Frames with begin_s <= t < end_s (an open end: the last frame's time + one
// frame period). Throws OptionError if no frame lies inside.
FrameWindow frame_window(const data::Tomogram& tomo, const TimeWindow& window);

// `label` with every character other than [A-Za-z0-9._-] replaced by '_'
// ("run" if empty): the name of the run's output folder.
std::string file_label(const std::string& label);

// One tomogram of the analysis.
struct RunSpec {
  std::string file;                    // as given (reported in the JSON)
  std::string label;
  std::optional<double> pressure_pa;   // unset = the tomogram's
};
// Labels and pressures of the runs. Throws OptionError if labels / pressures_bar
// are neither empty nor one per file, or two labels give the same file_label.
std::vector<RunSpec> plan_runs(const std::vector<std::string>& files, const AnalyzeOptions& options);

// What is analysed in one run.
struct RunPlan {
  RunOptions run;
  std::vector<std::string> notes;  // analyses skipped (kAll) and why
};
// Throws DataError (velocity requested but the tomogram has one plane, or the
// sensor describes another sensor) and OptionError (no plane spacing for
// kVelocity, bad window).
RunPlan plan_run(const data::Tomogram& tomo, const RunSpec& spec, AnalysisKind kind, const AnalyzeOptions& options,
                 const geometry::Sensor* sensor);
// Same from a source's header (nothing is read but the header).
RunPlan plan_run(const data::TomogramSource& source, const RunSpec& spec, AnalysisKind kind,
                 const AnalyzeOptions& options, const geometry::Sensor* sensor);

// Frame and slice-versus-time picture of one plane (thesis Fig. 6.6).
struct PlanePicture {
  std::string plane;
  long frame = 0;               // tomogram frame index
  double frame_time_s = 0.0;
  std::vector<double> frame_porosity;  // n*n, flat pixel order of the tomogram
  long slice_begin = 0, slice_end = 0;  // frames [begin, end)
  double slice_begin_s = 0.0;   // time of slice_begin
  double slice_end_s = 0.0;     // time of slice_end - 1 plus one frame period
  Eigen::MatrixXd slice;        // n x (slice_end - slice_begin): pixel (row n/2, col) of each frame
};

// Everything known about one analysed tomogram.
struct RunReport {
  RunSpec spec;
  double pressure_pa = 0.0;
  std::string sensor_name;
  long frames = 0;
  double frame_rate_hz = 0.0;
  ResolvedWindow window;
  double window_begin_s = 0.0, window_end_s = 0.0;  // time of window.begin; of window.end - 1 plus one period
  int grid_size = 0;
  std::vector<unsigned char> mask;  // n*n
  double packing_fraction = 0.0;
  RunAnalysis analysis;              // radial mean images are dropped (not reported)
  std::vector<PlanePicture> pictures;  // kAll: one per analysed plane, in the tomogram's plane order
  Eigen::VectorXd velocity_ring_radius;  // region ring: r/R of each ring (RingPartition::mean_radius)
};

struct AnalysisReport {
  AnalysisKind kind = AnalysisKind::kAll;
  AnalyzeOptions options;
  std::optional<double> pipe_radius_m;  // from the sensor: picture axes in metres, else in units of R
  // Electrodes of the sensor (the given one, else the tomogram's; empty if neither): centre of
  // electrode k+1 counter-clockwise from +x, and the angular width, for the pictures.
  std::vector<double> electrode_angles_rad;
  double electrode_span_rad = 0.0;
  std::vector<RunReport> runs;
  std::vector<SeriesComparison> series;  // one per plane analysed in every run
  std::vector<std::string> notes;
};

// Analyses one tomogram streamed from `source` (plan_run, the streamed analyse_run
// with block_frames frames per block, pictures): one pass over the window, in which
// the pictures' per-frame series (plane porosity for the pictured frame) and the
// slice rows are collected too; the pictured frame is read again alone afterwards.
// Memory does not grow with the run (series.hpp, analyse_run); the report is the
// same, to the bit, for any block_frames and as analyse_tomogram's.
RunReport analyse_source(data::TomogramSource& source, const RunSpec& spec, AnalysisKind kind,
                         const AnalyzeOptions& options, const geometry::Sensor* sensor, std::vector<std::string>& notes,
                         long block_frames = kDefaultBlockFrames);

// Analyses one tomogram in memory: analyse_source over an InMemoryTomogramSource, in one block.
RunReport analyse_tomogram(const data::Tomogram& tomo, const RunSpec& spec, AnalysisKind kind,
                           const AnalyzeOptions& options, const geometry::Sensor* sensor,
                           std::vector<std::string>& notes);

// Loads the tomogram of a run (e.g. io::read_tomogram(spec.file)).
using TomogramLoader = std::function<data::Tomogram(const RunSpec& spec)>;
// Opens the tomogram of a run for streaming (e.g. an io::TomogramReader of spec.file).
using SourceOpener = std::function<std::unique_ptr<data::TomogramSource>(const RunSpec& spec)>;

// Validates the options, plans the runs, analyses them one after the other
// (one source open at a time, analyse_source) and compares them. `sensor` may be
// null. What `ect analyze` runs, with io::TomogramReader sources.
AnalysisReport analyse_sources(AnalysisKind kind, const AnalyzeOptions& options, const std::vector<std::string>& files,
                               const SourceOpener& open, const geometry::Sensor* sensor = nullptr,
                               long block_frames = kDefaultBlockFrames);

// Same with each tomogram loaded whole (one in memory at a time), in one block.
AnalysisReport analyse(AnalysisKind kind, const AnalyzeOptions& options, const std::vector<std::string>& files,
                       const TomogramLoader& load, const geometry::Sensor* sensor = nullptr);

// JSON of a run as it appears in analysis.json: label, file, pressure_bar,
// sensor, frames, frame_rate_hz, window_frames, window_s, planes, and per kind
// pdf, radial, fluctuation (also for pdf), spectrum, velocity (null if skipped),
// pictures (kAll).
nlohmann::json to_json(const RunReport& run, AnalysisKind kind);
// JSON of analysis.json without its "files" list: command, runs, series
// ({plane: [SeriesRow...]}), notes.
nlohmann::json to_json(const AnalysisReport& report);
// The lines `ect analyze` prints: per run the planes' gas fraction, fluctuation,
// fraction above 1 and frames, the velocity and the spectrum peaks, then the notes.
std::string summary_text(const AnalysisReport& report);

}  // namespace ect::analysis
