#include "ect/sim/tfm/closures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/drag.hpp"

namespace ect::sim::tfm {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMuDiluteFactor = 1.01600 * 5.0 / 96.0 * kPi;       // Table 2.3, mu_s
constexpr double kKappaDiluteFactor = 1.02513 * 75.0 / 384.0 * kPi;  // Table 2.3, kappa_s

void check_eps(double eps_s, double limit, const char* where) {
  if (!(std::isfinite(eps_s) && eps_s >= 0.0 && eps_s < limit)) [[unlikely]]
    require(false, where, "eps_s (solids fraction)", eps_s, "finite and 0 <= eps_s < " + detail::to_text(limit));
}

// theta must be a temperature; below kThetaMin it is evaluated at the thesis minimum.
double checked_theta(double theta, const char* where) {
  require(std::isfinite(theta) && theta >= 0.0, where, "theta (granular temperature, m^2/s^2)", theta,
          "finite and >= 0");
  return std::max(theta, kThetaMin);
}

double checked_g0(const KtgfOptions& o, double eps_s, const char* where) {
  check_eps(eps_s, radial_limit(o.radial, o.eps_s_max), where);
  return radial_g0(o.radial, eps_s, o.eps_s_max);
}

// rho_s d sqrt(theta / pi): the scale every transport coefficient shares [kg m^-2 s^-1].
double transport_scale(const KtgfOptions& o, double theta) { return o.rho_s_kg_m3 * o.d_m * std::sqrt(theta / kPi); }

// eps_s mu_s, eps_s kappa_s written without the 1/(eps_s g0) so eps_s = 0 is the dilute limit.
double eps_mu(const KtgfOptions& o, double eps_s, double g0, double scale) {
  const double eg = eps_s * g0, e1 = 1.0 + o.restitution;
  return kMuDiluteFactor * scale * (1.0 + 8.0 / 5.0 * 0.5 * e1 * eg) * (1.0 + 8.0 / 5.0 * eg) / g0 +
         4.0 / 5.0 * eps_s * eps_s * g0 * e1 * scale;
}
double eps_kappa(const KtgfOptions& o, double eps_s, double g0, double scale) {
  const double eg = eps_s * g0, e1 = 1.0 + o.restitution;
  return kKappaDiluteFactor * scale * (1.0 + 12.0 / 5.0 * 0.5 * e1 * eg) * (1.0 + 12.0 / 5.0 * eg) / g0 +
         2.0 * eps_s * eps_s * g0 * e1 * scale;
}
double gamma_coef(const KtgfOptions& o, double eps_s, double g0, double theta, double div_us) {
  const double e = o.restitution;
  return 3.0 * (1.0 - e * e) * eps_s * eps_s * o.rho_s_kg_m3 * g0 *
         (4.0 / o.d_m * std::sqrt(theta / kPi) - div_us);
}

}  // namespace

void KtgfOptions::validate() const {
  const std::string w = "ktgf options";
  require(std::isfinite(eps_s_max) && eps_s_max > 0.0 && eps_s_max < 1.0, w, "eps_s_max", eps_s_max,
          "finite and 0 < eps_s_max < 1");
  require(std::isfinite(restitution) && restitution > 0.0 && restitution <= 1.0, w, "restitution", restitution,
          "finite and 0 < restitution <= 1");
  require(std::isfinite(d_m) && d_m > 0.0, w, "d_m", d_m, "finite and > 0");
  require(std::isfinite(rho_s_kg_m3) && rho_s_kg_m3 > 0.0, w, "rho_s_kg_m3", rho_s_kg_m3, "finite and > 0");
}

double radial_limit(RadialModel model, double eps_s_max) {
  return model == RadialModel::kCarnahanStarling ? 1.0 : eps_s_max;
}

double radial_g0(RadialModel model, double eps_s, double eps_s_max) {
  require(std::isfinite(eps_s_max) && eps_s_max > 0.0 && eps_s_max < 1.0, "radial g0", "eps_s_max", eps_s_max,
          "finite and 0 < eps_s_max < 1");
  check_eps(eps_s, radial_limit(model, eps_s_max), "radial g0");
  const double x = eps_s / eps_s_max;
  switch (model) {
    case RadialModel::kMaAhmadi: {
      const double num = 1.0 + eps_s * (2.5 + eps_s * (4.5904 + eps_s * 4.515439));
      return num / std::pow(1.0 - x * x * x, 0.67802);
    }
    case RadialModel::kCarnahanStarling: {
      const double ef = 1.0 - eps_s;
      return (1.0 - 0.5 * eps_s) / (ef * ef * ef);
    }
    case RadialModel::kSinclairJackson:
      return 1.0 / (1.0 - std::cbrt(x));
    case RadialModel::kLunSavage:
      return std::pow(1.0 - x, -2.5 * eps_s_max);
  }
  throw Error("internal: unknown radial model");
}

double radial_g0_derivative(RadialModel model, double eps_s, double eps_s_max) {
  const double g0 = radial_g0(model, eps_s, eps_s_max);
  const double x = eps_s / eps_s_max;
  switch (model) {
    case RadialModel::kMaAhmadi: {
      const double num = 1.0 + eps_s * (2.5 + eps_s * (4.5904 + eps_s * 4.515439));
      const double dnum = 2.5 + eps_s * (2.0 * 4.5904 + eps_s * 3.0 * 4.515439);
      return g0 * (dnum / num + 0.67802 * 3.0 * x * x / (eps_s_max * (1.0 - x * x * x)));
    }
    case RadialModel::kCarnahanStarling: {
      const double ef = 1.0 - eps_s;
      return -0.5 / (ef * ef * ef) + 3.0 * (1.0 - 0.5 * eps_s) / (ef * ef * ef * ef);
    }
    case RadialModel::kSinclairJackson:
      // d/dx (1 - x^(1/3))^-1 = g0^2 x^(-2/3) / 3; infinite at eps_s = 0 (not analytic there).
      return eps_s > 0.0 ? g0 * g0 / (3.0 * eps_s_max * std::cbrt(x * x)) : std::numeric_limits<double>::infinity();
    case RadialModel::kLunSavage:
      return 2.5 * std::pow(1.0 - x, -2.5 * eps_s_max - 1.0);
  }
  throw Error("internal: unknown radial model");
}

double solids_pressure_derivative(const KtgfOptions& o, double eps_s, double theta) {
  const double th = checked_theta(theta, "solids pressure derivative");
  const double g0 = checked_g0(o, eps_s, "solids pressure derivative");
  const double dg0 = radial_g0_derivative(o.radial, eps_s, o.eps_s_max);
  const double e1 = 1.0 + o.restitution;
  return o.rho_s_kg_m3 * th * (1.0 + 4.0 * e1 * eps_s * g0 + 2.0 * e1 * eps_s * eps_s * dg0);
}

double solids_pressure(const KtgfOptions& o, double eps_s, double theta) {
  const double th = checked_theta(theta, "solids pressure");
  const double g0 = checked_g0(o, eps_s, "solids pressure");
  return (1.0 + 2.0 * (1.0 + o.restitution) * eps_s * g0) * eps_s * o.rho_s_kg_m3 * th;
}

double bulk_viscosity(const KtgfOptions& o, double eps_s, double theta) {
  const double th = checked_theta(theta, "bulk viscosity");
  const double g0 = checked_g0(o, eps_s, "bulk viscosity");
  return 4.0 / 3.0 * eps_s * g0 * (1.0 + o.restitution) * transport_scale(o, th);
}

double shear_viscosity(const KtgfOptions& o, double eps_s, double theta) {
  require(eps_s > 0.0, "shear viscosity", "eps_s (solids fraction)", eps_s,
          "> 0 (mu_s is per unit eps_s; use shear_viscosity_eff at eps_s = 0)");
  return shear_viscosity_eff(o, eps_s, theta) / eps_s;
}

double conductivity(const KtgfOptions& o, double eps_s, double theta) {
  require(eps_s > 0.0, "conductivity", "eps_s (solids fraction)", eps_s,
          "> 0 (kappa_s is per unit eps_s; use conductivity_eff at eps_s = 0)");
  return conductivity_eff(o, eps_s, theta) / eps_s;
}

double shear_viscosity_eff(const KtgfOptions& o, double eps_s, double theta) {
  const double th = checked_theta(theta, "shear viscosity");
  const double g0 = checked_g0(o, eps_s, "shear viscosity");
  return eps_mu(o, eps_s, g0, transport_scale(o, th));
}

double conductivity_eff(const KtgfOptions& o, double eps_s, double theta) {
  const double th = checked_theta(theta, "conductivity");
  const double g0 = checked_g0(o, eps_s, "conductivity");
  return eps_kappa(o, eps_s, g0, transport_scale(o, th));
}

double dissipation_coefficient(const KtgfOptions& o, double eps_s, double theta, double div_us_1_s) {
  const double th = checked_theta(theta, "dissipation");
  require(std::isfinite(div_us_1_s), "dissipation", "div_us_1_s", div_us_1_s, "finite");
  const double g0 = checked_g0(o, eps_s, "dissipation");
  return gamma_coef(o, eps_s, g0, th, div_us_1_s);
}

double dissipation(const KtgfOptions& o, double eps_s, double theta, double div_us_1_s) {
  return dissipation_coefficient(o, eps_s, theta, div_us_1_s) * std::max(theta, kThetaMin);
}

KtgfPoint ktgf_point(const KtgfOptions& o, double eps_s, double theta) {
  const double th = checked_theta(theta, "ktgf point");
  KtgfPoint p;
  p.g0 = checked_g0(o, eps_s, "ktgf point");
  const double scale = transport_scale(o, th), e1 = 1.0 + o.restitution;
  p.p_s = (1.0 + 2.0 * e1 * eps_s * p.g0) * eps_s * o.rho_s_kg_m3 * th;
  p.lambda_s = 4.0 / 3.0 * eps_s * p.g0 * e1 * scale;
  p.eps_mu_s = eps_mu(o, eps_s, p.g0, scale);
  p.eps_kappa_s = eps_kappa(o, eps_s, p.g0, scale);
  p.gamma_coef = gamma_coef(o, eps_s, p.g0, th, 0.0);
  const double dg0 = o.radial == RadialModel::kSinclairJackson && eps_s == 0.0
                         ? 0.0
                         : radial_g0_derivative(o.radial, eps_s, o.eps_s_max);
  p.dp_s_deps = o.rho_s_kg_m3 * th * (1.0 + 4.0 * e1 * eps_s * p.g0 + 2.0 * e1 * eps_s * eps_s * dg0);
  return p;
}

double tfm_drag_beta(TfmDrag model, double eps_s, double re_p, double mu_pa_s, double d_m) {
  switch (model) {
    case TfmDrag::kKochHill:
      return dpm::drag_beta(dpm::DragModel::kKochHill, eps_s, re_p, mu_pa_s, d_m);
    case TfmDrag::kHklBenyahia:
      return dpm::drag_beta(dpm::DragModel::kHklBenyahia, eps_s, re_p, mu_pa_s, d_m);
    case TfmDrag::kErgunWenYu:
      return dpm::drag_beta(dpm::DragModel::kErgunWenYu, eps_s, re_p, mu_pa_s, d_m);
    case TfmDrag::kVdh2005Stokes: {
      const std::string w = "drag vdh2005-stokes";
      require(std::isfinite(eps_s) && eps_s >= 0.0 && eps_s < 1.0, w, "eps_s (solids fraction)", eps_s,
              "finite and 0 <= eps_s < 1");
      require(std::isfinite(re_p) && re_p >= 0.0, w, "re_p (particle Reynolds number)", re_p, "finite and >= 0");
      require(std::isfinite(mu_pa_s) && mu_pa_s > 0.0, w, "mu_pa_s", mu_pa_s, "finite and > 0");
      require(std::isfinite(d_m) && d_m > 0.0, w, "d_m", d_m, "finite and > 0");
      const double ef = 1.0 - eps_s;
      return 18.0 * mu_pa_s / (d_m * d_m) *
             (10.0 * eps_s * eps_s / ef + ef * ef * ef * eps_s * (1.0 + 1.5 * std::sqrt(eps_s)));
    }
  }
  throw Error("internal: unknown TFM drag model");
}

void JohnsonJacksonOptions::validate() const {
  const std::string w = "johnson-jackson options";
  require(std::isfinite(fr_pa) && fr_pa >= 0.0, w, "fr_pa", fr_pa, "finite and >= 0");
  require(std::isfinite(eta) && eta >= 1.0, w, "eta", eta, "finite and >= 1");
  require(std::isfinite(p) && p >= 0.0, w, "p", p, "finite and >= 0");
  require(std::isfinite(phi_deg) && phi_deg > 0.0 && phi_deg < 90.0, w, "phi_deg", phi_deg,
          "finite and 0 < phi_deg < 90 (degrees)");
  require(std::isfinite(eps_s_min) && eps_s_min > 0.0 && eps_s_min < 1.0, w, "eps_s_min", eps_s_min,
          "finite and 0 < eps_s_min < 1");
  require(std::isfinite(eps_s_max) && eps_s_max > eps_s_min && eps_s_max < 1.0, w, "eps_s_max", eps_s_max,
          "finite and eps_s_min (" + detail::to_text(eps_s_min) + ") < eps_s_max < 1");
  require(std::isfinite(delta_min) && delta_min > 0.0 && delta_min < 1.0, w, "delta_min", delta_min,
          "finite and 0 < delta_min < 1");
}

JohnsonJacksonFriction::JohnsonJacksonFriction(const JohnsonJacksonOptions& o) : o_(o) {
  o_.validate();
  angle_rad_ = o_.phi_deg * kPi / 180.0;
  sin_angle_ = std::sin(angle_rad_);
}

double JohnsonJacksonFriction::pressure(double eps_s) const {
  check_eps(eps_s, 1.0, "johnson-jackson friction");
  if (eps_s <= o_.eps_s_min) return 0.0;
  return o_.fr_pa * std::pow(eps_s - o_.eps_s_min, o_.eta) / std::pow(std::max(o_.eps_s_max - eps_s, o_.delta_min), o_.p);
}

double JohnsonJacksonFriction::viscosity(double eps_s) const { return 0.5 * pressure(eps_s) * sin_angle_; }

void TfmClosureOptions::validate() const {
  ktgf.validate();
  if (friction == FrictionModel::kJohnsonJackson) johnson_jackson.validate();
  if (friction == FrictionModel::kPlastic) plastic.validate();
}

void PlasticFrictionOptions::validate() const {
  const std::string w = "closures.plastic";
  require(std::isfinite(coef_pa) && coef_pa > 0.0, w, "coef_pa", coef_pa, "finite and > 0");
  require(std::isfinite(exponent) && exponent >= 2.0 && exponent <= 20.0, w, "exponent", exponent, "in [2, 20]");
  require(std::isfinite(eps_s_star) && eps_s_star > 0.0 && eps_s_star < 1.0, w, "eps_s_star", eps_s_star,
          "in (0, 1)");
}

double PlasticFrictionOptions::pressure(double eps_s) const {
  return eps_s > eps_s_star ? coef_pa * std::pow(eps_s - eps_s_star, exponent) : 0.0;
}

double PlasticFrictionOptions::derivative(double eps_s) const {
  return eps_s > eps_s_star ? coef_pa * exponent * std::pow(eps_s - eps_s_star, exponent - 1.0) : 0.0;
}

}  // namespace ect::sim::tfm
