#pragma once
// Gas-particle drag closures of the discrete particle model (thesis section 2.2.1).
//
// Every closure is written as a dimensionless drag F(phi, Re_p) normalised by Stokes:
//
//     beta = 18 mu eps_f^2 phi F / d^2                 [kg m^-3 s^-1]          (thesis eq. 2.7)
//     Re_p = eps_f rho_f |u_f - v| d / mu              (diameter based)         (thesis eq. 2.8)
//
// with phi = eps_s = 1 - eps_f the local solids fraction. The force on one particle of volume
// V is (V beta / eps_s)(u_f - v) = 3 pi mu d eps_f^2 F (u_f - v)  (thesis eq. 2.4), which is
// Stokes' 3 pi mu d for phi -> 0, Re_p -> 0 in every closure below.
//
// kKochHill (default): thesis eq. 2.7-2.10 at all Re_p (the thesis's "if Re_p > 40" is the
//   condition of Hill-Koch-Ladd's high-Re branch, not applied by the thesis's own code family):
//     F  = F0(phi) + 1/2 F3(phi) Re_p      (the 1/2: Koch & Hill use the radius Reynolds number)
//     F0 = [1 + 3 sqrt(phi/2) + (135/64) phi ln phi + 16.14 phi] / [1 + 0.681 phi - 8.48 phi^2
//          + 8.16 phi^3]   for phi < 0.4,    F0 = 10 phi / eps_f^3   for phi >= 0.4     (eq. 2.9)
//     F3 = 0.0673 + 0.212 phi + 0.0232 / eps_f^5                                      (eq. 2.10)
//   135/64 = 2.109375 as a real number (integer division would give 2: +0.63 % at phi = 0.3).
//   F0 jumps by 1.0 % at phi = 0.4 (thesis form, kept).
// kHklBenyahia: Hill, Koch & Ladd (2001) blended by Benyahia, Syamlal & O'Brien (2006) as in
//   MFiX's DRAG_KOCH_HILL (piecewise in phi and the radius Reynolds number Re = Re_p / 2; see
//   docs/dpm.md for the branches). Uses 17.14 in F0 where the thesis has 16.14.
// kErgunWenYu: Gidaspow (1994): Ergun for eps_f < 0.8, Wen & Yu above,
//     Ergun:  beta = 150 phi^2 mu / (eps_f d^2) + 1.75 phi rho_f |u - v| / d
//             -> F = [150 phi + 1.75 Re_p] / (18 eps_f^3)
//     Wen-Yu: beta = 3/4 C_d phi eps_f rho_f |u - v| / d * eps_f^-2.65,
//             C_d = 24 / Re_p (1 + 0.15 Re_p^0.687) (Re_p < 1000), 0.44 otherwise
//             -> F = (1 + 0.15 Re_p^0.687) eps_f^-4.65   (Re_p < 1000)
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"

namespace ect::sim::dpm {

enum class DragModel { kKochHill, kHklBenyahia, kErgunWenYu };
inline constexpr std::array<std::pair<DragModel, std::string_view>, 3> kDragModelNames{{
    {DragModel::kKochHill, "koch-hill"},
    {DragModel::kHklBenyahia, "hkl-benyahia"},
    {DragModel::kErgunWenYu, "ergun-wen-yu"},
}};
inline std::string to_string(DragModel m) { return enum_to_string(kDragModelNames, m); }
inline DragModel drag_model_from_string(std::string_view s) { return enum_from_string(kDragModelNames, s, "drag"); }

// Koch-Hill pieces (thesis eq. 2.9 and 2.10); phi in [0, 1).
double koch_hill_f0(double phi);
double koch_hill_f3(double phi);

// Dimensionless drag F(phi, Re_p) of the closure; phi in [0, 1), Re_p >= 0 (diameter based,
// eq. 2.8). Throws OptionError for values outside these ranges or non-finite values.
double drag_f(DragModel model, double phi, double re_p);

// Interphase momentum transfer coefficient beta [kg m^-3 s^-1] (eq. 2.7 form for every closure).
// mu_pa_s: gas viscosity [Pa s]; d_m: particle diameter [m].
double drag_beta(DragModel model, double phi, double re_p, double mu_pa_s, double d_m);

// Per-particle drag coefficient c [kg/s] with F_drag = c (u_f - v):
// c = V beta / eps_s = 3 pi mu d eps_f^2 F. Finite at phi = 0 (unlike beta / phi).
double drag_coefficient(DragModel model, double phi, double re_p, double mu_pa_s, double d_m);

// Particle Reynolds number of eq. 2.8: eps_f rho_f |u_f - v| d / mu.
inline double particle_reynolds(double eps_f, double rho_f, double slip_m_s, double d_m, double mu_pa_s) {
  return eps_f * rho_f * slip_m_s * d_m / mu_pa_s;
}

}  // namespace ect::sim::dpm
