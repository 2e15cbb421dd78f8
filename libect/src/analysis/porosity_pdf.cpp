#include "ect/analysis/porosity_pdf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ect/core/error.hpp"
#include "ect/metrics/metrics.hpp"
#include "internal.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

void PdfOptions::validate() const {
  const std::string at = "pdf options";
  require(std::isfinite(bin_width) && bin_width > 0, at, "bin_width", bin_width, "> 0");
  require(std::isfinite(range_min), at, "range_min", range_min, "finite");
  require(std::isfinite(range_max) && range_max > range_min, at, "range_max", range_max,
          "> range_min = " + detail::to_text(range_min));
  require(max_bins >= 1, at, "max_bins", max_bins, ">= 1");
  require((range_max - range_min) / bin_width <= static_cast<double>(max_bins), at, "bin_width", bin_width,
          "(range_max - range_min) / bin_width <= max_bins = " + std::to_string(max_bins));
  require(std::isfinite(packed_porosity), at, "packed_porosity", packed_porosity, "finite");
}

Eigen::VectorXd PorosityPdf::centres() const {
  Eigen::VectorXd c(bin_count());
  for (int k = 0; k < bin_count(); ++k) c[k] = bin_centre(k);
  return c;
}

double PorosityPdf::integral() const { return density.sum() * bin_width; }

namespace {

// Nominal absolute bin range [i0, i1) of the options. A tiny tolerance keeps
// range edges that are multiples of w (0, 1.2 for w = 0.01) from moving a bin.
void nominal_range(const PdfOptions& o, long& i0, long& i1) {
  i0 = static_cast<long>(std::floor(o.range_min / o.bin_width + 1e-9));
  i1 = static_cast<long>(std::ceil(o.range_max / o.bin_width - 1e-9));
  if (i1 <= i0) i1 = i0 + 1;
}

}  // namespace

PdfAccumulator::PdfAccumulator(std::string plane, const PdfOptions& options, std::vector<int> pixels)
    : plane_(std::move(plane)), o_(options), pixels_(std::move(pixels)) {
  o_.validate();
  nominal_range(o_, i0_, i1_);
  // Bins [e0, e1) of an extended range satisfy e1 - e0 <= max_bins and contain
  // [i0, i1), hence lie inside [i1 - max_bins, i0 + max_bins): values beyond are
  // only ever counted as below/above the range.
  lo_bound_ = static_cast<double>(i1_) - static_cast<double>(o_.max_bins);
  hi_bound_ = static_cast<double>(i0_) + static_cast<double>(o_.max_bins);
  base_ = i0_;
  counts_.assign(static_cast<std::size_t>(i1_ - i0_), 0);
}

void PdfAccumulator::grow(long bin) {
  // At least double the kept span (amortised), never beyond the bounds.
  const long span = static_cast<long>(counts_.size());
  const long lo_b = static_cast<long>(lo_bound_), hi_b = static_cast<long>(hi_bound_);
  long lo = base_, hi = base_ + span;
  if (bin < lo) lo = std::max(lo_b, std::min(bin, lo - span));
  if (bin >= hi) hi = std::min(hi_b, std::max(bin + 1, hi + span));
  std::vector<std::int64_t> c(static_cast<std::size_t>(hi - lo), 0);
  std::copy(counts_.begin(), counts_.end(), c.begin() + (base_ - lo));
  counts_.swap(c);
  base_ = lo;
}

inline void PdfAccumulator::add_value(double v) {
  if (n_ == 0) {
    shift_ = v;  // shifted sums keep the variance accurate
    min_ = max_ = v;
  }
  ++n_;
  const double d = v - shift_;
  sum_ += d;
  sum2_ += d * d;
  min_ = std::min(min_, v);
  max_ = std::max(max_, v);
  above_one_ += (v > 1.0);
  below_packed_ += (v < o_.packed_porosity);
  const double q = std::floor(v / o_.bin_width);  // absolute bin: [i w, (i+1) w)
  if (q < lo_bound_) {
    ++far_below_;
  } else if (q >= hi_bound_) {
    ++far_above_;
  } else {
    const long b = static_cast<long>(q);
    if (b < base_ || b >= base_ + static_cast<long>(counts_.size())) grow(b);
    ++counts_[static_cast<std::size_t>(b - base_)];
  }
}

void PdfAccumulator::add(const Eigen::Ref<const Eigen::MatrixXf>& porosity, long first_frame) {
  if (first_frame_ < 0) first_frame_ = first_frame;
  for (Eigen::Index k = 0; k < porosity.cols(); ++k) {
    const float* col = porosity.col(k).data();
    ++frames_;
    if (!detail_analysis::frame_finite(col, pixels_)) {
      if (o_.non_finite == NonFinitePolicy::kError)
        throw DataError(detail_analysis::non_finite_message(plane_, first_frame + k, Quantity::kPorosity));
      continue;
    }
    ++frames_used_;
    for (int p : pixels_) add_value(col[p]);
  }
}

void PdfAccumulator::add_samples(std::span<const float> values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      throw DataError("pdf: sample " + std::to_string(i) + " = " + detail::to_text(values[i]) + " is not finite");
    add_value(values[i]);
  }
}

PorosityPdf PdfAccumulator::finish() const {
  if (frames_ > 0 && frames_used_ == 0) {
    const long b = std::max(0L, first_frame_);
    throw DataError("pdf of plane " + plane_ + ": all " + std::to_string(frames_) + " frames of window [" +
                    std::to_string(b) + ", " + std::to_string(b + frames_) + ") have non-finite porosity values");
  }
  PorosityPdf pdf;
  pdf.plane = plane_;
  pdf.bin_width = o_.bin_width;
  long lo = i0_, hi = i1_;
  if (o_.extend_range && n_ > 0) {
    const double w = o_.bin_width;
    const double e0 = std::min(static_cast<double>(i0_), std::floor(min_ / w));
    const double e1 = std::max(static_cast<double>(i1_), std::floor(max_ / w) + 1.0);
    if (e1 - e0 <= static_cast<double>(o_.max_bins)) {
      lo = static_cast<long>(e0);
      hi = static_cast<long>(e1);
    }
  }
  const long nb = hi - lo;
  pdf.lower_edge = static_cast<double>(lo) * o_.bin_width;
  pdf.counts.assign(static_cast<std::size_t>(nb), 0);
  pdf.below_range = far_below_;
  pdf.above_range = far_above_;
  for (std::size_t k = 0; k < counts_.size(); ++k) {
    const long b = base_ + static_cast<long>(k);
    if (b < lo)
      pdf.below_range += counts_[k];
    else if (b >= hi)
      pdf.above_range += counts_[k];
    else
      pdf.counts[static_cast<std::size_t>(b - lo)] = counts_[k];
  }
  pdf.total_count = n_;
  pdf.density.resize(nb);
  const double norm = n_ > 0 ? 1.0 / (static_cast<double>(n_) * o_.bin_width) : 0.0;
  for (long k = 0; k < nb; ++k) pdf.density[k] = static_cast<double>(pdf.counts[k]) * norm;
  if (n_ > 0) {
    const double n = static_cast<double>(n_);
    const double mean_d = sum_ / n;
    pdf.mean = shift_ + mean_d;
    pdf.variance = std::max(0.0, sum2_ / n - mean_d * mean_d);
    pdf.min_value = min_;
    pdf.max_value = max_;
    pdf.fraction_above_one = static_cast<double>(above_one_) / n;
    pdf.fraction_below_packed = static_cast<double>(below_packed_) / n;
  }
  pdf.frames_used = frames_used_;
  pdf.frames_skipped = frames_ - frames_used_;
  return pdf;
}

PorosityPdf porosity_pdf(const data::Tomogram& tomo, const std::string& plane, const PdfOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, options.window, "pdf of plane " + plane);
  PdfAccumulator acc(plane, options, masked_pixels(tomo));
  acc.add(pt.porosity.middleCols(w.begin, w.size()), w.begin);
  return acc.finish();
}

PorosityPdf porosity_pdf(std::span<const float> values, const PdfOptions& options) {
  options.validate();
  if (values.empty()) throw DataError("pdf: no samples");
  PdfAccumulator acc("", options, {});
  acc.add_samples(values);
  return acc.finish();
}

double pdf_l1_distance(const PorosityPdf& a, const PorosityPdf& b) {
  const double w = a.bin_width;
  require(std::abs(a.bin_width - b.bin_width) <= 1e-12 * w, "pdf_l1_distance", "bin_width", b.bin_width,
          "== first PDF's bin_width = " + detail::to_text(a.bin_width));
  const double ia = a.lower_edge / w, ib = b.lower_edge / w;
  require(std::abs(ia - std::round(ia)) < 1e-6 && std::abs(ib - std::round(ib)) < 1e-6, "pdf_l1_distance",
          "lower_edge", b.lower_edge, "a whole multiple of bin_width (aligned bins)");
  const long a0 = std::lround(ia), b0 = std::lround(ib);
  const long lo = std::min(a0, b0), hi = std::max(a0 + a.bin_count(), b0 + b.bin_count());
  if (hi == lo) return 0.0;  // two PDFs without bins
  // Both densities on the union of their bins (missing bins: density 0).
  Eigen::VectorXd pa = Eigen::VectorXd::Zero(hi - lo), pb = Eigen::VectorXd::Zero(hi - lo);
  pa.segment(a0 - lo, a.bin_count()) = a.density;
  pb.segment(b0 - lo, b.bin_count()) = b.density;
  // D_1 of densities times w = D_1 of the masses (metrics.hpp).
  return metrics::pdf_l1(pa, pb) * w;
}

nlohmann::json to_json(const PorosityPdf& p) {
  using detail_analysis::json_number;
  return {{"plane", p.plane},
          {"bin_width", json_number(p.bin_width)},
          {"lower_edge", json_number(p.lower_edge)},
          {"bins", p.bin_count()},
          {"total_count", p.total_count},
          {"below_range", p.below_range},
          {"above_range", p.above_range},
          {"mean_porosity", json_number(p.mean)},
          {"variance", json_number(p.variance)},
          {"min", json_number(p.min_value)},
          {"max", json_number(p.max_value)},
          {"fraction_above_one", json_number(p.fraction_above_one)},
          {"fraction_below_packed", json_number(p.fraction_below_packed)},
          {"frames_used", p.frames_used},
          {"frames_skipped", p.frames_skipped}};
}

}  // namespace ect::analysis
