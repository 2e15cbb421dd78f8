// Terminal velocity of one particle in quiescent nitrogen, one-way coupled (design note 1.10.2):
// the DEM integrates m dv/dt = m g - V grad p + c (u_f - v) with u_f = 0, hydrostatic grad p =
// rho_g g, and the Koch-Hill coefficient c = 3 pi mu d F(phi = 0, Re_p) evaluated at the
// current velocity through the external-force hook.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ect/sim/dpm/dem.hpp"
#include "ect/sim/dpm/drag.hpp"

using namespace ect::sim::dpm;

namespace {

constexpr double kD = 0.5e-3, kRhoP = 925.0, kG = 9.81;

double gas_density(double pressure_pa) { return pressure_pa * 0.0280134 / (8.314462618 * 293.15); }  // N2, 20 C

// Analytic terminal velocity: weight minus buoyancy = drag, solved by bisection.
double analytic_terminal_velocity(double rho_g, double mu) {
  const double volume = std::numbers::pi / 6.0 * kD * kD * kD;
  const double net_weight = volume * (kRhoP - rho_g) * kG;
  double lo = 0.0, hi = 20.0;
  for (int k = 0; k < 200; ++k) {
    const double v = 0.5 * (lo + hi);
    const double re = particle_reynolds(1.0, rho_g, v, kD, mu);
    (drag_coefficient(DragModel::kKochHill, 0.0, re, mu, kD) * v > net_weight ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

double simulated_terminal_velocity(double rho_g, double mu) {
  DemOptions o;
  o.integrator = Integrator::kEuler;
  o.dt_s = 1e-4;                       // no contacts: the drag relaxation time (>= 0.013 s) limits dt
  o.max_dt_over_contact_time = 1e3;
  o.skin_m = 1.0;  // one particle: a 1 m skin keeps the cell grid tiny and rebuilds rare
  o.box_lo_m = {-1e-3, -1e-3, -5.0};
  o.box_hi_m = {1e-3, 1e-3, 0.01};
  o.threads = 1;
  ParticleStore p;
  p.add_sphere(0, 0, 0, kD, kRhoP);
  DemSystem s(o, p);
  const double volume = std::numbers::pi / 6.0 * kD * kD * kD;
  s.set_external_force_hook([&](double, const ParticleStore& st, ExternalForce& f) {
    const double speed = std::sqrt(st.vx[0] * st.vx[0] + st.vy[0] * st.vy[0] + st.vz[0] * st.vz[0]);
    const double c = drag_coefficient(DragModel::kKochHill, 0.0, particle_reynolds(1.0, rho_g, speed, kD, mu), mu, kD);
    f.fx[0] = -c * st.vx[0];
    f.fy[0] = -c * st.vy[0];
    f.fz[0] = -c * st.vz[0] + volume * rho_g * kG;  // -V grad p, hydrostatic gas
  });
  s.run(20000);  // 2 s: more than ten relaxation times at every pressure here
  return -s.particles().vz[0];
}

}  // namespace

TEST(VerificationDpmTerminalVelocity, OneWayCoupledKochHillAt1And8And64Bar) {
  const double mu = 1.747e-5;
  for (double bar : {1.0, 8.0, 64.0}) {
    const double rho_g = gas_density(bar * 1e5);
    const double expected = analytic_terminal_velocity(rho_g, mu);
    EXPECT_NEAR(simulated_terminal_velocity(rho_g, mu) / expected, 1.0, 0.005) << bar << " bar";
  }
}

TEST(KnownAnswerDpmTerminalVelocity, DesignNoteValues) {
  // Design note 1.10.2: 1.890 (1 bar), 0.734 (8 bar), 0.259 m/s (64 bar); Stokes check 0.1255 m/s
  // with mu = 1e-3 Pa s and rho_g = 1.15 kg/m^3.
  const double mu = 1.747e-5;
  EXPECT_NEAR(analytic_terminal_velocity(gas_density(1e5), mu), 1.890, 0.0015);
  EXPECT_NEAR(analytic_terminal_velocity(gas_density(8e5), mu), 0.734, 0.0015);
  EXPECT_NEAR(analytic_terminal_velocity(gas_density(64e5), mu), 0.259, 0.0015);
  EXPECT_NEAR(simulated_terminal_velocity(1.15, 1e-3) / 0.1255, 1.0, 0.005);
}
