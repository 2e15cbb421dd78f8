#pragma once
// Building and checking sensitivity matrices (see sensitivity_matrix.hpp for the
// definitions and conventions).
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

struct SensitivityOptions {
  forward::MeshOptions mesh;
  RimAttribution rim = RimAttribution::kNearest;
  void validate() const { mesh.validate(); }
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
};

// Progress callback: overall fraction done in [0, 1] and a stage name: "mesh", "factorisation
// (empty + full)" (moves as each of the two maps is factorised and solved), "field products",
// "rim attribution", "pairs" (per pair), "done".
using ProgressFn = std::function<void(double, const char*)>;

// Solves the empty and the full sensor and integrates the field products per pixel.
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
