#pragma once
// Temporal median filter over N frames (N odd), thesis section 6.2.3: "the median of
// every 5 frames", 100 Hz -> 20 Hz. Works per pair (or pixel) row of a block with one
// column per frame.
//  * decimate: non-overlapping windows [jN, (j+1)N), output frame j = median of
//    window j; floor(F/N) output frames, a trailing incomplete window is dropped
//    (counted). Frame rate becomes rate / N; the time of output frame j is the time of
//    the window's centre frame jN + (N-1)/2.
//  * sliding: F output frames, frame i = median of frames [i-h, i+h], h = (N-1)/2;
//    near the ends the window shrinks symmetrically to [i-h_i, i+h_i],
//    h_i = min(h, i, F-1-i), so it stays centred and odd (the end frames are copied).
// A window containing NaN gives NaN (never a silently filtered value); +-inf is ordered.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/data/frame_source.hpp"
#include "ect/data/recording.hpp"

namespace ect::calibration {

enum class MedianMode { kDecimate, kSliding };
inline constexpr std::array<std::pair<MedianMode, std::string_view>, 2> kMedianModeNames{{
    {MedianMode::kDecimate, "decimate"},
    {MedianMode::kSliding, "sliding"},
}};
inline std::string to_string(MedianMode m) { return enum_to_string(kMedianModeNames, m); }
inline MedianMode median_mode_from_string(std::string_view s) {
  return enum_from_string(kMedianModeNames, s, "median_mode");
}

struct MedianOptions {
  int window = 5;  // N, odd, >= 1
  MedianMode mode = MedianMode::kDecimate;
  void validate() const;
};

struct MedianSummary {
  long input_frames = 0;
  long output_frames = 0;
  long dropped_frames = 0;  // decimate: frames of the incomplete trailing window
  long nan_outputs = 0;     // output values that are NaN (window contained NaN)
};

long median_output_frames(long input_frames, const MedianOptions& options);

// Into `out` (rows = in.rows(), cols = median_output_frames(in.cols())); `out` must not
// overlap `in`. Throws DataError on a wrong output shape, Error on overlap. Allocates
// only one window buffer of N values.
MedianSummary median_filter(const Eigen::Ref<const Eigen::MatrixXd>& in, Eigen::Ref<Eigen::MatrixXd> out,
                            const MedianOptions& options);

// Output frames [out_begin, out_begin + out.cols()) of the filter over a run of `frames`
// input frames, from `in` = input frames [in_begin, in_begin + in.cols()), which must hold
// every frame of their windows (median_input_range); the values equal those of the
// whole-run filter above (the same windows). Throws DataError on a range outside the run
// or a block missing a window's frame. Summary: output_frames and nan_outputs of the range.
MedianSummary median_frames(const Eigen::Ref<const Eigen::MatrixXd>& in, long in_begin, long frames,
                            Eigen::Ref<Eigen::MatrixXd> out, long out_begin, const MedianOptions& options);
// Input frames [in_begin, in_begin + in_count) that output frames [out_begin, out_begin + out_count) need.
void median_input_range(long out_begin, long out_count, long frames, const MedianOptions& options, long& in_begin,
                        long& in_count);

struct MedianResult {
  Eigen::MatrixXd frames;
  MedianSummary summary;
};
MedianResult median_filter(const Eigen::Ref<const Eigen::MatrixXd>& in, const MedianOptions& options);

struct MedianRecording {
  data::Recording recording;  // every plane filtered; time axis, frame rate and segments adapted
  MedianSummary summary;      // nan_outputs summed over planes
  std::vector<std::string> dropped_segments;  // decimate: segments holding no complete window
};
// Decimate maps segment [b, e) to the windows lying completely inside it:
// [ceil(b/N), floor(e/N)). Sliding keeps time axis and segments.
MedianRecording median_filter(const data::Recording& recording, const MedianOptions& options);

// The filtered recording as a data::FrameSource, computed block by block from `input`:
// header (time axis, frame rate, segments, provenance) and values as in
// median_filter(Recording) above, bit for bit. A block of c output frames reads c N
// (decimate) or c + N - 1 (sliding) input frames into a buffer that grows to the largest
// block once. Not thread-safe (one buffer), as the file readers are not.
class MedianFrames final : public data::FrameSource {
 public:
  MedianFrames(std::shared_ptr<const data::FrameSource> input, const MedianOptions& options);
  const data::Recording& header() const override { return header_; }
  void read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const override;
  const std::vector<std::string>& dropped_segments() const { return dropped_segments_; }

 private:
  std::shared_ptr<const data::FrameSource> input_;
  MedianOptions options_;
  data::Recording header_;
  std::vector<std::string> dropped_segments_;
  mutable Eigen::MatrixXd buffer_;
};

}  // namespace ect::calibration
