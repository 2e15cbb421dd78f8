#pragma once
// Finite-volume electrostatic forward solver for circular ECT sensors.
//
// Solves  div(eps_r grad phi) = 0  on the sensor cross-section (2D: the sensor is
// taken as infinitely long; farads = F/m * electrode length) with phi = 1 on the
// source electrode and phi = 0 on every other electrode, the screen and the guards.
// Electrodes are zero-thickness conductors inside the domain (field on both sides).
//
// Discretisation (docs/forward-solver.md): vertex-centred finite volumes on the
// polar mesh of polar_mesh.hpp, permittivity constant per cell. The flux across a
// control-volume face is split between the two cells it crosses, each with its own
// permittivity, which is the conservative treatment of interfaces on grid lines
// (equivalent to harmonic averaging for the normal flux of a cell-centred scheme).
// The discrete system is A phi = 0 with A = sum over cells of eps_c * A_c, A_c the
// cell's geometric stiffness; A is symmetric positive semi-definite.
//
// Capacitance (Maxwell matrix, per unit length):
//   K_ab = eps0 * phi_b^T A phi_a = eps0 * sum_edges eps_c g_e dphi_a dphi_b,
// the energy form, exactly symmetric. K_aa > 0, K_ab < 0 for a != b. The
// measured inter-electrode capacitance of pair (a, b) is C_ab = -K_ab > 0.
//
// The free-node block of A is factorised once per permittivity map (sparse
// Cholesky, AMD ordering) and reused for all E right-hand sides.
#include <Eigen/Core>
#include <functional>
#include <memory>

#include "ect/forward/medium.hpp"
#include "ect/forward/polar_mesh.hpp"

namespace ect::forward {

inline constexpr double kEpsilon0 = 8.8541878128e-12;  // vacuum permittivity [F/m]

struct ForwardSummary {
  long nodes = 0;
  long free_nodes = 0;
  long nonzeros = 0;       // in the factorised matrix
  double factor_seconds = 0.0;
  double solve_seconds = 0.0;
  double max_residual = 0.0;  // max |A_ff phi_f + A_fd phi_d| relative to |A_fd phi_d|
};

struct ForwardSolution {
  Eigen::MatrixXd capacitance_per_length;  // E x E Maxwell matrix [F/m]
  Eigen::MatrixXd capacitance;             // E x E Maxwell matrix [F] (times electrode length)
  Eigen::VectorXd pair_capacitance;        // M values C_ab = -K_ab [F], sensor pair order
  Eigen::MatrixXd potential;               // nodes x E: column a is phi for electrode a at 1 V
  Eigen::VectorXd cell_permittivity;       // eps_r of every mesh cell
  ForwardSummary summary;
};

class ForwardSolver {
 public:
  ForwardSolver(const geometry::Sensor& sensor, const MeshOptions& options);
  ~ForwardSolver();
  ForwardSolver(ForwardSolver&&) noexcept;
  ForwardSolver& operator=(ForwardSolver&&) noexcept;

  const PolarMesh& mesh() const { return mesh_; }
  const geometry::Sensor& sensor() const { return sensor_; }
  const geometry::PixelGrid& grid() const { return grid_; }

  // Permittivity of every mesh cell for a given imaging-region medium.
  Eigen::VectorXd cell_permittivity(const Medium& medium) const;
  ForwardSolution solve(const Medium& medium, bool keep_potential = true) const;
  // `use_symmetry = false` forces E right-hand sides even for a uniform interior
  // (used by the tests that check the symmetry shortcut).
  ForwardSolution solve_cells(const Eigen::VectorXd& cell_eps, bool keep_potential = true,
                              bool use_symmetry = true) const;
  // Many permittivity maps: the sparsity pattern and its ordering are analysed once.
  // Maps are solved in parallel over OpenMP threads; results are identical to solve_cells.
  // `map_done(done, total)`, if given, is called after each map is solved (assembly,
  // factorisation and the right-hand sides), one call at a time, from the solving thread.
  using MapDoneFn = std::function<void(long done, long total)>;
  std::vector<ForwardSolution> solve_batch(const std::vector<Eigen::VectorXd>& cell_eps, bool keep_potential = false,
                                           const MapDoneFn& map_done = {}) const;
  // True if the mesh maps onto itself under rotation by one electrode pitch; then a
  // medium with uniform interior needs one right-hand side instead of E.
  bool rotation_symmetric() const { return !rotation_shift_.empty(); }

  // Maxwell matrix from potentials and cell permittivities, energy form [F/m].
  Eigen::MatrixXd maxwell_matrix(const Eigen::MatrixXd& potential, const Eigen::VectorXd& cell_eps) const;
  // The same matrix from the charge on each conductor, K_ab = eps0 * sum_{i in b} (A phi_a)_i
  // (flux form) [F/m]. Not symmetric by construction: its symmetry tests the solve.
  Eigen::MatrixXd charge_matrix(const Eigen::MatrixXd& potential, const Eigen::VectorXd& cell_eps) const;

  // d C_m / d eps_c for every cell c < count and every pair m: -eps0 * L * phi_b^T A_c phi_a
  // [F per unit relative permittivity], M x count. Exact derivative of pair_capacitance.
  Eigen::MatrixXd cell_sensitivity(const Eigen::MatrixXd& potential, long count) const;

  // Angular index shift of electrode k (rotation_symmetric() only): phi_k(i, j + shift_k) = phi_0(i, j).
  const std::vector<int>& rotation_shift() const { return rotation_shift_; }
  // The field products of a rotation-symmetric potential from the E-1 pairs (0, d) alone:
  //   G(d-1, c) = phi_0^T A_c phi_d  (geometric A_c, without eps), d = 1..E-1, cells c < count,
  // since phi_a, phi_b on cell (i, j) are phi_0, phi_{b-a} on cell (i, j - shift_a): pair (a, b) at
  // cell (i, j) is G(b-a-1, i*Nt + (j - shift_a) mod Nt), and cell_sensitivity of that pair is
  // -eps0 L times it (equal to round-off; test InvariantSensitivity.RotatedProductsEqualAllPairs).
  // (E-1) x count instead of M x count values: 11 instead of 66 columns per cell on 12 electrodes.
  Eigen::MatrixXd rotated_cell_products(const Eigen::MatrixXd& potential, long count) const;

  // Area-weight map from interior cells to pixels: for interior cell c, the pixels it
  // overlaps with the fraction area(c ∩ p) / area(c). Shared by pixel-image media
  // and the sensitivity integration, so the two are exact adjoints.
  struct CellPixelWeight {
    int pixel;
    float fraction;
  };
  const std::vector<std::vector<CellPixelWeight>>& cell_pixel_weights() const { return weights_; }

 private:
  geometry::Sensor sensor_;
  PolarMesh mesh_;
  geometry::PixelGrid grid_;
  std::vector<std::vector<CellPixelWeight>> weights_;
  std::vector<long> free_index_;  // node -> free-unknown index or -1
  long free_count_ = 0;
  // Sparse pattern of the free-node matrix (lower triangle, CSC) and, per edge, the
  // value slots it adds to: diagonal a, diagonal b, off-diagonal (or -1).
  struct EdgeSlots {
    long diag_a, diag_b, off;
  };
  std::vector<EdgeSlots> slots_;
  std::vector<int> outer_, inner_;
  std::vector<int> rotation_shift_;  // per electrode: angular index shift mapping electrode 0 onto it
  struct Factor;
  std::shared_ptr<const Factor> symbolic_;
  ForwardSolution solve_with(const Eigen::VectorXd& eps, bool keep_potential, bool use_symmetry,
                             Factor& factor) const;
};

}  // namespace ect::forward
