#include "ect/sim/dpm/drag.hpp"

#include <cmath>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {
namespace {

constexpr double k135Over64 = 135.0 / 64.0;  // 2.109375, never the integer quotient 2

// phi ln(phi) with its limit 0 at phi = 0.
double phi_ln_phi(double phi) { return phi > 0.0 ? phi * std::log(phi) : 0.0; }

void check_arguments(double phi, double re_p) {
  require(std::isfinite(phi) && phi >= 0.0 && phi < 1.0, "drag", "phi (solids fraction)", phi, "0 <= phi < 1");
  require(std::isfinite(re_p) && re_p >= 0.0, "drag", "re_p (particle Reynolds number)", re_p,
          "finite and >= 0");
}

double dense_limit(double phi) {
  const double ef = 1.0 - phi;
  return 10.0 * phi / (ef * ef * ef);
}

// Hill, Koch & Ladd (2001) with the Benyahia et al. (2006) blending, as MFiX DRAG_KOCH_HILL;
// re is the radius-based Reynolds number Re_p / 2.
double hkl_benyahia_f(double phi, double re) {
  const double w = phi > 0.0 ? std::exp(-10.0 * (0.4 - phi) / phi) : 0.0;
  const double root = std::sqrt(phi / 2.0);
  const double pl = phi_ln_phi(phi);
  double f0 = 0.0;
  if (phi > 0.01 && phi < 0.4)
    f0 = (1.0 - w) * (1.0 + 3.0 * root + k135Over64 * pl + 17.14 * phi) /
             (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi) +
         w * dense_limit(phi);
  else if (phi >= 0.4)
    f0 = dense_limit(phi);
  double f1 = 0.0;
  if (phi > 0.01 && phi <= 0.1)
    f1 = std::sqrt(2.0 / phi) / 40.0;
  else if (phi > 0.1)
    f1 = 0.11 + 5.1e-4 * std::exp(11.6 * phi);
  double f2 = 0.0;
  if (phi < 0.4)
    f2 = (1.0 - w) * (1.0 + 3.0 * root + k135Over64 * pl + 17.89 * phi) /
             (1.0 + 0.681 * phi - 11.03 * phi * phi + 15.41 * phi * phi * phi) +
         w * dense_limit(phi);
  else
    f2 = dense_limit(phi);
  const double ef = 1.0 - phi;
  const double f3 = phi < 0.0953 ? 0.9351 * phi + 0.03667 : 0.0673 + 0.212 * phi + 0.0232 / std::pow(ef, 5);
  if (phi <= 0.01) {
    const double re_t1 = (f2 - 1.0) / (3.0 / 8.0 - f3);
    if (re <= re_t1) return 1.0 + 3.0 / 8.0 * re;
    return f2 + f3 * re;
  }
  const double re_t2 = (f3 + std::sqrt(f3 * f3 - 4.0 * f1 * (f0 - f2))) / (2.0 * f1);
  if (re <= re_t2) return f0 + f1 * re * re;
  return f2 + f3 * re;
}

double ergun_wen_yu_f(double phi, double re_p) {
  const double ef = 1.0 - phi;
  if (ef < 0.8) return (150.0 * phi + 1.75 * re_p) / (18.0 * ef * ef * ef);
  const double correction = re_p < 1000.0 ? 1.0 + 0.15 * std::pow(re_p, 0.687) : 0.44 * re_p / 24.0;
  return correction * std::pow(ef, -4.65);
}

}  // namespace

double koch_hill_f0(double phi) {
  check_arguments(phi, 0.0);
  if (phi >= 0.4) return dense_limit(phi);
  return (1.0 + 3.0 * std::sqrt(phi / 2.0) + k135Over64 * phi_ln_phi(phi) + 16.14 * phi) /
         (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi);
}

double koch_hill_f3(double phi) {
  check_arguments(phi, 0.0);
  return 0.0673 + 0.212 * phi + 0.0232 / std::pow(1.0 - phi, 5);
}

double drag_f(DragModel model, double phi, double re_p) {
  check_arguments(phi, re_p);
  switch (model) {
    case DragModel::kKochHill:
      return koch_hill_f0(phi) + 0.5 * koch_hill_f3(phi) * re_p;
    case DragModel::kHklBenyahia:
      return hkl_benyahia_f(phi, 0.5 * re_p);
    case DragModel::kErgunWenYu:
      return ergun_wen_yu_f(phi, re_p);
  }
  throw Error("internal: unknown drag model");
}

double drag_beta(DragModel model, double phi, double re_p, double mu_pa_s, double d_m) {
  require(std::isfinite(mu_pa_s) && mu_pa_s > 0.0, "drag", "mu_pa_s", mu_pa_s, "finite and > 0");
  require(std::isfinite(d_m) && d_m > 0.0, "drag", "d_m", d_m, "finite and > 0");
  const double ef = 1.0 - phi;
  return 18.0 * mu_pa_s * ef * ef * phi * drag_f(model, phi, re_p) / (d_m * d_m);
}

double drag_coefficient(DragModel model, double phi, double re_p, double mu_pa_s, double d_m) {
  require(std::isfinite(mu_pa_s) && mu_pa_s > 0.0, "drag", "mu_pa_s", mu_pa_s, "finite and > 0");
  require(std::isfinite(d_m) && d_m > 0.0, "drag", "d_m", d_m, "finite and > 0");
  const double ef = 1.0 - phi;
  return 3.0 * std::numbers::pi * mu_pa_s * d_m * ef * ef * drag_f(model, phi, re_p);
}

}  // namespace ect::sim::dpm
