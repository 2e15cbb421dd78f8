#pragma once
// Porosity PDFs of simulated fluidised beds and the features and distances by which
// they are compared with ECT (design note docs/compare.md; thesis sections 6.3.1 and
// 7.1, Figs. 6.9 and 7.1-7.3).
//
// Simulation PDF (the "truth at cell resolution"): a histogram of the gas fraction
// eps_f of the cells of a simulation file (io/simulation_file.hpp) over a time window,
// with the conventions of analysis::PorosityPdf (bin 0.01, edges at whole multiples of
// the bin width, values > 1 kept, normalised as a density). A cell c of frame t enters
// when all of
//   * it is inside the domain (grid mask 1),
//   * its centre height z_c - z_lo (z_lo = the grid's lower z) lies in the slab
//     [slab_lo, slab_hi] (default: the whole grid height),
//   * its centre height is below the bed height h(t) (bed_cut, default on).
// Heights are measured from the bottom of the grid (the distributor), as the
// simulation file's bed-height series. Cells are taken whole by their centre (no
// partial cells): the slab and the bed surface are resolved to one cell height.
//
// Bed height h(t):
//   kFile:          the file's /bed_height series (the DPM writes, with every frame, the
//                   height below which 99 % of the particle centres lie), linearly
//                   interpolated to the frame time;
//   kSolidsVolume:  from the field itself: the height below which the fraction q
//                   (solids_quantile, default 0.99) of the solids volume of the frame
//                   lies, sum_c (1 - eps_c) V_c with the solids of a cell layer spread
//                   uniformly over its height (linear interpolation inside the layer).
// The PDF's sensitivity to the bed-surface rule is reported with the field rule at
// q = 0.95 and 0.995 (design 3.5: "sensitivity 95-99.5 %").
//
// Relative slab: [a, b] in units of the packed bed height H0 ([particles]
// packed_height_m of the stored scene TOML) gives [a H0, b H0]: a sensor plane at a
// relative height of a pressurised bed of another size.
// Time window: frames with begin <= t < end; default from the scene's start-up time
// ([time] startup_s of the stored scene; 0 if the scene has none) to the last frame.
#include <Eigen/Core>
#include <array>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/analysis/porosity_pdf.hpp"
#include "ect/core/enum_names.hpp"
#include "ect/io/simulation_file.hpp"

namespace ect::comparison {

enum class BedHeightSource { kFile, kSolidsVolume };
inline constexpr std::array<std::pair<BedHeightSource, std::string_view>, 2> kBedHeightSourceNames{{
    {BedHeightSource::kFile, "file"},
    {BedHeightSource::kSolidsVolume, "solids-volume"},
}};
inline std::string to_string(BedHeightSource s) { return enum_to_string(kBedHeightSourceNames, s); }
inline BedHeightSource bed_height_source_from_string(std::string_view s) {
  return enum_from_string(kBedHeightSourceNames, s, "bed_height");
}

// "a:b" with both sides numbers, either side empty = open: std::nullopt per side.
// Throws OptionError "<where>: <field> = '<text>' violates the form a:b" otherwise.
struct Range {
  std::optional<double> lo, hi;
};
Range parse_range(const std::string& text, const std::string& where, const std::string& field);

struct SimulationPdfOptions {
  std::string window;          // "begin:end" [s] on the simulation's time axis; "" = from start-up to the end
  std::string slab;            // "z0:z1" [m] above the grid bottom; "" = the whole height
  std::string relative_slab;   // "a:b" in units of H0 (packed bed height); "" = not used (exclusive with slab)
  bool bed_cut = true;         // only cells below the bed height h(t)
  BedHeightSource bed_height = BedHeightSource::kFile;
  double solids_quantile = 0.99;  // q of the solids-volume rule, in (0, 1]
  bool sensitivity = true;     // also the PDF with the solids-volume rule at q = 0.95 and 0.995
  double bin_width = 0.01;     // porosity bin width [-]
  double packed_porosity = 0.4;  // for fraction_below_packed

  void validate() const;  // throws OptionError naming the field, its value and the constraint
};

// The scene values the comparison uses, read from the stored scene TOML.
struct SceneFacts {
  std::optional<double> startup_time_s;    // [time] startup_s
  std::optional<double> packed_height_m;   // [particles] packed_height_m
};
// Unparsable TOML is a DataError naming the file; missing keys stay unset.
SceneFacts scene_facts(const std::string& scene_text, const std::string& where);

// A resolved time window and slab of a simulation file.
struct SimulationSelection {
  long frame_begin = 0, frame_end = 0;  // frames [begin, end)
  double window_begin_s = 0.0, window_end_s = 0.0;  // the window asked for (end may be +inf)
  double slab_lo_m = 0.0, slab_hi_m = 0.0;          // above the grid bottom
  std::string window_rule;  // "startup" | "option" | "all"
  long frames() const { return frame_end - frame_begin; }
};
// Checks the window and slab against the file (header only): OptionError when the window
// holds no frame or the slab lies outside the grid (messages give the file's range).
SimulationSelection select_simulation(const io::SimulationFile& header, const SimulationPdfOptions& options,
                                      const std::string& where);

// Bed height [m] above the grid bottom of one frame by the solids-volume rule.
// `gas_fraction` has grid.cell_count() values in cell order. 0 for a frame without solids.
double solids_bed_height(const io::SimulationGrid& grid, const Eigen::Ref<const Eigen::VectorXd>& gas_fraction,
                         double quantile);

// Bed height h(t) [m] above the grid bottom from the file's /bed_height series (linear
// interpolation; a frame may lie up to half a frame interval beyond the ends of the series).
// DataError naming `where` without a series or outside it.
double file_bed_height(const io::SimulationFile& file, double t, const std::string& where);

struct SensitivityEntry {
  double solids_quantile = 0.0;
  double mean_bed_height_m = 0.0;
  analysis::PorosityPdf pdf;
  double l1_to_main = 0.0;           // pdf_l1_distance to the main PDF
  double wasserstein1_to_main = 0.0;
};

struct SimulationPdf {
  analysis::PorosityPdf pdf;
  SimulationSelection selection;
  std::string bed_height_rule;       // "none" | "file" | "solids-volume q=0.99"
  double mean_bed_height_m = 0.0;    // mean of h(t) over the window (NaN without bed cut)
  double cells_per_frame = 0.0;      // mean number of cells entering per frame
  // Plane (slab) average over time: each frame's mean gas fraction of the domain cells of
  // the slab (no bed cut, as an ECT plane average sees every pixel), and its population
  // standard deviation over the window [-] (thesis Fig. 6.13/7.5 quantity).
  double slab_mean_porosity = 0.0;
  double slab_std_porosity = 0.0;
  std::vector<SensitivityEntry> sensitivity;  // q = 0.95, 0.995 when asked for and bed_cut
};

// Reads the header and the window's frames of `path` and builds the PDF. Throws
// OptionError (bad options, window without frames, slab outside the grid, relative slab
// without packed_height_m) and DataError (unreadable file, no bed-height series or a
// frame outside it under kFile, no cell in the selection).
SimulationPdf simulation_porosity_pdf(const std::string& path, const SimulationPdfOptions& options);
// The same on a file held in memory (porosity with every frame).
SimulationPdf simulation_porosity_pdf(const io::SimulationFile& file, const SimulationPdfOptions& options,
                                      const std::string& where = "simulation");

// Std of the pressure drop dp(t) = p_bottom(t) - p_top(t) [Pa] over the samples with
// begin <= t < end; mean too. NaN without samples in the window.
struct PressureDropStats {
  double mean_pa = 0.0, std_pa = 0.0;
  long samples = 0;
};
PressureDropStats pressure_drop_stats(const io::SimulationFile& header, double begin_s, double end_s);

// --- PDF features (design 3.5) -------------------------------------------------------

struct FeatureOptions {
  double emulsion_lo = 0.35, emulsion_hi = 0.70;  // range of the emulsion-peak search [-]
  double bubble_lo = 0.90, bubble_hi = 1.05;      // range of the bubble-peak search [-]
  double min_prominence = 0.10;                   // bubble peak: prominence > this x emulsion peak height
  int smoothing_bins = 3;                         // centred moving average (odd, >= 1)
  void validate() const;
};

// Features of a PDF:
//  * the density is smoothed by a centred moving average of smoothing_bins bins (bins
//    beyond the ends count as 0, i.e. the mass is not renormalised at the ends);
//  * emulsion peak = the bin of largest smoothed density with centre in
//    [emulsion_lo, emulsion_hi]; location = its centre. Equal smoothed maxima (a delta
//    spreads over three equal bins) go to the bin of larger raw density, then the first;
//  * bubble peak = a local maximum of the smoothed density (a bin, or a plateau of
//    equal bins, higher than both neighbours) with centre in [bubble_lo, bubble_hi];
//    its prominence is its height minus the higher of the two lowest points between it
//    and the nearest higher bin on each side (or the PDF's end). The peak of largest
//    prominence is reported (on a plateau: at the bin of largest raw density); present
//    when prominence > min_prominence x emulsion height;
//  * fraction above 1, below the packed porosity, mean and variance: from the PDF's
//    samples (analysis::PorosityPdf).
struct PdfFeatures {
  double emulsion_peak = 0.0;          // location [-] (NaN if no mass in the range)
  double emulsion_height = 0.0;        // smoothed density there
  bool bubble_peak_present = false;
  double bubble_peak = 0.0;            // location of the most prominent local max in range (NaN if none)
  double bubble_prominence = 0.0;      // in density units (0 if none)
  double bubble_prominence_ratio = 0.0;  // prominence / emulsion height
  double fraction_above_one = 0.0;
  double fraction_below_packed = 0.0;
  double mean = 0.0, variance = 0.0;
};
PdfFeatures pdf_features(const analysis::PorosityPdf& pdf, const FeatureOptions& options = {});

// The centred moving average used by pdf_features (exposed for tests and plots).
Eigen::VectorXd smoothed_density(const analysis::PorosityPdf& pdf, int bins);

// L1 (in [0, 2]), Hellinger (in [0, 1]) and Wasserstein-1 ([porosity]) distances between
// two PDFs on the union of their bins (metrics/metrics.hpp on masses density x w). Both
// PDFs must have the same bin width and aligned edges (OptionError) and unit mass (the
// default extended range; DataError otherwise).
struct PdfDistances {
  double l1 = 0.0, hellinger = 0.0, wasserstein1 = 0.0;
};
PdfDistances pdf_distances(const analysis::PorosityPdf& a, const analysis::PorosityPdf& b);

nlohmann::json to_json(const PdfFeatures& f);
nlohmann::json to_json(const PdfDistances& d);

}  // namespace ect::comparison
