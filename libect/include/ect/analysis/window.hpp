#pragma once
// Shared plumbing of the tomogram analyses (thesis section 6.3): frame windows,
// the non-finite-frame policy and plane-averaged time series.
//
// Conventions:
//  * A tomogram plane holds (n*n) x frames float matrices, ONE COLUMN PER FRAME,
//    flat pixel index p = row*n + col (see data/tomogram.hpp). Only pixels with
//    mask[p] != 0 enter any statistic.
//  * Windows are half-open frame ranges [begin, end) of the tomogram's frames.
//  * Plane average of a frame = unweighted mean over the masked pixels. All
//    pixels of the square grid have the same area, so this is the area average.
//  * A frame is "non-finite" for a quantity if any masked pixel of that
//    quantity is NaN or +-inf. Policy (NonFinitePolicy):
//      kSkip  : order-free statistics (PDF, radial profile, fluctuation) leave
//               the frame out; time series (cross-correlation, spectrum) keep
//               a uniform time axis by replacing the frame's plane average with
//               the linear interpolation between the nearest finite frames
//               (constant extrapolation at the ends). Every analysis reports
//               how many frames were skipped/bridged.
//      kError : throw ect::DataError naming plane and frame.
//    A window without any finite frame is always a DataError.
#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::analysis {

enum class NonFinitePolicy { kSkip, kError };
inline constexpr std::array<std::pair<NonFinitePolicy, std::string_view>, 2> kNonFinitePolicyNames{{
    {NonFinitePolicy::kSkip, "skip"},
    {NonFinitePolicy::kError, "error"},
}};
inline std::string to_string(NonFinitePolicy p) { return enum_to_string(kNonFinitePolicyNames, p); }
inline NonFinitePolicy non_finite_policy_from_string(std::string_view s) {
  return enum_from_string(kNonFinitePolicyNames, s, "non_finite");
}

// Which per-pixel quantity of a PlaneTomogram a series is made of.
enum class Quantity {
  kPorosity,      // gas fraction eps (PlaneTomogram::porosity)
  kPermittivity,  // normalised permittivity K_EN (PlaneTomogram::permittivity)
};
inline constexpr std::array<std::pair<Quantity, std::string_view>, 2> kQuantityNames{{
    {Quantity::kPorosity, "porosity"},
    {Quantity::kPermittivity, "permittivity"},
}};
inline std::string to_string(Quantity q) { return enum_to_string(kQuantityNames, q); }
inline Quantity quantity_from_string(std::string_view s) { return enum_from_string(kQuantityNames, s, "quantity"); }

// Half-open frame range [begin, end); end = -1 means "to the last frame".
struct FrameWindow {
  long begin = 0;
  long end = -1;
};

// A window checked against a tomogram: 0 <= begin < end <= frames.
struct ResolvedWindow {
  long begin = 0;
  long end = 0;
  long size() const { return end - begin; }
};

// Throws ect::DataError if the tomogram is inconsistent: mask size != n*n, no
// masked pixel, no planes, a plane whose matrices are not (n*n) x frames, planes
// with different frame counts, time_s neither empty nor one entry per frame, or
// frame_rate_hz <= 0.
void check_tomogram(const data::Tomogram& tomo, const std::string& where);

// Frames of the tomogram (columns of its first plane); 0 if it has no planes.
long frame_count(const data::Tomogram& tomo);

// Flat indices of the masked pixels, ascending.
std::vector<int> masked_pixels(const data::Tomogram& tomo);

// Time of frame k [s]: time_s[k] if the tomogram has a time axis, else k / frame_rate_hz.
double frame_time(const data::Tomogram& tomo, long k);

// Frames whose time t satisfies begin_s <= t < end_s. Throws ect::OptionError if
// begin_s >= end_s, or if no frame lies in the interval (message gives the
// tomogram's time range).
FrameWindow window_from_seconds(const data::Tomogram& tomo, double begin_s, double end_s);

// Checks `w` against the tomogram; throws ect::OptionError ("<where>: window.begin
// = 7000 violates < frames = 6000") for empty windows or windows beyond the recording.
ResolvedWindow resolve_window(const data::Tomogram& tomo, const FrameWindow& w, const std::string& where);
// Same against a frame count (a tomogram streamed from a data::TomogramSource).
ResolvedWindow resolve_window(long frames, const FrameWindow& w, const std::string& where);

// check_tomogram without the images: for the header of a data::TomogramSource
// with `frames` frames (time_s empty or one entry per frame).
void check_tomogram_header(const data::Tomogram& header, long frames, const std::string& where);

// Plane-averaged time series of one quantity over a window.
struct PlaneSeries {
  std::string plane;
  Quantity quantity = Quantity::kPermittivity;
  ResolvedWindow window;
  Eigen::VectorXd values;        // one plane average per frame of the window
  std::vector<unsigned char> finite;  // 1 if the frame had only finite masked pixels
  long non_finite_frames = 0;    // frames bridged by interpolation (policy kSkip)
};

// Plane average per frame (policy as described above: non-finite frames are
// bridged by linear interpolation, or an error).
PlaneSeries plane_series(const data::Tomogram& tomo, const std::string& plane, Quantity quantity,
                         const FrameWindow& window, NonFinitePolicy policy);

// Same, averaged over an arbitrary subset of pixels (e.g. one ring); `pixels`
// must be masked flat indices. Used for per-ring cross-correlation.
PlaneSeries region_series(const data::Tomogram& tomo, const std::string& plane, Quantity quantity,
                          const std::vector<int>& pixels, const FrameWindow& window, NonFinitePolicy policy);

// The plane (or region) average per frame, accumulated block by block over a
// window: region_series and plane_series are this over the whole window; streamed
// analyses feed it the blocks of a data::TomogramSource. Frames must be added in
// order without gaps; memory: one double and one flag per frame (reserved up
// front from expected_frames).
class SeriesAccumulator {
 public:
  // `pixels`: masked flat indices (OptionError if empty).
  SeriesAccumulator(std::string plane, Quantity quantity, std::vector<int> pixels, NonFinitePolicy policy,
                    long expected_frames = 0);
  // Frames first_frame .. first_frame + block.cols() - 1 of the quantity, (n*n) x frames.
  // Throws DataError at a non-finite frame under NonFinitePolicy::kError.
  void add(const Eigen::Ref<const Eigen::MatrixXf>& block, long first_frame);
  // The series with non-finite frames bridged; DataError if no frame was finite.
  PlaneSeries finish() const;

 private:
  std::string plane_;
  Quantity quantity_;
  std::vector<int> pixels_;
  NonFinitePolicy policy_;
  long first_ = -1;
  std::vector<double> values_;
  std::vector<unsigned char> finite_;
  long good_ = 0;
};

// The matrix of `quantity` of a plane.
const Eigen::MatrixXf& quantity_matrix(const data::PlaneTomogram& plane, Quantity quantity);

}  // namespace ect::analysis
