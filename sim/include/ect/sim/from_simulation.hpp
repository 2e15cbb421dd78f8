#pragma once
// Synthetic ECT recordings from simulation files (DPM or TFM porosity frames), design note
// docs/synthetic.md (simulation.md sections 3.1-3.4):
//
//  1. Cross-section map bed -> sensor (sensor point (x_s, y_s), pipe radius R):
//     * similarity (cylindrical bed, scene [domain] cylinder_diameter_m = D > 0):
//         x_bed = c + x_s / s,  s = R / (D/2);  no distortion;
//     * concentric (box bed, half widths a_x, a_y): the Shirley-Chiu concentric map of the
//       square [-1,1]^2 onto the unit disc (P. Shirley, K. Chiu, "A low distortion map between
//       disk and square", J. Graphics Tools 2(3), 1997), which is area-preserving (Jacobian
//       pi/4 everywhere) and continuous; the sensor point (x_s, y_s)/R is taken back to the
//       square by its inverse, s = R / sqrt(a_x a_y);  the PDF of the cross-section's
//       porosity is kept exactly; bubbles near the diagonals are distorted;
//     * extrude (pseudo-2D slab: a horizontal axis with <= 2 cells, or periodic and thinner than
//       a quarter of the other): eps(x_s) = depth-average of the slab's profile along its long
//       axis at x_bed = c + x_s a / R, the same for every y_s. A visual aid only (no
//       cross-section exists); refused unless FromSimulationOptions::extrude.
//  2. Heights: sensor plane z_p (sensor file, above the distributor) -> bed height
//       relative:  z_bed = lo_z + z_p H0_bed / H0_rig   (H0_rig = 0.6 m for the 30 cm rig,
//                  H0_bed = scene [particles] packed_height_m),
//       scale:     z_bed = lo_z + z_p / s.
//     The electrode length L_e maps to the slab [z_p - L_e/2, z_p + L_e/2] likewise, sampled at
//     n_s slice centres z_p + L_e ((q + 1/2)/n_s - 1/2); a slice takes the field of the
//     simulation cell layer it falls in (the field is cell-constant).
//  3. Mixing rule of the cell solids fraction phi = 1 - eps_f (phi in [0, 0.74]) to the cell's
//     relative permittivity (eps_p: sensor particle permittivity, eps_g: gas at the simulation's
//     pressure and temperature, calibration::gas_permittivity):
//       maxwell-garnett  eps = eps_g (1 + 2 phi B) / (1 - phi B),  B = (eps_p - eps_g)/(eps_p + 2 eps_g)
//                        (spheres in gas; default)
//       looyenga         eps^(1/3) = phi eps_p^(1/3) + (1 - phi) eps_g^(1/3)
//       parallel         eps = phi eps_p + (1 - phi) eps_g   (thesis eq. 3.25 for any porosity)
//     At phi = 0.6, eps_p = 2.25, eps_g = 1: 1.6429, 1.6692, 1.75.
//  4. Per frame: each mesh cell of the forward solver (forward::ForwardSolver, its own mesh, by
//     default 3.2 mm against the 2.3 mm of `ect sensitivity`: no inverse crime) gets the
//     area-weighted mean permittivity of the mapped simulation cells (sub-samples per mesh cell);
//     one FD solve per distinct (frame, cell layer), a layer field identical to one already in the
//     batch (e.g. an undisturbed emulsion) solved once; C(frame, plane) = mean over the n_s slices
//     (slices are capacitors in parallel along the axis). Frames are solved in parallel
//     (solve_batch, OpenMP); the results do not depend on the thread count.
//     --forward linear (exploration, design note 3.4): no FD solve per frame; the linear model
//       Cn = S K,  C = C_L + (C_H - C_L) .* Cn   (per pair)
//     with S the normalised sensitivity of `ect sensitivity` (data::SensitivityMatrix::normalised,
//     M x n^2), K the truth pixels' normalised permittivity (eps_pix - eps_g)/(eps_packed - eps_g),
//     eps_pix the pixel's area-weighted mean permittivity over the slices (for the parallel rule
//     K is the normalised packed fraction X), and C_L, C_H the FD capacitances of the empty and
//     the packed (phi = alpha) sensor at the run's gas (at 1 bar these are the calibration's).
//     Its error is measured against FD on every linear_check_every-th frame (FD solved there
//     too): normalised capacitance error dCn = (C_lin - C_fd)/(C_H - C_L), relative error
//     |C_lin - C_fd|_2 / |C_fd|_2, and the porosity error it causes through normalised LBP
//     (K = D^-1 S^T Cn, porosity = 1 - alpha K, the parallel model): pixel rms and plane mean.
//  5. Instrument: Gaussian noise sigma = noise_fraction (C_H - C_L) per pair and frame
//     (sim::add_noise; thesis 6.2.3 "noise level of about 5 %"), optional linear drift over the run
//     and a jump, both as fractions of C_H - C_L. No median filter (the reconstruction does it).
//  6. Recordings: run = packed-start (packed_start_s), analysis (the simulation frames),
//     packed-end (packed_end_s), the rig's protocol, so `ect validate` and `ect reconstruct` work
//     unchanged; packed segments from a uniform bed phi = alpha (sensor packing_fraction) at the
//     run's pressure, or from the simulation's first / last frame. Calibration recordings (2 s
//     each) at 1 bar, 293.15 K: empty = gas, full = uniform phi = alpha, same mixing rule.
//     Time axis of the run: analysis frame k at the simulation's frame time t_sim(first_frame) + k/rate
//     (the packed-start frames before it, possibly at negative times), so that tomograms of it share
//     the simulation's time axis (`ect compare --time-axis shared`); drift and jump times
//     (jump_time_s) count from the run's first frame.
//  7. Truth: tomogram of the mapped gas fraction (mean over the n_s slices) area-averaged over the
//     in-pipe part of each pixel of the sensor's image grid (as sim::truth_on_grid), NaN outside
//     the mask; its permittivity images hold the normalised packed fraction X = (1 - eps_f)/alpha.
// Scaling is geometric, not dynamic similarity (particles and gas differ from the rig's): every
// output's provenance states the map, the scale, the rule, the slices and the mesh.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/data/recording.hpp"
#include "ect/data/sensitivity_matrix.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/forward/polar_mesh.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/io/simulation_file.hpp"

namespace ect::sim {

enum class MixingRule { kMaxwellGarnett, kLooyenga, kParallel };
inline constexpr std::array<std::pair<MixingRule, std::string_view>, 3> kMixingRuleNames{{
    {MixingRule::kMaxwellGarnett, "maxwell-garnett"},
    {MixingRule::kLooyenga, "looyenga"},
    {MixingRule::kParallel, "parallel"},
}};
inline std::string to_string(MixingRule r) { return enum_to_string(kMixingRuleNames, r); }
inline MixingRule mixing_rule_from_string(std::string_view s) {
  return enum_from_string(kMixingRuleNames, s, "mixing rule");
}

// Relative permittivity of a particle-gas mixture of solids fraction phi (see 3. above).
// Throws OptionError unless 0 <= phi <= 0.74 (+1e-9) and eps_p >= eps_g > 0.
double mixing_permittivity(MixingRule rule, double solids_fraction, double eps_particle, double eps_gas);

enum class BedMap { kAuto, kSimilarity, kConcentric, kExtrude };
inline constexpr std::array<std::pair<BedMap, std::string_view>, 4> kBedMapNames{{
    {BedMap::kAuto, "auto"},
    {BedMap::kSimilarity, "similarity"},
    {BedMap::kConcentric, "concentric"},
    {BedMap::kExtrude, "extrude"},
}};
inline std::string to_string(BedMap m) { return enum_to_string(kBedMapNames, m); }
inline BedMap bed_map_from_string(std::string_view s) { return enum_from_string(kBedMapNames, s, "bed map"); }

enum class HeightMap { kRelative, kLengthScale };
inline constexpr std::array<std::pair<HeightMap, std::string_view>, 2> kHeightMapNames{{
    {HeightMap::kRelative, "relative"},
    {HeightMap::kLengthScale, "scale"},
}};
inline std::string to_string(HeightMap m) { return enum_to_string(kHeightMapNames, m); }
inline HeightMap height_map_from_string(std::string_view s) {
  return enum_from_string(kHeightMapNames, s, "height map");
}

enum class ForwardModel { kFd, kLinear };
inline constexpr std::array<std::pair<ForwardModel, std::string_view>, 2> kForwardModelNames{{
    {ForwardModel::kFd, "fd"},
    {ForwardModel::kLinear, "linear"},
}};
inline std::string to_string(ForwardModel m) { return enum_to_string(kForwardModelNames, m); }
inline ForwardModel forward_model_from_string(std::string_view s) {
  return enum_from_string(kForwardModelNames, s, "forward model");
}

enum class PackedSource { kUniform, kSimulation };
inline constexpr std::array<std::pair<PackedSource, std::string_view>, 2> kPackedSourceNames{{
    {PackedSource::kUniform, "uniform"},
    {PackedSource::kSimulation, "simulation"},
}};
inline std::string to_string(PackedSource p) { return enum_to_string(kPackedSourceNames, p); }
inline PackedSource packed_source_from_string(std::string_view s) {
  return enum_from_string(kPackedSourceNames, s, "packed source");
}

// Shirley-Chiu concentric map: (a, b) in [-1,1]^2 -> unit disc, area-preserving (Jacobian
// pi/4), continuous, bijective; the square's boundary goes to the circle. Inputs outside
// the square / disc are clamped onto it.
std::array<double, 2> square_to_disc(double a, double b);
// Its inverse: unit disc -> [-1,1]^2.
std::array<double, 2> disc_to_square(double x, double y);

// What the cross-section map needs to know about the bed: the field's grid and the scene's
// [domain] cylinder_diameter_m and periodic axes and [particles] packed_height_m.
struct BedGeometry {
  io::SimulationGrid grid;
  double cylinder_diameter_m = 0.0;  // 0 = box bed
  std::array<bool, 3> periodic{false, false, false};
  double packed_height_m = 0.0;      // H0 of the scene, 0 = not given
  // A horizontal axis with <= 2 cells, or periodic and thinner than 1/4 of the other: -1 if none,
  // else the thin axis (0 = x, 1 = y).
  int thin_axis() const;
  // Reads the keys above from the header's scene TOML (missing keys: 0 / false); throws
  // DataError naming the key on a wrong type.
  static BedGeometry from_header(const io::SimulationHeader& header);
};

// The resolved map from sensor coordinates to bed coordinates.
struct CrossSectionMap {
  BedMap map = BedMap::kConcentric;  // never kAuto
  double scale = 1.0;                // s: sensor length / bed length
  double pipe_radius_m = 0.15;
  double centre_x_m = 0.0, centre_y_m = 0.0;  // bed axis
  double half_x_m = 0.0, half_y_m = 0.0;      // box half widths (concentric, extrude)
  double radius_m = 0.0;                      // bed radius (similarity)
  int profile_axis = 0;                       // extrude: the long axis (0 = x, 1 = y)
  // Bed point (x, y) [m] of sensor point (x_s, y_s), |(x_s, y_s)| <= R. For extrude only the
  // profile axis's coordinate is meaningful (the other is the bed centre).
  std::array<double, 2> to_bed(double x_s, double y_s) const;
  std::string describe() const;  // "concentric s=12" etc.
};

// Chooses and builds the map: auto = similarity for a cylinder, concentric for a box; a slab
// (thin_axis() >= 0) is refused (OptionError naming --extrude) unless `extrude`, and then
// extruded; concentric on a cylindrical bed is refused; extrude needs `extrude`.
CrossSectionMap make_cross_section_map(const BedGeometry& bed, double pipe_radius_m, BedMap map, bool extrude);

struct FromSimulationOptions {
  BedMap map = BedMap::kAuto;
  bool extrude = false;                  // allow (and for slabs, use) the extrude map
  HeightMap height_map = HeightMap::kRelative;
  double rig_packed_height_m = 0.6;      // H0 of the rig (30 cm column: aspect ratio 2)
  double bed_packed_height_m = 0.0;      // H0 of the bed; 0 = the scene's packed_height_m
  int slices = 5;                        // n_s axial slices through the electrode length
  MixingRule rule = MixingRule::kMaxwellGarnett;
  forward::MeshOptions mesh = [] {       // differs from the sensitivity's 2.3 mm on purpose
    forward::MeshOptions m;
    m.spacing_m = 3.2e-3;
    return m;
  }();
  ForwardModel forward = ForwardModel::kFd;  // linear: C = C_L + (C_H - C_L) S K (see 4.)
  long linear_check_every = 50;          // linear: FD too on frames 0, n, 2n, ... for the error report
  forward::MeshOptions sensitivity_mesh; // linear: S built on this mesh (`ect sensitivity`'s default) ...
  std::shared_ptr<const data::SensitivityMatrix> sensitivity;  // ... unless given (same sensor file)
  double noise_fraction = 0.05;          // std of Gaussian noise / (C_H - C_L) (thesis 6.2.3)
  double drift_fraction = 0.0;           // linear drift over the whole run / (C_H - C_L)
  double jump_fraction = 0.0;            // step at jump_time_s / (C_H - C_L)
  double jump_time_s = 0.0;              // time of the jump in the run [s]
  double packed_start_s = 10.0;          // packed bed before the simulation frames [s]
  double packed_end_s = 10.0;            // and after them [s]
  PackedSource packed = PackedSource::kUniform;
  double calibration_s = 2.0;            // length of the empty / full recordings [s]
  long first_frame = 0;                  // simulation frames [first_frame, first_frame + frames)
  long frames = 0;                       // 0 = all from first_frame
  std::vector<std::string> planes;       // sensor planes; empty = the first two (or the only one)
  int truth_subsamples = 8;              // per pixel and direction
  long batch_frames = 16;                // frames per solve_batch (memory bound; results do not depend on it)
  std::uint64_t seed = 20080101;
  void validate() const;                 // throws OptionError naming the field
};

// Error of the linear forward model against FD on the check frames (see 4.); zero frames in FD mode.
struct LinearForwardError {
  long frames = 0;                  // check frames (each solved with FD and the linear model)
  double cn_rms = 0.0;              // rms over pairs, planes and frames of dCn
  double cn_max = 0.0;              // max |dCn|
  double relative_rms = 0.0;        // rms over planes and frames of |C_lin - C_fd|_2 / |C_fd|_2
  double porosity_rms = 0.0;        // rms over masked pixels, planes, frames of the LBP porosity difference
  double porosity_mean_max = 0.0;   // max |difference of the LBP plane-mean porosity|
  std::string describe() const;     // one line for the provenance
};

struct FromSimulationSummary {
  std::string map;                       // CrossSectionMap::describe()
  double scale = 0.0;
  std::vector<std::string> planes;
  std::vector<double> bed_heights_m;     // per plane: the slab centre in the bed [m]
  std::vector<std::vector<long>> slice_layers;  // per plane: the cell layer iz of each slice
  long frames = 0;                       // simulation frames used
  std::string forward = "fd";            // to_string(ForwardModel)
  long fd_solves = 0;
  long fd_reused = 0;                    // frame-layer fields identical to one already solved in the batch
  LinearForwardError linear_error;       // linear mode only
  double seconds_fd = 0.0;               // wall time of the frame solves (linear: model + check solves)
  double seconds = 0.0;                  // total
  double eps_gas = 0.0;                  // at the simulation's pressure and temperature
  double eps_packed = 0.0;               // mixing rule at phi = alpha, same gas
  std::string provenance;
};

struct FromSimulationResult {
  data::Recording run;    // packed-start, analysis, packed-end
  data::Recording empty;  // calibration, 1 bar
  data::Recording full;   // calibration, 1 bar, uniform phi = alpha
  data::Tomogram truth;   // frames of the analysis segment only (time as in the run)
  FromSimulationSummary summary;
};

// Frames [begin, end) of the gas fraction, cells x (end - begin) (io::read_porosity_frames).
using FrameReader = std::function<Eigen::MatrixXd(long begin, long end)>;

// The chain 1-7 above. `header`: the simulation (grid, scene, pressure, frame times; the
// porosity may be empty); `frames`: its reader; `source`: how the provenance names the
// simulation ("path sha256:..."). Throws OptionError for bad options, a refused map, plane
// heights outside the bed; DataError for a simulation without frames.
FromSimulationResult synthesize_from_simulation(const io::SimulationFile& header, const FrameReader& frames,
                                                const std::string& source, const geometry::Sensor& sensor,
                                                const FromSimulationOptions& options);
// In-memory simulation (its porosity holds every frame).
FromSimulationResult synthesize_from_simulation(const io::SimulationFile& simulation, const std::string& source,
                                                const geometry::Sensor& sensor, const FromSimulationOptions& options);
// A simulation file: reads the header, then the frames in batches; source = file_source(path).
FromSimulationResult synthesize_from_simulation_file(const std::string& path, const geometry::Sensor& sensor,
                                                     const FromSimulationOptions& options);

}  // namespace ect::sim
