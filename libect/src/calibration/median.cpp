#include "ect/calibration/median.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "ect/core/error.hpp"

namespace ect::calibration {

namespace {

// Median of buf[0..n), n odd; NaN if any value is NaN (nth_element needs a strict order).
double window_median(double* buf, int n) {
  for (int k = 0; k < n; ++k)
    if (std::isnan(buf[k])) return std::numeric_limits<double>::quiet_NaN();
  double* mid = buf + n / 2;
  std::nth_element(buf, mid, buf + n);
  return *mid;
}

bool overlaps(const double* a, Eigen::Index a_count, const double* b, Eigen::Index b_count) {
  if (a_count == 0 || b_count == 0) return false;
  const auto a0 = reinterpret_cast<std::uintptr_t>(a);
  const auto b0 = reinterpret_cast<std::uintptr_t>(b);
  const auto a1 = a0 + static_cast<std::uintptr_t>(a_count) * sizeof(double);
  const auto b1 = b0 + static_cast<std::uintptr_t>(b_count) * sizeof(double);
  return a0 < b1 && b0 < a1;
}

}  // namespace

void MedianOptions::validate() const {
  require(window >= 1 && window % 2 == 1, "median options", "window", window, "an odd number >= 1");
}

long median_output_frames(long input_frames, const MedianOptions& options) {
  options.validate();
  return options.mode == MedianMode::kDecimate ? input_frames / options.window : input_frames;
}

MedianSummary median_filter(const Eigen::Ref<const Eigen::MatrixXd>& in, Eigen::Ref<Eigen::MatrixXd> out,
                            const MedianOptions& options) {
  const long frames = in.cols();
  const long out_frames = median_output_frames(frames, options);
  if (out.rows() != in.rows() || out.cols() != out_frames)
    throw DataError("median filter (window " + std::to_string(options.window) + ", " + to_string(options.mode) +
                    "): output block is " + std::to_string(out.rows()) + " x " + std::to_string(out.cols()) +
                    ", expected " + std::to_string(in.rows()) + " x " + std::to_string(out_frames));
  if (overlaps(in.data(), in.outerStride() * in.cols(), out.data(), out.outerStride() * out.cols()))
    throw Error("median filter: output block overlaps the input block");

  const int n = options.window;
  const int h = n / 2;
  std::vector<double> buffer(static_cast<std::size_t>(n));
  MedianSummary s;
  s.input_frames = frames;
  s.output_frames = out_frames;
  const Eigen::Index rows = in.rows();
  for (long j = 0; j < out_frames; ++j) {
    long first;
    int size;
    if (options.mode == MedianMode::kDecimate) {
      first = j * n;
      size = n;
    } else {
      const long hj = std::min<long>({h, j, frames - 1 - j});  // shrink symmetrically at the ends
      first = j - hj;
      size = static_cast<int>(2 * hj + 1);
    }
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (int k = 0; k < size; ++k) buffer[static_cast<std::size_t>(k)] = in(i, first + k);
      const double v = window_median(buffer.data(), size);
      if (std::isnan(v)) ++s.nan_outputs;
      out(i, j) = v;
    }
  }
  s.dropped_frames = options.mode == MedianMode::kDecimate ? frames - out_frames * n : 0;
  return s;
}

MedianResult median_filter(const Eigen::Ref<const Eigen::MatrixXd>& in, const MedianOptions& options) {
  MedianResult r;
  r.frames.resize(in.rows(), median_output_frames(in.cols(), options));
  r.summary = median_filter(in, r.frames, options);
  return r;
}

MedianRecording median_filter(const data::Recording& recording, const MedianOptions& options) {
  options.validate();
  recording.validate("median filter: recording");
  MedianRecording r;
  r.recording = recording;
  const long out_frames = median_output_frames(recording.frame_count(), options);
  bool first = true;
  for (std::size_t k = 0; k < recording.planes.size(); ++k) {
    auto& plane = r.recording.planes[k];
    plane.capacitance.resize(recording.planes[k].capacitance.rows(), out_frames);
    const MedianSummary s = median_filter(recording.planes[k].capacitance, plane.capacitance, options);
    if (first) {
      r.summary = s;
      first = false;
    } else {
      r.summary.nan_outputs += s.nan_outputs;
    }
  }
  const long n = options.window;
  if (options.mode == MedianMode::kDecimate) {
    r.recording.time_s.resize(out_frames);
    for (long j = 0; j < out_frames; ++j) r.recording.time_s[j] = recording.time_s[j * n + n / 2];
    r.recording.frame_rate_hz = recording.frame_rate_hz / static_cast<double>(n);
    r.recording.segments.clear();
    for (const auto& seg : recording.segments) {
      data::Segment mapped{seg.name, (seg.begin + n - 1) / n, seg.end / n};  // windows inside [begin, end)
      if (mapped.begin < mapped.end)
        r.recording.segments.push_back(mapped);
      else
        r.dropped_segments.push_back(seg.name);
    }
  }
  r.recording.provenance += (r.recording.provenance.empty() ? "" : "; ") + std::string("temporal median over ") +
                            std::to_string(n) + " frames (" + to_string(options.mode) + ")";
  return r;
}

}  // namespace ect::calibration
