#include "ect/analysis/radial_profile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "ect/core/error.hpp"
#include "internal.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

double RingPartition::radius(int p) const {
  const double half = 0.5 * n_;
  const double x = (p % n_ + 0.5 - half) / half;
  const double y = (half - p / n_ - 0.5) / half;
  return std::sqrt(x * x + y * y);
}

RingPartition::RingPartition(int grid_size, const std::vector<unsigned char>& mask, int ring_count)
    : n_(grid_size) {
  require(grid_size >= 2, "RingPartition", "grid_size", grid_size, ">= 2");
  if (static_cast<long>(mask.size()) != static_cast<long>(grid_size) * grid_size)
    throw DataError("RingPartition: mask has " + std::to_string(mask.size()) + " entries, expected grid_size^2 = " +
                    std::to_string(grid_size * grid_size));
  std::vector<int> pix;
  for (int p = 0; p < static_cast<int>(mask.size()); ++p)
    if (mask[p]) pix.push_back(p);
  const int total = static_cast<int>(pix.size());
  require(ring_count >= 1, "radial profile", "ring_count", ring_count, ">= 1");
  require(ring_count <= total, "radial profile", "ring_count", ring_count,
          "<= masked pixels = " + std::to_string(total));
  std::vector<double> r(mask.size());
  for (int p : pix) r[p] = radius(p);
  std::stable_sort(pix.begin(), pix.end(), [&](int a, int b) { return r[a] < r[b]; });  // ties: flat index

  rings_.assign(ring_count, {});
  ring_of_.assign(mask.size(), -1);
  mean_radius_.resize(ring_count);
  min_radius_.resize(ring_count);
  max_radius_.resize(ring_count);
  for (int k = 0; k < ring_count; ++k) {
    const long first = static_cast<long>(k) * total / ring_count;
    const long last = static_cast<long>(k + 1) * total / ring_count;
    double sum = 0.0;
    for (long i = first; i < last; ++i) {
      rings_[k].push_back(pix[i]);
      ring_of_[pix[i]] = k;
      sum += r[pix[i]];
    }
    mean_radius_[k] = sum / static_cast<double>(last - first);
    min_radius_[k] = r[pix[first]];
    max_radius_[k] = r[pix[last - 1]];
  }
}

void RadialProfileOptions::validate() const {
  require(ring_count >= 1, "radial profile options", "ring_count", ring_count, ">= 1");
}

RadialProfile radial_profile(const data::Tomogram& tomo, const std::string& plane,
                             const RadialProfileOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, options.window, "radial profile of plane " + plane);
  const RingPartition rings(tomo.grid_size, tomo.mask, options.ring_count);
  const std::vector<int> pixels = masked_pixels(tomo);
  const int nr = rings.ring_count();
  const Eigen::MatrixXf& m = pt.porosity;

  // One pass over the window: per-pixel time sums, and per-ring per-frame
  // averages accumulated into first and second moments (shifted by the first
  // frame's ring mean to keep the variance accurate).
  Eigen::VectorXd pixel_sum = Eigen::VectorXd::Zero(m.rows());
  Eigen::VectorXd ring_s1 = Eigen::VectorXd::Zero(nr), ring_s2 = Eigen::VectorXd::Zero(nr);
  Eigen::VectorXd shift(nr);
  long used = 0;
  for (long f = w.begin; f < w.end; ++f) {
    const float* col = m.col(f).data();
    if (!detail_analysis::frame_finite(col, pixels)) {
      if (options.non_finite == NonFinitePolicy::kError)
        throw DataError(detail_analysis::non_finite_message(plane, f, Quantity::kPorosity));
      continue;
    }
    for (int p : pixels) pixel_sum[p] += col[p];
    for (int k = 0; k < nr; ++k) {
      double s = 0.0;
      for (int p : rings.ring(k)) s += col[p];
      const double avg = s / static_cast<double>(rings.ring(k).size());
      if (used == 0) shift[k] = avg;
      const double d = avg - shift[k];
      ring_s1[k] += d;
      ring_s2[k] += d * d;
    }
    ++used;
  }
  if (used == 0)
    throw DataError("radial profile of plane " + plane + ": all " + std::to_string(w.size()) +
                    " frames of the window have non-finite porosity values");

  RadialProfile out;
  out.plane = plane;
  out.frames_used = used;
  out.frames_skipped = w.size() - used;
  out.mean_radius = rings.mean_radius();
  out.porosity.resize(nr);
  out.porosity_std.resize(nr);
  out.pixel_count.resize(nr);
  out.mean_image = Eigen::VectorXd::Constant(m.rows(), std::numeric_limits<double>::quiet_NaN());
  for (int p : pixels) out.mean_image[p] = pixel_sum[p] / static_cast<double>(used);
  for (int k = 0; k < nr; ++k) {
    const double mean_d = ring_s1[k] / static_cast<double>(used);
    out.porosity[k] = shift[k] + mean_d;
    out.porosity_std[k] = std::sqrt(std::max(0.0, ring_s2[k] / static_cast<double>(used) - mean_d * mean_d));
    out.pixel_count[k] = static_cast<int>(rings.ring(k).size());
  }
  return out;
}

nlohmann::json to_json(const RadialProfile& r) {
  using detail_analysis::json_vector;
  return {{"plane", r.plane},
          {"rings", r.porosity.size()},
          {"mean_radius_r_over_R", json_vector(r.mean_radius)},
          {"porosity", json_vector(r.porosity)},
          {"porosity_std", json_vector(r.porosity_std)},
          {"pixel_count", r.pixel_count},
          {"frames_used", r.frames_used},
          {"frames_skipped", r.frames_skipped}};
}

}  // namespace ect::analysis
