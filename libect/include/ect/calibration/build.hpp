#pragma once
// Two-point calibration from recordings (thesis section 3.3): per plane and pair,
//   C_L = mean over the frames of the EMPTY recording,  C_H = mean over the FULL one,
//   noise = sample standard deviation over the same frames (0 for a single frame).
// The result is rejected (DataError naming plane and pair "(a,b)", 1-based electrodes)
// if a value is non-finite or C_H - C_L <= 0 on a pair (dead, swapped or saturated channel).
#include <string>

#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"

namespace ect::calibration {

struct CalibrationBuildOptions {
  std::string segment;              // "" = all frames; else average only this segment of each recording
  double low_gas_permittivity = 0;  // 0 = eps_g of the empty recording's gas, pressure and temperature
  std::string measured_at;          // stored in Calibration::measured_at
  void validate() const;            // low_gas_permittivity == 0 or >= 1 and finite
};

// Both recordings must have the same electrode count, sensor hash (if recorded) and
// plane names. Pressures come from each recording's OperatingConditions.
data::Calibration calibration_from_recordings(const data::Recording& empty, const data::Recording& full,
                                              const CalibrationBuildOptions& options = {});

}  // namespace ect::calibration
