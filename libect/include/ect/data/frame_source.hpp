#pragma once
// Frames of a recording, read block by block: what pipeline::reconstruct_run and
// pipeline::prepare_run consume, so that a run is imaged with memory independent of its
// length. Implemented by a data::Recording in memory (RecordingFrames below), by a
// recording file (io::RecordingReader) and by the temporal median over another source
// (calibration::MedianFrames).
// A block is pairs x count, one column per frame (the layout of data/recording.hpp).
#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "ect/data/recording.hpp"

namespace ect::data {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Everything of the recording except the capacitances: sensor, electrode count, frame
  // rate, time axis (frame_count()), plane names (planes[i].capacitance is empty),
  // segments, conditions, description, provenance. Validated by the source
  // (validate_header()).
  virtual const Recording& header() const = 0;
  // Frames [begin, begin + out.cols()) of plane `plane` (index into header().planes) into
  // `out` (pair_count() rows, columns contiguous). Throws DataError naming the plane and
  // the range if either is out of range (check_frame_block), and what the source throws
  // (a file: DataError, DamagedFileError).
  virtual void read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const = 0;
};

// A Recording in memory as a FrameSource; the recording must outlive this object.
class RecordingFrames final : public FrameSource {
 public:
  // Validates the recording (Recording::validate(where)).
  explicit RecordingFrames(const Recording& recording, const std::string& where = "recording");
  const Recording& header() const override { return header_; }
  void read_frames(std::size_t plane, long begin, Eigen::Ref<Eigen::MatrixXd> out) const override;

 private:
  const Recording& recording_;
  Recording header_;
};

// `recording` without its capacitances (every plane's matrix empty).
Recording header_of(const Recording& recording);

// Throws DataError "<where>: ..." unless `plane` < header.planes.size(), 0 <= begin,
// begin + count <= frames and out_rows = pairs; the message names the plane (by index and
// name) and the frame range.
void check_frame_block(const Recording& header, std::size_t plane, long begin, long count, long out_rows,
                       const std::string& where);

// Every frame of every plane of `source` in memory (Recording::validate passes).
Recording read_all(const FrameSource& source);

}  // namespace ect::data
