#pragma once
// Helpers shared by the analysis sources (not installed, not public API).
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "ect/analysis/window.hpp"
#include "ect/core/error.hpp"

namespace ect::analysis::detail_analysis {

// Replaces v[k] for finite[k] == 0 by linear interpolation between the nearest
// finite neighbours (constant at the ends). Requires at least one finite entry.
// Returns the number of replaced entries.
long bridge_non_finite(Eigen::VectorXd& v, const std::vector<unsigned char>& finite);

// True if all masked pixels of frame column `col` are finite.
inline bool frame_finite(const float* col, const std::vector<int>& pixels) {
  bool ok = true;
  for (int p : pixels) ok &= std::isfinite(col[p]);
  return ok;
}

// Message for a non-finite frame under NonFinitePolicy::kError.
inline std::string non_finite_message(const std::string& plane, long frame, Quantity q) {
  return "plane " + plane + " frame " + std::to_string(frame) + ": non-finite " + to_string(q) +
         " value in a masked pixel (use non_finite = skip to leave such frames out)";
}

}  // namespace ect::analysis::detail_analysis
