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

namespace {
int checked_ring_count(const RadialProfileOptions& options) {
  options.validate();
  return options.ring_count;
}

std::vector<int> mask_pixels(const std::vector<unsigned char>& mask) {
  std::vector<int> out;
  for (std::size_t p = 0; p < mask.size(); ++p)
    if (mask[p]) out.push_back(static_cast<int>(p));
  return out;
}
}  // namespace

RadialAccumulator::RadialAccumulator(std::string plane, const RadialProfileOptions& options, int grid_size,
                                     const std::vector<unsigned char>& mask)
    : plane_(std::move(plane)),
      policy_(options.non_finite),
      rings_(grid_size, mask, checked_ring_count(options)),
      pixels_(mask_pixels(mask)) {
  const int nr = rings_.ring_count();
  pixel_sum_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(mask.size()));
  ring_s1_ = Eigen::VectorXd::Zero(nr);
  ring_s2_ = Eigen::VectorXd::Zero(nr);
  shift_.resize(nr);
}

void RadialAccumulator::add(const Eigen::Ref<const Eigen::MatrixXf>& porosity, long first_frame) {
  // Per-pixel time sums, and per-ring per-frame averages accumulated into first
  // and second moments (shifted by the first frame's ring mean to keep the
  // variance accurate).
  const int nr = rings_.ring_count();
  for (Eigen::Index c = 0; c < porosity.cols(); ++c) {
    const float* col = porosity.col(c).data();
    ++frames_;
    if (!detail_analysis::frame_finite(col, pixels_)) {
      if (policy_ == NonFinitePolicy::kError)
        throw DataError(detail_analysis::non_finite_message(plane_, first_frame + c, Quantity::kPorosity));
      continue;
    }
    for (int p : pixels_) pixel_sum_[p] += col[p];
    for (int k = 0; k < nr; ++k) {
      double s = 0.0;
      for (int p : rings_.ring(k)) s += col[p];
      const double avg = s / static_cast<double>(rings_.ring(k).size());
      if (used_ == 0) shift_[k] = avg;
      const double d = avg - shift_[k];
      ring_s1_[k] += d;
      ring_s2_[k] += d * d;
    }
    ++used_;
  }
}

RadialProfile RadialAccumulator::finish() const {
  if (used_ == 0)
    throw DataError("radial profile of plane " + plane_ + ": all " + std::to_string(frames_) +
                    " frames of the window have non-finite porosity values");
  const int nr = rings_.ring_count();
  RadialProfile out;
  out.plane = plane_;
  out.frames_used = used_;
  out.frames_skipped = frames_ - used_;
  out.mean_radius = rings_.mean_radius();
  out.porosity.resize(nr);
  out.porosity_std.resize(nr);
  out.pixel_count.resize(nr);
  out.mean_image = Eigen::VectorXd::Constant(pixel_sum_.size(), std::numeric_limits<double>::quiet_NaN());
  for (int p : pixels_) out.mean_image[p] = pixel_sum_[p] / static_cast<double>(used_);
  for (int k = 0; k < nr; ++k) {
    const double mean_d = ring_s1_[k] / static_cast<double>(used_);
    out.porosity[k] = shift_[k] + mean_d;
    out.porosity_std[k] = std::sqrt(std::max(0.0, ring_s2_[k] / static_cast<double>(used_) - mean_d * mean_d));
    out.pixel_count[k] = static_cast<int>(rings_.ring(k).size());
  }
  return out;
}

RadialProfile radial_profile(const data::Tomogram& tomo, const std::string& plane,
                             const RadialProfileOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, options.window, "radial profile of plane " + plane);
  RadialAccumulator acc(plane, options, tomo.grid_size, tomo.mask);
  acc.add(pt.porosity.middleCols(w.begin, w.size()), w.begin);
  return acc.finish();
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
