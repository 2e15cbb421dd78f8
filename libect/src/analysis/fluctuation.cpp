#include "ect/analysis/fluctuation.hpp"

#include <algorithm>
#include <cmath>

#include "ect/analysis/format.hpp"
#include "ect/core/error.hpp"
#include "internal.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

FluctuationAccumulator::FluctuationAccumulator(std::string plane, const FluctuationOptions& options,
                                               std::vector<int> pixels)
    : plane_(std::move(plane)), policy_(options.non_finite), pixels_(std::move(pixels)) {
  options.validate();
}

void FluctuationAccumulator::add(const Eigen::Ref<const Eigen::MatrixXf>& porosity,
                                 const Eigen::Ref<const Eigen::MatrixXf>& permittivity, long first_frame) {
  const double inv_n = 1.0 / static_cast<double>(pixels_.size());
  // Shifted moments (shift = first used frame's average) for an accurate variance.
  for (Eigen::Index c = 0; c < porosity.cols(); ++c) {
    const float* ce = porosity.col(c).data();
    const float* cx = permittivity.col(c).data();
    ++frames_;
    double ae = 0, ax = 0;
    bool ok = true;
    for (int p : pixels_) {
      ok &= std::isfinite(ce[p]) && std::isfinite(cx[p]);
      ae += ce[p];
      ax += cx[p];
    }
    if (!ok) {
      if (policy_ == NonFinitePolicy::kError)
        throw DataError("fluctuation of plane " + plane_ + " frame " + std::to_string(first_frame + c) +
                        ": non-finite porosity or permittivity in a masked pixel "
                        "(use non_finite = skip to leave such frames out)");
      continue;
    }
    ae *= inv_n;
    ax *= inv_n;
    if (used_ == 0) {
      shift_eps_ = ae;
      shift_x_ = ax;
    }
    const double de = ae - shift_eps_, dx = ax - shift_x_;
    s_eps_ += de;
    s2_eps_ += de * de;
    s_x_ += dx;
    s2_x_ += dx * dx;
    ++used_;
  }
}

PlaneFluctuation FluctuationAccumulator::finish() const {
  if (used_ == 0)
    throw DataError("fluctuation of plane " + plane_ + ": all " + std::to_string(frames_) +
                    " frames of the window have non-finite values");
  const double t = static_cast<double>(used_);
  PlaneFluctuation r;
  r.plane = plane_;
  r.frames_used = used_;
  r.frames_skipped = frames_ - used_;
  r.mean_porosity = shift_eps_ + s_eps_ / t;
  r.std_porosity = std::sqrt(std::max(0.0, s2_eps_ / t - (s_eps_ / t) * (s_eps_ / t)));
  r.mean_permittivity = shift_x_ + s_x_ / t;
  r.std_permittivity = std::sqrt(std::max(0.0, s2_x_ / t - (s_x_ / t) * (s_x_ / t)));
  return r;
}

PlaneFluctuation plane_fluctuation(const data::Tomogram& tomo, const std::string& plane,
                                   const FluctuationOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, options.window, "fluctuation of plane " + plane);
  FluctuationAccumulator acc(plane, options, masked_pixels(tomo));
  acc.add(pt.porosity.middleCols(w.begin, w.size()), pt.permittivity.middleCols(w.begin, w.size()), w.begin);
  return acc.finish();
}

nlohmann::json to_json(const PlaneFluctuation& f) {
  using detail_analysis::json_number;
  return {{"plane", f.plane},
          {"mean_porosity", json_number(f.mean_porosity)},
          {"std_porosity", json_number(f.std_porosity)},
          {"mean_permittivity", json_number(f.mean_permittivity)},
          {"std_permittivity", json_number(f.std_permittivity)},
          {"frames_used", f.frames_used},
          {"frames_skipped", f.frames_skipped}};
}

std::string fluctuation_csv(const std::vector<PlaneFluctuation>& planes) {
  std::string csv = "plane,mean_porosity,std_porosity,mean_permittivity,std_permittivity,frames_used,frames_skipped\n";
  for (const auto& f : planes)
    csv += f.plane + "," + csv_number(f.mean_porosity) + "," + csv_number(f.std_porosity) + "," +
           csv_number(f.mean_permittivity) + "," + csv_number(f.std_permittivity) + "," +
           std::to_string(f.frames_used) + "," + std::to_string(f.frames_skipped) + "\n";
  return csv;
}

}  // namespace ect::analysis
