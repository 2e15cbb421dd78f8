#pragma once
// Two-fluid model solver (thesis section 2.3, eq. 2.33-2.40; closures of Table 2.3 in closures.hpp).
//
// Equations (constant densities; gas rho_g from the operating pressure, eq. 2.35):
//   d(eps_k)/dt + div(eps_k u_k) = 0,                 k = g, s;  eps_g = 1 - eps_s       (2.33, 2.36)
//   eps_g rho_g Du_g/Dt = -eps_g grad p + div(eps_g sigma_g) - beta (u_g - u_s) + eps_g rho_g g   (2.34)
//   eps_s rho_s Du_s/Dt = -eps_s grad p - grad(p_s + p_f) + div(eps_s sigma_s) + beta (u_g - u_s)
//                         + eps_s rho_s g                                                 (2.37)
//   (3/2) eps_s rho_s Dtheta/Dt = -(p_s I + eps_s tau_s):grad u_s + div(eps_s kappa_s grad theta)
//                                 - 3 beta theta - gamma                                  (2.40)
// written in the non-conservative (advective) form, which equals the conservative form of the thesis
// through the continuity equations and stays defined where a phase vanishes. The stress
// eps_k sigma_k = eps_k mu_k (grad u + grad u^T) + eps_k (lambda_k - 2/3 mu_k) (div u) I is the negative
// of eps_k tau_k of Table 2.3 (the thesis writes -div(eps tau) with tau = -[...]); the gas has
// lambda_g = 0 and mu_g the gas viscosity (laminar), the solids lambda_s, mu_s of Table 2.3 plus the
// optional frictional viscosity.
//
// Grid: uniform Cartesian, staggered (MAC): eps_s, theta, p at cell centres, velocity component a on
// the faces normal to axis a. Cell (i, j, k) has index c = (k*ny + j)*nx + i (x fastest, the order of
// the simulation file); z is vertical (gravity -z). Cells can be masked out (a round bed is a masked
// box): a face between a domain cell and a masked cell or the box side is a wall. An axis with one
// cell (ny = 1: the thesis's 2-D beds) has no velocity component along it.
//
// Boundaries: bottom faces of domain cells = gas inflow at the superficial velocity U (eps_g u_g = U,
// u_s = 0; a distributor that holds the solids); top faces = gas outlet at p = 0 (gauge; the solids
// cannot leave: u_s = 0 there); side walls: gas no-slip, solids partial slip after Johnson & Jackson
// (1987) with specularity phi' (the thesis gives none; wall value u_w = u_P / (1 + c h/2),
// c = pi eps_s g0 phi' sqrt(3 theta) rho_s / (6 eps_s,max mu_s), as OpenFOAM's
// JohnsonJacksonParticleSlip), or free slip for both phases (`slip`, for 1-D verification columns).
// theta has zero normal gradient at every boundary.
//
// Time step (one pass, no outer iterations; design note 2.5):
//  1. closures per cell at time n (g0, p_s, lambda_s, mu_s, kappa_s, gamma, beta, dp_s/deps_s);
//  2. momentum predictor per face with the transport's face fraction (upwind along u_s^n): convection
//     (first-order upwind, by the phase's volume fluxes) and stresses explicit in the neighbours and
//     implicit in the face's own velocity, drag implicit in both phases (the 2x2 per face, i.e. partial elimination), so u_k = u_k0 - D_k grad p;
//  3. pressure equation from the mixture continuity div(phi) = 0 for the mixture volume flux
//     phi = eps_gF u_g + eps_sF u_s, predicted as phi^n plus the predictor's change (so that p does not
//     scale with 1/dt), face fractions upwind along u_s^n (symmetric positive definite; direct sparse
//     Cholesky or ICCG); u_g on a face is then (phi - eps_sF u_s)/(1 - eps_sF);
//  4. solids continuity, explicit, flux form with the same face fractions -> the solids volume is
//     conserved to round-off. The solids pressure (KTGF p_s and the friction / packing limiter) acts
//     explicitly in the predictor; an implicit eps_s correction (Goldschmidt 2001, OpenFOAM's
//     implicitPhasePressure) was built and measured: it biased the fluidised-bed pressure drop by +6 %
//     on the ci grid (docs/tfm.md section 7.3), so the control limits dt by the compaction wave instead;
//  5. theta: implicit in diffusion, the dissipation gamma, 3 beta theta and -p_s div u_s where it is a
//     sink; explicit TVD convection; production with the new velocities; theta in [1e-12, theta_max].
// Time-step control: dt grows by at most 20 % per step up to dt_max and is limited by the Courant
// number of both phases, by half a cell per transit of a compaction wave c = sqrt((dp_s/deps_s)/rho_s) (the stresses are point-implicit on the face's own velocity, which keeps them
// stable where a nearly empty face sees dense neighbours); a step whose result is not finite, or with
// eps_s outside [-1e-9, eps_s,max), is repeated with dt/2 down to dt_min. The reason of the last
// change is kept in the Summary. Below dt_min the solver throws TfmDivergence naming the time, the
// cell and the variable; it never returns NaN.
//
// Determinism: every loop writes its own cell or face; sums are taken in a fixed order; the linear
// solvers are serial. Results are bit-identical at any thread count.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/tfm/closures.hpp"

namespace ect::sim::tfm {

// Side walls (x and y sides of the box and masked cells).
enum class TfmWall { kPartialSlip, kSlip };
inline constexpr std::array<std::pair<TfmWall, std::string_view>, 2> kTfmWallNames{{
    {TfmWall::kPartialSlip, "partial-slip"},
    {TfmWall::kSlip, "slip"},
}};
inline std::string to_string(TfmWall w) { return enum_to_string(kTfmWallNames, w); }
inline TfmWall tfm_wall_from_string(std::string_view s) { return enum_from_string(kTfmWallNames, s, "wall"); }

// Face value of eps_s and theta in the convective fluxes.
enum class TfmConvection { kUpwind, kVanLeer, kSuperbee };
inline constexpr std::array<std::pair<TfmConvection, std::string_view>, 3> kTfmConvectionNames{{
    {TfmConvection::kUpwind, "upwind"},
    {TfmConvection::kVanLeer, "van-leer"},
    {TfmConvection::kSuperbee, "superbee"},
}};
inline std::string to_string(TfmConvection c) { return enum_to_string(kTfmConvectionNames, c); }
inline TfmConvection tfm_convection_from_string(std::string_view s) {
  return enum_from_string(kTfmConvectionNames, s, "convection");
}

// auto: direct below 20 000 domain cells, iccg above.
enum class TfmLinearSolver { kAuto, kDirect, kIccg };
inline constexpr std::array<std::pair<TfmLinearSolver, std::string_view>, 3> kTfmLinearSolverNames{{
    {TfmLinearSolver::kAuto, "auto"},
    {TfmLinearSolver::kDirect, "direct"},
    {TfmLinearSolver::kIccg, "iccg"},
}};
inline std::string to_string(TfmLinearSolver s) { return enum_to_string(kTfmLinearSolverNames, s); }
inline TfmLinearSolver tfm_linear_solver_from_string(std::string_view s) {
  return enum_from_string(kTfmLinearSolverNames, s, "linear solver");
}

struct TfmOptions {
  std::array<int, 3> cells{20, 1, 80};             // nx, ny, nz (Table 5.4)
  std::array<double, 3> size_m{0.025, 0.003, 0.1};  // box edge lengths (Table 5.4)
  std::vector<std::uint8_t> mask;                  // 1 = domain cell, cell order; empty = all
  TfmClosureOptions closures{};                    // particles, g0, drag, friction
  double gas_density_kg_m3 = 1.149;                // N2 at 1 bar, 293.15 K
  double gas_viscosity_pa_s = 1.747e-5;
  double gravity_m_s2 = 9.81;                      // along -z; 0 switches gravity off
  double superficial_velocity_m_s = 0.0;           // U at the bottom (eps_g u_g)
  TfmWall wall = TfmWall::kPartialSlip;
  double specularity = 0.05;                       // phi' of the Johnson-Jackson wall, [0, 1]
  TfmConvection convection = TfmConvection::kVanLeer;
  TfmLinearSolver linear_solver = TfmLinearSolver::kAuto;
  double iccg_tolerance = 1e-10;                   // relative residual of the ICCG solves
  double dt_s = 2e-5;                              // first (and, if !adaptive_dt, every) step
  double dt_min_s = 1e-8;                          // below this a failing step stops the run
  double dt_max_s = 2e-5;
  bool adaptive_dt = true;                         // Courant / stress limits and growth
  double max_courant = 0.3;                        // of |u| dt / h, both phases
  double theta_max_m2_s2 = 100.0;                  // upper clamp of theta (OpenFOAM's default)
  double theta_initial_m2_s2 = 1e-4;
  bool frozen_solids = false;   // u_s = 0 and eps_s fixed (packed-bed test)
  bool solve_gas = true;        // false: no gas phase, no drag (homogeneous cooling, solids only)
  bool solve_theta = true;      // false: theta stays as set
  int threads = 1;              // OpenMP threads (results identical at any count)
  long parallel_min_cells = 16384;  // fewer domain cells run on one thread (a parallel region costs ~us)

  long cell_count() const { return static_cast<long>(cells[0]) * cells[1] * cells[2]; }
  double spacing(int axis) const { return size_m[axis] / cells[axis]; }
  // Throws OptionError naming the field, its value and the constraint.
  void validate() const;
};

// Why the time step changed last.
enum class DtReason { kInitial, kGrowth, kMaximum, kCourant, kSolidsPressure, kHalvedAfterFailure, kFixed };
inline constexpr std::array<std::pair<DtReason, std::string_view>, 7> kDtReasonNames{{
    {DtReason::kInitial, "initial"},
    {DtReason::kGrowth, "growth"},
    {DtReason::kMaximum, "maximum"},
    {DtReason::kCourant, "courant"},
    {DtReason::kSolidsPressure, "solids-pressure"},
    {DtReason::kHalvedAfterFailure, "halved-after-failure"},
    {DtReason::kFixed, "fixed"},
}};
inline std::string to_string(DtReason r) { return enum_to_string(kDtReasonNames, r); }

struct TfmSummary {
  long steps = 0;                       // accepted steps
  long rejected_steps = 0;              // steps repeated with dt/2
  std::string last_rejection;           // what failed (variable, cell, value), empty if none
  double time_s = 0;                    // simulated time
  double dt_s = 0;                      // last accepted dt
  double dt_min_used_s = 0, dt_max_used_s = 0;
  DtReason dt_reason = DtReason::kInitial;
  double solids_volume_initial_m3 = 0;  // sum eps_s V at the start
  double solids_volume_m3 = 0;          // now
  double solids_volume_relative_error = 0;  // |now - start| / start
  double max_mixture_divergence = 0;    // max |div(eps_g u_g + eps_s u_s)| h / U_ref over the last step [-]
  double max_eps_s = 0;                 // over cells, last step
  double max_courant = 0;               // over all steps
  long eps_s_clamped = 0;               // cell updates clamped into [0, eps_s,max - 1e-6] (mass error)
  long theta_clamped_high = 0;          // cell updates clamped at theta_max
  long linear_iterations = 0;           // CG iterations: theta (Jacobi CG) and, with ICCG, the pressure
  std::string linear_solver;            // "direct" or "iccg"
  long cell_steps = 0;                  // domain cells x accepted steps
  double wall_time_s = 0;
  double cell_steps_per_s = 0;
};

// Thrown when a step cannot be made stable even at dt_min (message: time, cell, variable, value).
class TfmDivergence : public Error {
 public:
  using Error::Error;
};

class TfmSolver {
 public:
  // Validates the options; initial state: eps_s = 0, theta = theta_initial, velocities 0, p hydrostatic
  // gas. Set the fields, then call start() (or step(), which starts implicitly).
  explicit TfmSolver(TfmOptions options);
  ~TfmSolver();
  TfmSolver(const TfmSolver&) = delete;
  TfmSolver& operator=(const TfmSolver&) = delete;

  const TfmOptions& options() const { return opt_; }
  long cell_count() const { return opt_.cell_count(); }
  long domain_cell_count() const;
  bool in_domain(long c) const;
  std::array<double, 3> cell_centre(long c) const;
  // Faces of component a: (n_a + 1) along a, n_b across; index of the face at the lower side of cell
  // (i, j, k) along a (i_a may equal n_a: the upper boundary face).
  std::array<int, 3> face_dims(int a) const;
  long face_index(int a, int i, int j, int k) const;

  // Cell fields (cell order) and face velocities [m/s]; writable for initial conditions.
  std::vector<double>& eps_s() { return eps_s_; }
  const std::vector<double>& eps_s() const { return eps_s_; }
  std::vector<double>& theta() { return theta_; }
  const std::vector<double>& theta() const { return theta_; }
  const std::vector<double>& pressure() const { return p_; }  // gauge, p = 0 at the top faces [Pa]
  std::vector<double>& gas_velocity(int a) { return ug_[a]; }
  const std::vector<double>& gas_velocity(int a) const { return ug_[a]; }
  std::vector<double>& solids_velocity(int a) { return us_[a]; }
  const std::vector<double>& solids_velocity(int a) const { return us_[a]; }
  const std::array<std::vector<double>, 3>& solids_velocity_faces() const { return us_; }
  // Cell-centred velocity component a (mean of the two faces) of the gas or the solids.
  std::vector<double> cell_velocity(bool solids, int a) const;

  // Gas inflow from the next step on (ramps).
  void set_superficial_velocity(double u_m_s);
  // Fixes the reference solids volume for the conservation figure (called by the first step).
  void start();
  // One accepted step (dt chosen by the control; failures retried with dt/2).
  void step();
  // Steps until time_s() >= t (the last step is shortened to end at t).
  void advance_to(double t_s);
  double time_s() const { return time_s_; }
  double next_dt_s() const { return dt_; }

  // Mean gauge pressure over the bottom and top rows of domain cells [Pa], and the gas pressure drop
  // between the inflow plane and the outlet extrapolated from the bottom cells [Pa].
  double bottom_pressure_pa() const;
  double pressure_drop_pa() const;
  // Solids volume sum eps_s V [m^3].
  double solids_volume_m3() const;
  // Height below which 99 % of the solids volume lies [m] (bed height).
  double bed_height_m() const;
  const TfmSummary& summary() const { return summary_; }

  // The state (fields, time, dt, counters) as bytes, and back (same options); restart is bit-identical.
  std::vector<std::uint8_t> save_state() const;
  void restore_state(const std::vector<std::uint8_t>& bytes);

  struct Impl;

 private:
  TfmOptions opt_;
  std::vector<double> eps_s_, theta_, p_;
  std::array<std::vector<double>, 3> ug_, us_;
  std::array<std::vector<double>, 3> phi_;  // mixture volume flux eps_gF u_g + eps_sF u_s per face [m/s]
  double time_s_ = 0;
  double dt_ = 0;
  bool started_ = false;
  TfmSummary summary_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ect::sim::tfm
