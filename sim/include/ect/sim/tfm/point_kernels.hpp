#pragma once
// Point (0-D) kernels of the two-fluid model: the per-cell updates the TFM solver performs, written
// exactly as the solver will perform them, so that they can be verified against closed-form solutions.
//
// (a) Granular temperature, homogeneous (u_s = 0, uniform eps_s, grad theta = 0). Thesis eq. 2.40 reduces to
//       (3/2) eps_s rho_s dtheta/dt = -3 beta theta - gamma(theta),   gamma = gamma_coef(theta) theta
//     (gamma of Table 2.3, closures.hpp). Both sinks are implicit (a negative Sp term, as OpenFOAM's
//     ThetaEqn and design note 2.5) with the coefficient lagged at the old theta (Picard linearisation):
//       (3/2) eps_s rho_s (theta1 - theta0)/dt = -(3 beta + gamma_coef(theta0)) theta1
//       => theta1 = theta0 / (1 + dt (3 beta + gamma_coef(theta0)) / ((3/2) eps_s rho_s))
//     It keeps theta > 0 for any dt and is first-order accurate; the result is floored at kThetaMin.
//     Without gas (beta = 0) the exact solution is Haff's law theta(t) = theta0 / (1 + t/tau)^2 with
//       1/tau = 4 (1 - e^2) eps_s g0 sqrt(theta0) / (d sqrt(pi)).
//
// (b) Interphase drag, two uniform phases, one velocity component, backward Euler with the drag implicit
//     in both phases (partial elimination, PEA, as MFiX; equivalent to the 2x2 solve per face):
//       a_g (u_g1 - u_g0)/dt = S_g - beta (u_g1 - u_s1),    a_g = eps_g rho_g
//       a_s (u_s1 - u_s0)/dt = S_s + beta (u_g1 - u_s1),    a_s = eps_s rho_s
//     S_g, S_s [N m^-3] are the explicit rest of each momentum equation (pressure gradient, gravity, ...).
//     With S = 0 the slip u_g - u_s decays by exactly 1/(1 + k dt) per step, k = beta (1/a_s + 1/a_g),
//     and the mixture momentum a_g u_g + a_s u_s is conserved; the exact solution is exp(-k t).
#include "ect/sim/tfm/closures.hpp"

namespace ect::sim::tfm {

// (a) One implicit step of the homogeneous granular-temperature equation. eps_s in (0, radial limit),
// theta0 finite >= 0 [m^2/s^2], dt_s finite > 0, beta_kg_m3_s finite >= 0 (0 = no gas). Returns theta1.
double granular_temperature_step(const KtgfOptions& o, double eps_s, double theta0, double dt_s,
                                 double beta_kg_m3_s = 0.0);

// 1/tau of Haff's law at (eps_s, theta0) [s^-1] from the options' g0 and restitution.
double haff_inverse_time(const KtgfOptions& o, double eps_s, double theta0);

struct TwoPhaseVelocity {
  double u_g = 0;  // gas velocity component [m/s]
  double u_s = 0;  // solids velocity component [m/s]
};

struct DragRelaxationInput {
  double eps_s = 0.3;         // solids fraction, 0 < eps_s < 1 (eps_g = 1 - eps_s)
  double rho_s_kg_m3 = 925;   // particle density
  double rho_g_kg_m3 = 1.149; // gas density
  double beta_kg_m3_s = 0;    // interphase momentum transfer coefficient, >= 0
  double s_g_n_m3 = 0;        // explicit source of the gas momentum equation
  double s_s_n_m3 = 0;        // explicit source of the solids momentum equation
  void validate() const;
};

// (b) One PEA step of the coupled drag relaxation from `v0` over dt_s (finite > 0).
TwoPhaseVelocity drag_relaxation_step(const DragRelaxationInput& in, TwoPhaseVelocity v0, double dt_s);

// k = beta (1/(eps_s rho_s) + 1/(eps_g rho_g)) [s^-1], the slip decay rate.
double drag_relaxation_rate(const DragRelaxationInput& in);

}  // namespace ect::sim::tfm
