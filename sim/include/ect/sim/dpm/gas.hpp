#pragma once
// Gas-phase solver of the DPM (thesis section 2.2.2, eq. 2.1-2.2, model A, constant gas density):
//
//   rho eps du/dt + rho div(eps u u) = -eps grad p + mu div(eps grad u)
//                                - K (u - v_s) + eps rho g + f_body       (2.2)
//   div(eps u) = s,   s = -d eps/dt (given per cell, zero by default)                       (2.1)
//
// eps = eps_f (porosity, per cell), K = per-cell implicit sink coefficient [kg m^-3 s^-1] (the
// future drag, K_c = sum_i V_i beta_i / eps_s,i W_ic / V_c), v_s the solids velocity per cell.
// Viscous term: mu div(eps grad u), the Laplacian form; the transpose and -2/3 div terms of
// tau_f (eq. 2.2) vanish for constant eps and are not included (our simplification; exact for
// the verification tests, whose eps is uniform). rho eps du/dt is rho d(eps u)/dt without its
// rho u d eps/dt part (eps is frozen within a flow step, as in Table 2.2; d eps/dt enters (2.1)).
//
// Discretisation: staggered (MAC) Cartesian grid; cell (ix, iy, iz) has index (iz*ny + iy)*nx + ix;
// velocity component a lives on the faces normal to axis a, face i along a lies at the lower side
// of cell i (n_a + 1 faces along a, or n_a if periodic). Time: backward Euler for diffusion,
// pressure and the sink (all implicit), forward Euler for convection (explicit), so the method is
// first order in time and second order in space. Convection: the conservative flux div(eps u u)
// with the transported velocity at each flux face either central (default, second order) or
// van Leer TVD (see GasConvection). Pressure: incremental
// pressure correction (projection) with the diagonal a_f = rho eps_f/dt + K_f (SIMPLE-type, no
// viscous part); repeated `outer_iterations` times with the updated pressure (each repetition
// moves the result towards the step with implicit pressure; measured in the tests). Every outer iteration ends with
// div(eps u) = s to the tolerance of the linear solver.
//
// Boundaries per axis side: wall (no-slip, u = 0), inflow (lower sides only; normal velocity
// u = u_sup / eps of the inner cell, tangential 0; thesis 2.2.4: eps u = u_sup), pressure (upper
// sides only; p = outlet_pressure_pa at the face, zero normal gradient of every velocity
// component), periodic (both sides). An axis with one cell must be periodic (2D problems: nz = 1
// or ny = 1). Units SI.
#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::sim::dpm {

enum class GasBoundary { kWall, kInflow, kPressure, kPeriodic };
inline constexpr std::array<std::pair<GasBoundary, std::string_view>, 4> kGasBoundaryNames{{
    {GasBoundary::kWall, "wall"},
    {GasBoundary::kInflow, "inflow"},
    {GasBoundary::kPressure, "pressure"},
    {GasBoundary::kPeriodic, "periodic"},
}};
inline std::string to_string(GasBoundary b) { return enum_to_string(kGasBoundaryNames, b); }
inline GasBoundary gas_boundary_from_string(std::string_view s) {
  return enum_from_string(kGasBoundaryNames, s, "gas boundary");
}

// direct: Eigen SimplicialLDLT; iccg: ConjugateGradient with IncompleteCholesky (both SPD).
enum class GasLinearSolver { kDirect, kIccg };
inline constexpr std::array<std::pair<GasLinearSolver, std::string_view>, 2> kGasLinearSolverNames{{
    {GasLinearSolver::kDirect, "direct"},
    {GasLinearSolver::kIccg, "iccg"},
}};
inline std::string to_string(GasLinearSolver s) { return enum_to_string(kGasLinearSolverNames, s); }
inline GasLinearSolver gas_linear_solver_from_string(std::string_view s) {
  return enum_from_string(kGasLinearSolverNames, s, "gas linear solver");
}

// central: mean of the two neighbours (second order). van-leer: TVD, flux-limited upwind with the
// van Leer limiter (our choice; the Barton scheme of the thesis is not built).
enum class GasConvection { kCentral, kVanLeer };
inline constexpr std::array<std::pair<GasConvection, std::string_view>, 2> kGasConvectionNames{{
    {GasConvection::kCentral, "central"},
    {GasConvection::kVanLeer, "van-leer"},
}};
inline std::string to_string(GasConvection c) { return enum_to_string(kGasConvectionNames, c); }
inline GasConvection gas_convection_from_string(std::string_view s) {
  return enum_from_string(kGasConvectionNames, s, "gas convection");
}

struct GasOptions {
  std::array<int, 3> cells{20, 1, 80};
  std::array<double, 3> lo_m{0, 0, 0};
  std::array<double, 3> hi_m{0.025, 0.00125, 0.1};
  std::array<GasBoundary, 3> lower{GasBoundary::kWall, GasBoundary::kPeriodic, GasBoundary::kInflow};
  std::array<GasBoundary, 3> upper{GasBoundary::kWall, GasBoundary::kPeriodic, GasBoundary::kPressure};
  double density_kg_m3 = 1.149;      // N2 at 1 bar, 293.15 K
  double viscosity_pa_s = 1.747e-5;  // N2
  double dt_s = 1e-4;                // thesis flow step
  std::array<double, 3> gravity_m_s2{0, 0, -9.81};
  std::array<double, 3> body_force_n_m3{0, 0, 0};  // extra uniform force per unit volume
  double inflow_superficial_m_s = 0.0;             // eps u at inflow faces, into the domain
  double outlet_pressure_pa = 0.0;                 // gauge pressure at pressure faces
  GasConvection convection = GasConvection::kCentral;
  GasLinearSolver linear_solver = GasLinearSolver::kDirect;
  double iccg_tolerance = 1e-12;  // relative residual of the ICCG solves
  int outer_iterations = 1;       // pressure-correction passes per step (>= 1)

  double spacing(int axis) const { return (hi_m[axis] - lo_m[axis]) / cells[axis]; }
  std::size_t cell_count() const {
    return static_cast<std::size_t>(cells[0]) * static_cast<std::size_t>(cells[1]) * static_cast<std::size_t>(cells[2]);
  }
  // Throws OptionError naming the field, its value and the violated constraint.
  void validate() const;
};

struct GasSummary {
  long steps = 0;
  long outer_iterations = 0;             // total over all steps
  double max_divergence_per_s = 0.0;     // max over cells of |div(eps u) - s| after the last step
  double relative_mass_defect = 0.0;     // the same times h_min / max|eps u| (dimensionless)
  double max_courant = 0.0;              // max over steps and faces of |u_a| dt / h_a (convection is explicit)
  long linear_iterations = 0;            // ICCG iterations (0 for the direct solver)
  double wall_time_s = 0.0;
};

class GasSolver {
 public:
  explicit GasSolver(GasOptions options);
  ~GasSolver();
  GasSolver(const GasSolver&) = delete;  // the implementation refers to opt_
  GasSolver& operator=(const GasSolver&) = delete;

  const GasOptions& options() const { return opt_; }
  // Faces of component a along each axis (n + 1 along a unless periodic, n across).
  std::array<int, 3> face_dims(int a) const;
  std::size_t face_index(int a, int i, int j, int k) const;
  // Position of face (i, j, k) of component a [m].
  std::array<double, 3> face_position(int a, int i, int j, int k) const;
  std::array<double, 3> cell_centre(int i, int j, int k) const;

  // Per-cell fields; sizes must equal cell_count(). Porosity in (0, 1].
  void set_porosity(const std::vector<double>& eps_f);
  void set_porosity_rate(const std::vector<double>& deps_dt_per_s);
  void set_sink(const std::vector<double>& k_kg_m3_s, const std::array<std::vector<double>, 3>& solids_velocity_m_s);

  // Face velocities (interstitial) and cell pressures; writable for initial conditions.
  std::vector<double>& velocity(int a) { return u_[a]; }
  const std::vector<double>& velocity(int a) const { return u_[a]; }
  std::vector<double>& pressure() { return p_; }
  const std::vector<double>& pressure() const { return p_; }

  // Changes the superficial inflow velocity from the next step on (velocity ramps) [m/s].
  void set_inflow_superficial(double u_m_s);
  // Prescribed faces (walls, inflow) are reset; then one flow step of dt_s.
  void step();
  void advance(int steps);
  // div(eps u) - s per cell [1/s].
  std::vector<double> divergence() const;
  const GasSummary& summary() const { return summary_; }

 private:
  struct Impl;
  GasOptions opt_;
  std::array<std::vector<double>, 3> u_;
  std::vector<double> p_;
  GasSummary summary_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ect::sim::dpm
