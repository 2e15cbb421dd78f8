// Gas-phase solver alone (design note 1.10.12): Poiseuille and Taylor-Green convergence orders,
// divergence to solver tolerance, the implicit sink, inflow/outflow through a porous column,
// bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/gas.hpp"

using namespace ect::sim::dpm;

namespace {

constexpr double kPi = std::numbers::pi;
using B = GasBoundary;

// Channel between no-slip walls at y = 0 and y = H, periodic along x and z, driven by a body
// force G along x. Steady profile u = G/(2 mu) y (H - y). Returns the max error / u_max.
double poiseuille_error(int ny, int flow_axis, int wall_axis, GasLinearSolver solver) {
  const double height = 0.01, mu = 1e-3, rho = 1.0, g = 1.0;
  GasOptions o;
  o.cells = {1, 1, 1};
  o.cells[flow_axis] = 2;
  o.cells[wall_axis] = ny;
  o.lo_m = {0, 0, 0};
  o.hi_m = {0.002, 0.002, 0.002};
  o.hi_m[wall_axis] = height;
  o.lower = {B::kPeriodic, B::kPeriodic, B::kPeriodic};
  o.upper = o.lower;
  o.lower[wall_axis] = o.upper[wall_axis] = B::kWall;
  o.density_kg_m3 = rho;
  o.viscosity_pa_s = mu;
  o.gravity_m_s2 = {0, 0, 0};
  o.body_force_n_m3[flow_axis] = g;
  o.dt_s = rho * height * height / mu;  // backward Euler: the slowest mode shrinks 10x per step
  o.linear_solver = solver;
  GasSolver s(o);
  s.advance(30);
  const double umax = g * height * height / (8.0 * mu);
  double err = 0.0;
  const auto fd = s.face_dims(flow_axis);
  for (int k = 0; k < fd[2]; ++k)
    for (int j = 0; j < fd[1]; ++j)
      for (int i = 0; i < fd[0]; ++i) {
        const double y = s.face_position(flow_axis, i, j, k)[wall_axis];
        const double exact = g / (2.0 * mu) * y * (height - y);
        err = std::max(err, std::abs(s.velocity(flow_axis)[s.face_index(flow_axis, i, j, k)] - exact));
      }
  EXPECT_LT(s.summary().max_divergence_per_s * height / umax, 1e-10);
  return err / umax;
}

double order(double coarse, double fine) { return std::log2(coarse / fine); }

// Decaying Taylor-Green vortex on [0, 2 pi]^2 (periodic), nu = mu/rho:
//   u = sin x cos y F, v = -cos x sin y F, p = rho/4 (cos 2x + cos 2y) F^2, F = exp(-2 nu t).
struct TgResult {
  double error;  // max velocity error / F at t_end
  double max_div;
};
// With a uniform background velocity (c0, c1) the vortex is carried along: x -> x - c t. Then
// the convection term is no longer a pure gradient, so its discretisation shows in the error.
TgResult taylor_green(int n, int steps, double t_end, GasLinearSolver solver, int axis_off = 2, double c0 = 0.0,
                      double c1 = 0.0, GasConvection convection = GasConvection::kCentral) {
  const double rho = 1.0, mu = 0.1, nu = mu / rho;
  GasOptions o;
  o.cells = {n, n, n};
  o.cells[axis_off] = 1;
  o.lo_m = {0, 0, 0};
  o.hi_m = {2 * kPi, 2 * kPi, 2 * kPi};
  o.lower = {B::kPeriodic, B::kPeriodic, B::kPeriodic};
  o.upper = o.lower;
  o.density_kg_m3 = rho;
  o.viscosity_pa_s = mu;
  o.gravity_m_s2 = {0, 0, 0};
  o.dt_s = t_end / steps;
  o.linear_solver = solver;
  o.iccg_tolerance = 1e-12;
  o.convection = convection;
  GasSolver s(o);
  // The two in-plane axes.
  const int a0 = axis_off == 0 ? 1 : 0, a1 = axis_off == 2 ? 1 : 2;
  double t = 0.0;
  auto exact = [&](int a, const std::array<double, 3>& x, double f) {
    const double x0 = x[a0] - c0 * t, x1 = x[a1] - c1 * t;
    return a == a0 ? c0 + std::sin(x0) * std::cos(x1) * f : c1 - std::cos(x0) * std::sin(x1) * f;
  };
  for (int a : {a0, a1}) {
    const auto fd = s.face_dims(a);
    for (int k = 0; k < fd[2]; ++k)
      for (int j = 0; j < fd[1]; ++j)
        for (int i = 0; i < fd[0]; ++i)
          s.velocity(a)[s.face_index(a, i, j, k)] = exact(a, s.face_position(a, i, j, k), 1.0);
  }
  for (int k = 0; k < o.cells[2]; ++k)
    for (int j = 0; j < o.cells[1]; ++j)
      for (int i = 0; i < o.cells[0]; ++i) {
        const auto x = s.cell_centre(i, j, k);
        s.pressure()[(static_cast<std::size_t>(k) * o.cells[1] + j) * o.cells[0] + i] =
            rho / 4.0 * (std::cos(2 * x[a0]) + std::cos(2 * x[a1]));
      }
  s.advance(steps);
  t = t_end;
  const double f = std::exp(-2.0 * nu * t_end);
  double err = 0.0;
  for (int a : {a0, a1}) {
    const auto fd = s.face_dims(a);
    for (int k = 0; k < fd[2]; ++k)
      for (int j = 0; j < fd[1]; ++j)
        for (int i = 0; i < fd[0]; ++i)
          err = std::max(err, std::abs(s.velocity(a)[s.face_index(a, i, j, k)] - exact(a, s.face_position(a, i, j, k), f)));
  }
  return {err / f, s.summary().max_divergence_per_s};
}

}  // namespace

TEST(VerificationGas, PlanePoiseuilleIsSecondOrder) {
  const double e1 = poiseuille_error(8, 0, 1, GasLinearSolver::kDirect);
  const double e2 = poiseuille_error(16, 0, 1, GasLinearSolver::kDirect);
  const double e3 = poiseuille_error(32, 0, 1, GasLinearSolver::kDirect);
  std::printf("Poiseuille max error / u_max: %.4e %.4e %.4e, orders %.3f %.3f\n", e1, e2, e3, order(e1, e2),
              order(e2, e3));
  EXPECT_NEAR(order(e1, e2), 2.0, 0.25);
  EXPECT_NEAR(order(e2, e3), 2.0, 0.25);
  EXPECT_LT(e3, 1e-2);
}

// Square duct (side a, walls on y and z, periodic along x), body force G: the series solution
//   u = 4 G a^2/(mu pi^3) sum_{n odd} (-1)^((n-1)/2) / n^3 [1 - cosh(n pi z/a)/cosh(n pi/2)] cos(n pi y/a)
// with y, z in (-a/2, a/2). Exercises the 3D stencil with walls on two axes.
double duct_error(int n) {
  const double a = 0.01, mu = 1e-3, rho = 1.0, g = 1.0;
  GasOptions o;
  o.cells = {2, n, n};
  o.lo_m = {0, -a / 2, -a / 2};
  o.hi_m = {0.002, a / 2, a / 2};
  o.lower = {B::kPeriodic, B::kWall, B::kWall};
  o.upper = o.lower;
  o.density_kg_m3 = rho;
  o.viscosity_pa_s = mu;
  o.gravity_m_s2 = {0, 0, 0};
  o.body_force_n_m3 = {g, 0, 0};
  o.dt_s = rho * a * a / mu;
  GasSolver s(o);
  s.advance(25);
  auto exact = [&](double y, double z) {
    double sum = 0.0;
    for (int m = 1; m < 400; m += 2)
      sum += ((m / 2) % 2 == 0 ? 1.0 : -1.0) / (double(m) * m * m) *
             (1.0 - std::cosh(m * kPi * z / a) / std::cosh(m * kPi / 2)) * std::cos(m * kPi * y / a);
    return 4.0 * g * a * a / (mu * kPi * kPi * kPi) * sum;
  };
  const double umax = exact(0, 0);
  double err = 0.0;
  const auto fd = s.face_dims(0);
  for (int k = 0; k < fd[2]; ++k)
    for (int j = 0; j < fd[1]; ++j) {
      const auto x = s.face_position(0, 0, j, k);
      err = std::max(err, std::abs(s.velocity(0)[s.face_index(0, 0, j, k)] - exact(x[1], x[2])));
    }
  EXPECT_LT(s.summary().max_divergence_per_s * a / umax, 1e-10);
  return err / umax;
}

TEST(VerificationGas, SquareDuctIsSecondOrder) {
  const double e1 = duct_error(8), e2 = duct_error(16), e3 = duct_error(32);
  std::printf("square duct max error / u_max: %.4e %.4e %.4e, orders %.3f %.3f\n", e1, e2, e3, order(e1, e2),
              order(e2, e3));
  EXPECT_NEAR(order(e1, e2), 2.0, 0.25);
  EXPECT_NEAR(order(e2, e3), 2.0, 0.25);
}

TEST(InvariantGas, PoiseuilleDoesNotDependOnTheAxesOrTheSolver) {
  const double ref = poiseuille_error(16, 0, 1, GasLinearSolver::kDirect);
  EXPECT_NEAR(poiseuille_error(16, 2, 0, GasLinearSolver::kDirect), ref, 1e-12);  // 3D code paths
  EXPECT_NEAR(poiseuille_error(16, 1, 2, GasLinearSolver::kIccg), ref, 1e-8);
}

TEST(VerificationGas, TaylorGreenIsSecondOrderInSpaceWithDtRefined) {
  // dt proportional to h^2 (backward Euler / forward Euler in time, central in space).
  const double t_end = 1.0;
  const TgResult r1 = taylor_green(16, 8, t_end, GasLinearSolver::kDirect);
  const TgResult r2 = taylor_green(32, 32, t_end, GasLinearSolver::kDirect);
  const TgResult r3 = taylor_green(64, 128, t_end, GasLinearSolver::kDirect);
  std::printf("Taylor-Green max error / F: %.4e %.4e %.4e, orders %.3f %.3f; max div %.2e\n", r1.error, r2.error,
              r3.error, order(r1.error, r2.error), order(r2.error, r3.error), r3.max_div);
  EXPECT_NEAR(order(r1.error, r2.error), 2.0, 0.25);
  EXPECT_NEAR(order(r2.error, r3.error), 2.0, 0.25);
  EXPECT_LT(r3.max_div, 1e-10);
}

TEST(VerificationGas, AdvectedTaylorGreenIsSecondOrder) {
  const double t_end = 1.0, c0 = 0.5, c1 = -0.25;
  const TgResult r1 = taylor_green(16, 8, t_end, GasLinearSolver::kDirect, 2, c0, c1);
  const TgResult r2 = taylor_green(32, 32, t_end, GasLinearSolver::kDirect, 2, c0, c1);
  const TgResult r3 = taylor_green(64, 128, t_end, GasLinearSolver::kDirect, 2, c0, c1);
  std::printf("advected Taylor-Green max error / F: %.4e %.4e %.4e, orders %.3f %.3f\n", r1.error, r2.error, r3.error,
              order(r1.error, r2.error), order(r2.error, r3.error));
  EXPECT_NEAR(order(r1.error, r2.error), 2.0, 0.25);
  EXPECT_NEAR(order(r2.error, r3.error), 2.0, 0.25);
  // A wrong sign or a missing convection term would leave the vortex in place: error O(1).
  EXPECT_LT(r3.error, 0.05);
}

TEST(VerificationGas, AdvectedTaylorGreenWithVanLeer) {
  const double t_end = 1.0, c0 = 0.5, c1 = -0.25;
  const auto vl = GasConvection::kVanLeer;
  const TgResult r1 = taylor_green(16, 8, t_end, GasLinearSolver::kDirect, 2, c0, c1, vl);
  const TgResult r2 = taylor_green(32, 32, t_end, GasLinearSolver::kDirect, 2, c0, c1, vl);
  const TgResult r3 = taylor_green(64, 128, t_end, GasLinearSolver::kDirect, 2, c0, c1, vl);
  std::printf("advected Taylor-Green, van-leer, max error / F: %.4e %.4e %.4e, orders %.3f %.3f\n", r1.error,
              r2.error, r3.error, order(r1.error, r2.error), order(r2.error, r3.error));
  EXPECT_NEAR(order(r1.error, r2.error), 2.0, 0.25);
  EXPECT_NEAR(order(r2.error, r3.error), 2.0, 0.25);
  EXPECT_LT(r3.error, 0.05);
}

// A step in the transverse velocity v(x) carried by a uniform u (v depends on x only, so the
// field stays divergence-free and the pressure uniform): van Leer keeps v within [0, 1],
// central differences overshoot.
TEST(VerificationGas, VanLeerKeepsAnAdvectedStepBounded) {
  auto run = [](GasConvection convection) {
    GasOptions o;
    o.cells = {64, 2, 1};
    o.hi_m = {1.0, 1.0 / 32, 1.0 / 64};
    o.lower = {B::kPeriodic, B::kPeriodic, B::kPeriodic};
    o.upper = o.lower;
    o.density_kg_m3 = 1.0;
    o.viscosity_pa_s = 1e-6;
    o.gravity_m_s2 = {0, 0, 0};
    o.dt_s = 0.2 / 64;  // CFL 0.2
    o.convection = convection;
    GasSolver s(o);
    for (double& u : s.velocity(0)) u = 1.0;
    const auto fd = s.face_dims(1);
    for (int j = 0; j < fd[1]; ++j)
      for (int i = 0; i < fd[0]; ++i) {
        const double x = s.face_position(1, i, j, 0)[0];
        s.velocity(1)[s.face_index(1, i, j, 0)] = (x > 0.25 && x < 0.5) ? 1.0 : 0.0;
      }
    s.advance(80);  // t = 0.25: the step moves by 16 cells
    double lo = 1e300, hi = -1e300, mass = 0.0;
    for (double v : s.velocity(1)) lo = std::min(lo, v), hi = std::max(hi, v), mass += v;
    for (double u : s.velocity(0)) EXPECT_NEAR(u, 1.0, 1e-12);
    if (convection == GasConvection::kVanLeer) EXPECT_NEAR(s.summary().max_courant, 0.2, 1e-12);
    return std::array<double, 3>{lo, hi, mass};
  };
  const auto vl = run(GasConvection::kVanLeer);
  const auto ce = run(GasConvection::kCentral);
  std::printf("advected step: van-leer v in [%.3e, %.6f], central v in [%.3e, %.6f]\n", vl[0], vl[1], ce[0], ce[1]);
  EXPECT_GT(vl[0], -1e-12);
  EXPECT_LT(vl[1], 1.0 + 1e-12);
  EXPECT_LT(ce[0], -0.02);  // the test can tell the schemes apart
  EXPECT_NEAR(vl[2], ce[2], 1e-9);  // both conserve the transported quantity
  EXPECT_NEAR(vl[2], 2.0 * 16, 1e-9);  // 16 faces in the step per row, 2 rows
}

TEST(InvariantGas, TaylorGreenInAnyPlaneAndWithIccg) {
  const TgResult ref = taylor_green(16, 8, 1.0, GasLinearSolver::kDirect);
  const TgResult xz = taylor_green(16, 8, 1.0, GasLinearSolver::kDirect, 1);
  const TgResult cg = taylor_green(16, 8, 1.0, GasLinearSolver::kIccg, 0);
  EXPECT_NEAR(xz.error, ref.error, 1e-12);
  EXPECT_NEAR(cg.error, ref.error, 1e-8);
  EXPECT_LT(cg.max_div, 1e-9);
}

// A non-solenoidal start in a 3D box with walls, a porous column, inflow and a pressure outlet:
// one step leaves div(eps u) = 0 to the linear solver's tolerance, for both solvers.
TEST(InvariantGas, DivergenceFreeToSolverTolerance) {
  for (GasLinearSolver solver : {GasLinearSolver::kDirect, GasLinearSolver::kIccg}) {
    GasOptions o;
    o.cells = {6, 5, 8};
    o.hi_m = {0.006, 0.005, 0.008};
    o.lower = {B::kWall, B::kWall, B::kInflow};
    o.upper = {B::kWall, B::kWall, B::kPressure};
    o.density_kg_m3 = 1.149;
    o.dt_s = 1e-4;
    o.inflow_superficial_m_s = 0.2;
    o.linear_solver = solver;
    o.iccg_tolerance = 1e-13;
    o.outer_iterations = 2;
    GasSolver s(o);
    std::vector<double> eps(o.cell_count()), k(o.cell_count());
    for (std::size_t c = 0; c < eps.size(); ++c) {
      eps[c] = 0.4 + 0.5 * std::abs(std::sin(0.7 * c));
      k[c] = 1e4 * (1.0 - eps[c]);
    }
    s.set_porosity(eps);
    s.set_sink(k, {std::vector<double>(eps.size(), 0.01), std::vector<double>(eps.size(), 0.0),
                   std::vector<double>(eps.size(), -0.05)});
    for (int a = 0; a < 3; ++a)
      for (std::size_t f = 0; f < s.velocity(a).size(); ++f) s.velocity(a)[f] = 0.3 * std::cos(1.3 * f + a);
    const double before = [&] {
      double m = 0;
      for (double d : s.divergence()) m = std::max(m, std::abs(d));
      return m;
    }();
    s.advance(3);
    EXPECT_GT(before, 10.0);
    EXPECT_LT(s.summary().max_divergence_per_s, 1e-9) << to_string(solver);
    EXPECT_LT(s.summary().relative_mass_defect, 1e-10) << to_string(solver);
    EXPECT_EQ(s.summary().steps, 3);
    EXPECT_EQ(s.summary().outer_iterations, 6);
  }
}

// Developing channel (walls, inflow, outlet) from rest: repeating the pressure correction with
// the updated pressure converges to the fully implicit step (difference to 20 passes shrinks by
// more than 5x per pass).
TEST(InvariantGas, OuterIterationsConvergeToTheImplicitStep) {
  auto run = [](int outer) {
    GasOptions o;
    o.cells = {16, 1, 32};
    o.hi_m = {0.01, 0.001, 0.02};
    o.lower = {B::kWall, B::kPeriodic, B::kInflow};
    o.upper = {B::kWall, B::kPeriodic, B::kPressure};
    o.dt_s = 1e-3;
    o.inflow_superficial_m_s = 0.1;
    o.outer_iterations = outer;
    GasSolver s(o);
    s.advance(10);
    EXPECT_EQ(s.summary().outer_iterations, 10L * outer);
    return s.velocity(2);
  };
  const std::vector<double> ref = run(20);
  double previous = 0.0;
  for (int outer = 1; outer <= 4; ++outer) {
    const std::vector<double> w = run(outer);
    double diff = 0.0;
    for (std::size_t f = 0; f < w.size(); ++f) diff = std::max(diff, std::abs(w[f] - ref[f]));
    std::printf("outer %d: max |w - w(20 passes)| = %.3e m/s\n", outer, diff);
    if (outer == 1) EXPECT_GT(diff, 1e-6);  // the splitting error is visible
    if (outer > 1) EXPECT_LT(diff, 0.2 * previous);
    previous = diff;
  }
}

// Uniform sink K, solids velocity v_s, no walls: rho eps du/dt = -K (u - v_s) gives
// u - v_s = (u0 - v_s) exp(-K t / (eps rho)); backward Euler is first order in dt.
TEST(VerificationGas, ImplicitSinkDecaysExponentiallyFirstOrderInDt) {
  const double rho = 2.3, eps_f = 0.6, kc = 50.0, u0 = 1.0, vsx = 0.25, t_end = 0.05;
  auto run = [&](int steps) {
    GasOptions o;
    o.cells = {4, 3, 1};
    o.hi_m = {0.004, 0.003, 0.001};
    o.lower = {B::kPeriodic, B::kPeriodic, B::kPeriodic};
    o.upper = o.lower;
    o.density_kg_m3 = rho;
    o.gravity_m_s2 = {0, 0, 0};
    o.dt_s = t_end / steps;
    GasSolver s(o);
    const std::size_t nc = o.cell_count();
    s.set_porosity(std::vector<double>(nc, eps_f));
    s.set_sink(std::vector<double>(nc, kc), {std::vector<double>(nc, vsx), std::vector<double>(nc, 0.0),
                                             std::vector<double>(nc, 0.0)});
    for (double& u : s.velocity(0)) u = u0;
    s.advance(steps);
    const double exact = vsx + (u0 - vsx) * std::exp(-kc * t_end / (eps_f * rho));
    double err = 0;
    for (double u : s.velocity(0)) err = std::max(err, std::abs(u - exact));
    for (double v : s.velocity(1)) err = std::max(err, std::abs(v));
    return err / (u0 - vsx);
  };
  const double e1 = run(10), e2 = run(20), e3 = run(40);
  std::printf("sink relative error: %.4e %.4e %.4e, orders %.3f %.3f\n", e1, e2, e3, order(e1, e2), order(e2, e3));
  EXPECT_GT(order(e1, e2), 0.9);
  EXPECT_GT(order(e2, e3), 0.9);
  EXPECT_LT(e3, 0.05);
}

// Porous column, periodic sides, inflow at the bottom and a pressure outlet at the top: steady
// interstitial velocity u_sup/eps and dp/dz = -K u/eps + rho g_z, exact for linear pressure.
TEST(VerificationGas, PorousColumnPressureDropWithInflowAndOutlet) {
  GasOptions o;
  o.cells = {3, 1, 10};
  o.hi_m = {0.003, 0.001, 0.01};
  o.lower = {B::kPeriodic, B::kPeriodic, B::kInflow};
  o.upper = {B::kPeriodic, B::kPeriodic, B::kPressure};
  o.density_kg_m3 = 9.195;
  o.dt_s = 1e-3;
  o.inflow_superficial_m_s = 0.1;
  o.outlet_pressure_pa = 1000.0;
  const double eps_f = 0.45, kc = 2e4;
  GasSolver s(o);
  const std::size_t nc = o.cell_count();
  s.set_porosity(std::vector<double>(nc, eps_f));
  s.set_sink(std::vector<double>(nc, kc), {std::vector<double>(nc, 0.0), std::vector<double>(nc, 0.0),
                                           std::vector<double>(nc, 0.0)});
  s.advance(50);
  const double w = o.inflow_superficial_m_s / eps_f;
  for (double v : s.velocity(2)) EXPECT_NEAR(v, w, 1e-9 * w);
  const double dpdz = -kc * w / eps_f + o.density_kg_m3 * o.gravity_m_s2[2];
  for (int k = 0; k < o.cells[2]; ++k) {
    const double z = s.cell_centre(0, 0, k)[2];
    const double exact = o.outlet_pressure_pa + dpdz * (z - o.hi_m[2]);
    EXPECT_NEAR(s.pressure()[static_cast<std::size_t>(k) * 3], exact, 1e-8 * std::abs(dpdz * o.hi_m[2])) << k;
  }
  EXPECT_LT(s.summary().relative_mass_defect, 1e-12);
}

// d eps/dt enters continuity: div(eps u) = -d eps/dt, so with inflow u_sup at the bottom the
// superficial velocity leaving face z is u_sup - (d eps/dt) z (porosity falling, so the gas is pushed out faster).
TEST(VerificationGas, PorosityRateEntersContinuity) {
  GasOptions o;
  o.cells = {2, 2, 8};
  o.hi_m = {0.002, 0.002, 0.008};
  o.lower = {B::kPeriodic, B::kPeriodic, B::kInflow};
  o.upper = {B::kPeriodic, B::kPeriodic, B::kPressure};
  o.inflow_superficial_m_s = 0.1;
  o.outer_iterations = 2;
  const double eps_f = 0.5, rate = -5.0;  // 1/s
  GasSolver s(o);
  s.set_porosity(std::vector<double>(o.cell_count(), eps_f));
  s.set_porosity_rate(std::vector<double>(o.cell_count(), rate));
  s.advance(5);
  const auto fd = s.face_dims(2);
  for (int k = 0; k < fd[2]; ++k) {
    const double z = s.face_position(2, 0, 0, k)[2];
    const double superficial = eps_f * s.velocity(2)[s.face_index(2, 1, 1, k)];
    EXPECT_NEAR(superficial, o.inflow_superficial_m_s - rate * z, 1e-10) << k;
  }
  EXPECT_LT(s.summary().max_divergence_per_s, 1e-8);
}

TEST(BadInputGas, OptionsNameTheField) {
  auto expect_msg = [](GasOptions o, const std::string& field) {
    try {
      o.validate();
      ADD_FAILURE() << "accepted, expected an error on " << field;
    } catch (const ect::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  GasOptions ok;
  EXPECT_NO_THROW(ok.validate());
  GasOptions o = ok;
  o.dt_s = 0.0;
  expect_msg(o, "dt_s");
  o = ok;
  o.viscosity_pa_s = -1.0;
  expect_msg(o, "viscosity_pa_s");
  o = ok;
  o.density_kg_m3 = std::nan("");
  expect_msg(o, "density_kg_m3");
  o = ok;
  o.cells[0] = 0;
  expect_msg(o, "cells[x]");
  o = ok;
  o.cells[0] = 1;  // a single cell across walls
  expect_msg(o, "cells[x]");
  o = ok;
  o.hi_m[2] = o.lo_m[2];
  expect_msg(o, "hi_m[z]");
  o = ok;
  o.upper[1] = B::kWall;  // periodic on one side only
  expect_msg(o, "lower[y]");
  o = ok;
  o.upper[2] = B::kInflow;
  expect_msg(o, "upper[z]");
  o = ok;
  o.lower[0] = B::kPressure;
  expect_msg(o, "lower[x]");
  o = ok;
  o.upper[2] = B::kWall;  // inflow with nowhere to go
  expect_msg(o, "pressure boundary");
  o = ok;
  o.outer_iterations = 0;
  expect_msg(o, "outer_iterations");
  o = ok;
  o.iccg_tolerance = 0.0;
  expect_msg(o, "iccg_tolerance");
  EXPECT_THROW(GasSolver{o}, ect::OptionError);
  EXPECT_EQ(gas_boundary_from_string(to_string(B::kPressure)), B::kPressure);
  EXPECT_THROW(gas_boundary_from_string("outflow"), ect::OptionError);
  EXPECT_EQ(gas_linear_solver_from_string("iccg"), GasLinearSolver::kIccg);
  EXPECT_EQ(gas_convection_from_string(to_string(GasConvection::kVanLeer)), GasConvection::kVanLeer);
  EXPECT_THROW(gas_convection_from_string("barton"), ect::OptionError);
}

TEST(BadInputGas, FieldsAreChecked) {
  GasOptions o;
  o.cells = {4, 1, 6};
  GasSolver s(o);
  EXPECT_THROW(s.set_porosity(std::vector<double>(5, 0.5)), ect::OptionError);
  std::vector<double> eps(o.cell_count(), 0.5);
  eps[3] = 0.0;
  EXPECT_THROW(s.set_porosity(eps), ect::OptionError);
  eps[3] = 1.2;
  EXPECT_THROW(s.set_porosity(eps), ect::OptionError);
  std::vector<double> k(o.cell_count(), 1.0), v(o.cell_count(), 0.0);
  k[2] = -1.0;
  EXPECT_THROW(s.set_sink(k, {v, v, v}), ect::OptionError);
  k[2] = 1.0;
  EXPECT_THROW(s.set_sink(k, {v, std::vector<double>(2), v}), ect::OptionError);
  EXPECT_THROW(s.set_porosity_rate(std::vector<double>(o.cell_count(), std::nan(""))), ect::OptionError);
  EXPECT_THROW(s.advance(-1), ect::OptionError);
}
