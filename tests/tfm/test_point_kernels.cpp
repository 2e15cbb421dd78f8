// TFM point kernels (ect/sim/tfm/point_kernels.hpp): homogeneous cooling against Haff's law and the
// PEA drag relaxation against exp(-k t), with the convergence order of both implicit steps.
//
// Numbers: python3 -c "from math import *; e,eps,d,th0=.8,.3,5e-4,1e-2
//   g=(1+2.5*eps+4.5904*eps**2+4.515439*eps**3)/(1-(eps/.644)**3)**.67802
//   print(g, 1/(4*(1-e*e)*eps*g*sqrt(th0)/(d*sqrt(pi))))"          -> 2.456277, tau = 8.351871e-3 s
// python3 -c "from math import *; p,f,mu,d=.3,.7,1.747e-5,5e-4
//   F0=(1+3*sqrt(p/2)+135/64*p*log(p)+16.14*p)/(1+.681*p-8.48*p*p+8.16*p**3); b=18*mu*f*f*p*F0/d**2
//   print(b, b*(1/(p*925)+1/(f*1.149)))"                              -> beta 1744.9765, k 2175.8475 1/s
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/sim/tfm/closures.hpp"
#include "ect/sim/tfm/point_kernels.hpp"

using namespace ect::sim::tfm;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Haff case of design note 2.8.2 (Table 5.4 particles: d 0.5 mm, rho 925, e 0.8).
struct HaffCase {
  KtgfOptions o{};
  double eps_s = 0.3;
  double theta0 = 1e-2;
  double tau() const { return 1.0 / haff_inverse_time(o, eps_s, theta0); }
  double exact(double t) const { return theta0 / std::pow(1.0 + t / tau(), 2); }
  // theta after n implicit steps of dt.
  double integrate(double dt, int n) const {
    double theta = theta0;
    for (int i = 0; i < n; ++i) theta = granular_temperature_step(o, eps_s, theta, dt);
    return theta;
  }
};

DragRelaxationInput one_bar_case() {
  DragRelaxationInput in;  // eps_s 0.3, rho_s 925, rho_g 1.149 (N2, 1 bar, 20 C)
  in.beta_kg_m3_s = tfm_drag_beta(TfmDrag::kKochHill, 0.3, 0.0, 1.747e-5, 0.5e-3);
  return in;
}

}  // namespace

TEST(KnownAnswerTfmHaff, TimeScale) {
  const HaffCase c;
  EXPECT_NEAR(radial_g0(c.o, c.eps_s), 2.456277, 5e-7);
  EXPECT_NEAR(c.tau(), 8.351871e-3, 1e-9);
  // tau derived from gamma of Table 2.3 through (3/2) eps rho dtheta/dt = -gamma = -A' theta^(3/2):
  // theta = theta0 / (1 + t/tau)^2 with 1/tau = (A'/(3/2 eps rho)) sqrt(theta0) / 2.
  const double a = dissipation(c.o, c.eps_s, c.theta0) / std::pow(c.theta0, 1.5) / (1.5 * c.eps_s * c.o.rho_s_kg_m3);
  EXPECT_NEAR(2.0 / (a * std::sqrt(c.theta0)) / c.tau(), 1.0, 1e-12);
  EXPECT_NEAR(c.exact(c.tau()), 2.5e-3, 1e-15);
}

TEST(VerificationTfmHaff, HomogeneousCoolingWithinOnePercent) {
  const HaffCase c;
  const int n = 100;  // dt = tau / 100
  const double dt = c.tau() / n;
  double theta = c.theta0, worst = 0;
  for (int i = 1; i <= 5 * n; ++i) {
    theta = granular_temperature_step(c.o, c.eps_s, theta, dt);
    worst = std::max(worst, std::abs(theta / c.exact(i * dt) - 1.0));
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_GT(worst, 1e-4);  // a first-order scheme at this dt is not exact: the comparison is live
  EXPECT_NEAR(c.integrate(dt, n) / 2.5e-3, 1.0, 0.01);
}

TEST(VerificationTfmHaff, FirstOrderConvergence) {
  const HaffCase c;
  std::vector<double> err;
  for (int n : {25, 50, 100, 200, 400}) err.push_back(std::abs(c.integrate(c.tau() / n, n) - c.exact(c.tau())));
  for (std::size_t i = 1; i < err.size(); ++i) {
    const double order = std::log2(err[i - 1] / err[i]);
    EXPECT_NEAR(order, 1.0, 0.05) << i;
  }
}

TEST(InvariantTfmHaff, PositiveAndMonotoneForAnyStep) {
  const HaffCase c;
  for (double dt : {1e-6, 1e-3, 1.0, 1e3}) {
    const double t1 = granular_temperature_step(c.o, c.eps_s, c.theta0, dt);
    EXPECT_GT(t1, 0.0) << dt;
    EXPECT_LT(t1, c.theta0) << dt;
  }
  // Floored at the thesis minimum.
  EXPECT_EQ(granular_temperature_step(c.o, c.eps_s, 0.0, 1e-4), kThetaMin);
  EXPECT_EQ(granular_temperature_step(c.o, c.eps_s, 1e-300, 1e-4), kThetaMin);
  // Elastic particles without gas keep their temperature.
  KtgfOptions elastic;
  elastic.restitution = 1.0;
  EXPECT_EQ(granular_temperature_step(elastic, c.eps_s, c.theta0, 1e-3), c.theta0);
}

TEST(UnitTfmHaff, GasDampingTermImplicit) {
  // e = 1 removes gamma; -3 beta theta alone: theta1 = theta0 / (1 + 2 beta dt / (eps rho)).
  KtgfOptions o;
  o.restitution = 1.0;
  const double beta = 1745.0, dt = 1e-3, eps = 0.3;
  const double t1 = granular_temperature_step(o, eps, 1e-2, dt, beta);
  EXPECT_NEAR(t1 / (1e-2 / (1.0 + 2.0 * beta * dt / (eps * o.rho_s_kg_m3))), 1.0, 1e-14);
}

TEST(KnownAnswerTfmDragRelaxation, RateAtOneBar) {
  const auto in = one_bar_case();
  EXPECT_NEAR(in.beta_kg_m3_s, 1744.9765, 1e-3);
  EXPECT_NEAR(drag_relaxation_rate(in), 2175.8475, 1e-3);
}

TEST(VerificationTfmDragRelaxation, StepFactorIsExactAndStable) {
  const auto in = one_bar_case();
  const double k = drag_relaxation_rate(in);
  const double ag = 0.7 * in.rho_g_kg_m3, as = 0.3 * in.rho_s_kg_m3;
  for (double dt : {1e-7, 2e-5, 1e-3, 1.0, 1e3}) {
    const TwoPhaseVelocity v0{0.5, -0.1};
    const TwoPhaseVelocity v1 = drag_relaxation_step(in, v0, dt);
    const double slip0 = v0.u_g - v0.u_s, slip1 = v1.u_g - v1.u_s;
    // Exact up to rounding of the two velocities (|u| ~ 0.5 m/s): absolute 1e-15 m/s.
    EXPECT_NEAR(slip1, slip0 / (1.0 + k * dt), 1e-15) << dt;
    if (dt <= 1.0) EXPECT_NEAR(slip1 / slip0 * (1.0 + k * dt), 1.0, 1e-12) << dt;
    EXPECT_GT(slip1 / slip0, 0.0) << dt;  // no overshoot however large dt
    EXPECT_NEAR(ag * v1.u_g + as * v1.u_s, ag * v0.u_g + as * v0.u_s, 1e-13) << dt;
  }
}

TEST(VerificationTfmDragRelaxation, FirstOrderConvergenceToExponential) {
  const auto in = one_bar_case();
  const double k = drag_relaxation_rate(in), t_end = 2.0 / k, s0 = 0.6;
  std::vector<double> err;
  for (int n : {20, 40, 80, 160, 320}) {
    TwoPhaseVelocity v{0.5, -0.1};
    for (int i = 0; i < n; ++i) v = drag_relaxation_step(in, v, t_end / n);
    err.push_back(std::abs((v.u_g - v.u_s) - s0 * std::exp(-k * t_end)));
  }
  for (std::size_t i = 1; i < err.size(); ++i) EXPECT_NEAR(std::log2(err[i - 1] / err[i]), 1.0, 0.06) << i;
}

TEST(VerificationTfmDragRelaxation, SourcesGiveForceBalanceSlip) {
  // Equal and opposite explicit forces: the steady slip is F / beta; unequal ones add momentum (S_g + S_s) dt.
  auto in = one_bar_case();
  in.s_g_n_m3 = 50.0;
  in.s_s_n_m3 = -50.0;
  TwoPhaseVelocity v{0.0, 0.0};
  for (int i = 0; i < 20; ++i) v = drag_relaxation_step(in, v, 1.0);
  EXPECT_NEAR((v.u_g - v.u_s) / (50.0 / in.beta_kg_m3_s), 1.0, 1e-12);
  in.s_s_n_m3 = 30.0;
  const double ag = 0.7 * in.rho_g_kg_m3, as = 0.3 * in.rho_s_kg_m3, dt = 1e-4;
  const TwoPhaseVelocity v0{0.2, 0.1};
  const TwoPhaseVelocity v1 = drag_relaxation_step(in, v0, dt);
  EXPECT_NEAR(ag * v1.u_g + as * v1.u_s - (ag * v0.u_g + as * v0.u_s), 80.0 * dt, 1e-12);
  // Without drag each phase just integrates its own source.
  in.beta_kg_m3_s = 0.0;
  const TwoPhaseVelocity v2 = drag_relaxation_step(in, v0, dt);
  EXPECT_NEAR(v2.u_g, v0.u_g + 50.0 * dt / ag, 1e-14);
  EXPECT_NEAR(v2.u_s, v0.u_s + 30.0 * dt / as, 1e-14);
}

TEST(BadInputTfmPointKernels, Rejected) {
  const KtgfOptions o;
  EXPECT_THROW(granular_temperature_step(o, 0.3, 1e-2, 0.0), ect::OptionError);
  EXPECT_THROW(granular_temperature_step(o, 0.3, 1e-2, kNaN), ect::OptionError);
  EXPECT_THROW(granular_temperature_step(o, 0.3, -1e-2, 1e-4), ect::OptionError);
  EXPECT_THROW(granular_temperature_step(o, 0.3, kNaN, 1e-4), ect::OptionError);
  EXPECT_THROW(granular_temperature_step(o, 0.0, 1e-2, 1e-4), ect::OptionError);
  EXPECT_THROW(granular_temperature_step(o, 0.644, 1e-2, 1e-4), ect::OptionError);
  EXPECT_THROW(granular_temperature_step(o, 0.3, 1e-2, 1e-4, -1.0), ect::OptionError);
  auto in = one_bar_case();
  EXPECT_THROW(drag_relaxation_step(in, {0, 0}, -1e-4), ect::OptionError);
  EXPECT_THROW(drag_relaxation_step(in, {kNaN, 0}, 1e-4), ect::OptionError);
  in.eps_s = 1.0;
  try {
    drag_relaxation_step(in, {0, 0}, 1e-4);
    ADD_FAILURE() << "no exception";
  } catch (const ect::OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("eps_s = 1 violates"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0 < eps_s < 1"), std::string::npos) << msg;
  }
  in = one_bar_case();
  in.beta_kg_m3_s = -1.0;
  EXPECT_THROW(drag_relaxation_rate(in), ect::OptionError);
  in = one_bar_case();
  in.s_g_n_m3 = kNaN;
  EXPECT_THROW(in.validate(), ect::OptionError);
}
