#pragma once
// Fits of a mixing-index curve M(t) and the 95 % mixing time (thesis section 5.3.6,
// Table 5.1), by least squares (Levenberg-Marquardt on the sum of squared residuals; t as
// given, the mixing windows pass times from the window's first snapshot):
//   damped exponential   M = 1 - A exp(-gamma t)                    (eq. 5.32)
//                        t95 = -(1/gamma) ln(0.05 / A)              (eq. 5.33)
//   damped oscillator    M = 1 - A exp(-gamma t) cos(omega t)       (eq. 5.34)
//                        t95 of its envelope, eq. 5.33 ("the fit without the oscillator")
//   Gompertz             M = exp(b exp(-c t)), a = 1                (eq. 5.35)
//                        t95 = ln(ln 0.95 / b) / (-c)               (eq. 5.36)
// Start values: the exponential and Gompertz forms are linear in t after a double
// logarithm (ln(1 - M), ln(-ln M)) over the points with 0 < M < 1; the oscillator starts
// from the exponential fit and the best of a grid of omega values (up to the Nyquist
// frequency of the samples), so that the fit does not stop in a local minimum of omega.
// t95 is the formula's value (negative when the fitted amplitude is below 0.05: the curve
// starts mixed beyond 95 %); NaN when gamma or c is not positive.
#include <array>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"

namespace ect::sim::analytics {

enum class FitModel { kDampedExponential, kDampedOscillator, kGompertz };
inline constexpr std::array<std::pair<FitModel, std::string_view>, 3> kFitModelNames{{
    {FitModel::kDampedExponential, "damped-exponential"},
    {FitModel::kDampedOscillator, "damped-oscillator"},
    {FitModel::kGompertz, "gompertz"},
}};
inline std::string to_string(FitModel m) { return enum_to_string(kFitModelNames, m); }
inline FitModel fit_model_from_string(std::string_view s) { return enum_from_string(kFitModelNames, s, "fit"); }

struct MixingFit {
  FitModel model = FitModel::kDampedExponential;
  double amplitude = 0.0;  // A (exponential, oscillator)
  double gamma = 0.0;      // damping [1/s]
  double omega = 0.0;      // angular frequency [rad/s] (oscillator)
  double b = 0.0, c = 0.0; // Gompertz (c [1/s])
  double t95_s = 0.0;
  double rms = 0.0;        // root mean square residual
  int iterations = 0;
  long points = 0;
};

// Value of the fitted curve at t.
double evaluate(const MixingFit& fit, double t);
// Eq. 5.33 and 5.36.
double t95_exponential(double amplitude, double gamma);
double t95_gompertz(double b, double c);

// Fits `m` at times `t` (same length >= 3 for two parameters, >= 4 for the oscillator,
// finite; DataError otherwise).
MixingFit fit_mixing(std::span<const double> t, std::span<const double> m, FitModel model);

}  // namespace ect::sim::analytics
