#pragma once
// Particle <-> grid mapping window of the DPM (thesis section 2.2.3, eq. 2.28-2.29, Fig. 2.2-2.3).
//
//   D(x - x_i) = (n - |x - x_i|) / n^2  for |x - x_i| < n, else 0          (eq. 2.28, 1D hat)
//   D(r - r_i) = D(x - x_i) D(y - y_i) D(z - z_i)                            (eq. 2.29)
//   W_ic = integral of D over cell c (exact: separable product of 1D integrals of the hat)
//
// n is the semi-width (thesis: window edge 5 d_p, so n = 2.5 d_p). The 1D cell weight is the
// difference of the hat's cumulative distribution C(s) at the two cell faces, so the weights of
// a particle sum to one up to round-off. Walls: the part of the window beyond a wall is mirrored
// back into the domain (an image particle at the reflected position; corners reflect in each
// direction, Fig. 2.3), i.e. cell k outside maps to its mirror cell. Periodic directions wrap.
// The same weights deposit particle quantities onto the grid and interpolate grid fields to the
// particles (the two operations are adjoint), so e.g. the drag force the particles receive and
// the sink the gas receives are equal and opposite to round-off (thesis eq. 2.3 and 2.4).
#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::sim::dpm {

enum class GridBoundary { kWall, kPeriodic };
inline constexpr std::array<std::pair<GridBoundary, std::string_view>, 2> kGridBoundaryNames{{
    {GridBoundary::kWall, "wall"},
    {GridBoundary::kPeriodic, "periodic"},
}};
inline std::string to_string(GridBoundary b) { return enum_to_string(kGridBoundaryNames, b); }
inline GridBoundary grid_boundary_from_string(std::string_view s) {
  return enum_from_string(kGridBoundaryNames, s, "boundary");
}

// Uniform Cartesian cell grid; cell (ix, iy, iz) has index (iz * ny + iy) * nx + ix.
struct MappingGrid {
  std::array<int, 3> cells{20, 20, 80};
  std::array<double, 3> lo_m{0, 0, 0};
  std::array<double, 3> hi_m{0.025, 0.025, 0.1};
  std::array<GridBoundary, 3> boundary{GridBoundary::kWall, GridBoundary::kWall, GridBoundary::kWall};

  double spacing(int axis) const { return (hi_m[axis] - lo_m[axis]) / cells[axis]; }
  double cell_volume() const { return spacing(0) * spacing(1) * spacing(2); }
  std::size_t cell_count() const {
    return static_cast<std::size_t>(cells[0]) * static_cast<std::size_t>(cells[1]) * static_cast<std::size_t>(cells[2]);
  }
  std::size_t index(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * cells[1] + iy) * cells[0] + ix;
  }
  void validate() const;
};

class MappingWindow {
 public:
  static constexpr int kMaxCellsPerAxis = 64;

  // semi_width_m: n of eq. 2.28 (thesis: 2.5 d_p).
  MappingWindow(MappingGrid grid, double semi_width_m);

  const MappingGrid& grid() const { return grid_; }
  double semi_width() const { return n_; }

  // 1D weights of a particle at coordinate x along `axis`: writes folded cell indices and
  // weights (a folded cell may appear more than once), returns the count.
  int weights_1d(int axis, double x, int* cells, double* weights) const;

  // The particle's (cell index, weight) stencil; weights sum to one.
  void stencil(double x, double y, double z, std::vector<std::pair<std::size_t, double>>& out) const;

  // field[c] += sum_i q_i W_ic. field is resized to the cell count if empty. Serial, particle
  // order: the result does not depend on the thread count.
  void deposit(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
               const std::vector<double>& q, std::vector<double>& field) const;

  // out_i = sum_c W_ic field[c] (parallel over particles).
  void interpolate(const std::vector<double>& field, const std::vector<double>& x, const std::vector<double>& y,
                   const std::vector<double>& z, std::vector<double>& out) const;

  // Solids volume fraction per cell: (1 / V_c) sum_i V_i W_ic  (eps_f = 1 - this).
  std::vector<double> solids_fraction(const std::vector<double>& x, const std::vector<double>& y,
                                      const std::vector<double>& z, const std::vector<double>& volume_m3) const;

 private:
  MappingGrid grid_;
  double n_;
};

}  // namespace ect::sim::dpm
