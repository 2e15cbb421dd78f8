#pragma once
// Building and checking sensitivity matrices (see sensitivity_matrix.hpp for the
// definitions and conventions).
#include <array>
#include <functional>
#include <vector>

#include "ect/forward/solver.hpp"
#include "ect/data/sensitivity_matrix.hpp"

namespace ect::sensitivity {

// What happens to the in-pipe part of rim pixels outside the mask (the thin
// slivers between the 812-pixel staircase and the pipe wall, which carry up to ~9%
// of an adjacent pair's sensitivity on pvc300-12e).
enum class RimAttribution {
  kNearest,  // added to the nearest masked pixel: the mask tiles the whole pipe (default)
  kDrop,     // left out: S_m(p) = 0 there and the image cannot explain those slivers
};
inline constexpr std::array<std::pair<RimAttribution, std::string_view>, 2> kRimAttributionNames{{
    {RimAttribution::kNearest, "nearest"},
    {RimAttribution::kDrop, "drop"},
}};
inline std::string to_string(RimAttribution r) { return enum_to_string(kRimAttributionNames, r); }
inline RimAttribution rim_attribution_from_string(std::string_view s) {
  return enum_from_string(kRimAttributionNames, s, "rim");
}

// Extrapolated mode (docs/forward-solver.md, "Extrapolated mode"): three builds of the same mesh
// family at spacing H, H/2, H/4 (refinement 1, 2, 4 of base_spacing_m; grading and interior factor
// from SensitivityOptions::mesh) combined by Richardson extrapolation with the fixed exponents of
// the scheme,
//   C(h) = C* + a h^2 + b h^3,
// solved exactly through the three levels for C* (weights 1/21, -4/7, 32/21 on H, H/2, H/4). Order 2
// is the scheme's asymptotic order (coaxial verification: 2.0); the h^3 term models the approach of
// the observed order to 2 from below (1.62, 1.80, 1.88, 1.93 from 16 mm down to 2 mm on pvc300-12e),
// so no order is estimated from noisy differences. The same weights combine the Maxwell matrices,
// the pair capacitances, the gas derivative and the raw pixel sensitivities; `normalised` is then
// formed from the extrapolated values as in the single build.
// Error estimate of C*: |C* - C2| / |C*|, C2 the two-level order-2 extrapolation of H/2 and H/4,
// i.e. the size of the h^3 correction; the largest over pairs and both states is reported. Against
// a stored FreeFem++ P2 reference it bounds the true error (tests/sensitivity). If it is above
// `accuracy`, H shrinks by 0.9 (accuracy / estimate)^(1/3) (the estimate scales with h^3) and the
// three levels are built again, at most max_rounds times in all.
struct ExtrapolationOptions {
  bool enabled = false;
  double base_spacing_m = 14e-3;  // H [m]; 14 mm: estimate 0.089 % on pvc300-12e in one round
  double accuracy = 1e-3;         // target of the estimated relative capacitance error
  int max_rounds = 3;
  void validate() const;
};

struct SensitivityOptions {
  forward::MeshOptions mesh;
  RimAttribution rim = RimAttribution::kNearest;
  ExtrapolationOptions extrapolation;
  void validate() const {
    mesh.validate();
    extrapolation.validate();
  }
};

// What the extrapolated mode did (SensitivitySummary::extrapolation).
struct ExtrapolationSummary {
  bool used = false;
  int rounds = 0;
  double base_spacing_m = 0.0;               // H of the last round
  std::array<long, 3> level_nodes{};          // nodes of the H, H/2, H/4 meshes of the last round
  std::array<double, 3> level_seconds{};      // build time of each level of the last round
  double estimated_error = 0.0;  // max over pairs and states of |C* - C2| / |C*| (see ExtrapolationOptions)
  int worst_pair = -1;           // pair index of estimated_error
  double accuracy = 0.0;         // the target
  bool accuracy_met = false;     // estimated_error <= accuracy
  double correction = 0.0;       // max over pairs and states of |C* - C(H/4)| / |C*|: what extrapolation moved
  Eigen::VectorXd pair_error_empty, pair_error_full;  // the estimate of each pair, sensor pair order
};

struct SensitivitySummary {
  forward::ForwardSummary empty_solve;
  forward::ForwardSummary full_solve;
  double setup_seconds = 0.0;        // mesh, pattern, pixel weights
  double sensitivity_seconds = 0.0;  // field products and pixel integration
  double total_seconds = 0.0;
  // max over pairs of |sum_p S_m(p) over ALL pixels - ratio_m|, ratio_m = the
  // linearisation ratio (sum of raw sensitivity * delta eps) / (C_full - C_empty):
  // diagnostic of how nonlinear the full-bed change is (1 would be linear).
  double min_linearity_ratio = 0.0;
  double max_linearity_ratio = 0.0;
  // Fraction of each pair's raw sensitivity that falls in rim pixels outside the mask
  // (the largest over pairs): what the 812-pixel image cannot see.
  double max_unmasked_fraction = 0.0;
  ExtrapolationSummary extrapolation;  // used = false for a single build
};

// Progress callback: overall fraction done in [0, 1] and a stage name: "mesh", "factorisation
// (empty + full)" (moves as each of the two maps is factorised and solved), "field products",
// "rim attribution", "pairs" (per pair), "done"; the extrapolated mode reports "extrapolation
// levels" at the start of each round (its three levels are built concurrently) and "done".
using ProgressFn = std::function<void(double, const char*)>;

// Solves the empty and the full sensor and integrates the field products per pixel; with
// options.extrapolation.enabled, the extrapolated mode above (options.mesh.spacing_m and
// refinement are then not used; the file's resolution names the finest level).
data::SensitivityMatrix build_sensitivity(const geometry::Sensor& sensor, const SensitivityOptions& options,
                                    SensitivitySummary* summary = nullptr, const ProgressFn& progress = {});

// Same, reusing an existing solver (its mesh options are used).
data::SensitivityMatrix build_sensitivity(const forward::ForwardSolver& solver, SensitivitySummary* summary = nullptr,
                                    const ProgressFn& progress = {},
                                    RimAttribution rim = RimAttribution::kNearest);

// Explicit-perturbation check of the field-product sensitivity: for each chosen
// pixel, raise its permittivity from eps_empty by `delta`, re-solve with the full
// FD solver, and difference: (C(eps + delta e_p) - C(eps)) / delta, against raw(:, p).
struct PerturbationResult {
  int pixel = -1;
  Eigen::VectorXd field_product;  // raw(:, p) [F]
  Eigen::VectorXd perturbation;   // finite difference [F]
  double max_relative_error = 0.0;  // max_m |fp - pert| / max_m |pert|
};

struct PerturbationOptions {
  double delta = 1e-3;  // permittivity step (relative permittivity units)
  bool central = true;  // central difference (+-delta), second order in delta
  void validate() const;
};

std::vector<PerturbationResult> check_perturbation(const forward::ForwardSolver& solver,
                                                   const data::SensitivityMatrix& s, const std::vector<int>& pixels,
                                                   const PerturbationOptions& options = {});

}  // namespace ect::sensitivity
