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

// Absolute bin index of value v for width w: bins are [i w, (i+1) w).
inline long absolute_bin(double v, double w) { return static_cast<long>(std::floor(v / w)); }

// Nominal absolute bin range [i0, i1) of the options. A tiny tolerance keeps
// range edges that are multiples of w (0, 1.2 for w = 0.01) from moving a bin.
void nominal_range(const PdfOptions& o, long& i0, long& i1) {
  i0 = static_cast<long>(std::floor(o.range_min / o.bin_width + 1e-9));
  i1 = static_cast<long>(std::ceil(o.range_max / o.bin_width - 1e-9));
  if (i1 <= i0) i1 = i0 + 1;
}

// First pass statistics over all finite values.
struct Moments {
  std::int64_t n = 0;
  double shift = 0.0, sum = 0.0, sum2 = 0.0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  std::int64_t above_one = 0, below_packed = 0;
  void add(double v, double packed) {
    if (n == 0) shift = v;  // shifted sums keep the variance accurate
    ++n;
    const double d = v - shift;
    sum += d;
    sum2 += d * d;
    min = std::min(min, v);
    max = std::max(max, v);
    above_one += (v > 1.0);
    below_packed += (v < packed);
  }
};

// Builds the PDF given a callable for_each(f) that calls f(value) for every sample.
template <class ForEach>
PorosityPdf build_pdf(const PdfOptions& o, const Moments& m, ForEach&& for_each) {
  PorosityPdf pdf;
  pdf.bin_width = o.bin_width;
  long i0 = 0, i1 = 0;
  nominal_range(o, i0, i1);
  if (o.extend_range && m.n > 0) {
    const long e0 = std::min(i0, absolute_bin(m.min, o.bin_width));
    const long e1 = std::max(i1, absolute_bin(m.max, o.bin_width) + 1);
    if (e1 - e0 <= o.max_bins) {
      i0 = e0;
      i1 = e1;
    }
  }
  const long nb = i1 - i0;
  pdf.lower_edge = static_cast<double>(i0) * o.bin_width;
  pdf.counts.assign(nb, 0);
  for_each([&](double v) {
    const long b = absolute_bin(v, o.bin_width) - i0;
    if (b < 0)
      ++pdf.below_range;
    else if (b >= nb)
      ++pdf.above_range;
    else
      ++pdf.counts[b];
  });
  pdf.total_count = m.n;
  pdf.density.resize(nb);
  const double norm = m.n > 0 ? 1.0 / (static_cast<double>(m.n) * o.bin_width) : 0.0;
  for (long k = 0; k < nb; ++k) pdf.density[k] = static_cast<double>(pdf.counts[k]) * norm;
  if (m.n > 0) {
    const double n = static_cast<double>(m.n);
    const double mean_d = m.sum / n;
    pdf.mean = m.shift + mean_d;
    pdf.variance = std::max(0.0, m.sum2 / n - mean_d * mean_d);
    pdf.min_value = m.min;
    pdf.max_value = m.max;
    pdf.fraction_above_one = static_cast<double>(m.above_one) / n;
    pdf.fraction_below_packed = static_cast<double>(m.below_packed) / n;
  }
  return pdf;
}

}  // namespace

PorosityPdf porosity_pdf(const data::Tomogram& tomo, const std::string& plane, const PdfOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, options.window, "pdf of plane " + plane);
  const std::vector<int> pixels = masked_pixels(tomo);
  const Eigen::MatrixXf& m = pt.porosity;

  // Pass 1: finiteness per frame and moments of the finite frames.
  std::vector<long> good;
  good.reserve(w.size());
  Moments mom;
  for (long f = w.begin; f < w.end; ++f) {
    const float* col = m.col(f).data();
    if (!detail_analysis::frame_finite(col, pixels)) {
      if (options.non_finite == NonFinitePolicy::kError)
        throw DataError(detail_analysis::non_finite_message(plane, f, Quantity::kPorosity));
      continue;
    }
    good.push_back(f);
    for (int p : pixels) mom.add(col[p], options.packed_porosity);
  }
  if (good.empty())
    throw DataError("pdf of plane " + plane + ": all " + std::to_string(w.size()) + " frames of window [" +
                    std::to_string(w.begin) + ", " + std::to_string(w.end) + ") have non-finite porosity values");
  // Pass 2: histogram.
  PorosityPdf pdf = build_pdf(options, mom, [&](auto&& add) {
    for (long f : good) {
      const float* col = m.col(f).data();
      for (int p : pixels) add(col[p]);
    }
  });
  pdf.plane = plane;
  pdf.frames_used = static_cast<long>(good.size());
  pdf.frames_skipped = w.size() - pdf.frames_used;
  return pdf;
}

PorosityPdf porosity_pdf(std::span<const float> values, const PdfOptions& options) {
  options.validate();
  if (values.empty()) throw DataError("pdf: no samples");
  Moments mom;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      throw DataError("pdf: sample " + std::to_string(i) + " = " + detail::to_text(values[i]) + " is not finite");
    mom.add(values[i], options.packed_porosity);
  }
  PorosityPdf pdf = build_pdf(options, mom, [&](auto&& add) {
    for (float v : values) add(v);
  });
  pdf.plane = "";
  return pdf;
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
