#pragma once
// Reconstructed images. One COLUMN PER FRAME; rows are the n*n pixels in flat
// order p = row*n + col (row 0 at the top, y = +R; see geometry/pixel_grid.hpp).
// Pixels outside the mask hold NaN in files and are never used in statistics.
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ect/data/recording.hpp"
#include "ect/geometry/sensor.hpp"

namespace ect::data {

// What the concentration conversion met, whole run, counted in pixel values (one
// per masked pixel per frame): how many values had a normalised permittivity K_EN
// outside [0, 1], and on which side. What happened to them is the tomogram's
// range_policy (extrapolate: the model applied as is; clamp: K_EN clamped to [0, 1]),
// so "out of range" is not "clamped" unless the policy is clamp.
// Tomograms of format_version 1 stored only the sum (as `clamped_pixels`): reading
// one gives below = above = converted = non_finite = -1 (not recorded).
struct RangeCounts {
  long converted = 0;     // masked pixel values converted (mask pixels x frames)
  long below = 0;         // finite K_EN < 0
  long above = 0;         // finite K_EN > 1
  long non_finite = 0;    // NaN/inf K_EN (flagged frames), stored as NaN
  long out_of_range = 0;  // below + above (the only count format_version 1 had)
  bool recorded() const { return converted >= 0; }
};

// Throws DataError naming `where` and the field unless every count is >= 0,
// out_of_range = below + above and below + above + non_finite <= converted.
void check_range_counts(const RangeCounts& counts, const std::string& where);

struct PlaneTomogram {
  std::string name;
  Eigen::MatrixXf permittivity;  // normalised permittivity K_EN, (n*n) x frames
  Eigen::MatrixXf porosity;      // gas fraction eps = 1 - alpha * X, (n*n) x frames
  std::vector<unsigned char> frame_flags;  // per frame: 0 ok, bit 1 = input had NaN/inf, bit 2 = saturated
  RangeCounts range;             // K_EN outside [0, 1], whole run (see RangeCounts)
};

// Everything about a tomogram but its planes' images.
struct TomogramInfo {
  std::string sensor_name;
  std::string sensor_sha256;
  int grid_size = 32;
  std::vector<unsigned char> mask;  // n*n, 1 = imaged
  Eigen::VectorXd time_s;           // frame times [s]
  double frame_rate_hz = 100.0;
  std::string method;          // reconstruction method name (enum string)
  std::string parameters_json; // method and model parameters, as JSON text
  std::string model;           // concentration model name
  double packing_fraction = 0.6;
  std::string calibration_source;   // file + hash
  std::string sensitivity_source;   // file + hash
  std::string recording_source;     // file + hash
  double pressure_pa = 101325.0;
  std::string provenance;
  // What the concentration model did with K_EN outside [0, 1]: "extrapolate" or
  // "clamp" (concentration::RangePolicy names); "none" for images not converted from
  // K_EN (e.g. truth images); "" if not recorded (format_version 1).
  std::string range_policy = "none";
  // The sensor the images belong to (pipe radius, electrode angles, plane heights);
  // unset only for tomograms of format_version 1, which did not store it.
  std::optional<geometry::Sensor> sensor;
  // The recording's operating conditions (conditions->pressure_pa == pressure_pa;
  // unset when not known, e.g. truth images of a simulation, and for format_version 1)
  // and its named segments in the tomogram's frame indices (clipped to the imaged
  // frames; segments outside them are dropped; none for format_version 1).
  std::optional<OperatingConditions> conditions;
  std::vector<Segment> segments;
  bool has_segment(const std::string& name) const;
  const Segment& segment(const std::string& name) const;  // throws DataError naming the segments
};

struct Tomogram : TomogramInfo {
  std::vector<PlaneTomogram> planes;

  const PlaneTomogram& plane(const std::string& name) const;  // throws DataError
  // The metadata with the planes' names and range counts only (no images, no
  // flags): what TomogramSink::begin() takes.
  Tomogram header() const;
};

// Receives a tomogram while it is computed, in blocks of consecutive frames, so
// that a long run never has to be held in memory whole (pipeline::reconstruct_run
// writes to io::TomogramWriter, or to TomogramCollector below).
// Call order: begin() once; then write_block() for every plane, each plane's
// blocks in frame order without gaps (planes may interleave); then finish() once.
class TomogramSink {
 public:
  virtual ~TomogramSink() = default;
  // Everything but the images: time_s for all frames, and one entry per plane that
  // will follow with its name (images and frame_flags empty).
  virtual void begin(const Tomogram& header) = 0;
  // Frames [first_frame, first_frame + count) of header.planes[plane]:
  // permittivity and porosity are (n*n) x count, one column per frame, rows in flat
  // pixel order p = row*n + col; frame_flags points to count entries (never null).
  // Values of pixels outside header.mask are ignored: sinks store NaN there.
  virtual void write_block(std::size_t plane, long first_frame, const Eigen::Ref<const Eigen::MatrixXf>& permittivity,
                           const Eigen::Ref<const Eigen::MatrixXf>& porosity, const unsigned char* frame_flags) = 0;
  // After the last block; one RangeCounts per plane (PlaneTomogram::range), counts >= 0.
  virtual void finish(const std::vector<RangeCounts>& range) = 0;
};

// Book-keeping every sink needs: checks the call order and the block shapes and
// throws DataError naming `who` otherwise.
class SinkOrder {
 public:
  explicit SinkOrder(std::string who) : who_(std::move(who)) {}
  void begin(const Tomogram& header);
  // Checks a block; returns its frame count.
  long block(std::size_t plane, long first_frame, Eigen::Index perm_rows, Eigen::Index perm_cols,
             Eigen::Index por_rows, Eigen::Index por_cols);
  // Checks that every plane is complete and one RangeCounts per plane was given, its
  // counts >= 0 and out_of_range = below + above.
  void finish(const std::vector<RangeCounts>& range);
  bool finished() const { return finished_; }

 private:
  std::string who_;
  long frames_ = 0;
  Eigen::Index pixels_ = 0;
  std::vector<long> next_frame_;
  bool begun_ = false, finished_ = false;
};

// A sink that assembles the whole Tomogram in memory. Throws DataError on blocks
// out of order, of the wrong shape, or on finish() before every frame arrived.
class TomogramCollector final : public TomogramSink {
 public:
  void begin(const Tomogram& header) override;
  void write_block(std::size_t plane, long first_frame, const Eigen::Ref<const Eigen::MatrixXf>& permittivity,
                   const Eigen::Ref<const Eigen::MatrixXf>& porosity, const unsigned char* frame_flags) override;
  void finish(const std::vector<RangeCounts>& range) override;
  // The assembled tomogram (valid after finish()); take it with std::move.
  Tomogram& tomogram() { return tomogram_; }

 private:
  Tomogram tomogram_;
  SinkOrder order_{"tomogram collector"};
};

}  // namespace ect::data
