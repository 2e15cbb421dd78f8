#include "ect/concentration/concentration.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "ect/core/error.hpp"

namespace ect::concentration {

namespace {

constexpr const char* kWhere = "concentration options";

// Moebius form (header): X = (1+g) y / (1 + g y), y = K_EN in [0, 1], g >= 0.
inline double inverse_moebius(double y, double g) { return (1.0 + g) * y / (1.0 + g * y); }
inline double forward_moebius(double x, double g) { return x / (1.0 + g - g * x); }

struct Counts {
  long low = 0;
  long high = 0;
  long bad = 0;
};

// Applies the clamp/NaN policy and the inversion to one value.
inline double convert_value(double k_en, double g, double alpha, bool porosity, Counts& c) {
  if (!std::isfinite(k_en)) {
    ++c.bad;
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (k_en < 0.0) {
    ++c.low;
    k_en = 0.0;
  } else if (k_en > 1.0) {
    ++c.high;
    k_en = 1.0;
  }
  // Rounding can put (1+g)y/(1+gy) one ulp above 1; keep X inside [0, 1].
  double x = std::fmin(inverse_moebius(k_en, g), 1.0);
  return porosity ? 1.0 - alpha * x : x;
}

template <class In, class Out>
ConcentrationSummary convert_block(const In& in, Out& out, double g, double alpha, ConcentrationQuantity q) {
  using Scalar = typename Out::Scalar;
  const bool porosity = q == ConcentrationQuantity::kPorosity;
  Counts c;
  const Eigen::Index rows = in.rows();
  const Eigen::Index cols = in.cols();
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i)
      out(i, j) = static_cast<Scalar>(convert_value(static_cast<double>(in(i, j)), g, alpha, porosity, c));
  ConcentrationSummary s;
  s.values = static_cast<long>(rows * cols);
  s.clamped_low = c.low;
  s.clamped_high = c.high;
  s.non_finite = c.bad;
  return s;
}

void require_same_shape(Eigen::Index in_rows, Eigen::Index in_cols, Eigen::Index out_rows, Eigen::Index out_cols) {
  if (in_rows != out_rows || in_cols != out_cols)
    throw DataError("concentration conversion: output block is " + std::to_string(out_rows) + " x " +
                    std::to_string(out_cols) + ", input is " + std::to_string(in_rows) + " x " +
                    std::to_string(in_cols) + " (pixels x frames); the shapes must be equal");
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

void ConcentrationOptions::validate() const {
  require(packing_fraction > 0.0 && packing_fraction <= 1.0, kWhere, "packing_fraction", packing_fraction,
          "0 < packing_fraction <= 1");
  require(std::isfinite(k_low) && k_low > 0.0, kWhere, "k_low", k_low, "finite and > 0");
  require(std::isfinite(k_high), kWhere, "k_high", k_high, "finite");
  require(k_high > k_low, kWhere, "k_high", k_high,
          "k_high > k_low = " + detail::to_text(k_low) +
              " (packed bed must have the higher permittivity; K = k_high/k_low = 1 is degenerate)");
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
  }
  throw Error("internal: unknown concentration model");
}

double normalised_permittivity(ConcentrationModel model, double volume_fraction, double ratio) {
  return forward_moebius(volume_fraction, moebius_parameter(model, ratio - 1.0));
}

double volume_fraction(ConcentrationModel model, double normalised_permittivity, double ratio) {
  return inverse_moebius(normalised_permittivity, moebius_parameter(model, ratio - 1.0));
}

ConcentrationConverter::ConcentrationConverter(const ConcentrationOptions& options) : options_(options), g_(0.0) {
  options_.validate();
  g_ = concentration::moebius_parameter(options_.model, (options_.k_high - options_.k_low) / options_.k_low);
}

double ConcentrationConverter::volume_fraction(double k_en) const {
  Counts c;
  return convert_value(k_en, g_, options_.packing_fraction, false, c);
}

double ConcentrationConverter::porosity(double k_en) const {
  Counts c;
  return convert_value(k_en, g_, options_.packing_fraction, true, c);
}

double ConcentrationConverter::normalised_permittivity(double x) const {
  require(std::isfinite(x) && x >= 0.0 && x <= 1.0, "concentration forward model", "volume_fraction", x,
          "0 <= X <= 1");
  return std::fmin(forward_moebius(x, g_), 1.0);
}

ConcentrationSummary ConcentrationConverter::convert(Eigen::Ref<Eigen::MatrixXf> block,
                                                     ConcentrationQuantity quantity) const {
  return convert_block(block, block, g_, options_.packing_fraction, quantity);
}

ConcentrationSummary ConcentrationConverter::convert(Eigen::Ref<Eigen::MatrixXd> block,
                                                     ConcentrationQuantity quantity) const {
  return convert_block(block, block, g_, options_.packing_fraction, quantity);
}

ConcentrationSummary ConcentrationConverter::convert(const Eigen::Ref<const Eigen::MatrixXf>& in,
                                                     Eigen::Ref<Eigen::MatrixXf> out,
                                                     ConcentrationQuantity quantity) const {
  require_same_shape(in.rows(), in.cols(), out.rows(), out.cols());
  return convert_block(in, out, g_, options_.packing_fraction, quantity);
}

ConcentrationSummary ConcentrationConverter::convert(const Eigen::Ref<const Eigen::MatrixXd>& in,
                                                     Eigen::Ref<Eigen::MatrixXd> out,
                                                     ConcentrationQuantity quantity) const {
  require_same_shape(in.rows(), in.cols(), out.rows(), out.cols());
  return convert_block(in, out, g_, options_.packing_fraction, quantity);
}

}  // namespace ect::concentration
