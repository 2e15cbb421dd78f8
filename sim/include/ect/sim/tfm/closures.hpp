#pragma once
// Closures of the two-fluid model (TFM): kinetic theory of granular flow (KTGF, thesis section 2.3,
// Table 2.3, after Nieuwland et al. 1996 and Goldschmidt et al. 2001), the interphase drag and an
// optional frictional stress. Point functions only; the solver (not built yet) evaluates them per cell.
//
// Units: SI. eps_s = solids volume fraction [-], theta = granular temperature [m^2 s^-2]
// (thesis eq. 2.38: theta = <C.C>/3), rho_s = particle density [kg m^-3], d = particle
// diameter [m], e = normal coefficient of restitution [-].
//
// Convention (why "per unit eps_s"): the solids momentum equation (thesis eq. 2.37) carries
// -grad p_s - div(eps_s tau_s) and the granular-temperature equation -div(eps_s q_s). So p_s is a
// total pressure [Pa], but lambda_s, mu_s and kappa_s as printed in Table 2.3 are *per unit eps_s*:
// the physical (mixture) viscosity is eps_s mu_s. The dissipation gamma is a *total* rate per unit
// mixture volume [W m^-3] that enters the theta equation as -gamma (it carries eps_s^2).
// The *_eff functions return eps_s times the coefficient, finite at eps_s = 0 (dilute limit).
//
// Granular-temperature equation (thesis eq. 2.40 / 5.15, printed garbled; standard form, see docs/tfm.md):
//   (3/2)[d(eps_s rho_s theta)/dt + div(eps_s rho_s theta u_s)]
//       = -(p_s I + eps_s tau_s):grad u_s - div(eps_s q_s) - 3 beta theta - gamma
//
// Table 2.3 (e = e_n):
//   p_s      = [1 + 2(1+e) eps_s g0] eps_s rho_s theta                                       [Pa]
//   tau_s    = -[(lambda_s - 2/3 mu_s)(div u_s) I + mu_s (grad u_s + grad u_s^T)]
//   lambda_s = (4/3) eps_s rho_s d g0 (1+e) sqrt(theta/pi)                                    [Pa s]
//   mu_s     = 1.01600 (5/96) pi rho_s d sqrt(theta/pi) [1 + (8/5)((1+e)/2) eps_s g0][1 + (8/5) eps_s g0]
//              / (eps_s g0)  +  (4/5) eps_s rho_s d g0 (1+e) sqrt(theta/pi)                  [Pa s]
//   q_s      = -kappa_s grad theta
//   kappa_s  = 1.02513 (75/384) pi rho_s d sqrt(theta/pi) [1 + (12/5)((1+e)/2) eps_s g0][1 + (12/5) eps_s g0]
//              / (eps_s g0)  +  2 eps_s rho_s d g0 (1+e) sqrt(theta/pi)                      [kg m^-1 s^-1]
//   gamma    = 3 (1 - e^2) eps_s^2 rho_s g0 theta [(4/d) sqrt(theta/pi) - div u_s]          [W m^-3]
// Dilute limits (eps_s -> 0, g0 -> 1): eps_s mu_s -> 1.016 (5/96) pi rho_s d sqrt(theta/pi) and
// eps_s kappa_s -> 1.02513 (75/384) pi rho_s d sqrt(theta/pi) (Chapman-Enskog with Sonine corrections).
// theta below kThetaMin (1e-12, the thesis minimum) is evaluated as kThetaMin.
//
// Radial distribution g0 (RadialModel):
//   ma-ahmadi (default; Ma & Ahmadi 1986, the resolved Table 2.3 form, eps_s,max = 0.644):
//     g0 = [1 + 2.5 eps + 4.5904 eps^2 + 4.515439 eps^3] / [1 - (eps/eps_max)^3]^0.67802
//     (the transcript's numerator lost the 2.5 eps term, prints 4.515436 and 0.678202; docs/tfm.md)
//   carnahan-starling: g0 = (1 - eps/2) / (1 - eps)^3                (no packing limit; eps < 1)
//   sinclair-jackson:  g0 = 1 / (1 - (eps/eps_max)^(1/3))
//   lun-savage:        g0 = (1 - eps/eps_max)^(-2.5 eps_max)
//   All require 0 <= eps_s < eps_max (carnahan-starling: < 1) and diverge at that limit.
//
// Drag (TfmDrag), beta [kg m^-3 s^-1] with phi = eps_s, eps_f = 1 - phi:
//   koch-hill (default; thesis 2.3 "same as the DPM", eq. 2.7-2.10), hkl-benyahia, ergun-wen-yu:
//     exactly the DPM closures of ect/sim/dpm/drag.hpp (drag_beta), Re_p = eps_f rho_f |u_f - u_s| d / mu.
//   vdh2005-stokes (thesis eq. 5.12, Van der Hoef, Beetstra & Kuipers 2005, Stokes limit only):
//     beta = 18 mu / d^2 (10 eps_s^2 / eps_f + eps_f^3 eps_s (1 + 1.5 sqrt(eps_s)))   (Re_p ignored)
//
// Frictional stress (FrictionModel, default none: the thesis has none; g0 alone limits packing):
//   johnson-jackson (Johnson & Jackson 1987 as OpenFOAM's JohnsonJacksonFrictionalStress):
//     p_f  = Fr (eps_s - eps_min)^eta / max(eps_max_f - eps_s, delta_min)^p  for eps_s > eps_min, else 0  [Pa]
//     mu_f = (0.5 s) p_f sin(phi_f)   [Pa s], per unit eps_s like mu_s (OpenFOAM adds alpha rho nu_f with
//            nu_f = 0.5 s (p_f / rho) sin(phi_f) to the phase stress; the 0.5 s factor and delta_min = 0.05
//            (alphaDeltaMin) are recalled from OpenFOAM's source, not re-read: docs/tfm.md section 4)
//   phi_f is given in degrees and converted to radians once, in the JohnsonJacksonFriction constructor.
//   plastic (the packing limiter of MFiX's Schaeffer model, P* = 1e25 (eps_g* - eps_g)^10 Pa):
//     p_f = coef (eps_s - eps_s*)^n for eps_s > eps_s*, else 0; no frictional viscosity. It only keeps
//     eps_s from reaching the radial limit where theta is too small for p_s to resist compaction.
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"

namespace ect::sim::tfm {

inline constexpr double kThetaMin = 1e-12;       // m^2 s^-2, lower bound of theta (thesis)
inline constexpr double kMaAhmadiEpsMax = 0.644;  // packing limit in g0 (thesis 2.3; "0.36" in ch. 7 is 1 - 0.644)

enum class RadialModel { kMaAhmadi, kCarnahanStarling, kSinclairJackson, kLunSavage };
inline constexpr std::array<std::pair<RadialModel, std::string_view>, 4> kRadialModelNames{{
    {RadialModel::kMaAhmadi, "ma-ahmadi"},
    {RadialModel::kCarnahanStarling, "carnahan-starling"},
    {RadialModel::kSinclairJackson, "sinclair-jackson"},
    {RadialModel::kLunSavage, "lun-savage"},
}};
inline std::string to_string(RadialModel m) { return enum_to_string(kRadialModelNames, m); }
inline RadialModel radial_model_from_string(std::string_view s) {
  return enum_from_string(kRadialModelNames, s, "radial model");
}

enum class TfmDrag { kKochHill, kVdh2005Stokes, kHklBenyahia, kErgunWenYu };
inline constexpr std::array<std::pair<TfmDrag, std::string_view>, 4> kTfmDragNames{{
    {TfmDrag::kKochHill, "koch-hill"},
    {TfmDrag::kVdh2005Stokes, "vdh2005-stokes"},
    {TfmDrag::kHklBenyahia, "hkl-benyahia"},
    {TfmDrag::kErgunWenYu, "ergun-wen-yu"},
}};
inline std::string to_string(TfmDrag m) { return enum_to_string(kTfmDragNames, m); }
inline TfmDrag tfm_drag_from_string(std::string_view s) { return enum_from_string(kTfmDragNames, s, "drag"); }

enum class FrictionModel { kNone, kJohnsonJackson, kPlastic };
inline constexpr std::array<std::pair<FrictionModel, std::string_view>, 3> kFrictionModelNames{{
    {FrictionModel::kNone, "none"},
    {FrictionModel::kJohnsonJackson, "johnson-jackson"},
    {FrictionModel::kPlastic, "plastic"},
}};
inline std::string to_string(FrictionModel m) { return enum_to_string(kFrictionModelNames, m); }
inline FrictionModel friction_model_from_string(std::string_view s) {
  return enum_from_string(kFrictionModelNames, s, "friction");
}

// Particle and KTGF parameters (thesis Table 5.4 particles by default: LLDPE 0.5 mm, 925 kg/m^3, e 0.8).
struct KtgfOptions {
  RadialModel radial = RadialModel::kMaAhmadi;
  double eps_s_max = kMaAhmadiEpsMax;  // packing limit of g0 (unused by carnahan-starling)
  double restitution = 0.8;            // e_n in (0, 1]
  double d_m = 0.5e-3;                 // particle diameter
  double rho_s_kg_m3 = 925.0;          // particle density
  // Throws OptionError naming the field, its value and the constraint.
  void validate() const;
};

// Largest admissible eps_s of the radial model (exclusive): eps_s_max, or 1 for carnahan-starling.
double radial_limit(RadialModel model, double eps_s_max);

// g0 [-] of the model; requires finite 0 <= eps_s < radial_limit(model, eps_s_max) (throws otherwise).
double radial_g0(RadialModel model, double eps_s, double eps_s_max = kMaAhmadiEpsMax);
inline double radial_g0(const KtgfOptions& o, double eps_s) { return radial_g0(o.radial, eps_s, o.eps_s_max); }

// dg0/deps_s [-] (analytic); same domain as radial_g0 (sinclair-jackson: infinite at eps_s = 0).
double radial_g0_derivative(RadialModel model, double eps_s, double eps_s_max = kMaAhmadiEpsMax);

// Table 2.3 closures. eps_s as radial_g0 (mu_s, kappa_s additionally eps_s > 0); theta finite and >= 0,
// evaluated as max(theta, kThetaMin). The options are not re-validated here (call validate() once).
double solids_pressure(const KtgfOptions& o, double eps_s, double theta);   // p_s [Pa], total
// dp_s/deps_s at fixed theta [Pa]: rho_s theta [1 + 4(1+e) eps_s g0 + 2(1+e) eps_s^2 dg0/deps_s]; the
// solids compressibility of the solver's eps_s correction.
double solids_pressure_derivative(const KtgfOptions& o, double eps_s, double theta);
double bulk_viscosity(const KtgfOptions& o, double eps_s, double theta);    // lambda_s [Pa s], per unit eps_s
double shear_viscosity(const KtgfOptions& o, double eps_s, double theta);   // mu_s [Pa s], per unit eps_s
double conductivity(const KtgfOptions& o, double eps_s, double theta);      // kappa_s [kg/(m s)], per unit eps_s
double shear_viscosity_eff(const KtgfOptions& o, double eps_s, double theta);  // eps_s mu_s [Pa s], eps_s >= 0
double conductivity_eff(const KtgfOptions& o, double eps_s, double theta);     // eps_s kappa_s, eps_s >= 0
// gamma [W m^-3], total per unit mixture volume; div_us_1_s = div u_s [s^-1] (0 for homogeneous cooling).
double dissipation(const KtgfOptions& o, double eps_s, double theta, double div_us_1_s = 0.0);
// gamma / theta [kg m^-3 s^-1] at theta: the coefficient the solver treats implicitly (-Sp theta).
double dissipation_coefficient(const KtgfOptions& o, double eps_s, double theta, double div_us_1_s = 0.0);

// Every Table 2.3 quantity of one cell in one pass (what the solver's fused closure loop computes).
struct KtgfPoint {
  double g0 = 0;           // [-]
  double p_s = 0;          // [Pa]
  double lambda_s = 0;     // [Pa s], per unit eps_s
  double eps_mu_s = 0;     // eps_s mu_s [Pa s]
  double eps_kappa_s = 0;  // eps_s kappa_s [kg/(m s)]
  double gamma_coef = 0;   // gamma / theta [kg m^-3 s^-1], div u_s = 0 part
  double dp_s_deps = 0;    // dp_s/deps_s at fixed theta [Pa] (sinclair-jackson at eps_s = 0: the dg0 term taken as 0)
};
KtgfPoint ktgf_point(const KtgfOptions& o, double eps_s, double theta);

// Interphase momentum transfer coefficient beta [kg m^-3 s^-1] (see the header comment).
// eps_s in [0, 1), re_p >= 0 (diameter based, eq. 2.8), mu_pa_s > 0, d_m > 0; throws OptionError otherwise.
double tfm_drag_beta(TfmDrag model, double eps_s, double re_p, double mu_pa_s, double d_m);

// Johnson-Jackson frictional stress, OpenFOAM tutorial fluidisedBed constants by default.
struct JohnsonJacksonOptions {
  double fr_pa = 0.05;           // Fr
  double eta = 2.0;              // exponent of (eps_s - eps_min)
  double p = 5.0;                // exponent of (eps_max - eps_s)
  double phi_deg = 28.5;         // internal friction angle [degrees]
  double eps_s_min = 0.5;        // friction starts above this solids fraction
  double eps_s_max = 0.62;       // packing limit of the frictional pressure
  double delta_min = 0.05;       // floor of eps_max - eps_s (OpenFOAM alphaDeltaMin; keeps p_f finite)
  void validate() const;
};

class JohnsonJacksonFriction {
 public:
  // Validates the options and converts phi_deg to radians (once).
  explicit JohnsonJacksonFriction(const JohnsonJacksonOptions& o);
  double angle_rad() const { return angle_rad_; }
  double sin_angle() const { return sin_angle_; }
  // p_f [Pa]; eps_s finite in [0, 1).
  double pressure(double eps_s) const;
  // mu_f = (0.5 s) p_f sin(phi_f) [Pa s], per unit eps_s.
  double viscosity(double eps_s) const;

 private:
  JohnsonJacksonOptions o_;
  double angle_rad_ = 0;
  double sin_angle_ = 0;
};

// Packing limiter (FrictionModel::kPlastic), MFiX constants by default.
struct PlasticFrictionOptions {
  double coef_pa = 1e25;     // P*
  double exponent = 10.0;    // n
  double eps_s_star = 0.63;  // solids fraction where it starts (MFiX ep_star = 1 - eps_g*)
  void validate() const;
  double pressure(double eps_s) const;    // p_f [Pa]
  double derivative(double eps_s) const;  // dp_f/deps_s [Pa]
};

// The closure choices of one TFM run (what the solver's Options will embed).
struct TfmClosureOptions {
  KtgfOptions ktgf{};
  TfmDrag drag = TfmDrag::kKochHill;
  FrictionModel friction = FrictionModel::kNone;
  JohnsonJacksonOptions johnson_jackson{};  // used when friction = johnson-jackson
  PlasticFrictionOptions plastic{};          // used when friction = plastic
  // Validates ktgf always and johnson_jackson when it is selected (messages name the nested field).
  void validate() const;
};

}  // namespace ect::sim::tfm
