#pragma once
// Porosity probability density function (thesis section 6.3.1, Fig. 6.9/6.10):
// a histogram of the porosity of all masked pixels over all frames of a window
// of one plane, bin width 0.01, normalised as a density.
//
//   density_k = count_k / (N_total * w),   bin k = [lower_edge + k w, lower_edge + (k+1) w)
//
// so that sum_k density_k * w = (values inside the bin range) / N_total, which is
// exactly 1 when the range covers all values (extend_range, the default).
// Bin edges are whole multiples of w (lower_edge = i*w for an integer i), so
// PDFs made with the same w share bins and can be compared bin by bin.
//
// Unphysical values are kept, not clipped: porosities above 1 (the thesis
// reports about 8% above 1 at high pressure) and below the packed-bed porosity
// (1 - packing fraction) are histogrammed and their fractions reported.
// Frames with a non-finite masked pixel follow NonFinitePolicy (window.hpp).
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ect/analysis/window.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::analysis {

struct PdfOptions {
  double bin_width = 0.01;   // porosity bin width [-]
  double range_min = 0.0;    // left edge of the nominal range (rounded down to a multiple of bin_width)
  double range_max = 1.2;    // right edge of the nominal range (rounded up to a multiple of bin_width)
  // Grow the range by whole bins so that every finite value falls in a bin.
  // If false, values outside [range_min, range_max) are counted in
  // below_range/above_range and the density integrates to the in-range fraction.
  bool extend_range = true;
  long max_bins = 100000;    // cap on the extended range; values beyond it are counted as out of range
  double packed_porosity = 0.4;  // porosity of the packed bed (1 - packing fraction), for fraction_below_packed
  FrameWindow window;
  NonFinitePolicy non_finite = NonFinitePolicy::kSkip;

  void validate() const;  // throws ect::OptionError naming the field
};

struct PorosityPdf {
  std::string plane;
  double bin_width = 0.01;
  double lower_edge = 0.0;          // left edge of bin 0
  std::vector<std::int64_t> counts;  // per bin
  Eigen::VectorXd density;           // per bin [1/unit of porosity]
  std::int64_t total_count = 0;      // finite values histogrammed or counted out of range
  std::int64_t below_range = 0;      // values < lower_edge (only if the range was not extended to them)
  std::int64_t above_range = 0;      // values >= upper edge
  double fraction_above_one = 0.0;   // fraction of values > 1 (unphysical porosity)
  double fraction_below_packed = 0.0;  // fraction of values < packed_porosity
  double mean = 0.0;                 // mean porosity = average gas fraction of the window
  double variance = 0.0;             // population variance of the values
  double min_value = 0.0;
  double max_value = 0.0;
  long frames_used = 0;
  long frames_skipped = 0;           // frames with a non-finite masked pixel

  int bin_count() const { return static_cast<int>(counts.size()); }
  double upper_edge() const { return lower_edge + bin_width * bin_count(); }
  double bin_centre(int k) const { return lower_edge + (k + 0.5) * bin_width; }
  Eigen::VectorXd centres() const;
  // sum_k density_k * bin_width (1 when the range covers all values).
  double integral() const;
};

// The PDF accumulated block by block (one pass: the histogram is kept on absolute
// bins i*w and cut to the final range at finish(), which is what the two-pass
// build over min/max gives; the same counts and, the values being added in the
// same order, the same moments to the bit). porosity_pdf(tomo, ...) is this over
// the whole window; streamed analyses feed it the blocks of a data::TomogramSource.
// Memory: the bins between the smallest and largest value (at most about
// 2 max_bins + the nominal range), grown when a new extreme arrives.
class PdfAccumulator {
 public:
  // `pixels`: the masked flat indices (ascending). Validates the options.
  PdfAccumulator(std::string plane, const PdfOptions& options, std::vector<int> pixels);
  // Frames first_frame .. first_frame + porosity.cols() - 1, (n*n) x frames, in
  // order without gaps. Frames with a non-finite masked pixel are skipped, or a
  // DataError under NonFinitePolicy::kError (options.window is not used here).
  void add(const Eigen::Ref<const Eigen::MatrixXf>& porosity, long first_frame);
  // Samples that are all finite (DataError naming the first that is not).
  void add_samples(std::span<const float> values);
  // DataError if frames were added and none was finite.
  PorosityPdf finish() const;

 private:
  void add_value(double v);
  void grow(long bin);

  std::string plane_;
  PdfOptions o_;
  std::vector<int> pixels_;
  long i0_ = 0, i1_ = 0;        // nominal absolute bin range [i0, i1)
  double lo_bound_ = 0.0, hi_bound_ = 0.0;  // absolute bins kept: [i1 - max_bins, i0 + max_bins)
  long base_ = 0;               // absolute bin of counts_[0]
  std::vector<std::int64_t> counts_;
  std::int64_t far_below_ = 0, far_above_ = 0;  // values outside the kept bins
  // Shifted moments (shift = first value) for an accurate variance.
  std::int64_t n_ = 0;
  double shift_ = 0.0, sum_ = 0.0, sum2_ = 0.0, min_ = 0.0, max_ = 0.0;
  std::int64_t above_one_ = 0, below_packed_ = 0;
  long first_frame_ = -1, frames_ = 0, frames_used_ = 0;
};

// PDF of the porosity of one plane of a tomogram over options.window.
// Throws OptionError for bad options/windows, DataError for inconsistent data,
// non-finite frames under kError, or a window without any finite frame.
PorosityPdf porosity_pdf(const data::Tomogram& tomo, const std::string& plane, const PdfOptions& options);

// PDF of an arbitrary set of samples (e.g. DPM/TFM cell porosities). Non-finite
// samples are not allowed (DataError); options.window/non_finite are ignored.
PorosityPdf porosity_pdf(std::span<const float> values, const PdfOptions& options);

// L1 distance  D = sum_k |p_k - q_k| * w  in [0, 2] between two densities on the
// union of their bins (missing bins count as density 0). Both PDFs must have the
// same bin width and aligned edges (OptionError otherwise). 0 = identical,
// 2 = disjoint supports.
double pdf_l1_distance(const PorosityPdf& a, const PorosityPdf& b);

// JSON object of a PDF's scalar fields (the bins are in the chart's CSV):
// plane, bin_width, lower_edge, bins, total_count, below_range, above_range,
// mean_porosity, variance, min, max, fraction_above_one, fraction_below_packed,
// frames_used, frames_skipped. Non-finite numbers are null.
nlohmann::json to_json(const PorosityPdf& pdf);

}  // namespace ect::analysis
