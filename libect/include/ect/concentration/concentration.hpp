#pragma once
// Concentration models: normalised permittivity K_EN <-> volume fraction X of the
// packed-bed material, thesis section 3.5 (eqs. 3.25-3.35), and porosity.
//
// Conventions
//  * K_H = permittivity of the PACKED BED (thesis eq. 3.25:
//    K_H = eps_p * alpha + eps_gas * (1 - alpha)), K_L = permittivity of the gas,
//    both relative (dimensionless); K = K_H / K_L > 1.
//  * K_EN = (K_E - K_L) / (K_H - K_L) is the normalised mixture permittivity
//    (what a reconstruction of normalised capacitances produces), X in [0, 1] the
//    volume fraction of packed-bed ("emulsion") material, normalised so that the
//    packed bed is X = 1. Porosity (gas fraction) is eps = 1 - alpha * X, alpha =
//    solids fraction of the packed bed.
//
// Models (derivations in docs/concentration.md):
//  parallel          K_E = X K_H + (1-X) K_L                      K_EN = X               (3.26-3.28)
//  series            1/K_E = X/K_H + (1-X)/K_L                    K_EN = X / (K - (K-1) X)  (3.29-3.32)
//  maxwell           Maxwell-Garnett, spheres of packed-bed material in gas:
//                    K_EN = 3X / (2 + K + X (1-K)),  X = K_EN (2+K) / (3 + K_EN (K-1))   (3.33, 3.34)
//  inverted-maxwell  Maxwell-Garnett, gas bubbles in packed-bed material (phases swapped):
//                    K_EN = (2K+1) X / (3K - (K-1) X),  X = 3K K_EN / (2K + 1 + (K-1) K_EN)
//                    NOTE: thesis eq. 3.35 is this FORWARD relation with X and K_EN
//                    interchanged (eq. 3.34 with K -> 1/K); it would put K_EN above the
//                    parallel (Wiener) bound, so it is not used. See docs/concentration.md.
//
// All four are one Moebius family with a single parameter g >= 0 (K > 1):
//    X = (1+g) K_EN / (1 + g K_EN),        K_EN = X / (1 + g - g X),
//    g = 0 (parallel), K-1 (series), (K-1)/3 (maxwell), (K-1)/(2K+1) (inverted-maxwell).
// For K_EN, X in [0, 1] every denominator is >= 1, so no division is ill-conditioned,
// also for K -> 1 (where every model tends to parallel); K - 1 is computed as
// (K_H - K_L) / K_L to keep its relative precision.
#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"

namespace ect::concentration {

enum class ConcentrationModel { kParallel, kSeries, kMaxwell, kInvertedMaxwell };
inline constexpr std::array<std::pair<ConcentrationModel, std::string_view>, 4> kConcentrationModelNames{{
    {ConcentrationModel::kParallel, "parallel"},
    {ConcentrationModel::kSeries, "series"},
    {ConcentrationModel::kMaxwell, "maxwell"},
    {ConcentrationModel::kInvertedMaxwell, "inverted-maxwell"},
}};
inline std::string to_string(ConcentrationModel m) { return enum_to_string(kConcentrationModelNames, m); }
inline ConcentrationModel concentration_model_from_string(std::string_view s) {
  return enum_from_string(kConcentrationModelNames, s, "model");
}

// What a batch conversion writes.
enum class ConcentrationQuantity { kVolumeFraction, kPorosity };
inline constexpr std::array<std::pair<ConcentrationQuantity, std::string_view>, 2> kConcentrationQuantityNames{{
    {ConcentrationQuantity::kVolumeFraction, "volume-fraction"},
    {ConcentrationQuantity::kPorosity, "porosity"},
}};
inline std::string to_string(ConcentrationQuantity q) { return enum_to_string(kConcentrationQuantityNames, q); }
inline ConcentrationQuantity concentration_quantity_from_string(std::string_view s) {
  return enum_from_string(kConcentrationQuantityNames, s, "quantity");
}

// Thesis eq. 3.25 (parallel mixing of particles and gas in the packed bed):
//   K_H = eps_particle * alpha + eps_gas * (1 - alpha).
double packed_bed_permittivity(double particle_permittivity, double gas_permittivity, double packing_fraction);

struct ConcentrationOptions {
  ConcentrationModel model = ConcentrationModel::kInvertedMaxwell;  // thesis choice (section 3.6)
  double packing_fraction = 0.6;  // alpha, solids fraction of the packed bed, in (0, 1]
  double k_high = 1.750224;       // K_H, packed bed; default LLDPE 2.25 in gas 1.00056, alpha 0.6
  double k_low = 1.00056;         // K_L, gas (thesis Table 3.1, 1 bar)

  double ratio() const { return k_high / k_low; }  // K
  // Throws OptionError: finite values, 0 < packing_fraction <= 1, k_low > 0, k_high > k_low
  // (so K > 1; K == 1 makes the normalisation K_H - K_L meaningless).
  void validate() const;
};

// Moebius parameter g of a model for ratio K = 1 + k_minus_one (see top of file).
double moebius_parameter(ConcentrationModel model, double k_minus_one);

// Scalar model relations without any range policy. Precondition: K > 1 and the
// argument in [0, 1] (outside it the denominators may vanish); use
// ConcentrationConverter for measured data.
double normalised_permittivity(ConcentrationModel model, double volume_fraction, double ratio);  // X -> K_EN
double volume_fraction(ConcentrationModel model, double normalised_permittivity, double ratio);  // K_EN -> X

// Outcome of a batch conversion.
struct ConcentrationSummary {
  long values = 0;        // values converted (including the ones counted below)
  long clamped_low = 0;   // finite K_EN < 0, converted as K_EN = 0
  long clamped_high = 0;  // finite K_EN > 1, converted as K_EN = 1
  long non_finite = 0;    // NaN or +-inf input, written as NaN
  long clamped() const { return clamped_low + clamped_high; }
};

// K_EN -> X or porosity with one documented out-of-range policy:
//   finite K_EN is clamped to [0, 1] before inversion (counted as clamped_low/high),
//   non-finite K_EN (NaN, +-inf) gives NaN (counted as non_finite).
// Hence every finite input gives X in [0, 1] and porosity in [1 - alpha, 1].
class ConcentrationConverter {
 public:
  explicit ConcentrationConverter(const ConcentrationOptions& options);  // validates

  const ConcentrationOptions& options() const { return options_; }
  double moebius_parameter() const { return g_; }

  // Single values with the policy above (no counting).
  double volume_fraction(double k_en) const;
  double porosity(double k_en) const;
  // Forward X -> K_EN; X outside [0, 1] or non-finite throws OptionError.
  double normalised_permittivity(double x) const;

  // Block of K_EN (pixels x frames, any shape) converted in place.
  ConcentrationSummary convert(Eigen::Ref<Eigen::MatrixXf> block, ConcentrationQuantity quantity) const;
  ConcentrationSummary convert(Eigen::Ref<Eigen::MatrixXd> block, ConcentrationQuantity quantity) const;
  // Into `out`, which must already have the shape of `in` (DataError otherwise); no allocation.
  ConcentrationSummary convert(const Eigen::Ref<const Eigen::MatrixXf>& in, Eigen::Ref<Eigen::MatrixXf> out,
                               ConcentrationQuantity quantity) const;
  ConcentrationSummary convert(const Eigen::Ref<const Eigen::MatrixXd>& in, Eigen::Ref<Eigen::MatrixXd> out,
                               ConcentrationQuantity quantity) const;

 private:
  ConcentrationOptions options_;
  double g_;
};

}  // namespace ect::concentration
