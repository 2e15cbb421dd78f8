#pragma once
// Reconstruction method study (project issue 5, `ect bench`): accuracy against speed
// of every reconstruction method over its parameter, on phantoms whose capacitances
// come from the full finite-volume solver, and where methods and models fail.
// This header: settings, options, the computation and its result. Output from a
// StudyResult: study_tables.hpp (CSV), study_charts.hpp (figures), study_report.hpp
// (markdown) and study_output.hpp (all of them, as `ect bench` writes them). Method and
// measures in prose: docs/method-study.md.
//
// Chain per case (sensor + packed-bed material):
//   FD solve of each phantom on the DATA mesh (spacing data_spacing_pixels * pixel size)
//   -> pair capacitances C [F] -> optional noise (sim::add_noise: std = level * (C_H - C_L)
//   per pair, i.e. `level` in normalised units) -> Cn = (C - C_L) / (C_H - C_L) (thesis
//   eq. 3.3, C_L/C_H from FD solves of the uniform gas / packed bed on the same mesh)
//   -> reconstruct::Reconstructor with the masked normalised sensitivity matrix built on
//   the SENSITIVITY mesh (a different spacing: the data are never S*K, and the two meshes
//   differ as a real sensor differs from its model) -> K_EN on the 812 masked pixels.
//
// Truth: sim::truth_masked, the area fraction X of packed bed in the in-pipe part of each
// pixel. Porosity: eps = 1 - alpha X (alpha = packing fraction of the sensor file).
// Measures of one frame (K reconstructed, T truth, both on the masked pixels):
//   relative error     ||K - T||_2 / ||T - mean(T)||_2        (metrics::relative_image_error)
//   truncated error    the same for P(K) = K clamped to [0, 1] (what the thesis images
//                      show; identical for the projected methods ilbp and projected-landweber)
//   correlation        Pearson correlation of K and T         (metrics::correlation)
//   porosity           eps_K = 1 - alpha X(K) with the parallel model X = K_EN
//                      (extrapolated, so values outside [0, 1] are kept, not clipped)
//   mean-porosity error |mean(eps_K) - mean(eps_T)|           (plane-averaged porosity)
//   PDF error          L1 distance sum_b |p_b - q_b| of the porosity histograms of eps_K
//                      and eps_T (bin width pdf_bin_width, edges at multiples of it;
//                      0 = identical, 2 = disjoint; metrics::sample_pdfs, metrics::pdf_l1)
// Frames per second: reconstruct() on a block of timing_frames noisy frames, best
// of repeated calls lasting at least timing_seconds, for each entry of thread_counts.
// Set-up time: the Reconstructor constructor (SVD and operator compilation).
//
// Parameters (all relative, reconstruct::ParameterMode::kRelative):
//   relaxation  L = value * 2 / sigma_max^2     (stable for value < 1)
//   tikhonov_t  t = value * sigma_max^2
//   ilbp_gain   g = value * ilbp_gain_limit()
//
// Textbook and product forms. By default the sweeps use the textbook forms of the
// thesis: S as stored (tangent row scaling, pipeline::RowScaling::kTangent) and, for
// tikhonov and landweber, regularisation towards zero (StartImage::kZero). `ect
// reconstruct` uses instead prior = lbp (regularise towards the normalised LBP image,
// still one compiled matrix) with secant row scaling of S (each pair's row divided by
// its sum, pipeline::RowScaling::kSecant); MethodSetting::product_form selects that form
// so that the study measures the product default against the textbook one. It applies
// to tikhonov and landweber only: projected-landweber already starts from P(LBP) and
// ilbp has no prior, and both stay on the stored S, so that their sweeps remain the
// thesis methods as printed. Discrepancy-principle runs, the concentration-model study
// and the linear-model sweep use textbook settings only (see where they are computed).
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ect/concentration/concentration.hpp"
#include "ect/reconstruct/reconstructor.hpp"
#include "ect/sim/phantoms.hpp"

namespace ect::studies {

// One sensor with one packed-bed material.
struct StudyCase {
  std::string name;         // label used in file names and tables, e.g. "pvc300-lldpe"
  std::string sensor_file;  // sensor TOML (sensors/*.toml)
  // Particle permittivity replacing the sensor file's (0 = keep it). The packed bed is
  // then eps_high = eps_p alpha + eps_gas (1 - alpha) (thesis eq. 3.25).
  double particle_permittivity = 0.0;
};

// One point of a parameter sweep.
struct MethodSetting {
  reconstruct::Method method = reconstruct::Method::kLandweber;
  int iterations = 50;       // landweber N, ilbp / projected-landweber updates
  double relaxation = 0.5;   // relative to 2 / sigma_max^2
  double tikhonov_t = 0.01;  // relative to sigma_max^2
  double ilbp_gain = 0.9;    // relative to the ilbp stability limit
  // Product form (tikhonov and landweber only, see the file comment): prior = lbp and
  // secant row scaling of S. Must stay false for the other methods (they have no such
  // form; StudyOptions::validate refuses it in linear_setting, build_settings never sets it).
  bool product_form = false;
  // "lbp", "tikhonov t=0.01", "landweber N=50 L=0.5", "landweber N=50 L=0.5 +prior", "ilbp N=50", ...
  std::string label() const;
  // The series a setting belongs to in charts and tables: the method name, with "+prior"
  // appended for the product form ("landweber", "landweber+prior", "tikhonov+prior", ...).
  std::string family() const;
  // True if the reconstruction uses the secant-scaled S (product form of tikhonov / landweber).
  bool secant_rows() const;
  // The parameter the sweep varies, as a number (iterations, or t for tikhonov, 0 for lbp).
  double parameter() const;
  reconstruct::ReconstructionOptions options() const;
};

struct StudyOptions {
  std::vector<StudyCase> cases;
  std::vector<sim::Phantom> phantoms = sim::standard_suite();
  std::vector<double> noise_levels{0.0, 0.01, 0.05};  // noise std in normalised units
  int noise_realisations = 4;  // noisy frames per phantom and noise level > 0 (noise 0: one)
  std::uint64_t seed = 20240601;
  double data_spacing_pixels = 0.2;          // FD data mesh spacing / pixel size
  double sensitivity_spacing_pixels = 0.25;  // sensitivity mesh spacing / pixel size

  std::vector<reconstruct::Method> methods{reconstruct::Method::kLbp, reconstruct::Method::kIlbp,
                                           reconstruct::Method::kTikhonov, reconstruct::Method::kLandweber,
                                           reconstruct::Method::kProjectedLandweber};
  std::vector<int> iterations{1, 2, 3, 5, 7, 10, 15, 20, 30, 50, 70, 100, 150, 200, 300, 500, 700, 1000};
  std::vector<double> relaxations{0.1, 0.5, 0.95};  // landweber and projected-landweber
  std::vector<double> tikhonov_t{1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1, 1.0, 3.0, 10.0, 30.0, 100.0};
  double ilbp_gain = 0.9;
  // Also sweep the product form (MethodSetting::product_form) of tikhonov and landweber
  // over the same grid, plus product_default_setting() and its textbook twin if the grid
  // lacks them, so that the report can compare the `ect reconstruct` default directly.
  bool product_forms = true;
  // If non-empty: the iteration counts of the landweber product-form grid (the quick form
  // uses a shorter one); empty = `iterations`.
  std::vector<int> product_iterations;
  // Error-against-iterations curves (semiconvergence) use this relaxation of the sweep.
  double semiconvergence_relaxation = 0.5;
  // Discrepancy principle (noise level known) for the iterative methods, at most
  // the largest entry of `iterations` updates.
  bool discrepancy = true;
  double discrepancy_tau = 1.1;

  std::vector<int> thread_counts{1, 2};
  double timing_seconds = 0.25;
  int timing_frames = 256;  // iterative methods: half of it (at least 64)

  double pdf_bin_width = 0.02;  // porosity histogram bin width [-]

  // Concentration-model study: noise-free reconstructions with the most accurate setting of
  // this method, converted with every model; partial-fraction phantoms are solved with every
  // mixing rule (two-phase ones need none: X is 0 or 1). Default: the method that is most
  // accurate in the sweeps (projected Landweber), so that the models are compared on the
  // best images available rather than on reconstruction artefacts.
  bool concentration_study = true;
  reconstruct::Method concentration_method = reconstruct::Method::kProjectedLandweber;

  // Linear model against the full solver: contrast ratios eps_high / eps_low swept for the
  // sensor of every case (one sweep per distinct sensor file).
  std::vector<double> linear_contrasts{1.05, 1.25, 1.5, 1.75, 2.5, 4.0, 6.0, 10.0};
  double linear_spacing_pixels = 0.25;
  // Reconstruction used for the image part of the sweep (default projected Landweber,
  // N = 100, L = 0.5: the most accurate family of the sweeps).
  MethodSetting linear_setting{reconstruct::Method::kProjectedLandweber, 100, 0.5, 0.01, 0.9};

  // Throws OptionError naming the field, value and constraint.
  void validate() const;
};

// The quick form (`ect bench --quick`, well under 2 minutes on one core: coarse 0.55-0.65-pixel
// FD meshes, 4 phantoms, a short parameter grid) and the full form used for the documentation
// (3 cases: pvc300-12e with LLDPE and with glass, lab100-8e-guarded with glass; the
// 10-phantom standard suite plus two more random-smooth seeds and one more many-bubbles seed).
// `sensor_dir` holds pvc300-12e.toml and lab100-8e-guarded.toml.
StudyOptions quick_study_options(const std::string& sensor_dir);
StudyOptions full_study_options(const std::string& sensor_dir);

// The reconstruction `ect reconstruct` uses by default, as a study setting, derived from
// pipeline::default_run_reconstruction() and pipeline::ReconstructRunOptions (currently
// landweber N=50 L=0.5 +prior). Throws Error if those defaults have no study form
// (e.g. prior and row scaling not both the product form, or absolute parameters).
MethodSetting product_default_setting();

// The settings run_method_study sweeps for these options, in sweep order (each family's
// block contiguous, product forms right after their textbook family). Validates `options`.
std::vector<MethodSetting> study_settings(const StudyOptions& options);

struct CaseInfo {
  std::string name;
  std::string sensor_name;
  std::string sensor_file;
  int electrodes = 0, pairs = 0, pixels = 0;
  double eps_low = 0, eps_high = 0, packing_fraction = 0;
  double pixel_size_m = 0;
  double data_spacing_m = 0, sensitivity_spacing_m = 0;
  long data_nodes = 0, sensitivity_nodes = 0;
  double sensitivity_seconds = 0;  // build_sensitivity on its mesh
  double data_seconds = 0;         // all FD solves of the phantoms and references
  long data_solves = 0;
  double sigma_max = 0, sigma_min = 0, condition_number = 0;
};

// Mean measures of one setting over all frames of one case and noise level.
struct MethodPoint {
  std::string case_name;
  double noise = 0;
  MethodSetting setting;
  int frames = 0;
  double relative_error = 0, relative_error_max = 0;
  double truncated_error = 0;  // relative error of P(K), K clamped to [0, 1]
  double correlation = 0;
  double mean_porosity_error = 0;
  double pdf_l1 = 0;
  std::vector<double> frames_per_second;  // one per StudyOptions::thread_counts
  double setup_seconds = 0;
  double noise_gain = 0;     // ||R||_2 of the compiled operator (NaN for iterative methods)
  double iterations_mean = 0;
  bool diverged = false;
  long out_of_range_pixels = 0;  // K_EN outside [0, 1] over all frames
  bool pareto = false;           // on the accuracy / frames-per-second front (1 thread)
  bool pareto_truncated = false; // the same front for truncated_error
};

// Per-phantom means (over the noise realisations) of one MethodPoint.
struct PhantomPoint {
  std::size_t point = 0;  // index into StudyResult::points
  std::string phantom;
  double relative_error = 0, truncated_error = 0, correlation = 0, mean_porosity_error = 0, pdf_l1 = 0;
};

// Discrepancy principle against the best fixed iteration count of the sweep. Textbook
// forms only (product_form = false): the principle is a property of the iteration, and
// the prior form would need its own explicit iteration towards K0 to be stopped early.
struct DiscrepancyPoint {
  std::string case_name;
  double noise = 0;
  reconstruct::Method method = reconstruct::Method::kLandweber;
  int optimal_iterations = 0;  // of the sweep at semiconvergence_relaxation
  double minimum_error = 0;
  double final_error = 0;      // at the largest iteration count of the sweep
  double iterations_mean = 0;  // used by the discrepancy principle (mean over frames)
  int iterations_min = 0, iterations_max = 0;
  double error = 0;            // mean relative error at the discrepancy stop
};

struct ConcentrationPoint {
  std::string case_name;
  std::string phantom;
  std::string data_rule;  // mixing rule of the FD data ("sharp" for two-phase phantoms)
  concentration::ConcentrationModel model = concentration::ConcentrationModel::kParallel;
  double mean_porosity_error = 0;  // signed: mean(eps_K) - mean(eps_T)
  double rms_porosity_error = 0;   // over the masked pixels
  long out_of_range = 0;           // K_EN outside [0, 1]
};

struct LinearityPoint {
  std::string sensor_name;
  double contrast = 0;  // eps_high / eps_low
  std::string phantom;
  // Cn_lin = S K_truth against Cn_FD (normalised units, i.e. fractions of C_H - C_L):
  double rms_error = 0;        // S normalised for this contrast
  double max_error = 0;
  double rms_error_fixed = 0;  // the sensor file's S (normalised for its own contrast)
  double image_error_fd = 0;      // relative image error of linear_setting on Cn_FD
  double image_error_linear = 0;  // ... on Cn_lin (the model's own data: reconstruction alone)
};

// One panel of the Figure 3.10-like grid.
struct GridPanel {
  std::string case_name;
  double noise = 0;
  std::string row;  // "truth" or the setting label
  reconstruct::Method method = reconstruct::Method::kLbp;
  bool truth = false;
  std::string phantom;
  Eigen::VectorXd image;  // n*n, NaN outside the mask
  double relative_error = 0, truncated_error = 0, correlation = 0;
};

struct StudyEnvironment {
  std::string cpu_model;
  int hardware_threads = 0;
  std::string simd_flags;  // the CPU's vector extensions among sse4_2 avx avx2 fma avx512f (/proc/cpuinfo)
  std::string compiler;    // compiler and the vector extensions the build targets
  std::string date_utc;  // ISO 8601
  std::string toolkit_version;
};

struct StudyResult {
  StudyOptions options;
  StudyEnvironment environment;
  std::vector<CaseInfo> cases;
  std::vector<MethodPoint> points;
  std::vector<PhantomPoint> phantom_points;
  std::vector<DiscrepancyPoint> discrepancy;
  std::vector<ConcentrationPoint> concentration;
  std::vector<LinearityPoint> linearity;
  std::vector<GridPanel> grid;
  int grid_n = 32;
  double total_seconds = 0;

  // Index of the most accurate point (lowest mean relative error, or truncated error if
  // `truncated`) of a case and noise level, optionally restricted to one method; -1 if none.
  long best_point(const std::string& case_name, double noise, const reconstruct::Method* method = nullptr,
                  bool truncated = false) const;
  // The same restricted to one MethodSetting::family() ("landweber+prior", ...).
  long best_point_of_family(const std::string& case_name, double noise, const std::string& family,
                            bool truncated = false) const;
  // Index of the point of a case and noise level with exactly this setting (method,
  // iterations, relaxation, tikhonov_t, ilbp_gain, product_form); -1 if not swept.
  long find_point(const std::string& case_name, double noise, const MethodSetting& setting) const;
  // Families in the order of the sweep (lbp, ilbp, tikhonov, tikhonov+prior, ...).
  std::vector<std::string> families() const;
};

// Unique labels of the phantoms of a study, in order: Phantom::name(), with "#2", "#3", ...
// appended to repeated names (e.g. several seeds of random-smooth). Used in every table.
std::vector<std::string> phantom_labels(const std::vector<sim::Phantom>& phantoms);

using StudyProgress = std::function<void(double fraction, const std::string& stage)>;

// Runs the whole study. Throws OptionError for invalid options, ect::Error for
// unreadable sensor files. Never prints.
StudyResult run_method_study(const StudyOptions& options, const StudyProgress& progress = {});

// Indices of the non-dominated points of (cost, error) pairs: minimal error for the
// speed, i.e. no other point is at least as fast and at least as accurate and strictly
// better in one. `speed` larger is better, `error` smaller is better; non-finite skipped.
std::vector<std::size_t> pareto_front(const std::vector<double>& speed, const std::vector<double>& error);

}  // namespace ect::studies
