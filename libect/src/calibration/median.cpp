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

// Time axis, frame rate, segments and provenance of the filtered recording `out` (a copy
// of `in`'s header); returns the names of the segments dropped (decimate).
std::vector<std::string> filter_header(const data::Recording& in, data::Recording& out, const MedianOptions& options) {
  std::vector<std::string> dropped;
  const long n = options.window;
  if (options.mode == MedianMode::kDecimate) {
    const long out_frames = median_output_frames(in.frame_count(), options);
    out.time_s.resize(out_frames);
    for (long j = 0; j < out_frames; ++j) out.time_s[j] = in.time_s[j * n + n / 2];
    out.frame_rate_hz = in.frame_rate_hz / static_cast<double>(n);
    out.segments.clear();
    for (const auto& seg : in.segments) {
      data::Segment mapped{seg.name, (seg.begin + n - 1) / n, seg.end / n};  // windows inside [begin, end)
      if (mapped.begin < mapped.end)
        out.segments.push_back(mapped);
      else
        dropped.push_back(seg.name);
    }
  }
  out.provenance += (out.provenance.empty() ? "" : "; ") + std::string("temporal median over ") + std::to_string(n) +
                    " frames (" + to_string(options.mode) + ")";
  return dropped;
}

}  // namespace

void MedianOptions::validate() const {
  require(window >= 1 && window % 2 == 1, "median options", "window", window, "an odd number >= 1");
}

long median_output_frames(long input_frames, const MedianOptions& options) {
  options.validate();
  return options.mode == MedianMode::kDecimate ? input_frames / options.window : input_frames;
}

MedianSummary median_frames(const Eigen::Ref<const Eigen::MatrixXd>& in, long in_begin, long frames,
                            Eigen::Ref<Eigen::MatrixXd> out, long out_begin, const MedianOptions& options) {
  const long out_frames = median_output_frames(frames, options);
  const int n = options.window;
  const int h = n / 2;
  const long in_end = in_begin + in.cols();
  if (out_begin < 0 || out_begin + out.cols() > out_frames || out.rows() != in.rows())
    throw DataError("median filter (window " + std::to_string(n) + ", " + to_string(options.mode) + "): output frames [" +
                    std::to_string(out_begin) + ", " + std::to_string(out_begin + out.cols()) + ") x " +
                    std::to_string(out.rows()) + " rows violate 0 <= begin <= end <= " + std::to_string(out_frames) +
                    ", rows = " + std::to_string(in.rows()));
  std::vector<double> buffer(static_cast<std::size_t>(n));
  MedianSummary s;
  s.output_frames = out.cols();
  const Eigen::Index rows = in.rows();
  for (long jo = 0; jo < out.cols(); ++jo) {
    const long j = out_begin + jo;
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
    if (first < in_begin || first + size > in_end)
      throw DataError("median filter: output frame " + std::to_string(j) + " needs input frames [" +
                      std::to_string(first) + ", " + std::to_string(first + size) + "), the block holds [" +
                      std::to_string(in_begin) + ", " + std::to_string(in_end) + ")");
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (int q = 0; q < size; ++q) buffer[static_cast<std::size_t>(q)] = in(i, first - in_begin + q);
      const double v = window_median(buffer.data(), size);
      if (std::isnan(v)) ++s.nan_outputs;
      out(i, jo) = v;
    }
  }
  return s;
}

void median_input_range(long out_begin, long out_count, long frames, const MedianOptions& options, long& in_begin,
                        long& in_count) {
  const long n = options.window;
  if (out_count <= 0) {
    in_begin = 0;
    in_count = 0;
    return;
  }
  if (options.mode == MedianMode::kDecimate) {
    in_begin = out_begin * n;
    in_count = out_count * n;
  } else {
    const long h = n / 2;
    in_begin = std::max<long>(0, out_begin - h);
    in_count = std::min<long>(frames, out_begin + out_count + h) - in_begin;
  }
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

  MedianSummary s = median_frames(in, 0, frames, out, 0, options);
  s.input_frames = frames;
  s.dropped_frames = options.mode == MedianMode::kDecimate ? frames - out_frames * options.window : 0;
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
  r.dropped_segments = filter_header(recording, r.recording, options);
  return r;
}

}  // namespace ect::calibration

namespace ect::calibration {

MedianFrames::MedianFrames(std::shared_ptr<const data::FrameSource> input, const MedianOptions& options)
    : input_(std::move(input)), options_(options) {
  options_.validate();
  header_ = input_->header();
  dropped_segments_ = filter_header(input_->header(), header_, options_);
}

void MedianFrames::read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const {
  data::check_frame_block(header_, plane, begin, out.cols(), out.rows(), "median filter");
  long in_begin = 0, in_count = 0;
  const long frames = input_->header().frame_count();
  median_input_range(begin, out.cols(), frames, options_, in_begin, in_count);
  if (buffer_.rows() != out.rows() || buffer_.cols() < in_count) buffer_.resize(out.rows(), in_count);  // grows once
  auto in = buffer_.leftCols(in_count);
  input_->read_frames(plane, in_begin, in);
  median_frames(in, in_begin, frames, out, begin, options_);
}

}  // namespace ect::calibration
