#pragma once
// The coupled discrete particle model: gas solver + soft-sphere DEM + mapping window, advanced
// as the thesis's Table 2.2 (section 2.2, eq. 2.1-2.6, 2.28-2.29). One flow step of dt_flow:
//
//   1. gas step with eps_f^n (mapped), d eps_f/dt = (eps_f^n - eps_f^(n-1)) / dt_flow and the
//      implicit drag sink K_c, v_s,c of the particles at step n                    (eq. 2.1, 2.2)
//   2. gas fields at the cell centres (u_c: mean of the two faces; grad p: mean of the two face
//      gradients, the outlet face at half a cell) interpolated to the particles with the same
//      window weights W_ic as the deposition (adjoint; Link et al. 2005)
//   3. per-particle drag coefficient, frozen for the flow step:
//         c_i = V_i beta_i / eps_s,i = 3 pi mu d_i eps_f,i^2 F(phi_i, Re_p,i)            (eq. 2.4, 2.7)
//         Re_p,i = eps_f,i rho_f |u_f(x_i) - v_i| d_i / mu                                  (eq. 2.8)
//   4. dt_flow / dt_coll collision steps with the force on particle i
//         F_i = c_i (u_f(x_i) - v_i) - V_i grad p(x_i)   (+ contacts, walls, gravity)    (eq. 2.4)
//      v_i is the current velocity at every collision step; u_f(x_i), grad p(x_i), c_i frozen.
//   5. mapping at the new positions: eps_f,c = 1 - sum_i V_i W_ic / V_c                (eq. 2.28-2.29)
//      sink K_c = sum_i c_i W_ic / V_c, K_c v_s,c = sum_i c_i v_i W_ic / V_c            (eq. 2.3)
//
// Conventions: p is the gauge pressure (0 at the outlet face) and includes the gas's own
// hydrostatic head; the particles feel -V grad p (buoyancy included, "model A"). The gas
// receives S_p,c = K_c (u_c - v_s,c) with u_c the cell-centred velocity, so that
// sum_c S_p,c V_c = sum_i c_i (u_f(x_i) - v_i) exactly (Summary::max_momentum_exchange_error);
// the gas solver applies the sink on its faces with face-averaged K and v_s (second order).
// Cells: the gas solver's order (iz * ny + iy) * nx + ix, the same grid as the mapping.
// Simplifications (docs/dpm.md): constant gas density; the gas fraction given to the gas solver
// and the closure is floored at min_gas_fraction (counted in the Summary); the viscous term is
// mu div(eps grad u) (see gas.hpp).
//
// Determinism: deposition is serial in particle order, interpolation and forces are per
// particle, the gas solver is serial: results are bit-identical for any thread count.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ect/sim/dpm/dem.hpp"
#include "ect/sim/dpm/drag.hpp"
#include "ect/sim/dpm/gas.hpp"
#include "ect/sim/dpm/mapping.hpp"

namespace ect::sim::dpm {

struct DpmOptions {
  DemOptions dem;  // collision step dem.dt_s; box, periodic axes and walls of the particles
  GasOptions gas;  // flow step gas.dt_s (an integer multiple of dem.dt_s); the same box and periodic axes
  DragModel drag = DragModel::kKochHill;
  double window_semi_width_m = 1.25e-3;  // n of eq. 2.28: 2.5 d_p (window edge 5 d_p)
  double min_gas_fraction = 0.05;        // floor of the mapped eps_f seen by the gas and the closure
  // false: one-way coupling (the gas sees no particles: eps_f = 1, no sink); the particles still
  // feel drag and pressure of the gas. For verification against single-particle closures.
  bool two_way = true;

  // Throws OptionError naming the field, its value and the constraint.
  void validate() const;
  int collision_steps_per_flow_step() const;
};

struct DpmSummary {
  long flow_steps = 0;
  long collision_steps = 0;
  double time_s = 0;  // simulated time at the end
  std::size_t particles = 0;
  double wall_s = 0;           // all of it
  double dem_wall_s = 0;       // collision steps (contacts, walls, drag force application)
  double gas_wall_s = 0;       // gas solver
  double coupling_wall_s = 0;  // mapping, interpolation, closure, sink
  double particle_steps_per_s = 0;  // particles x collision steps / wall_s
  double coupled_over_dem = 0;      // wall_s / dem_wall_s (cost of the coupling)
  // Accuracy figures.
  double max_solids_volume_error = 0;      // max over mappings of |sum_c eps_s,c V_c - sum_i V_i| / sum_i V_i
  double max_momentum_exchange_error = 0;  // max over flow steps of |sum_c S_p V_c - sum_i F_drag,i| / sum_i |F_drag,i|
  double min_gas_fraction = 1;             // smallest mapped eps_f (before the floor)
  long floored_cells = 0;                  // cell-steps where the floor applied
  long dense_cell_steps = 0;               // cell-steps with mapped eps_f < 0.2 (overlap pile-ups)
  double max_overlap_fraction = 0;         // largest overlap / smallest diameter (DEM)
  double max_gas_courant = 0;
  double max_gas_mass_defect = 0;          // relative, after each gas step
};

// Callback after every flow step (progress, output sampling).
class DpmSimulation;
using DpmObserver = std::function<void(const DpmSimulation&)>;

class DpmSimulation {
 public:
  DpmSimulation(DpmOptions options, ParticleStore particles);
  ~DpmSimulation();
  DpmSimulation(const DpmSimulation&) = delete;
  DpmSimulation& operator=(const DpmSimulation&) = delete;

  // Superficial inflow velocity from the next flow step on (velocity ramps) [m/s].
  void set_inflow_superficial(double u_m_s) { gas_->set_inflow_superficial(u_m_s); }
  // One flow step (steps 1-5 above).
  void step();
  // Flow steps until time_s() >= end_time_s - dt_flow / 2; observer after every step.
  const DpmSummary& run_until(double end_time_s, const DpmObserver& observer = {});

  const DpmOptions& options() const { return opt_; }
  double time_s() const { return time_s_; }
  long flow_steps() const { return summary_.flow_steps; }
  const DemSystem& dem() const { return *dem_; }
  const GasSolver& gas() const { return *gas_; }
  const MappingWindow& window() const { return window_; }
  const DpmSummary& summary() const { return summary_; }

  // Mapped gas fraction per cell at the current positions (before the floor).
  const std::vector<double>& gas_fraction() const { return eps_; }
  // Gauge pressure at the bottom face (mean over the bottom cells, linear extrapolation from the
  // two lowest cell rows) and at the top face (the outlet value) [Pa].
  double bottom_pressure_pa() const;
  double top_pressure_pa() const;
  // Height below which 99 % of the particle centres lie, from the domain bottom [m].
  double bed_height_m() const;
  // Drag force on every particle at the last flow step's frozen coefficients and current v [N].
  void drag_forces(std::vector<double>& fx, std::vector<double>& fy, std::vector<double>& fz) const;
  // Relative error of the momentum-exchange identity for the current state (see header comment).
  double momentum_exchange_error() const;

  // Complete state for a checkpoint (format version, checksum): restore_state into a simulation
  // built from the same options and particle count continues bit-identically (the wall-time
  // figures of the Summary excepted). Throws DataError for damaged bytes or another set-up.
  std::vector<std::uint8_t> save_state() const;
  void restore_state(const std::vector<std::uint8_t>& bytes);

 private:
  struct Impl;
  void map_particles();        // eps_, stencils
  void update_coefficients();  // c_i from interpolated fields
  void build_sink();

  DpmOptions opt_;
  MappingWindow window_;
  std::unique_ptr<GasSolver> gas_;
  std::unique_ptr<DemSystem> dem_;
  std::unique_ptr<Impl> impl_;
  std::vector<double> eps_, eps_prev_;
  double time_s_ = 0;
  int threads_ = 1;  // of the per-particle loops (the DEM's)
  DpmSummary summary_;
};

}  // namespace ect::sim::dpm
