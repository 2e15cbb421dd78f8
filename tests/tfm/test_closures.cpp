// TFM closures (ect/sim/tfm/closures.hpp): golden values recomputed independently from the formulas of
// docs/tfm.md with python3, the virial series of g0, dilute limits, positivity/monotonicity, drag
// pass-through, the Johnson-Jackson angle and bad input.
//
// Golden values: python3 -c "from math import *
//   ma=lambda e,m=0.644:(1+2.5*e+4.5904*e**2+4.515439*e**3)/(1-(e/m)**3)**0.67802
//   cs=lambda e:(1-e/2)/(1-e)**3; sj=lambda e,m=0.644:1/(1-(e/m)**(1/3)); ls=lambda e,m=0.644:(1-e/m)**(-2.5*m)
//   print([ma(x) for x in (.1,.3,.4,.5,.6,.63,.64)], [cs(x) for x in (.1,.3,.4,.5,.6)], sj(.3), ls(.3))"
// and for Table 2.3 at (eps, theta) with rho 925, d 5e-4, e 0.8, g = ma(eps), s = rho*d*sqrt(theta/pi):
//   p_s = (1+2*1.8*eps*g)*eps*rho*theta;  lambda = 4/3*eps*g*1.8*s
//   mu = 1.016*5/96*pi*s*(1+1.6*0.9*eps*g)*(1+1.6*eps*g)/(eps*g) + 0.8*eps*g*1.8*s
//   kappa = 1.02513*75/384*pi*s*(1+2.4*0.9*eps*g)*(1+2.4*eps*g)/(eps*g) + 2*eps*g*1.8*s
//   gamma = 3*(1-0.64)*eps**2*rho*g*theta*(4/d*sqrt(theta/pi) - div)
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/drag.hpp"
#include "ect/sim/tfm/closures.hpp"

using namespace ect::sim::tfm;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Expects an OptionError whose message contains every fragment (field, value, constraint).
template <class F>
void expect_option_error(F&& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    for (const auto& s : fragments) EXPECT_NE(msg.find(s), std::string::npos) << msg << " lacks '" << s << "'";
  }
}

// Taylor coefficients c0..c3 of g0 at eps = 0 from the interpolating polynomial through eps = i h,
// i = 0..6 (i.e. forward finite differences of order 6), solved by Gaussian elimination.
std::array<double, 4> series_coefficients(RadialModel model, double h) {
  constexpr int n = 7;
  double a[n][n], b[n];
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) a[i][k] = std::pow(static_cast<double>(i), k);
    b[i] = radial_g0(model, i * h);
  }
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(a[r][c]) > std::abs(a[p][c])) p = r;
    for (int k = 0; k < n; ++k) std::swap(a[c][k], a[p][k]);
    std::swap(b[c], b[p]);
    for (int r = c + 1; r < n; ++r) {
      const double m = a[r][c] / a[c][c];
      for (int k = c; k < n; ++k) a[r][k] -= m * a[c][k];
      b[r] -= m * b[c];
    }
  }
  double x[n];
  for (int r = n - 1; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < n; ++k) s -= a[r][k] * x[k];
    x[r] = s / a[r][r];
  }
  return {x[0], x[1] / h, x[2] / (h * h), x[3] / (h * h * h)};
}

}  // namespace

TEST(UnitTfmNames, RoundTrip) {
  for (const auto& [m, name] : kRadialModelNames) {
    EXPECT_EQ(to_string(m), name);
    EXPECT_EQ(radial_model_from_string(name), m);
  }
  for (const auto& [m, name] : kTfmDragNames) {
    EXPECT_EQ(to_string(m), name);
    EXPECT_EQ(tfm_drag_from_string(name), m);
  }
  for (const auto& [m, name] : kFrictionModelNames) {
    EXPECT_EQ(to_string(m), name);
    EXPECT_EQ(friction_model_from_string(name), m);
  }
  // The DPM's drag names are shared verbatim.
  for (const auto& [m, name] : ect::sim::dpm::kDragModelNames) EXPECT_NO_THROW(tfm_drag_from_string(name));
  EXPECT_EQ(KtgfOptions{}.radial, RadialModel::kMaAhmadi);
  EXPECT_EQ(KtgfOptions{}.eps_s_max, 0.644);
  expect_option_error([] { radial_model_from_string("ma_ahmadi"); }, {"radial model", "ma_ahmadi", "ma-ahmadi|"});
  EXPECT_THROW(tfm_drag_from_string("vdh2005"), ect::OptionError);
  EXPECT_THROW(friction_model_from_string("schaeffer"), ect::OptionError);
}

TEST(KnownAnswerTfmRadial, MaAhmadiGoldenValues) {
  const std::vector<std::pair<double, double>> golden{{0.0, 1.0},          {0.1, 1.303731},   {0.3, 2.456277},
                                                      {0.4, 3.640546},     {0.5, 6.077977},   {0.6, 15.738898},
                                                      {0.63, 35.704325},   {0.64, 84.668626}};
  for (const auto& [eps, g] : golden) EXPECT_NEAR(radial_g0(RadialModel::kMaAhmadi, eps) / g, 1.0, 5e-7) << eps;
  EXPECT_NEAR(radial_g0(RadialModel::kMaAhmadi, 0.6, 0.644), 15.738898, 1e-5);
}

TEST(KnownAnswerTfmRadial, OtherModelsGoldenValues) {
  const std::vector<std::pair<double, double>> cs{{0.1, 1.303155}, {0.3, 2.478134}, {0.4, 3.703704},
                                                  {0.5, 6.0},      {0.6, 10.9375}};
  for (const auto& [eps, g] : cs) EXPECT_NEAR(radial_g0(RadialModel::kCarnahanStarling, eps) / g, 1.0, 5e-7) << eps;
  EXPECT_NEAR(radial_g0(RadialModel::kSinclairJackson, 0.3), 4.448329, 5e-6);
  EXPECT_NEAR(radial_g0(RadialModel::kSinclairJackson, 0.6), 42.893366, 5e-5);
  EXPECT_NEAR(radial_g0(RadialModel::kLunSavage, 0.3), 2.744398, 5e-6);
  EXPECT_NEAR(radial_g0(RadialModel::kLunSavage, 0.6), 75.222444, 5e-5);
  // Ma-Ahmadi and Carnahan-Starling agree within 2 % up to eps_s = 0.4 (design note 2.2, point 3).
  for (double eps = 0.0; eps <= 0.4; eps += 0.01)
    EXPECT_LT(std::abs(radial_g0(RadialModel::kMaAhmadi, eps) / radial_g0(RadialModel::kCarnahanStarling, eps) - 1.0),
              0.02)
        << eps;
}

TEST(VerificationTfmRadial, VirialSeriesOfContactValue) {
  // Hard spheres: g0 = (Z - 1)/(4 eps) = 1 + 2.5 eps + (B4/4) eps^2 + (B5/4) eps^3 + ... with the reduced
  // virial coefficients B4 = 18.3648, B5 = 28.2245 (literature values, quoted, not recomputed here):
  // 4.5912, 7.0561.
  constexpr double kHs2 = 18.3648 / 4.0, kHs3 = 28.2245 / 4.0;
  const auto ma = series_coefficients(RadialModel::kMaAhmadi, 0.005);
  const double ma3 = 4.515439 + 0.67802 / std::pow(0.644, 3);  // numerator + denominator's first term
  EXPECT_NEAR(ma[0], 1.0, 1e-12);
  EXPECT_NEAR(ma[1], 2.5, 1e-7);
  EXPECT_NEAR(ma[2], 4.5904, 1e-5);
  EXPECT_NEAR(ma[3], ma3, 2e-4);
  EXPECT_NEAR(ma3, 7.05398, 1e-5);
  // Against hard spheres: exact to first order, 2e-4 relative at second, 3e-4 at third.
  EXPECT_NEAR(ma[2], kHs2, 2e-3);
  EXPECT_NEAR(ma[3], kHs3, 5e-3);
  // The extraction itself, on Carnahan-Starling's exact series 1 + 2.5 eps + 4.5 eps^2 + 7 eps^3 + ...
  const auto cs = series_coefficients(RadialModel::kCarnahanStarling, 0.005);
  EXPECT_NEAR(cs[1], 2.5, 1e-7);
  EXPECT_NEAR(cs[2], 4.5, 1e-5);
  EXPECT_NEAR(cs[3], 7.0, 2e-4);
  // Lun-Savage (1 - x)^(-2.5 eps_max), x = eps/eps_max, has the exact linear term by construction but
  // c2 = 2.5 (1 + 2.5 eps_max) / (2 eps_max) = 5.066 (10 % above hard spheres); Sinclair-Jackson is not
  // analytic at 0 (g0 - 1 ~ x^(1/3)), so its "slope" at small eps is far above 2.5.
  const auto ls = series_coefficients(RadialModel::kLunSavage, 0.005);
  EXPECT_NEAR(ls[1], 2.5, 1e-7);
  EXPECT_NEAR(ls[2], 2.5 * (1.0 + 2.5 * 0.644) / (2.0 * 0.644), 1e-5);
  EXPECT_GT(ls[2] - kHs2, 0.4);
  EXPECT_GT((radial_g0(RadialModel::kSinclairJackson, 1e-4) - 1.0) / 1e-4, 100.0);
}

TEST(KnownAnswerTfmKtgf, Table23GoldenValues) {
  const KtgfOptions o;  // rho 925, d 0.5 mm, e 0.8, ma-ahmadi 0.644
  struct Row {
    double eps, theta, p_s, lambda, mu, kappa, gamma, gamma_div5;
  };
  const std::vector<Row> rows{
      {0.3, 1e-2, 10.13646364, 0.04614734564, 0.05412721688, 0.2290383741, 996.7826659, 985.7404704},
      {0.55, 1e-3, 9.319191673, 0.09526619068, 0.07681884273, 0.297081091, 377.2541151, 364.0384526}};
  for (const auto& r : rows) {
    EXPECT_NEAR(solids_pressure(o, r.eps, r.theta) / r.p_s, 1.0, 1e-9);
    EXPECT_NEAR(bulk_viscosity(o, r.eps, r.theta) / r.lambda, 1.0, 1e-9);
    EXPECT_NEAR(shear_viscosity(o, r.eps, r.theta) / r.mu, 1.0, 1e-9);
    EXPECT_NEAR(conductivity(o, r.eps, r.theta) / r.kappa, 1.0, 1e-9);
    EXPECT_NEAR(dissipation(o, r.eps, r.theta) / r.gamma, 1.0, 1e-9);
    EXPECT_NEAR(dissipation(o, r.eps, r.theta, 5.0) / r.gamma_div5, 1.0, 1e-9);
    EXPECT_NEAR(shear_viscosity_eff(o, r.eps, r.theta) / (r.eps * shear_viscosity(o, r.eps, r.theta)), 1.0, 1e-14);
    EXPECT_NEAR(conductivity_eff(o, r.eps, r.theta) / (r.eps * conductivity(o, r.eps, r.theta)), 1.0, 1e-14);
    EXPECT_NEAR(dissipation_coefficient(o, r.eps, r.theta) * r.theta / dissipation(o, r.eps, r.theta), 1.0, 1e-14);
    // The fused pass gives the same numbers.
    const KtgfPoint p = ktgf_point(o, r.eps, r.theta);
    EXPECT_DOUBLE_EQ(p.g0, radial_g0(o, r.eps));
    EXPECT_DOUBLE_EQ(p.p_s, solids_pressure(o, r.eps, r.theta));
    EXPECT_DOUBLE_EQ(p.lambda_s, bulk_viscosity(o, r.eps, r.theta));
    EXPECT_DOUBLE_EQ(p.eps_mu_s, shear_viscosity_eff(o, r.eps, r.theta));
    EXPECT_DOUBLE_EQ(p.eps_kappa_s, conductivity_eff(o, r.eps, r.theta));
    EXPECT_DOUBLE_EQ(p.gamma_coef, dissipation_coefficient(o, r.eps, r.theta));
  }
}

TEST(VerificationTfmKtgf, DiluteLimits) {
  const KtgfOptions o;
  const double theta = 2e-3;
  const double scale = o.rho_s_kg_m3 * o.d_m * std::sqrt(theta / std::numbers::pi);
  const double mu0 = 1.016 * 5.0 / 96.0 * std::numbers::pi * scale;
  const double kappa0 = 1.02513 * 75.0 / 384.0 * std::numbers::pi * scale;
  EXPECT_NEAR(shear_viscosity_eff(o, 0.0, theta) / mu0, 1.0, 1e-14);
  EXPECT_NEAR(conductivity_eff(o, 0.0, theta) / kappa0, 1.0, 1e-14);
  // Approach: eps_s mu_s - limit = O(eps_s), so the relative gap shrinks tenfold per decade.
  double prev_mu = 1, prev_kappa = 1;
  for (double eps : {1e-3, 1e-4, 1e-5, 1e-6}) {
    const double gm = std::abs(eps * shear_viscosity(o, eps, theta) / mu0 - 1.0);
    const double gk = std::abs(eps * conductivity(o, eps, theta) / kappa0 - 1.0);
    EXPECT_LT(gm, 0.2 * prev_mu) << eps;
    EXPECT_LT(gk, 0.2 * prev_kappa) << eps;
    EXPECT_LT(gm, 10.0 * eps);
    EXPECT_LT(gk, 10.0 * eps);
    prev_mu = gm;
    prev_kappa = gk;
  }
  // The ideal-gas pressure and vanishing lambda, gamma.
  EXPECT_NEAR(solids_pressure(o, 1e-9, theta) / (1e-9 * o.rho_s_kg_m3 * theta), 1.0, 1e-8);
  EXPECT_EQ(bulk_viscosity(o, 0.0, theta), 0.0);
  EXPECT_EQ(dissipation(o, 0.0, theta), 0.0);
}

TEST(InvariantTfmKtgf, PositivityAndMonotonicity) {
  for (const auto& [model, name] : kRadialModelNames) {
    KtgfOptions o;
    o.radial = model;
    const double limit = radial_limit(model, o.eps_s_max);
    double prev_g = 0, prev_p = 0;
    for (double eps = 0.0; eps < limit - 1e-3; eps += 1e-3) {
      const double g = radial_g0(o, eps);
      EXPECT_GE(g, 1.0) << name << " " << eps;
      EXPECT_GT(g, prev_g) << name << " " << eps;
      const double p = solids_pressure(o, eps, 1e-2);
      if (eps > 0) EXPECT_GT(p, prev_p) << name << " " << eps;
      prev_g = g;
      prev_p = p;
      double prev_theta_p = -1, prev_gamma = -1, prev_mu = -1;
      for (double theta : {0.0, 1e-8, 1e-4, 1e-2, 1.0}) {
        const KtgfPoint k = ktgf_point(o, eps, theta);
        EXPECT_GT(k.eps_mu_s, 0.0);
        EXPECT_GT(k.eps_kappa_s, 0.0);
        EXPECT_GE(k.lambda_s, 0.0);
        EXPECT_GE(k.gamma_coef, 0.0);
        const double gam = dissipation(o, eps, theta);
        if (eps > 0) {
          EXPECT_GT(k.p_s, prev_theta_p);
          EXPECT_GT(gam, prev_gamma);
          EXPECT_GT(k.eps_mu_s, prev_mu);
        }
        prev_theta_p = k.p_s;
        prev_gamma = gam;
        prev_mu = k.eps_mu_s;
      }
    }
  }
  // g0 diverges at the packing limit.
  EXPECT_GT(radial_g0(RadialModel::kMaAhmadi, std::nextafter(0.644, 0.0)), 1e6);
  // Elastic particles do not dissipate; the compression term -div u_s adds, expansion removes.
  KtgfOptions elastic;
  elastic.restitution = 1.0;
  EXPECT_EQ(dissipation(elastic, 0.4, 1e-2), 0.0);
  const KtgfOptions o;
  EXPECT_GT(dissipation(o, 0.4, 1e-2, -10.0), dissipation(o, 0.4, 1e-2));
  EXPECT_LT(dissipation(o, 0.4, 1e-2, 10.0), dissipation(o, 0.4, 1e-2));
}

TEST(UnitTfmKtgf, ThetaMinimum) {
  const KtgfOptions o;
  EXPECT_EQ(kThetaMin, 1e-12);
  EXPECT_EQ(solids_pressure(o, 0.3, 0.0), solids_pressure(o, 0.3, kThetaMin));
  EXPECT_EQ(shear_viscosity(o, 0.3, 1e-15), shear_viscosity(o, 0.3, kThetaMin));
  EXPECT_GT(shear_viscosity(o, 0.3, 0.0), 0.0);
  EXPECT_GT(solids_pressure(o, 0.3, 2e-12), solids_pressure(o, 0.3, kThetaMin));
}

TEST(KnownAnswerTfmDrag, PassThroughAndVanDerHoef2005) {
  namespace dpm = ect::sim::dpm;
  const double mu = 1.747e-5, d = 0.5e-3;
  for (double eps : {0.05, 0.3, 0.45, 0.6})
    for (double re : {0.0, 1.0, 30.0}) {
      EXPECT_EQ(tfm_drag_beta(TfmDrag::kKochHill, eps, re, mu, d), dpm::drag_beta(dpm::DragModel::kKochHill, eps, re, mu, d));
      EXPECT_EQ(tfm_drag_beta(TfmDrag::kHklBenyahia, eps, re, mu, d),
                dpm::drag_beta(dpm::DragModel::kHklBenyahia, eps, re, mu, d));
      EXPECT_EQ(tfm_drag_beta(TfmDrag::kErgunWenYu, eps, re, mu, d),
                dpm::drag_beta(dpm::DragModel::kErgunWenYu, eps, re, mu, d));
    }
  // Stokes-limit Koch-Hill at eps_s 0.3, N2 1 bar (design note 2.8.3): 1745 kg m^-3 s^-1.
  EXPECT_NEAR(tfm_drag_beta(TfmDrag::kKochHill, 0.3, 0.0, mu, d), 1744.9765, 1e-3);
  // Eq. 5.12: python3 -c "from math import *; p=.3; f=1-p; print(18*1.747e-5/5e-4**2*(10*p*p/f+f**3*p*(1+1.5*sqrt(p))))"
  EXPECT_NEAR(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.3, 0.0, mu, d), 1852.99362, 1e-4);
  EXPECT_EQ(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.3, 50.0, mu, d), tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.3, 0.0, mu, d));
  // In units of 18 mu / d^2 at eps_s 0.6: 9.0830 (eq. 5.12) vs 9.0000 (Koch-Hill, eps_f^2 phi F0).
  const double unit = 18.0 * mu / (d * d);
  EXPECT_NEAR(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.6, 0.0, mu, d) / unit, 9.083017, 1e-6);
  EXPECT_NEAR(tfm_drag_beta(TfmDrag::kKochHill, 0.6, 0.0, mu, d) / unit, 9.0, 1e-12);
  EXPECT_EQ(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.0, 0.0, mu, d), 0.0);
}

TEST(UnitTfmFriction, JohnsonJacksonAngleAndValues) {
  const JohnsonJacksonFriction jj{JohnsonJacksonOptions{}};
  // 28.5 degrees -> 0.4974188368 rad, sin = 0.4771587603 (sin(28.5 rad) would be -0.2237556).
  EXPECT_NEAR(jj.angle_rad(), 0.4974188368, 1e-10);
  EXPECT_NEAR(jj.sin_angle(), 0.4771587603, 1e-10);
  EXPECT_EQ(jj.pressure(0.5), 0.0);
  EXPECT_EQ(jj.pressure(0.3), 0.0);
  // Fr (eps - 0.5)^2 / max(0.62 - eps, 0.05)^5: 74.373773 Pa at 0.55, 1600 at 0.6 (delta_min floor).
  EXPECT_NEAR(jj.pressure(0.55), 74.3737728, 1e-6);
  EXPECT_NEAR(jj.pressure(0.6), 1600.0, 1e-8);
  EXPECT_NEAR(jj.viscosity(0.55) / jj.pressure(0.55), 0.5 * 0.4771587603, 1e-10);
  EXPECT_GT(jj.pressure(0.61), jj.pressure(0.55));
  JohnsonJacksonOptions o;
  o.phi_deg = 90.1;
  expect_option_error([&] { JohnsonJacksonFriction{o}; }, {"phi_deg", "90.1", "degrees"});
  o = {};
  o.eps_s_max = 0.4;
  expect_option_error([&] { o.validate(); }, {"eps_s_max", "0.4", "eps_s_min"});
  EXPECT_THROW(jj.pressure(kNaN), ect::OptionError);
  EXPECT_THROW(jj.pressure(1.0), ect::OptionError);
}

TEST(BadInputTfmClosures, OutOfRangeAndNonFinite) {
  const KtgfOptions o;
  expect_option_error([&] { radial_g0(o, 0.644); }, {"eps_s", "0.644", "< 0.644"});
  expect_option_error([&] { radial_g0(o, -0.01); }, {"eps_s", "-0.01", "0 <= eps_s"});
  EXPECT_THROW(radial_g0(o, kNaN), ect::OptionError);
  EXPECT_THROW(radial_g0(o, kInf), ect::OptionError);
  EXPECT_THROW(radial_g0(RadialModel::kCarnahanStarling, 1.0), ect::OptionError);
  EXPECT_NO_THROW(radial_g0(RadialModel::kCarnahanStarling, 0.9));
  EXPECT_THROW(radial_g0(RadialModel::kMaAhmadi, 0.3, 1.2), ect::OptionError);
  expect_option_error([&] { solids_pressure(o, 0.3, -1e-3); }, {"theta", "-0.001", ">= 0"});
  EXPECT_THROW(solids_pressure(o, 0.3, kNaN), ect::OptionError);
  EXPECT_THROW(bulk_viscosity(o, 0.3, kInf), ect::OptionError);
  EXPECT_THROW(conductivity(o, 0.7, 1e-2), ect::OptionError);
  expect_option_error([&] { shear_viscosity(o, 0.0, 1e-2); }, {"eps_s", "0", "shear_viscosity_eff"});
  EXPECT_THROW(shear_viscosity_eff(o, kNaN, 1e-2), ect::OptionError);
  EXPECT_THROW(dissipation(o, 0.3, 1e-2, kNaN), ect::OptionError);
  EXPECT_THROW(ktgf_point(o, 0.65, 1e-2), ect::OptionError);
  EXPECT_THROW(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 1.0, 0.0, 1.8e-5, 5e-4), ect::OptionError);
  EXPECT_THROW(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.3, -1.0, 1.8e-5, 5e-4), ect::OptionError);
  EXPECT_THROW(tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.3, 0.0, 0.0, 5e-4), ect::OptionError);
  EXPECT_THROW(tfm_drag_beta(TfmDrag::kKochHill, kNaN, 0.0, 1.8e-5, 5e-4), ect::OptionError);
  // Options name the field, the value and the constraint.
  KtgfOptions bad;
  bad.restitution = 1.5;
  expect_option_error([&] { bad.validate(); }, {"ktgf options", "restitution", "1.5", "<= 1"});
  bad = {};
  bad.d_m = -1e-3;
  expect_option_error([&] { bad.validate(); }, {"d_m", "-0.001", "> 0"});
  bad = {};
  bad.eps_s_max = kNaN;
  expect_option_error([&] { bad.validate(); }, {"eps_s_max", "nan", "finite"});
  bad = {};
  bad.rho_s_kg_m3 = 0.0;
  EXPECT_THROW(bad.validate(), ect::OptionError);
  EXPECT_NO_THROW(KtgfOptions{}.validate());
}

TEST(BadInputTfmClosures, ClosureOptionsValidateTheSelectedParts) {
  TfmClosureOptions o;
  EXPECT_NO_THROW(o.validate());
  EXPECT_EQ(o.drag, TfmDrag::kKochHill);
  EXPECT_EQ(o.friction, FrictionModel::kNone);
  o.johnson_jackson.phi_deg = -5.0;  // unused while friction = none
  EXPECT_NO_THROW(o.validate());
  o.friction = FrictionModel::kJohnsonJackson;
  expect_option_error([&] { o.validate(); }, {"johnson-jackson options", "phi_deg", "-5"});
  o = {};
  o.ktgf.restitution = 0.0;
  expect_option_error([&] { o.validate(); }, {"ktgf options", "restitution", "0 < restitution"});
}

TEST(UnitTfmClosures, SolidsPressureDerivativeMatchesFiniteDifferences) {
  for (RadialModel m : {RadialModel::kMaAhmadi, RadialModel::kCarnahanStarling, RadialModel::kSinclairJackson,
                        RadialModel::kLunSavage}) {
    KtgfOptions o;
    o.radial = m;
    for (double eps : {0.05, 0.3, 0.55, 0.62}) {
      const double h = 1e-6;
      const double fd_g0 = (radial_g0(o, eps + h) - radial_g0(o, eps - h)) / (2 * h);
      EXPECT_NEAR(radial_g0_derivative(m, eps, o.eps_s_max) / fd_g0, 1.0, 1e-6) << to_string(m) << " " << eps;
      const double fd = (solids_pressure(o, eps + h, 1e-2) - solids_pressure(o, eps - h, 1e-2)) / (2 * h);
      EXPECT_NEAR(solids_pressure_derivative(o, eps, 1e-2) / fd, 1.0, 1e-6) << to_string(m) << " " << eps;
      EXPECT_NEAR(ktgf_point(o, eps, 1e-2).dp_s_deps / fd, 1.0, 1e-6);
    }
  }
  // Ma-Ahmadi at eps_s = 0: dg0/deps = 2.5 (the virial coefficient), so dp_s/deps = rho_s theta.
  EXPECT_NEAR(radial_g0_derivative(RadialModel::kMaAhmadi, 0.0), 2.5, 1e-12);
  EXPECT_NEAR(solids_pressure_derivative(KtgfOptions{}, 0.0, 1e-2), 925.0 * 1e-2, 1e-12);
}

TEST(UnitTfmClosures, PlasticLimiterIsZeroBelowStarAndStiffAbove) {
  PlasticFrictionOptions p;  // MFiX constants: 1e25 Pa, exponent 10, eps_s* 0.63
  EXPECT_EQ(p.pressure(0.62), 0.0);
  EXPECT_EQ(p.derivative(0.63), 0.0);
  EXPECT_NEAR(p.pressure(0.64), 1e25 * std::pow(0.01, 10), 1e-6 * 1e5);  // 1e5 Pa
  EXPECT_NEAR(p.derivative(0.64), 1e26 * std::pow(0.01, 9), 1e-6 * 1e8);
  TfmClosureOptions o;
  o.friction = FrictionModel::kPlastic;
  o.plastic.exponent = 1.0;
  expect_option_error([&] { o.validate(); }, {"closures.plastic", "exponent", "[2, 20]"});
  EXPECT_EQ(friction_model_from_string("plastic"), FrictionModel::kPlastic);
}
