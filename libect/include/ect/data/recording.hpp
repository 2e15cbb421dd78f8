#pragma once
// Measured data: a recording of raw inter-electrode capacitances.
//
// Layout convention (all of libect): a block of frames is an Eigen column-major
// matrix with one COLUMN PER FRAME, rows = pairs in sensor pair order
// (1,2),(1,3)..(E-1,E). In memory this is identical to a row-major
// (frames x pairs) array, which is how HDF5 files store it (data-schema/).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ect/core/gas_reference.hpp"

namespace ect::data {

// A named, half-open range of frames [begin, end).
struct Segment {
  std::string name;  // "packed-start", "analysis", "packed-end" (see kSegment*)
  long begin = 0;
  long end = 0;
  long size() const { return end - begin; }
};

inline constexpr const char* kSegmentPackedStart = "packed-start";
inline constexpr const char* kSegmentAnalysis = "analysis";
inline constexpr const char* kSegmentPackedEnd = "packed-end";

struct PlaneRecording {
  std::string name;             // sensor plane name, e.g. "P1"
  Eigen::MatrixXd capacitance;  // pairs x frames [F]
};

struct OperatingConditions {
  // Absolute operating pressure [Pa]; default the reference state (1 bar, as every command's default).
  double pressure_pa = kReferencePressurePa;
  double temperature_k = 293.15;
  std::string gas = "nitrogen";
  std::string particles = "LLDPE";
  double superficial_velocity_m_s = 0.0;  // 0 = unknown
};

struct Recording {
  std::string sensor_name;
  std::string sensor_sha256;  // hash of the sensor file the recording belongs to
  int electrode_count = 0;
  double frame_rate_hz = 100.0;
  Eigen::VectorXd time_s;  // frame times [s], one per frame, shared by all planes
  std::vector<PlaneRecording> planes;
  std::vector<Segment> segments;
  OperatingConditions conditions;
  std::string description;
  std::string provenance;  // free text: who/what made it (toolkit version, command)

  long frame_count() const { return time_s.size(); }
  int pair_count() const { return electrode_count * (electrode_count - 1) / 2; }
  // Segment by name; throws ect::DataError naming the missing segment.
  const Segment& segment(const std::string& name) const;
  bool has_segment(const std::string& name) const;
  // Plane by name; throws ect::DataError naming the missing plane.
  const PlaneRecording& plane(const std::string& name) const;
  // Throws ect::DataError on inconsistent shapes or segments out of range. Non-finite
  // capacitances are not an error here: they are flagged per frame downstream
  // (calibration::assess_quality) and imaged as NaN, never silently.
  void validate(const std::string& where) const;
  // The same without the capacitances (a header, data::FrameSource::header()): electrode
  // count, planes present, frame rate, segments in range of the time axis.
  void validate_header(const std::string& where) const;

 private:
  void validate_impl(const std::string& where, bool capacitance) const;
};

}  // namespace ect::data
