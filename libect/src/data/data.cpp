#include <cmath>

#include "ect/core/error.hpp"
#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::data {

const Segment& Recording::segment(const std::string& name) const {
  for (const auto& s : segments)
    if (s.name == name) return s;
  throw DataError("recording has no segment '" + name + "' (segments are needed to validate the calibration; "
                  "define them with `ect import --segment` or in the file's /segments group)");
}

bool Recording::has_segment(const std::string& name) const {
  for (const auto& s : segments)
    if (s.name == name) return true;
  return false;
}

const PlaneRecording& Recording::plane(const std::string& name) const {
  std::string names;
  for (const auto& p : planes) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ",") + p.name;
  }
  throw DataError("recording has no plane '" + name + "' (planes: " + names + ")");
}

void Recording::validate(const std::string& where) const { validate_impl(where, true); }
void Recording::validate_header(const std::string& where) const { validate_impl(where, false); }

void Recording::validate_impl(const std::string& where, bool capacitance) const {
  const long f = frame_count();
  if (electrode_count < 3) throw DataError(where + ": electrode_count = " + std::to_string(electrode_count) + " violates >= 3");
  if (planes.empty()) throw DataError(where + ": recording has no planes");
  if (!(frame_rate_hz > 0)) throw DataError(where + ": frame_rate_hz must be > 0");
  for (const auto& p : planes) {
    if (!capacitance) break;
    if (p.capacitance.rows() != pair_count())
      throw DataError(where + ": plane " + p.name + " has " + std::to_string(p.capacitance.rows()) +
                      " pairs, expected " + std::to_string(pair_count()) + " for " +
                      std::to_string(electrode_count) + " electrodes");
    if (p.capacitance.cols() != f)
      throw DataError(where + ": plane " + p.name + " has " + std::to_string(p.capacitance.cols()) +
                      " frames, time axis has " + std::to_string(f));
  }
  for (const auto& s : segments)
    if (s.begin < 0 || s.end > f || s.begin >= s.end)
      throw DataError(where + ": segment '" + s.name + "' = [" + std::to_string(s.begin) + ", " +
                      std::to_string(s.end) + ") violates 0 <= begin < end <= frames = " + std::to_string(f));
}

const PlaneCalibration& Calibration::plane(const std::string& name) const {
  std::string names;
  for (const auto& p : planes) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ",") + p.name;
  }
  throw DataError("calibration has no plane '" + name + "' (planes: " + names + ")");
}

void Calibration::validate(const std::string& where) const {
  const int m = electrode_count * (electrode_count - 1) / 2;
  if (planes.empty()) throw DataError(where + ": calibration has no planes");
  for (const auto& p : planes) {
    if (p.c_low.size() != m || p.c_high.size() != m)
      throw DataError(where + ": plane " + p.name + " has " + std::to_string(p.c_low.size()) + "/" +
                      std::to_string(p.c_high.size()) + " C_L/C_H values, expected " + std::to_string(m));
    for (int i = 0; i < m; ++i) {
      if (!std::isfinite(p.c_low[i]) || !std::isfinite(p.c_high[i]))
        throw DataError(where + ": plane " + p.name + " pair " + std::to_string(i) + " has a non-finite C_L or C_H");
      // Inter-electrode capacitances are positive; C_L <= 0 is a sign convention or a
      // dead channel, which the normalisation (C - C_L) / (C_H - C_L) would not notice.
      if (!(p.c_low[i] > 0.0))
        throw DataError(where + ": plane " + p.name + " pair index " + std::to_string(i) + ": C_L = " +
                        detail::to_text(p.c_low[i]) + " F violates C_L > 0 (capacitances are positive)");
      if (!(p.c_high[i] > p.c_low[i]))
        throw DataError(where + ": plane " + p.name + " pair index " + std::to_string(i) +
                        ": C_H = " + detail::to_text(p.c_high[i]) + " F violates C_H > C_L = " +
                        detail::to_text(p.c_low[i]) + " F");
    }
  }
}

const PlaneTomogram& Tomogram::plane(const std::string& name) const {
  for (const auto& p : planes)
    if (p.name == name) return p;
  throw DataError("tomogram has no plane '" + name + "'");
}

}  // namespace ect::data
