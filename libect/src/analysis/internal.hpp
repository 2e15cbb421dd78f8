#pragma once
// Helpers shared by the analysis sources (not installed, not public API).
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "ect/analysis/cross_correlation.hpp"
#include "ect/analysis/window.hpp"
#include "ect/core/error.hpp"

namespace ect::analysis::detail_analysis {

// Replaces v[k] for finite[k] == 0 by linear interpolation between the nearest
// finite neighbours (constant at the ends). Requires at least one finite entry.
// Returns the number of replaced entries.
long bridge_non_finite(Eigen::VectorXd& v, const std::vector<unsigned char>& finite);

// window_from_seconds against a frame count (a streamed tomogram's header).
FrameWindow window_from_seconds(const data::Tomogram& tomo, long frames, double begin_s, double end_s);

// twin_plane_velocity's checks against a header with `frames` frames; the window.
ResolvedWindow check_velocity(const data::Tomogram& header, long frames, const std::string& lower_plane,
                              const std::string& upper_plane, double plane_spacing_m, const VelocityOptions& options);
// The pixel groups of options.region (rings, or one group per masked pixel; none for
// kPlane) and their ids (ring index, flat pixel index).
void velocity_regions(const data::Tomogram& header, const VelocityOptions& options,
                      std::vector<std::vector<int>>& groups, std::vector<int>& ids);
// twin_plane_velocity from the permittivity series of the window (plane averages
// and one per region), however they were formed.
VelocityAnalysis velocity_from_series(const data::Tomogram& header, const ResolvedWindow& w,
                                      const std::string& lower_plane, const std::string& upper_plane,
                                      double plane_spacing_m, const VelocityOptions& options, const PlaneSeries& lo,
                                      const PlaneSeries& up, const std::vector<PlaneSeries>& region_lo,
                                      const std::vector<PlaneSeries>& region_up, std::vector<int> region_ids);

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
