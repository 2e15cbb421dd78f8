#pragma once
// TFM verification cases (design note 2.8; docs/tfm.md section 6), each a library function that runs
// the solver on a small scene with a closed-form answer and returns expected, measured and tolerance.
// The tests assert them (tests/tfm/test_solver.cpp) and `ect tfm verify` prints the table.
//
//  packed bed    frozen solids at eps_s 0.6, 1 and 64 bar: dP = (beta U/eps_g^2 + rho_g g) H, beta of the
//                closure at Re_p of the flow (design note: 2879 Pa/m at 1 bar, U 0.04 m/s)
//  haff          no gas, uniform eps_s 0.3, theta0 1e-2: theta(tau) = theta0/4, tau = 8.352 ms, dt = tau/100
//  drag          equal densities, no gravity, uniform slip: factor 1/(1 + k dt) per step (PEA)
//  fluidised     10 x 1 x 40 bed at 2 u_mf (1 bar): time-mean dP = eps_s H0 (rho_s - rho_g) g + rho_g g H
//  at rest       U = 0: -dp/dz = rho_g g inside the bed (the solids carry their own weight)
//  u_mf ramp     1-D column, U ramped 0 -> 0.12 m/s in 4 s: U where dP reaches the bed weight vs the
//                closure's u_mf (tfm_closure_u_mf) at the bed's mean eps_s at that moment (the lag of the
//                bed behind the ramp: +5.3 % at 2 s, +1.5 % at 8 s)
//  poiseuille    single phase between the x walls: the parabolic profile (error relative to the peak) and
//                -dp/dz = 12 mu U/W^2 + rho_g g; second order in the cells across (tested)
//  tracers       solid-body rotation, one revolution with Heun at 200 steps: return error vs the
//                second-order bound r (2 pi / N)^2 2 pi / 6 (the phase error of Heun on a rotation)
#include <string>
#include <vector>

#include "ect/sim/tfm/solver.hpp"

namespace ect::sim::tfm {

struct TfmVerificationRow {
  std::string name;      // case
  std::string quantity;  // what is compared, with its unit
  double expected = 0, measured = 0;
  double tolerance = 0;  // relative if relative, else absolute
  bool relative = true;
  bool pass = false;
  std::string note;      // conservation and other side figures
};

struct TfmVerificationOptions {
  bool quick = false;  // shorter fluidised run (0.3 s of statistics instead of 1 s)
  int threads = 1;
};

// The cases' scene: nx x 1 x nz cells of the Table 5.4 particles with the plastic packing limiter, and
// its initial bed (eps_s0 below h0_m, gas flux U on every z face).
TfmOptions verification_column(int nx, int nz, double width_m, double height_m);
void fill_verification_bed(TfmSolver& s, double h0_m, double eps_s0);

TfmVerificationRow verify_packed_bed(double pressure_bar);
TfmVerificationRow verify_haff();
TfmVerificationRow verify_drag_relaxation();
TfmVerificationRow verify_fluidised(bool quick, int threads);
TfmVerificationRow verify_bed_at_rest();
TfmVerificationRow verify_umf_ramp(double ramp_s = 4.0);
TfmVerificationRow verify_poiseuille(int cells_across = 16);
TfmVerificationRow verify_tracer_rotation(int steps_per_revolution = 200);

std::vector<TfmVerificationRow> run_tfm_verification(const TfmVerificationOptions& options = {});

}  // namespace ect::sim::tfm
