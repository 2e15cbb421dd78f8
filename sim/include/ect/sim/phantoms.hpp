#pragma once
// Phantoms: known packed-bed distributions for known-answer tests of the whole
// chain  FD forward solve -> normalisation -> reconstruction -> image  (docs/phantoms.md).
//
// Conventions
//  * A phantom is a field X(xi, eta) in [0, 1], the normalised packed-bed fraction
//    (1 = packed bed, 0 = gas), of the NORMALISED cross-section coordinates
//    xi = x / R, eta = y / R (R = pipe inner radius; x to the right, y up, so
//    eta = +1 is the top of the pipe, image row 0). Only |(xi, eta)| < 1 is used.
//    Phantoms are therefore sensor-independent; R comes from the grid or solver.
//  * Images (truth_on_grid) are n x n, flat index p = row*n + col, row 0 at the
//    top, as geometry/pixel_grid.hpp. Masked vectors hold the masked pixels in
//    ascending flat order (the column order of pipeline::masked_sensitivity).
//  * Capacitance blocks are pairs x phantoms (ONE COLUMN PER PHANTOM/FRAME), rows in
//    sensor pair order (1,2),(1,3)..(E-1,E); values in farads, C_ab = -K_ab.
//  * Capacitances always come from the full finite-volume solver
//    (forward::ForwardSolver), never from the linear model S*K.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/concentration/concentration.hpp"
#include "ect/core/enum_names.hpp"
#include "ect/forward/medium.hpp"
#include "ect/forward/solver.hpp"
#include "ect/geometry/pixel_grid.hpp"

namespace ect::sim {

enum class PhantomKind {
  kCentralBubble,    // one gas disc at the centre
  kOffCentreBubble,  // one gas disc away from the centre
  kTwoBubbles,       // two gas discs, point-symmetric about the centre
  kCoreAnnulus,      // dilute core (X = core_fraction) inside a packed annulus
  kStratified,       // packed bed below a horizontal interface, gas above
  kWallBubble,       // small gas disc close to the wall
  kManyBubbles,      // many small non-overlapping gas discs (seeded), like a high-pressure bed
  kRandomSmooth,     // random smooth field in [0, 1] (seeded sum of plane waves)
};
inline constexpr std::array<std::pair<PhantomKind, std::string_view>, 8> kPhantomKindNames{{
    {PhantomKind::kCentralBubble, "central-bubble"},
    {PhantomKind::kOffCentreBubble, "off-centre-bubble"},
    {PhantomKind::kTwoBubbles, "two-bubbles"},
    {PhantomKind::kCoreAnnulus, "core-annulus"},
    {PhantomKind::kStratified, "stratified"},
    {PhantomKind::kWallBubble, "wall-bubble"},
    {PhantomKind::kManyBubbles, "many-bubbles"},
    {PhantomKind::kRandomSmooth, "random-smooth"},
}};
inline std::string to_string(PhantomKind k) { return enum_to_string(kPhantomKindNames, k); }
inline PhantomKind phantom_kind_from_string(std::string_view s) {
  return enum_from_string(kPhantomKindNames, s, "phantom");
}

// Local permittivity of a packed-bed fraction X between eps_low (gas, X = 0) and
// eps_high (packed bed, X = 1): the mixing rules are the concentration models,
// concentration::mixture_permittivity(model, X, eps_low, eps_high) (thesis eqs 3.26-3.35,
// concentration.hpp), so the simulator's forward mixing and the converter's inverse are
// one implementation. Parallel is the default; for X in {0, 1} (two-phase phantoms) every
// rule gives eps_low or eps_high.
using concentration::ConcentrationModel;

// A gas disc, lengths in units of R.
struct Disc {
  double x = 0.0, y = 0.0, radius = 0.0;
};

// Geometry of a phantom; lengths in units of R, angles in degrees CCW from +x.
// Which fields a kind uses (defaults of default_parameters(kind) in brackets):
//  central-bubble     bubble_radius [0.4]
//  off-centre-bubble  bubble_radius [0.3], centre_x, centre_y [0.4, 0.2]
//  two-bubbles        bubble_radius [0.25], discs at +-(centre_x, centre_y) [0.45, 0.15]
//  core-annulus       core_radius [0.6], core_fraction [0.3]
//  stratified         fill_level [0.5]: packed bed for eta < -1 + 2 * fill_level
//  wall-bubble        bubble_radius [0.15], angle_deg [60], wall_gap [0.03]:
//                     centre at distance 1 - wall_gap - bubble_radius from the axis
//  many-bubbles       bubble_radius [0.07], count [24], seed; discs uniformly placed
//                     (rejection sampling) with centres inside 1 - wall_gap - radius
//                     and a clearance of min_spacing [0.02] between discs
//  random-smooth      modes [12] plane waves, wave numbers |k| <= max_wavenumber [3]
//                     (in units of pi/R), seed (see docs/phantoms.md)
struct PhantomParameters {
  double bubble_radius = 0.4;
  double centre_x = 0.0;
  double centre_y = 0.0;
  double core_radius = 0.6;
  double core_fraction = 0.3;
  double fill_level = 0.5;
  double angle_deg = 60.0;
  double wall_gap = 0.03;
  int count = 24;
  double min_spacing = 0.02;
  int modes = 12;
  double max_wavenumber = 3.0;
  std::uint64_t seed = 1;
  // Throws OptionError naming the field, value and constraint (for the fields `kind` uses).
  void validate(PhantomKind kind) const;
};

PhantomParameters default_parameters(PhantomKind kind);

class Phantom {
 public:
  // Validates the parameters and builds the geometry (discs, waves) once.
  explicit Phantom(PhantomKind kind) : Phantom(kind, default_parameters(kind)) {}
  Phantom(PhantomKind kind, const PhantomParameters& parameters);

  PhantomKind kind() const { return kind_; }
  // Kind name, with the fill level for stratified ("stratified-0.50").
  const std::string& name() const { return name_; }
  const PhantomParameters& parameters() const { return parameters_; }
  // The parameters the kind uses as "key=value" text, e.g. "bubble_radius=0.4".
  std::string description() const;
  // True if X only takes the values 0 and 1 (bubbles, stratified).
  bool two_phase() const;
  // Packed-bed fraction X at normalised coordinates (xi, eta), in [0, 1].
  double fraction(double xi, double eta) const;
  // Gas discs of the bubble kinds (empty for the others), units of R.
  const std::vector<Disc>& discs() const { return discs_; }

 private:
  struct Wave {
    double amplitude, kx, ky, phase;
  };
  // Random-smooth waves and their normalisation, computed once at the first evaluation
  // and shared by the copies of the phantom.
  struct RandomWaves {
    std::once_flag once;
    std::vector<Wave> waves;
    double norm = 1.0;
    const RandomWaves& get(const PhantomParameters& p);
  };
  PhantomKind kind_;
  PhantomParameters parameters_;
  std::string name_;
  std::vector<Disc> discs_;
  std::shared_ptr<RandomWaves> waves_;  // random-smooth only
};

// The suite used by the known-answer tests: one phantom of every kind with the
// default parameters, stratified at fill levels 0.25, 0.5 and 0.75 (10 phantoms).
// `seed` is used by many-bubbles and random-smooth.
std::vector<Phantom> standard_suite(std::uint64_t seed = 20240601);

struct TruthOptions {
  int subsamples = 16;  // per pixel and direction (q x q point samples)
  void validate() const;  // 1 <= subsamples <= 256
};

// Ground-truth image, n*n values: the mean of X over the sub-samples of each pixel that
// lie INSIDE the pipe (r < R), i.e. the area average over the in-pipe part of the pixel.
// Pixels outside the grid's mask are NaN (as in data::Tomogram); masked pixels always
// have in-pipe samples (their centre is inside).
Eigen::VectorXd truth_on_grid(const Phantom& phantom, const geometry::PixelGrid& grid,
                              const TruthOptions& options = {});
// The masked entries of truth_on_grid, in ascending flat pixel order (mask_count values).
Eigen::VectorXd truth_masked(const Phantom& phantom, const geometry::PixelGrid& grid,
                             const TruthOptions& options = {});
// Masked entries of any n*n image (DataError on a size mismatch).
Eigen::VectorXd masked_values(const Eigen::VectorXd& image, const geometry::PixelGrid& grid);

// Imaging-region medium eps(x, y) = concentration::mixture_permittivity(rule, X(x/R, y/R), eps_low, eps_high)
// [x, y in m]. Wall and gap keep the sensor file's permittivities.
forward::Medium phantom_medium(const Phantom& phantom, double radius_m, double eps_low, double eps_high,
                               ConcentrationModel rule = ConcentrationModel::kParallel);

// Pair capacitances C_ab [F] (M values, sensor pair order) of the phantom from the full
// FD solver. The solver averages eps(x, y) over sub-samples of every mesh cell, so a
// cell cut by an interface gets the area-weighted mean permittivity.
Eigen::VectorXd fd_capacitances(const forward::ForwardSolver& solver, const Phantom& phantom, double eps_low,
                                double eps_high, ConcentrationModel rule = ConcentrationModel::kParallel);
// Many phantoms in one ForwardSolver::solve_batch (shared symbolic analysis, OpenMP over
// phantoms): M x P, column j = fd_capacitances(solver, phantoms[j], ...) exactly.
Eigen::MatrixXd fd_capacitances_batch(const forward::ForwardSolver& solver, const std::vector<Phantom>& phantoms,
                                      double eps_low, double eps_high, ConcentrationModel rule = ConcentrationModel::kParallel);

// Two-point calibration references from the FD solver: uniform eps_low and eps_high.
struct FdReference {
  Eigen::VectorXd c_low;   // M values [F]
  Eigen::VectorXd c_high;  // M values [F]
};
FdReference fd_reference(const forward::ForwardSolver& solver, double eps_low, double eps_high);

// Thesis eq. 3.3 per pair: Cn = (C - C_L) / (C_H - C_L); c is pairs x frames. Evaluated by
// calibration::Normaliser (the library's eq. 3.3) for a plane "FD reference" with C_L, C_H.
// Throws DataError on a size mismatch, a non-finite reference or C_H <= C_L on a pair
// (naming the pair).
Eigen::MatrixXd normalised_capacitance(const Eigen::MatrixXd& c, const Eigen::VectorXd& c_low,
                                       const Eigen::VectorXd& c_high);

// c + level * (C_H - C_L)_m * z with z ~ N(0, 1) independent per pair and frame, drawn
// in column-major order from std::mt19937_64(seed): the noise standard deviation is a
// fraction `level` of each pair's calibration span (e.g. 0, 0.01, 0.05), i.e. `level`
// in normalised units. level = 0 returns c unchanged. Throws OptionError unless
// 0 <= level < 1; DataError on a size mismatch.
Eigen::MatrixXd add_noise(const Eigen::MatrixXd& c, const Eigen::VectorXd& c_low, const Eigen::VectorXd& c_high,
                          double level, std::uint64_t seed);

// Image quality of a reconstruction K against the truth T, both on the masked pixels
// (ascending flat order), docs/phantoms.md:
//   relative_error  = ||K - T||_2 / ||T - mean(T)||_2   (1 for the constant image mean(T);
//                     metrics::relative_image_error)
//   error_vs_norm   = ||K - T||_2 / ||T||_2
//   correlation     = Pearson correlation coefficient of K and T (metrics::correlation;
//                     NaN for a constant K)
//   gas centroid    = sum w_p (x_p, y_p) / sum w_p [units of R], w_p = g_p where
//                     g_p = clamp(1 - K_p, 0, 1) >= half of max_p g_p, else 0;
//                     NaN if no pixel has g_p > 0. The same rule is applied to T.
struct ImageMetrics {
  double relative_error = 0.0;
  double error_vs_norm = 0.0;
  double correlation = 0.0;
  double gas_centroid_x = 0.0, gas_centroid_y = 0.0;
  double truth_centroid_x = 0.0, truth_centroid_y = 0.0;
  double centroid_distance = 0.0;  // |centroid - truth centroid| [units of R]
};
// Throws DataError if the sizes differ from grid.mask_count(), a value is non-finite, or T
// is constant.
ImageMetrics compare_images(const Eigen::VectorXd& k_masked, const Eigen::VectorXd& truth_masked,
                            const geometry::PixelGrid& grid);

}  // namespace ect::sim
