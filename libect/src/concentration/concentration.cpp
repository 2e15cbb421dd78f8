#include "ect/concentration/concentration.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "ect/core/error.hpp"

namespace ect::concentration {

namespace {

constexpr const char* kWhere = "concentration options";

// Moebius form (header): X = (1+g) y / (1 + g y), y = K_EN, g > -1/3. For y in [-L, 1 + L]
// the denominator is >= 1 - g L > 0 (g >= 0) or >= 1 + g (1 + L) > 0 (g < 0), validate().
inline double inverse_moebius(double y, double g) { return (1.0 + g) * y / (1.0 + g * y); }
inline double forward_moebius(double x, double g) { return x / (1.0 + g - g * x); }

double k_minus_one(double k_high, double k_low) { return (k_high - k_low) / k_low; }

struct Counts {
  long low = 0;
  long high = 0;
  long bad = 0;
  long limited = 0;
};

// Range of the policy: [lo, hi] = [0, 1] (clamp) or [-L, 1 + L] (extrapolate).
struct Range {
  double lo;
  double hi;
};

// Applies the range/NaN policy and the inversion to one value.
inline double convert_value(double k_en, double g, double alpha, Range r, bool porosity, Counts& c) {
  if (!std::isfinite(k_en)) {
    ++c.bad;
    return std::numeric_limits<double>::quiet_NaN();
  }
  // Out-of-range values are counted under both policies; under clamp lo = 0, hi = 1.
  if (k_en < 0.0) ++c.low;
  if (k_en > 1.0) ++c.high;
  if (k_en < r.lo) {
    if (r.lo < 0.0) ++c.limited;
    k_en = r.lo;
  } else if (k_en > r.hi) {
    if (r.hi > 1.0) ++c.limited;
    k_en = r.hi;
  }
  // Rounding can put (1+g)y/(1+gy) one ulp on the wrong side of 1; keep X <= 1 for y <= 1
  // (clamp result in [0, 1], round trip unchanged) and X >= 1 for y > 1 (monotone).
  const double x_raw = inverse_moebius(k_en, g);
  const double x = k_en <= 1.0 ? std::fmin(x_raw, 1.0) : std::fmax(x_raw, 1.0);
  return porosity ? 1.0 - alpha * x : x;
}

template <class In, class Out>
ConcentrationSummary convert_block(const In& in, Out& out, double g, double alpha, Range r,
                                   ConcentrationQuantity q) {
  using Scalar = typename Out::Scalar;
  const bool porosity = q == ConcentrationQuantity::kPorosity;
  Counts c;
  const Eigen::Index rows = in.rows();
  const Eigen::Index cols = in.cols();
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i)
      out(i, j) = static_cast<Scalar>(convert_value(static_cast<double>(in(i, j)), g, alpha, r, porosity, c));
  ConcentrationSummary s;
  s.values = static_cast<long>(rows * cols);
  s.clamped_low = c.low;
  s.clamped_high = c.high;
  s.non_finite = c.bad;
  s.limited = c.limited;
  return s;
}

void require_same_shape(Eigen::Index in_rows, Eigen::Index in_cols, Eigen::Index out_rows, Eigen::Index out_cols) {
  if (in_rows != out_rows || in_cols != out_cols)
    throw DataError("concentration conversion: output block is " + std::to_string(out_rows) + " x " +
                    std::to_string(out_cols) + ", input is " + std::to_string(in_rows) + " x " +
                    std::to_string(in_cols) + " (pixels x frames); the shapes must be equal");
}

void check_mixture_permittivities(double k_low, double k_high, bool strict, const char* where) {
  require(std::isfinite(k_low) && k_low > 0.0, where, "k_low", k_low, "finite and > 0");
  if (strict)
    require(std::isfinite(k_high) && k_high > k_low, where, "k_high", k_high,
            "finite and > k_low = " + detail::to_text(k_low));
  else
    require(std::isfinite(k_high) && k_high >= k_low, where, "k_high", k_high,
            "finite and >= k_low = " + detail::to_text(k_low));
}

}  // namespace

double packed_bed_permittivity(double particle_permittivity, double gas_permittivity, double packing_fraction) {
  require(std::isfinite(particle_permittivity) && particle_permittivity >= 1.0, "packed_bed_permittivity",
          "particle_permittivity", particle_permittivity, "finite and >= 1");
  require(std::isfinite(gas_permittivity) && gas_permittivity >= 1.0, "packed_bed_permittivity", "gas_permittivity",
          gas_permittivity, "finite and >= 1");
  require(packing_fraction > 0.0 && packing_fraction <= 1.0, "packed_bed_permittivity", "packing_fraction",
          packing_fraction, "0 < packing_fraction <= 1");
  return particle_permittivity * packing_fraction + gas_permittivity * (1.0 - packing_fraction);
}

double gas_solids_permittivity(double particle_permittivity, double gas_permittivity, double porosity) {
  require(std::isfinite(particle_permittivity) && particle_permittivity >= 1.0, "gas_solids_permittivity",
          "particle_permittivity", particle_permittivity, "finite and >= 1");
  require(std::isfinite(gas_permittivity) && gas_permittivity >= 1.0, "gas_solids_permittivity", "gas_permittivity",
          gas_permittivity, "finite and >= 1");
  require(std::isfinite(porosity) && porosity >= 0.0 && porosity <= 1.0, "gas_solids_permittivity", "porosity",
          porosity, "0 <= porosity <= 1");
  return particle_permittivity * (1.0 - porosity) + gas_permittivity * porosity;
}

void ConcentrationOptions::validate() const {
  require(packing_fraction > 0.0 && packing_fraction <= 1.0, kWhere, "packing_fraction", packing_fraction,
          "0 < packing_fraction <= 1");
  require(std::isfinite(k_low) && k_low > 0.0, kWhere, "k_low", k_low, "finite and > 0");
  require(std::isfinite(k_high), kWhere, "k_high", k_high, "finite");
  require(k_high > k_low, kWhere, "k_high", k_high,
          "k_high > k_low = " + detail::to_text(k_low) +
              " (packed bed must have the higher permittivity; K = k_high/k_low = 1 is degenerate)");
  require(std::isfinite(extrapolation_limit) && extrapolation_limit >= 0.0, kWhere, "extrapolation_limit",
          extrapolation_limit, "finite and >= 0");
  if (range_policy == RangePolicy::kExtrapolate) {
    // The inverse X = (1+g) y / (1 + g y) has its pole at y = -1/g (none for g = 0). It lies
    // outside [-L, 1 + L] iff the smallest denominator on that interval is positive:
    // 1 - g L for g >= 0, 1 + g (1 + L) for g < 0 (printed eq. 3.35). Test that exact
    // floating-point expression, the smallest denominator the converter evaluates.
    const double g = moebius_parameter(model, k_minus_one(k_high, k_low));
    const double min_denominator = g >= 0.0 ? 1.0 - g * extrapolation_limit : 1.0 + g * (1.0 + extrapolation_limit);
    if (!(min_denominator > 0.0)) {
      require(false, kWhere, "extrapolation_limit", extrapolation_limit,
              (g >= 0.0 ? "extrapolation_limit < 1/g = " + detail::to_text(1.0 / g)
                        : "extrapolation_limit < -1/g - 1 = " + detail::to_text(-1.0 / g - 1.0)) +
                  " (range_policy = extrapolate, model " +
                  to_string(model) + ", K = " + detail::to_text(ratio()) + ": the pole K_EN = -1/g = " +
                  detail::to_text(-1.0 / g) +
                  " of the inverse must lie outside [-extrapolation_limit, 1 + extrapolation_limit]); "
                  "use a smaller extrapolation_limit or range_policy = clamp");
    }
  }
}

double moebius_parameter(ConcentrationModel model, double k_minus_one) {
  switch (model) {
    case ConcentrationModel::kParallel:
      return 0.0;
    case ConcentrationModel::kSeries:
      return k_minus_one;
    case ConcentrationModel::kMaxwell:
      return k_minus_one / 3.0;
    case ConcentrationModel::kInvertedMaxwell:
      // (K-1)/(2K+1) with K = 1 + k_minus_one.
      return k_minus_one / (3.0 + 2.0 * k_minus_one);
    case ConcentrationModel::kInvertedMaxwellPrinted:
      // -(K-1)/(3K): eq. 3.35 as printed, X = (2K+1) y / (3K - (K-1) y) = (1+g) y / (1 + g y).
      return -k_minus_one / (3.0 + 3.0 * k_minus_one);
  }
  throw Error("internal: unknown concentration model");
}

double normalised_permittivity(ConcentrationModel model, double volume_fraction, double ratio) {
  return forward_moebius(volume_fraction, moebius_parameter(model, ratio - 1.0));
}

double volume_fraction(ConcentrationModel model, double normalised_permittivity, double ratio) {
  return inverse_moebius(normalised_permittivity, moebius_parameter(model, ratio - 1.0));
}

double mixture_permittivity(ConcentrationModel model, double volume_fraction, double k_low, double k_high) {
  check_mixture_permittivities(k_low, k_high, false, "mixture_permittivity");
  require(std::isfinite(volume_fraction) && volume_fraction >= 0.0 && volume_fraction <= 1.0,
          "mixture_permittivity", "volume_fraction", volume_fraction, "0 <= X <= 1");
  const double g = moebius_parameter(model, k_minus_one(k_high, k_low));
  // Written as K_L + (K_H - K_L) X / (1 + g - g X) in this order of operations, which the
  // simulator's phantom media have always used (bit-identical FD data).
  return k_low + (k_high - k_low) * volume_fraction / (1.0 + g - g * volume_fraction);
}

double mixture_volume_fraction(ConcentrationModel model, double mixture_permittivity, double k_low, double k_high) {
  check_mixture_permittivities(k_low, k_high, true, "mixture_volume_fraction");
  require(std::isfinite(mixture_permittivity) && mixture_permittivity >= k_low && mixture_permittivity <= k_high,
          "mixture_volume_fraction", "mixture_permittivity", mixture_permittivity,
          "k_low = " + detail::to_text(k_low) + " <= K_E <= k_high = " + detail::to_text(k_high));
  const double y = (mixture_permittivity - k_low) / (k_high - k_low);
  return inverse_moebius(y, moebius_parameter(model, k_minus_one(k_high, k_low)));
}

ConcentrationConverter::ConcentrationConverter(const ConcentrationOptions& options)
    : options_(options), g_(0.0), lo_(0.0), hi_(1.0) {
  options_.validate();
  g_ = concentration::moebius_parameter(options_.model, k_minus_one(options_.k_high, options_.k_low));
  if (options_.range_policy == RangePolicy::kExtrapolate) {
    lo_ = -options_.extrapolation_limit;
    hi_ = 1.0 + options_.extrapolation_limit;
  }
}

double ConcentrationConverter::volume_fraction(double k_en) const {
  Counts c;
  return convert_value(k_en, g_, options_.packing_fraction, Range{lo_, hi_}, false, c);
}

double ConcentrationConverter::porosity(double k_en) const {
  Counts c;
  return convert_value(k_en, g_, options_.packing_fraction, Range{lo_, hi_}, true, c);
}

double ConcentrationConverter::normalised_permittivity(double x) const {
  require(std::isfinite(x) && x >= 0.0 && x <= 1.0, "concentration forward model", "volume_fraction", x,
          "0 <= X <= 1");
  return std::fmin(forward_moebius(x, g_), 1.0);
}

ConcentrationSummary ConcentrationConverter::convert(Eigen::Ref<Eigen::MatrixXf> block,
                                                     ConcentrationQuantity quantity) const {
  return convert_block(block, block, g_, options_.packing_fraction, Range{lo_, hi_}, quantity);
}

ConcentrationSummary ConcentrationConverter::convert(Eigen::Ref<Eigen::MatrixXd> block,
                                                     ConcentrationQuantity quantity) const {
  return convert_block(block, block, g_, options_.packing_fraction, Range{lo_, hi_}, quantity);
}

ConcentrationSummary ConcentrationConverter::convert(const Eigen::Ref<const Eigen::MatrixXf>& in,
                                                     Eigen::Ref<Eigen::MatrixXf> out,
                                                     ConcentrationQuantity quantity) const {
  require_same_shape(in.rows(), in.cols(), out.rows(), out.cols());
  return convert_block(in, out, g_, options_.packing_fraction, Range{lo_, hi_}, quantity);
}

ConcentrationSummary ConcentrationConverter::convert(const Eigen::Ref<const Eigen::MatrixXd>& in,
                                                     Eigen::Ref<Eigen::MatrixXd> out,
                                                     ConcentrationQuantity quantity) const {
  require_same_shape(in.rows(), in.cols(), out.rows(), out.cols());
  return convert_block(in, out, g_, options_.packing_fraction, Range{lo_, hi_}, quantity);
}

}  // namespace ect::concentration
