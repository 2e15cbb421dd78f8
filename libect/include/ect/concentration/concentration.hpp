#pragma once
// Concentration models: normalised permittivity K_EN <-> volume fraction X of the
// packed-bed material, thesis section 3.5 (eqs. 3.25-3.35), and porosity. The same
// relations, written for absolute permittivities, are the MIXING RULES of the simulator
// (mixture_permittivity: X -> K_E), so forward model and inverse are one implementation.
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
//                    (the default; thesis section 3.6 chooses the inverted Maxwell model)
//  inverted-maxwell-printed
//                    thesis eq. 3.35 AS PRINTED: X = (2K+1) K_EN / (3K - (K-1) K_EN), which is
//                    the inverted-maxwell FORWARD relation with X and K_EN interchanged (eq. 3.34
//                    with K -> 1/K, phases not swapped). It puts K_EN above the parallel (Wiener)
//                    bound, so it is no two-phase mixing law; it is offered only to reproduce the
//                    thesis porosities and measure the difference (docs/concentration.md: for
//                    LLDPE it gives porosities higher by 0.017 at K_EN = 0.9, 0.046 at 0.5).
//
// All five are one Moebius family with a single parameter g (K > 1):
//    X = (1+g) K_EN / (1 + g K_EN),        K_EN = X / (1 + g - g X),
//    g = 0 (parallel), K-1 (series), (K-1)/3 (maxwell), (K-1)/(2K+1) (inverted-maxwell),
//    -(K-1)/(3K) (inverted-maxwell-printed, the only g < 0; -1/3 < g < 0).
// For K_EN, X in [0, 1] every denominator is >= min(1, 1 + g) > 2/3, so no division is
// ill-conditioned, also for K -> 1 (where every model tends to parallel); K - 1 is computed
// as (K_H - K_L) / K_L to keep its relative precision.
#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"
#include "ect/core/gas_reference.hpp"

namespace ect::concentration {

enum class ConcentrationModel { kParallel, kSeries, kMaxwell, kInvertedMaxwell, kInvertedMaxwellPrinted };
// The four models derived from a two-phase mixing law, in order of increasing K_E at
// fixed X (series <= maxwell <= inverted-maxwell <= parallel). Loops over "the models"
// (studies, simulator mixing rules) iterate over this list; the printed thesis form is
// not in it because it is no mixing law.
inline constexpr std::array<std::pair<ConcentrationModel, std::string_view>, 4> kConcentrationModelNames{{
    {ConcentrationModel::kParallel, "parallel"},
    {ConcentrationModel::kSeries, "series"},
    {ConcentrationModel::kMaxwell, "maxwell"},
    {ConcentrationModel::kInvertedMaxwell, "inverted-maxwell"},
}};
// Every model with its name (CLI and files): the four above and the printed eq. 3.35.
inline constexpr std::array<std::pair<ConcentrationModel, std::string_view>, 5> kAllConcentrationModelNames{{
    {ConcentrationModel::kParallel, "parallel"},
    {ConcentrationModel::kSeries, "series"},
    {ConcentrationModel::kMaxwell, "maxwell"},
    {ConcentrationModel::kInvertedMaxwell, "inverted-maxwell"},
    {ConcentrationModel::kInvertedMaxwellPrinted, "inverted-maxwell-printed"},
}};
inline std::string to_string(ConcentrationModel m) { return enum_to_string(kAllConcentrationModelNames, m); }
inline ConcentrationModel concentration_model_from_string(std::string_view s) {
  return enum_from_string(kAllConcentrationModelNames, s, "model");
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

// What the converter does with a finite K_EN outside [0, 1] (measurement noise, smoothing
// of the reconstruction; thesis section 6.3.1 reports ~8% of the porosity PDF above 1).
//  clamp        K_EN is clamped to [0, 1] first: X in [0, 1], porosity in [1 - alpha, 1].
//  extrapolate  the model formula is applied to K_EN as is (analytic continuation of the
//               Moebius map), guarded by clamping K_EN to [-limit, 1 + limit] so that the pole
//               K_EN = -1/g is never reached. Porosity may exceed 1 (K_EN < 0) or fall below
//               1 - alpha (K_EN > 1); that keeps the PDFs comparable with the thesis.
enum class RangePolicy { kClamp, kExtrapolate };
inline constexpr std::array<std::pair<RangePolicy, std::string_view>, 2> kRangePolicyNames{{
    {RangePolicy::kClamp, "clamp"},
    {RangePolicy::kExtrapolate, "extrapolate"},
}};
inline std::string to_string(RangePolicy p) { return enum_to_string(kRangePolicyNames, p); }
inline RangePolicy range_policy_from_string(std::string_view s) {
  return enum_from_string(kRangePolicyNames, s, "range_policy");
}

// Thesis eq. 3.25 (parallel mixing of particles and gas in the packed bed):
//   K_H = eps_particle * alpha + eps_gas * (1 - alpha).
double packed_bed_permittivity(double particle_permittivity, double gas_permittivity, double packing_fraction);
// The same parallel mixing of particles and gas for a given GAS fraction (porosity) eps,
// e.g. an emulsion looser than the packed bed:
//   K = eps_particle * (1 - eps) + eps_gas * eps.
// Throws OptionError unless both permittivities are finite and >= 1 and 0 <= eps <= 1.
double gas_solids_permittivity(double particle_permittivity, double gas_permittivity, double porosity);

struct ConcentrationOptions {
  ConcentrationModel model = ConcentrationModel::kInvertedMaxwell;  // thesis choice (section 3.6)
  double packing_fraction = 0.6;  // alpha, solids fraction of the packed bed, in (0, 1]
  double k_high = 1.750224;       // K_H, packed bed; default LLDPE 2.25 in gas 1.00056, alpha 0.6
  double k_low = kReferenceGasPermittivity;  // K_L, gas at 1 bar (thesis Table 3.1)
  RangePolicy range_policy = RangePolicy::kExtrapolate;  // comparability with the thesis PDFs
  // Under kExtrapolate, K_EN is clamped to [-extrapolation_limit, 1 + extrapolation_limit]
  // (dimensionless, in units of K_EN); unused under kClamp.
  double extrapolation_limit = 0.5;

  double ratio() const { return k_high / k_low; }  // K
  // Throws OptionError: finite values, 0 < packing_fraction <= 1, k_low > 0, k_high > k_low
  // (so K > 1; K == 1 makes the normalisation K_H - K_L meaningless), extrapolation_limit
  // finite and >= 0, and under kExtrapolate the pole K_EN = -1/g of the model's Moebius map
  // outside [-limit, 1 + limit], i.e. g * limit < 1 (evaluated as 1 - g * limit > 0 in
  // floating point, the smallest denominator the converter can meet). With limit 0.5 this
  // holds for parallel and inverted-maxwell at every K, for maxwell if K < 7 and for series
  // if K < 3. For the printed form (g < 0) the pole K_EN = -1/g = 3K/(K-1) > 3 must lie above
  // 1 + limit: checked as 1 + g (1 + limit) > 0 (the smallest denominator there), i.e.
  // limit < (2K+1)/(K-1); always true for limit <= 2.
  void validate() const;
};

// Moebius parameter g of a model for ratio K = 1 + k_minus_one (see top of file).
double moebius_parameter(ConcentrationModel model, double k_minus_one);

// Scalar model relations without any range policy. Precondition: K > 1 and the
// argument in [0, 1] (outside it the denominators may vanish: the inverse has its pole at
// K_EN = -1/g, the forward map at X = 1 + 1/g); use ConcentrationConverter for measured data.
double normalised_permittivity(ConcentrationModel model, double volume_fraction, double ratio);  // X -> K_EN
double volume_fraction(ConcentrationModel model, double normalised_permittivity, double ratio);  // K_EN -> X

// The model as a mixing rule in absolute permittivities (the simulator's phantoms):
//   K_E = K_L + (K_H - K_L) X / (1 + g - g X),    g of the model for K = K_H / K_L,
// i.e. K_E = K_L + (K_H - K_L) * normalised_permittivity(model, X, K). For X in {0, 1} every
// model gives K_L or K_H (up to rounding); K_H == K_L is allowed (g = 0, K_E = K_L).
// Throws OptionError unless 0 < k_low <= k_high (finite) and 0 <= X <= 1.
double mixture_permittivity(ConcentrationModel model, double volume_fraction, double k_low, double k_high);
// Its inverse K_E -> X (normalise, then volume_fraction above):
//   X = (1+g) K_EN / (1 + g K_EN),  K_EN = (K_E - K_L) / (K_H - K_L).
// Throws OptionError unless 0 < k_low < k_high (finite) and k_low <= K_E <= k_high.
double mixture_volume_fraction(ConcentrationModel model, double mixture_permittivity, double k_low, double k_high);

// Outcome of a batch conversion.
// The names clamped_low/high are kept for compatibility: under kExtrapolate they count
// OUT-OF-RANGE values (converted by extrapolation, not clamped to [0, 1]).
struct ConcentrationSummary {
  long values = 0;        // values converted (including the ones counted below)
  long clamped_low = 0;   // finite K_EN < 0 (kClamp: converted as K_EN = 0)
  long clamped_high = 0;  // finite K_EN > 1 (kClamp: converted as K_EN = 1)
  long non_finite = 0;    // NaN or +-inf input, written as NaN
  long limited = 0;       // kExtrapolate only: finite K_EN outside [-limit, 1 + limit], converted
                          // at the limit (also counted in clamped_low/high); 0 under kClamp
  long clamped() const { return clamped_low + clamped_high; }  // out-of-range values
  // Counts of two blocks converted with the same options.
  ConcentrationSummary& operator+=(const ConcentrationSummary& o) {
    values += o.values;
    clamped_low += o.clamped_low;
    clamped_high += o.clamped_high;
    non_finite += o.non_finite;
    limited += o.limited;
    return *this;
  }
};

// K_EN -> X or porosity with the out-of-range policy of the options (RangePolicy above):
//   kClamp: finite K_EN is clamped to [0, 1] before inversion, so X in [0, 1] and porosity
//     in [1 - alpha, 1].
//   kExtrapolate: finite K_EN is clamped to [-L, 1 + L] (L = extrapolation_limit) and the
//     Moebius map applied as is, so X in [X(-L), X(1 + L)] with X(-L) < 0 and X(1 + L) > 1,
//     porosity in [1 - alpha X(1 + L), 1 - alpha X(-L)]; all finite (validate() keeps the pole
//     out). Inside [0, 1] both policies give identical results.
//   Both: non-finite K_EN (NaN, +-inf) gives NaN (counted as non_finite); a finite K_EN
//     never gives NaN or inf. Out-of-range values are counted in clamped_low/high.
class ConcentrationConverter {
 public:
  explicit ConcentrationConverter(const ConcentrationOptions& options);  // validates

  const ConcentrationOptions& options() const { return options_; }
  double moebius_parameter() const { return g_; }

  // K_EN range the converter maps without clamping: [0, 1] (kClamp) or [-L, 1 + L].
  double lowest_normalised_permittivity() const { return lo_; }
  double highest_normalised_permittivity() const { return hi_; }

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
  double lo_;  // K_EN clamp interval of the policy
  double hi_;
};

}  // namespace ect::concentration
