#pragma once
// Polar finite-volume mesh of a circular ECT sensor cross-section.
//
// Why polar: every material interface (pipe inner/outer wall, screen) and every
// conductor (electrode arcs, radial guards) lies on a grid line, so interfaces
// need no staircase and the scheme keeps its second order on the coaxial test
// (docs/forward-solver.md has the measured orders).
//
// Nodes: node 0 is the centre; node(i, j) = 1 + (i-1)*Nt + j for ring i >= 1
// (radius r_i) and angle index j (angle theta_j, periodic). Cells: cell (i, j)
// spans [r_i, r_{i+1}] x [theta_j, theta_{j+1}], index c = i*Nt + j; ring-0 cells
// are wedges touching the centre. The radial and angular breakpoints (wall radii,
// electrode radius, electrode edges, guard angles) are grid lines; each segment
// between breakpoints is split uniformly into refinement * ceil(length/spacing)
// cells (angular lengths measured as arcs at the electrode radius), graded towards
// electrode edges (MeshOptions::edge_grading).
#include <Eigen/Core>
#include <vector>

#include "ect/geometry/sensor.hpp"

namespace ect::forward {

struct MeshOptions {
  double spacing_m = 2.3e-3;  // nominal spacing at the electrode radius [m] (default: <0.5% error, docs)
  int refinement = 1;         // integer factor on every segment's cell count (for convergence studies)
  // Spacing in the imaging region relative to spacing_m (the field there is smooth).
  double interior_spacing_factor = 1.0;
  // Verification only: every node of the electrode ring belongs to electrode 1,
  // a gapless closed ring (the coaxial configuration of docs/forward-solver.md).
  bool tie_electrodes = false;
  // Power-law grading towards electrode edges (the field has an r^(-1/2)
  // singularity there). Segments ending at an electrode edge or at the electrode
  // radius map s in [0,1] to s^p / (s^p + (1-s)^p) (two-sided) or 1-(1-s)^p
  // (one-sided); p = 1 is uniform. p = 3 restores second-order convergence of the
  // inter-electrode capacitances (measured order 1.9; p = 1 gives order 1) (docs/forward-solver.md).
  double edge_grading = 3.0;
  // Largest mesh the constructor builds (cells); a finer one is refused before anything
  // 2-D is allocated, naming spacing_m, the cell count and the estimated memory
  // (kMeshBytesPerCell). 5e6 cells: about 9.5 GB; 28x the default mesh of the 300 mm sensor
  // (177 157 cells at 2.3 mm), 6.6x the finest of the convergence sweep (docs/forward-solver.md).
  long max_cells = 5'000'000;
  void validate() const;
};

// Peak memory of `ect sensitivity` per mesh cell [bytes], measured on pvc300-12e: 293 MB at
// 177 157 cells (2.3 mm), 1.64 GB at 907 201 cells (1 mm), i.e. 1 650-1 890 B per cell
// (docs/reliability.md, "Mesh size bound"). Used only to state the memory a refused mesh needs.
inline constexpr double kMeshBytesPerCell = 1900.0;

enum class Region : unsigned char { kInterior = 0, kWall = 1, kGap = 2 };

// One coupling between two nodes with its geometric factor g (the conductance is
// eps_r(cell) * g); every edge belongs to exactly one cell.
struct CellEdge {
  int a, b;
  double g;
};

class PolarMesh {
 public:
  PolarMesh(const geometry::Sensor& sensor, const MeshOptions& options);

  const std::vector<double>& radii() const { return r_; }      // r_0 = 0 .. r_{Nr-1} = screen
  const std::vector<double>& angles() const { return theta_; } // theta_0 .. theta_{Nt-1}, in [0, 2 pi)
  int ring_count() const { return static_cast<int>(r_.size()); }
  int angular_count() const { return static_cast<int>(theta_.size()); }
  long node_count() const { return 1 + static_cast<long>(ring_count() - 1) * angular_count(); }
  long cell_count() const { return static_cast<long>(ring_count() - 1) * angular_count(); }
  long node(int i, int j) const { return i == 0 ? 0 : 1 + static_cast<long>(i - 1) * angular_count() + j; }
  double node_x(long n) const;
  double node_y(long n) const;

  // Conductor of each node: -1 free, 0..E-1 electrode, E = earth (screen, guards).
  const std::vector<int>& conductor() const { return conductor_; }
  int electrode_count() const { return electrode_count_; }
  const std::vector<Region>& cell_region() const { return region_; }
  // Number of rings whose cells lie in the imaging region: cells c < interior_cell_count().
  long interior_cell_count() const { return static_cast<long>(interior_rings_) * angular_count(); }
  double cell_area(long c) const { return area_[c]; }

  // The edges of cell c are edges()[edge_begin(c) .. edge_begin(c+1)).
  const std::vector<CellEdge>& edges() const { return edges_; }
  long edge_begin(long c) const { return edge_offset_[c]; }

  const MeshOptions& options() const { return options_; }

 private:
  MeshOptions options_;
  int electrode_count_;
  int interior_rings_ = 0;
  std::vector<double> r_, theta_;
  std::vector<int> conductor_;
  std::vector<Region> region_;
  std::vector<double> area_;
  std::vector<CellEdge> edges_;
  std::vector<long> edge_offset_;
};

}  // namespace ect::forward
