#include "ect/analysis/window.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "ect/core/error.hpp"
#include "internal.hpp"

namespace ect::analysis {

void check_tomogram_header(const data::Tomogram& tomo, long frames, const std::string& where) {
  const std::string at = where.empty() ? "tomogram" : where;
  const int n = tomo.grid_size;
  if (n < 2) throw DataError(at + ": grid_size = " + std::to_string(n) + " violates >= 2");
  const long np = static_cast<long>(n) * n;
  if (static_cast<long>(tomo.mask.size()) != np)
    throw DataError(at + ": mask has " + std::to_string(tomo.mask.size()) + " entries, expected grid_size^2 = " +
                    std::to_string(np));
  long masked = 0;
  for (unsigned char m : tomo.mask) masked += (m != 0);
  if (masked == 0) throw DataError(at + ": mask has no imaged pixel");
  if (tomo.planes.empty()) throw DataError(at + ": tomogram has no planes");
  if (!(tomo.frame_rate_hz > 0) || !std::isfinite(tomo.frame_rate_hz))
    throw DataError(at + ": frame_rate_hz = " + detail::to_text(tomo.frame_rate_hz) + " violates > 0");
  if (tomo.time_s.size() != 0 && tomo.time_s.size() != frames)
    throw DataError(at + ": time axis has " + std::to_string(tomo.time_s.size()) + " entries, planes have " +
                    std::to_string(frames) + " frames");
}

void check_tomogram(const data::Tomogram& tomo, const std::string& where) {
  const std::string at = where.empty() ? "tomogram" : where;
  const long np = static_cast<long>(tomo.grid_size) * tomo.grid_size;
  const long frames = frame_count(tomo);
  check_tomogram_header(tomo, frames, where);  // grid, mask, planes, frame rate, time axis
  for (const auto& p : tomo.planes) {
    for (const auto* m : {&p.porosity, &p.permittivity}) {
      const char* what = m == &p.porosity ? "porosity" : "permittivity";
      if (m->rows() != np)
        throw DataError(at + ": plane " + p.name + " " + what + " has " + std::to_string(m->rows()) +
                        " pixel rows, expected grid_size^2 = " + std::to_string(np));
      if (m->cols() != frames)
        throw DataError(at + ": plane " + p.name + " " + what + " has " + std::to_string(m->cols()) +
                        " frames, plane " + tomo.planes.front().name + " porosity has " + std::to_string(frames));
    }
  }
}

long frame_count(const data::Tomogram& tomo) {
  return tomo.planes.empty() ? 0 : tomo.planes.front().porosity.cols();
}

std::vector<int> masked_pixels(const data::Tomogram& tomo) {
  std::vector<int> out;
  for (std::size_t p = 0; p < tomo.mask.size(); ++p)
    if (tomo.mask[p]) out.push_back(static_cast<int>(p));
  return out;
}

double frame_time(const data::Tomogram& tomo, long k) {
  if (tomo.time_s.size() > k && k >= 0) return tomo.time_s[k];
  return static_cast<double>(k) / tomo.frame_rate_hz;
}

FrameWindow window_from_seconds(const data::Tomogram& tomo, double begin_s, double end_s) {
  return detail_analysis::window_from_seconds(tomo, frame_count(tomo), begin_s, end_s);
}

FrameWindow detail_analysis::window_from_seconds(const data::Tomogram& tomo, long frames, double begin_s,
                                                 double end_s) {
  require(std::isfinite(begin_s) && std::isfinite(end_s), "window", "begin_s", begin_s, "finite bounds");
  require(begin_s < end_s, "window", "begin_s", begin_s, "< end_s = " + detail::to_text(end_s) + " (empty window)");
  FrameWindow w{-1, -1};
  for (long k = 0; k < frames; ++k) {
    const double t = frame_time(tomo, k);
    if (t >= begin_s && t < end_s) {
      if (w.begin < 0) w.begin = k;
      w.end = k + 1;
    }
  }
  if (w.begin < 0) {
    std::ostringstream msg;
    msg.precision(10);
    msg << "window: " << begin_s << ":" << end_s << " s contains no frame; the tomogram's frame times are ";
    if (frames == 0)
      msg << "empty";
    else
      msg << "[" << frame_time(tomo, 0) << ", " << frame_time(tomo, frames - 1) << "] s";
    throw OptionError(msg.str());
  }
  return w;
}

ResolvedWindow resolve_window(const data::Tomogram& tomo, const FrameWindow& w, const std::string& where) {
  return resolve_window(frame_count(tomo), w, where);
}

ResolvedWindow resolve_window(long frames, const FrameWindow& w, const std::string& where) {
  const long end = w.end < 0 ? frames : w.end;
  require(w.begin >= 0, where, "window.begin", w.begin, ">= 0");
  require(w.begin < frames, where, "window.begin", w.begin,
          "< frames = " + std::to_string(frames) + " (window beyond the recording)");
  require(end <= frames, where, "window.end", end,
          "<= frames = " + std::to_string(frames) + " (window beyond the recording)");
  require(end > w.begin, where, "window.end", end, "> window.begin = " + std::to_string(w.begin) + " (empty window)");
  return {w.begin, end};
}

const Eigen::MatrixXf& quantity_matrix(const data::PlaneTomogram& plane, Quantity quantity) {
  return quantity == Quantity::kPorosity ? plane.porosity : plane.permittivity;
}

namespace detail_analysis {

long bridge_non_finite(Eigen::VectorXd& v, const std::vector<unsigned char>& finite) {
  const long n = v.size();
  long prev = -1, bad = 0;
  for (long k = 0; k < n; ++k) {
    if (finite[k]) {
      // Fill the gap (prev, k) linearly; a leading gap takes the first finite value.
      for (long j = prev + 1; j < k; ++j) {
        const double a = prev < 0 ? 1.0 : static_cast<double>(j - prev) / static_cast<double>(k - prev);
        v[j] = prev < 0 ? v[k] : (1.0 - a) * v[prev] + a * v[k];
      }
      prev = k;
    } else {
      ++bad;
    }
  }
  for (long j = prev + 1; j < n; ++j) v[j] = v[prev];  // trailing gap (prev >= 0 checked by caller)
  return bad;
}

}  // namespace detail_analysis

SeriesAccumulator::SeriesAccumulator(std::string plane, Quantity quantity, std::vector<int> pixels,
                                     NonFinitePolicy policy, long expected_frames)
    : plane_(std::move(plane)), quantity_(quantity), pixels_(std::move(pixels)), policy_(policy) {
  if (pixels_.empty()) throw OptionError("plane " + plane_ + ": region has no pixels");
  values_.reserve(static_cast<std::size_t>(std::max(0L, expected_frames)));
  finite_.reserve(static_cast<std::size_t>(std::max(0L, expected_frames)));
}

void SeriesAccumulator::add(const Eigen::Ref<const Eigen::MatrixXf>& block, long first_frame) {
  if (first_ < 0) first_ = first_frame;
  for (Eigen::Index k = 0; k < block.cols(); ++k) {
    const float* col = block.col(k).data();
    double sum = 0.0;
    bool ok = true;
    for (int p : pixels_) {
      const float x = col[p];
      ok &= std::isfinite(x);
      sum += x;
    }
    if (!ok) {
      if (policy_ == NonFinitePolicy::kError)
        throw DataError("plane " + plane_ + " frame " + std::to_string(first_frame + k) + ": non-finite " +
                        to_string(quantity_) + " value in a masked pixel (use non_finite = skip to bridge it)");
      values_.push_back(0.0);
      finite_.push_back(0);
    } else {
      values_.push_back(sum / static_cast<double>(pixels_.size()));
      finite_.push_back(1);
      ++good_;
    }
  }
}

PlaneSeries SeriesAccumulator::finish() const {
  const long n = static_cast<long>(values_.size());
  const long begin = std::max(0L, first_);
  if (good_ == 0)
    throw DataError("plane " + plane_ + ": all " + std::to_string(n) + " frames of window [" + std::to_string(begin) +
                    ", " + std::to_string(begin + n) + ") have non-finite " + to_string(quantity_) + " values");
  PlaneSeries s;
  s.plane = plane_;
  s.quantity = quantity_;
  s.window = {begin, begin + n};
  s.values = Eigen::Map<const Eigen::VectorXd>(values_.data(), n);
  s.finite = finite_;
  s.non_finite_frames = detail_analysis::bridge_non_finite(s.values, s.finite);
  return s;
}

PlaneSeries region_series(const data::Tomogram& tomo, const std::string& plane, Quantity quantity,
                          const std::vector<int>& pixels, const FrameWindow& window, NonFinitePolicy policy) {
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, window, "plane " + plane);
  SeriesAccumulator acc(plane, quantity, pixels, policy, w.size());
  acc.add(quantity_matrix(pt, quantity).middleCols(w.begin, w.size()), w.begin);
  return acc.finish();
}

PlaneSeries plane_series(const data::Tomogram& tomo, const std::string& plane, Quantity quantity,
                         const FrameWindow& window, NonFinitePolicy policy) {
  return region_series(tomo, plane, quantity, masked_pixels(tomo), window, policy);
}

}  // namespace ect::analysis
