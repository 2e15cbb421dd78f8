#pragma once
// Twin-plane cross-correlation and bubble rise velocity (thesis section 6.3.3,
// "Cross correlation", eqs. 6.1 and 6.2, Fig. 6.17-6.20).
//
// Signals: x1(t), x2(t) = plane-averaged normalised permittivity of the LOWER
// (plane 1, passed first by rising bubbles) and the UPPER plane; the correlated
// signals are f = 1 - x, so that bubbles (high f) rather than the emulsion are
// correlated (thesis, below eq. 6.1).
//
// Raw CCF, eq. 6.1, for lags m = -max_lag..+max_lag frames:
//     CCF(m) = (1/n_m) sum_t f1(t) f2(t + m),
// the sum running over the n_m = N - |m| frames where both terms exist. (The
// thesis writes 1/n; averaging over the overlap keeps CCF from sagging
// linearly with |m| over a finite window, which would otherwise bias CCF_min
// and hence CS.) Positive m: the upper plane lags the lower one, i.e. upward flow.
// Means are NOT removed in eq. 6.1 (the thesis does not), and the correlation
// strength needs exactly that raw product:
//     CS = (CCF_max - CCF_min) / CCF_max            (eq. 6.2, over the lag range).
// Normalised CCF (mean removed, per lag):
//     rho(m) = (1/n_m) sum_t (f1(t) - mu1)(f2(t+m) - mu2) / (sigma1 sigma2),
// with mu, sigma the window mean and population std of f1, f2. Its maximum does
// not depend on the signals' mean level, so it is the default for peak finding
// (CcfOptions::peak_on); the raw CCF is always reported for CS.
//
// Sub-frame peak: around the integer maximum i of the searched CCF y, with
// y-, y0, y+ the values at i-1, i, i+1:
//   parabolic: delta = (y- - y+) / (2 (y- - 2 y0 + y+))
//   gaussian : the same on ln y (needs y-, y0, y+ > 0; falls back to parabolic)
// peak_lag = lag_i + delta [frames]; delay = peak_lag / frame_rate [s];
// velocity = plane_spacing / delay [m/s], plane spacing = z_upper - z_lower.
//
// A peak is FLAGGED (valid = false, velocity NaN, `flag` says why) instead of
// reporting a velocity when:
//   flat       a signal has zero variance over the window;
//   edge       the maximum is at the first or last lag (true maximum outside the range);
//   ambiguous  another distinct local maximum reaches max_secondary of the main
//              peak's height above the CCF minimum (periodic signals);
//   weak       CS <= min_strength, or rho at the peak < min_coefficient;
//   non-positive delay   peak_lag <= 0 (reversed flow, or planes passed in the wrong order).
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <array>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "ect/analysis/window.hpp"
#include "ect/core/enum_names.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/geometry/sensor.hpp"

namespace ect::analysis {

enum class PeakFit { kParabolic, kGaussian };
inline constexpr std::array<std::pair<PeakFit, std::string_view>, 2> kPeakFitNames{{
    {PeakFit::kParabolic, "parabolic"},
    {PeakFit::kGaussian, "gaussian"},
}};
inline std::string to_string(PeakFit f) { return enum_to_string(kPeakFitNames, f); }
inline PeakFit peak_fit_from_string(std::string_view s) { return enum_from_string(kPeakFitNames, s, "peak_fit"); }

// Which CCF the peak is searched in.
enum class CcfKind { kRaw, kNormalised };
inline constexpr std::array<std::pair<CcfKind, std::string_view>, 2> kCcfKindNames{{
    {CcfKind::kRaw, "raw"},
    {CcfKind::kNormalised, "normalised"},
}};
inline std::string to_string(CcfKind k) { return enum_to_string(kCcfKindNames, k); }
inline CcfKind ccf_kind_from_string(std::string_view s) { return enum_from_string(kCcfKindNames, s, "peak_on"); }

// Spatial resolution of the correlation in addition to the plane average.
enum class CcfRegion { kPlane, kRing, kPixel };
inline constexpr std::array<std::pair<CcfRegion, std::string_view>, 3> kCcfRegionNames{{
    {CcfRegion::kPlane, "plane"},
    {CcfRegion::kRing, "ring"},
    {CcfRegion::kPixel, "pixel"},
}};
inline std::string to_string(CcfRegion r) { return enum_to_string(kCcfRegionNames, r); }
inline CcfRegion ccf_region_from_string(std::string_view s) {
  return enum_from_string(kCcfRegionNames, s, "region");
}

struct CcfOptions {
  int max_lag = 50;                        // [frames]; lags -max_lag..+max_lag
  CcfKind peak_on = CcfKind::kNormalised;  // CCF searched for the maximum
  PeakFit fit = PeakFit::kParabolic;
  double min_strength = 0.0;     // CS must exceed this
  double min_coefficient = 0.1;  // rho at the peak must reach this
  double max_secondary = 0.8;    // relative height of a secondary maximum that makes the peak ambiguous
  void validate() const;
};

struct CcfResult {
  Eigen::VectorXi lags;        // -max_lag..+max_lag [frames]
  Eigen::VectorXd raw;         // eq. 6.1 per lag
  Eigen::VectorXd normalised;  // rho per lag (all 0 if a signal is flat)
  long frames = 0;             // N, frames in the correlated window
  int peak_index = -1;         // index into lags of the integer maximum of the searched CCF
  double peak_lag = std::numeric_limits<double>::quiet_NaN();    // fitted peak [frames]
  double peak_value = std::numeric_limits<double>::quiet_NaN();  // fit value at peak_lag (searched CCF)
  PeakFit fit_used = PeakFit::kParabolic;  // gaussian falls back to parabolic for non-positive values
  double peak_coefficient = std::numeric_limits<double>::quiet_NaN();  // rho at the integer peak
  double raw_max = std::numeric_limits<double>::quiet_NaN();
  double raw_min = std::numeric_limits<double>::quiet_NaN();
  double strength = std::numeric_limits<double>::quiet_NaN();  // CS, eq. 6.2
  double delay_s = std::numeric_limits<double>::quiet_NaN();   // peak_lag / frame_rate
  double velocity_m_s = std::numeric_limits<double>::quiet_NaN();  // NaN unless valid
  bool valid = false;
  std::string flag;  // "" when valid, else "; "-joined reasons starting with the keywords above
};

// Cross-correlates two normalised-permittivity series of equal length N
// (f = 1 - x is formed inside). Throws OptionError if the lengths differ, or
// N <= 2 * max_lag, or frame_rate_hz / plane_spacing_m are not > 0; DataError
// for non-finite samples.
CcfResult cross_correlate(const Eigen::Ref<const Eigen::VectorXd>& lower_x,
                          const Eigen::Ref<const Eigen::VectorXd>& upper_x, double frame_rate_hz,
                          double plane_spacing_m, const CcfOptions& options);

struct VelocityOptions {
  CcfOptions ccf;
  FrameWindow window;
  NonFinitePolicy non_finite = NonFinitePolicy::kSkip;  // non-finite frames are bridged (window.hpp)
  long sliding_length = 0;  // frames per sliding window; 0 = whole window only
  long sliding_step = 0;    // frames between sliding-window starts; 0 = sliding_length / 2
  CcfRegion region = CcfRegion::kPlane;  // also correlate per ring / per pixel
  int ring_count = 14;      // rings for CcfRegion::kRing (see radial_profile.hpp)
  void validate() const;
};

struct SlidingCcf {
  long begin_frame = 0;  // tomogram frame indices [begin, end)
  long end_frame = 0;
  double centre_time_s = 0.0;
  CcfResult ccf;
};

struct VelocityAnalysis {
  std::string lower_plane, upper_plane;
  double plane_spacing_m = 0.0;
  double frame_rate_hz = 0.0;
  ResolvedWindow window;
  long non_finite_frames_lower = 0;  // bridged frames per plane
  long non_finite_frames_upper = 0;
  CcfResult overall;                 // plane averages over the whole window
  std::vector<SlidingCcf> sliding;
  long sliding_valid = 0;
  double sliding_median_velocity_m_s = std::numeric_limits<double>::quiet_NaN();  // over valid windows
  CcfRegion region = CcfRegion::kPlane;
  // kRing: one result per ring (centre first); kPixel: one per masked pixel.
  // region_ids holds the ring index or the flat pixel index of each entry.
  std::vector<CcfResult> regions;
  std::vector<int> region_ids;
};

// Velocity from the two planes of a tomogram. Throws DataError if the tomogram
// has fewer than two planes or lacks a named plane, OptionError for bad options,
// lower_plane == upper_plane, plane_spacing_m <= 0, or a bad window.
VelocityAnalysis twin_plane_velocity(const data::Tomogram& tomo, const std::string& lower_plane,
                                     const std::string& upper_plane, double plane_spacing_m,
                                     const VelocityOptions& options);

// z_upper - z_lower [m] from a sensor description; DataError for a missing plane.
double plane_spacing(const geometry::Sensor& sensor, const std::string& lower_plane, const std::string& upper_plane);

// JSON object of a correlation's scalars: valid, flag, frames, peak_lag_frames,
// delay_s, velocity_m_s, correlation_strength, peak_coefficient, raw_max,
// raw_min, fit (the CCF curves are in the charts' CSV). Non-finite numbers are null.
nlohmann::json to_json(const CcfResult& ccf);

// JSON object: lower_plane, upper_plane, plane_spacing_m, frame_rate_hz,
// window_frames [begin, end), non_finite_frames [lower, upper], overall (CcfResult),
// sliding_windows (count), sliding_valid, sliding_median_velocity_m_s, region;
// for region ring also rings (one CcfResult object per ring with its "ring" index),
// for region pixel the counts pixels and pixels_valid. Non-finite numbers are null.
nlohmann::json to_json(const VelocityAnalysis& velocity);

}  // namespace ect::analysis
