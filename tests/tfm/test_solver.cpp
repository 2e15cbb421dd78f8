// TFM solver (ect/sim/tfm/solver.hpp): verification against closed-form answers (design note 2.8),
// invariants (conservation, threads, restart) and bad input.
//
// Expected numbers:
//  * packed bed: -dp/dz = beta U / eps_g^2 + rho_g g from the steady gas momentum with u_s = 0,
//    u_g = U / eps_g, beta from the same closure (Koch-Hill at eps_s 0.6 and Re_p of the flow);
//  * Haff: theta0 / (1 + t/tau)^2 with tau = 8.351871e-3 s (test_point_kernels.cpp);
//  * drag relaxation: slip factor 1/(1 + k dt) per step, k = beta (1/(eps_s rho_s) + 1/(eps_g rho_g));
//  * fluidised: time-mean dP = eps_s H0 (rho_s - rho_g) g + rho_g g H (weight per area plus gas head).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/sim/tfm/closures.hpp"
#include "ect/sim/tfm/point_kernels.hpp"
#include "ect/sim/tfm/solver.hpp"
#include "ect/sim/tfm/verification.hpp"

using namespace ect::sim::tfm;


// The verification cases live in the library (ect tfm verify prints the same table).
static void expect_row(const TfmVerificationRow& r) {
  EXPECT_TRUE(r.pass) << r.name << " | " << r.quantity << ": expected " << r.expected << ", measured " << r.measured
                      << ", tolerance " << r.tolerance << (r.relative ? " (relative)" : " (absolute)") << "; " << r.note;
}

TEST(VerificationTfmSolver, PackedBedPressureDropMatchesDragClosure) {
  const auto r1 = verify_packed_bed(1.0);
  expect_row(r1);
  EXPECT_NEAR(r1.expected / 0.1, 2879.0, 20.0);  // design note 2.8.4 (Pa/m)
  expect_row(verify_packed_bed(64.0));
}

TEST(VerificationTfmSolver, HomogeneousCoolingFollowsHaff) {
  expect_row(verify_haff());
  // The solver's uniform state follows the point kernel step for step (it adds nothing there).
  TfmOptions o = verification_column(4, 4, 0.01, 0.01);
  o.solve_gas = false;
  o.gravity_m_s2 = 0.0;
  o.closures.friction = FrictionModel::kNone;
  o.theta_initial_m2_s2 = 1e-2;
  o.dt_s = o.dt_max_s = o.dt_min_s = 1e-4;
  o.adaptive_dt = false;
  TfmSolver s(o);
  std::fill(s.eps_s().begin(), s.eps_s().end(), 0.3);
  s.advance_to(5e-3);
  double pk = 1e-2;
  for (long i = 0; i < s.summary().steps; ++i) pk = granular_temperature_step(o.closures.ktgf, 0.3, pk, 1e-4);
  EXPECT_NEAR(s.theta()[5] / pk, 1.0, 1e-9);
  EXPECT_EQ(s.summary().solids_volume_relative_error, 0.0);
}

TEST(VerificationTfmSolver, DragRelaxationOfUniformSlip) { expect_row(verify_drag_relaxation()); }

TEST(VerificationTfmSolver, FluidisedPressureDropEqualsWeight) { expect_row(verify_fluidised(true, 1)); }

TEST(VerificationTfmSolver, BedAtRestCarriesOnlyTheGasHead) { expect_row(verify_bed_at_rest()); }

TEST(VerificationTfmSolver, MinimumFluidisationFromAVelocityRamp) { expect_row(verify_umf_ramp()); }

TEST(VerificationTfmTracers, SolidBodyRotationReturnsWithinHeunError) {
  const auto r200 = verify_tracer_rotation(200);
  expect_row(r200);
  // Second order: half the step, a quarter of the error.
  const auto r400 = verify_tracer_rotation(400);
  EXPECT_NEAR(r200.measured / r400.measured, 4.0, 0.2);
}

TEST(InvariantTfmSolver, ThreadsAndRestartAreBitIdentical) {
  TfmOptions o = verification_column(10, 40, 0.025, 0.1);
  o.superficial_velocity_m_s = 0.15;
  auto run = [&](int threads, bool restart) {
    TfmOptions q = o;
    q.threads = threads;
    q.parallel_min_cells = 0;  // threads even on this small grid
    TfmSolver s(q);
    fill_verification_bed(s, 0.05, 0.6);
    s.advance_to(0.01);
    if (restart) {
      const auto bytes = s.save_state();
      TfmSolver r(q);
      r.restore_state(bytes);
      r.advance_to(0.02);
      return std::vector<double>(r.eps_s());
    }
    s.advance_to(0.02);
    return std::vector<double>(s.eps_s());
  };
  const auto a = run(1, false);
  EXPECT_EQ(a, run(2, false));
  EXPECT_EQ(a, run(1, true));
}

TEST(BadInputTfmSolver, DivergingRunStopsWithTimeCellAndVariable) {
  TfmOptions o = verification_column(10, 40, 0.025, 0.1);
  o.superficial_velocity_m_s = 3.0;
  o.dt_s = o.dt_max_s = 5e-3;
  o.adaptive_dt = false;
  TfmSolver s(o);
  fill_verification_bed(s, 0.05, 0.6);
  try {
    s.advance_to(0.5);
    FAIL() << "no divergence";
  } catch (const TfmDivergence& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t = "), std::string::npos) << m;
    EXPECT_NE(m.find("fixed time step"), std::string::npos) << m;
  }
  // The state is the last accepted one: finite.
  for (double v : s.eps_s()) EXPECT_TRUE(std::isfinite(v));
}

TEST(BadInputTfmSolver, OptionsNameFieldValueAndConstraint) {
  TfmOptions o;
  o.cells[2] = 1;
  EXPECT_THROW(
      {
        try {
          TfmSolver s(o);
        } catch (const ect::OptionError& e) {
          EXPECT_NE(std::string(e.what()).find("cells.z = 1"), std::string::npos) << e.what();
          throw;
        }
      },
      ect::OptionError);
  o = TfmOptions{};
  o.mask.assign(5, 1);
  EXPECT_THROW(TfmSolver{o}, ect::OptionError);
  o = TfmOptions{};
  o.dt_min_s = 1.0;
  EXPECT_THROW(TfmSolver{o}, ect::OptionError);
  TfmSolver s{TfmOptions{}};
  s.eps_s()[3] = 0.7;
  EXPECT_THROW(s.step(), ect::OptionError);
}

TEST(VerificationTfmSolver, PoiseuilleIsSecondOrder) {
  const auto r8 = verify_poiseuille(8), r16 = verify_poiseuille(16), r32 = verify_poiseuille(32);
  expect_row(r16);
  // Measured errors 1.45e-2, 3.67e-3, 8.36e-4 of the peak velocity: order 1.98 and 2.13.
  EXPECT_GT(std::log2(r8.measured / r16.measured), 1.8);
  EXPECT_GT(std::log2(r16.measured / r32.measured), 1.8);
}
