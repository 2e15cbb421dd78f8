#pragma once
// The DPM's verification cases (docs/dpm.md, "Verification"), as library functions: the tests
// assert them (tests/dpm/) and `ect dpm verify` prints them as a table. Each case sets up its own
// small scene, runs the model and returns what it measured next to what it should be; the
// expected values come from closed-form physics (closures solved for the case), never from an
// earlier run.
//
// Cases (design-note numbering 1.10.x):
//   terminal_velocity   2  one particle in quiescent N2, one-way: u_t from the closure's own
//                          force balance (V (rho_p - rho_g) g = c(u_t) u_t)
//   head_on_restitution 3  two particles at 1 m/s: measured e_n vs the model's e_n
//   wall_impact         4  sticking (v_t 0.05 m/s) and sliding (1 m/s) impacts on a plane
//   packed_bed          5  frozen BCC packing (exactly uniform window sum): interior dP/L vs
//                          18 mu phi U F(phi, rho U d / mu) / d^2
//   fluidised_bed       6  periodic sides: mean dP = N V (rho_p - rho_g) g / A + rho_g g H, and
//                          the same plus the particles' momentum change (Newton, exact)
//   umf_ramp            7  decreasing velocity ramp: intersection of the packed branch and the
//                          weight, vs the closure's u_mf at the bed-mean packed phi
// Conservation (8, 9) is part of every coupled case's summary.
#include <functional>
#include <string>
#include <vector>

#include "ect/sim/dpm/drag.hpp"
#include "ect/sim/dpm/simulation.hpp"

namespace ect::sim::dpm {

// N2 at 293.15 K (the thesis's gas): density at `pressure_bar` [kg/m^3] and viscosity [Pa s].
double nitrogen_density(double pressure_bar);
inline constexpr double kNitrogenViscosity = 1.747e-5;

struct TerminalVelocityCase {
  double expected_m_s = 0, measured_m_s = 0;
};
// One-way coupled (phi = 0 in the closure), Koch-Hill; particle d 0.5 mm, rho 925 kg/m^3.
TerminalVelocityCase terminal_velocity(double gas_density_kg_m3, double viscosity_pa_s);

// The same particle two-way coupled in a closed 10 x 10 x 40 mm box (8 x 8 x 32 cells): the
// closure now sees the window's phi (about 0.004: +13 % drag in Koch-Hill's dilute F0) and the
// particle drags its window of gas along (a smoothed Stokeslet, raising u); `expected_m_s` is
// the one-way closure value. Stokes regime (mu = 1e-3 Pa s) keeps the fall inside the box.
TerminalVelocityCase terminal_velocity_two_way(double gas_density_kg_m3, double viscosity_pa_s);

struct RestitutionCase {
  double expected = 0, measured = 0;
  double contact_time_s = 0;
};
// Head-on pair (thesis contact model, Table 4.1 parameters) at 1 m/s relative velocity.
RestitutionCase head_on_restitution(Integrator integrator, double dt_s);

struct WallImpactCase {
  double expected_m_s = 0, measured_m_s = 0;  // sticking: contact-point v_t after; sliding: delta v_t
  double expected_spin_rad_s = 0, measured_spin_rad_s = 0;  // sliding only
};
// v_n = 1 m/s onto the plane z = 0, no initial spin; v_t 0.05 m/s sticks, 1 m/s slides.
WallImpactCase wall_impact(double tangential_m_s, double dt_s);

struct PackedBedCase {
  double phi = 0;                 // mapped solids fraction in the interior
  double phi_exact = 0;           // 2 (pi/6) / 1.25^3 of the lattice
  double max_phi_deviation = 0;   // largest |phi_c - phi_exact| over the interior cells
  double expected_pa_m = 0, measured_pa_m = 0;
  DpmSummary summary;
};
PackedBedCase packed_bed(double pressure_bar, double superficial_m_s, DragModel drag = DragModel::kKochHill);

struct FluidisedBedCase {
  double expected_pa = 0;       // N V (rho_p - rho_g) g / A + rho_g g H
  double momentum_rate_pa = 0;  // (P_z(t1) - P_z(t0)) / (t1 - t0) / A of the particles
  double measured_pa = 0;       // time mean of p_bottom - p_top over [startup, end]
  double bed_height_m = 0;      // at the end (99 % of the centres below)
  double packed_height_m = 0;   // initial stack
  DpmSummary summary;
};
FluidisedBedCase fluidised_bed(double pressure_bar, double superficial_m_s, double startup_s, double end_s,
                               int threads = 1);

struct UmfRampCase {
  double predicted_m_s = 0;   // closure's u_mf at the bed-mean packed phi
  double measured_m_s = 0;    // ramp: packed branch meets the weight
  double packed_phi = 0;      // bed-mean solids fraction at the end: N V / (A (H_99 + R))
  double predicted_cellwise_m_s = 0;  // closure through the settled bed's mapped phi field, cell by cell
  double weight_pa = 0;      // N V (rho_p - rho_g) g / A
  std::vector<double> velocity_m_s, bed_pressure_drop_pa;  // the ramp (gas head removed)
  DpmSummary summary;
};
// Fluidises at u_start, then decreases u linearly to zero over ramp_s.
UmfRampCase umf_ramp(double pressure_bar, double u_start_m_s, double settle_s, double ramp_s, int threads = 1);

// Superficial velocity that makes the closure's packed-bed pressure gradient carry the bed:
// 18 mu phi U F(phi, rho U d / mu) / d^2 = phi (rho_p - rho_g) g.
double closure_umf(DragModel drag, double phi, double gas_density_kg_m3, double viscosity_pa_s, double d_m,
                   double particle_density_kg_m3, double gravity_m_s2 = 9.81);

}  // namespace ect::sim::dpm

namespace ect::sim::dpm {

// One line of the verification table (`ect dpm verify`).
struct VerificationRow {
  std::string id;        // design-note case, e.g. "1.10.5"
  std::string name;      // what is checked
  double expected = 0;   // closed-form value
  double measured = 0;
  double tolerance = 0;  // on |measured / expected - 1| (relative) unless `absolute`
  bool absolute = false;  // tolerance on |measured - expected|
  std::string unit;
  double wall_s = 0;
  bool passed() const;
  double error() const;  // relative or absolute, as the tolerance
};

struct VerificationOptions {
  bool quick = false;  // the cheaper half: no u_mf ramp, one terminal-velocity pressure fewer, a shorter fluidised mean
  int threads = 1;     // for the coupled cases (results do not depend on it)
  void validate() const;
};

// Runs the cases and returns the table (in case order).
std::vector<VerificationRow> run_verification(const VerificationOptions& options,
                                              const std::function<void(const VerificationRow&)>& on_row = {});

}  // namespace ect::sim::dpm
