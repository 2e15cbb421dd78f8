#include "ect/sim/tfm/point_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::sim::tfm {

double granular_temperature_step(const KtgfOptions& o, double eps_s, double theta0, double dt_s,
                                 double beta_kg_m3_s) {
  const std::string w = "granular temperature step";
  require(std::isfinite(dt_s) && dt_s > 0.0, w, "dt_s", dt_s, "finite and > 0");
  require(std::isfinite(beta_kg_m3_s) && beta_kg_m3_s >= 0.0, w, "beta_kg_m3_s", beta_kg_m3_s, "finite and >= 0");
  require(eps_s > 0.0, w, "eps_s (solids fraction)", eps_s, "> 0 (no granular temperature without solids)");
  // Lagged (Picard) coefficient: linear in theta1, so the update is one division and stays positive.
  const double sp = 3.0 * beta_kg_m3_s + dissipation_coefficient(o, eps_s, theta0);
  const double theta = std::max(theta0, kThetaMin);
  const double theta1 = theta / (1.0 + dt_s * sp / (1.5 * eps_s * o.rho_s_kg_m3));
  return std::max(theta1, kThetaMin);
}

double haff_inverse_time(const KtgfOptions& o, double eps_s, double theta0) {
  require(std::isfinite(theta0) && theta0 >= 0.0, "haff time", "theta0", theta0, "finite and >= 0");
  const double e = o.restitution;
  return 4.0 * (1.0 - e * e) * eps_s * radial_g0(o, eps_s) * std::sqrt(theta0) /
         (o.d_m * std::sqrt(std::numbers::pi));
}

void DragRelaxationInput::validate() const {
  const std::string w = "drag relaxation";
  require(std::isfinite(eps_s) && eps_s > 0.0 && eps_s < 1.0, w, "eps_s", eps_s, "finite and 0 < eps_s < 1");
  require(std::isfinite(rho_s_kg_m3) && rho_s_kg_m3 > 0.0, w, "rho_s_kg_m3", rho_s_kg_m3, "finite and > 0");
  require(std::isfinite(rho_g_kg_m3) && rho_g_kg_m3 > 0.0, w, "rho_g_kg_m3", rho_g_kg_m3, "finite and > 0");
  require(std::isfinite(beta_kg_m3_s) && beta_kg_m3_s >= 0.0, w, "beta_kg_m3_s", beta_kg_m3_s, "finite and >= 0");
  require(std::isfinite(s_g_n_m3), w, "s_g_n_m3", s_g_n_m3, "finite");
  require(std::isfinite(s_s_n_m3), w, "s_s_n_m3", s_s_n_m3, "finite");
}

double drag_relaxation_rate(const DragRelaxationInput& in) {
  in.validate();
  return in.beta_kg_m3_s * (1.0 / (in.eps_s * in.rho_s_kg_m3) + 1.0 / ((1.0 - in.eps_s) * in.rho_g_kg_m3));
}

TwoPhaseVelocity drag_relaxation_step(const DragRelaxationInput& in, TwoPhaseVelocity v0, double dt_s) {
  in.validate();
  const std::string w = "drag relaxation";
  require(std::isfinite(dt_s) && dt_s > 0.0, w, "dt_s", dt_s, "finite and > 0");
  require(std::isfinite(v0.u_g), w, "u_g", v0.u_g, "finite");
  require(std::isfinite(v0.u_s), w, "u_s", v0.u_s, "finite");
  const double ag = (1.0 - in.eps_s) * in.rho_g_kg_m3 / dt_s;  // gas diagonal without drag
  const double as = in.eps_s * in.rho_s_kg_m3 / dt_s;          // solids diagonal without drag
  const double b = in.beta_kg_m3_s;
  const double rg = ag * v0.u_g + in.s_g_n_m3;  // right-hand sides
  const double rs = as * v0.u_s + in.s_s_n_m3;
  // Partial elimination: the gas equation gives u_g1 = (rg + b u_s1)/(ag + b); substituted into the solids
  // equation the coupling becomes a diagonal term, so u_s1 needs no iteration.
  const double ag_b = ag + b;
  const double diag_s = as + b * ag / ag_b;  // = as + b - b^2/(ag + b), without the cancellation
  TwoPhaseVelocity v1;
  v1.u_s = (rs + b * rg / ag_b) / diag_s;
  v1.u_g = (rg + b * v1.u_s) / ag_b;
  return v1;
}

}  // namespace ect::sim::tfm
