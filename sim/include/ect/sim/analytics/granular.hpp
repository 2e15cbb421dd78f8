#pragma once
// Granular temperature of a particle bed on sampling cells (thesis section 4.4.4, eq.
// 4.10-4.14, Fig. 4.11-4.15, Table 4.4; Goldschmidt et al. 2002). Takes plain arrays of
// particle positions and velocities (DPM particles or TFM tracers), one snapshot at a time.
//
// Per sampling cell k holding N_k >= 2 particle centres (cells with 0 or 1 particle carry
// no temperature and are skipped, as in the thesis):
//   u_s,k       = (1/N_k) sum_i v_i                                   (eq. 4.12, 4.14)
//   theta_k,x   = (1/N_k) sum_i (v_i,x - u_s,k,x)^2                   (eq. 4.11), y, z alike
//   theta_k     = (theta_k,x + theta_k,y + theta_k,z) / 3             (eq. 4.13)
//   eps_k       = 1 - sum_i (pi/6) d_i^3 / V_cell                    (cell porosity, by centre)
// Statistics over all cell samples of all snapshots (each cell sample counts once):
//   mean theta, mean theta_x, _y, _z; anisotropy a_x = <theta_x>/<theta> (Table 4.4;
//   a_x + a_y + a_z = 3 by eq. 4.13); the distribution of theta over 16 classes of
//   delta log10 theta = 0.25 from 1e-5 m^2/s^2 (Fig. 4.13; values outside counted apart);
//   the mean theta per porosity class of delta eps = 0.1 (Fig. 4.15); and, per theta
//   class, the distribution of C/sqrt(theta_k) over 25 classes (Fig. 4.11-4.12): for
//   x, y, z of width 0.25 with the first class c < -2.875 and the last c > 2.875; for
//   |C|/sqrt(theta_k) of width 0.25 from 0 with the last class > 6.0.
//
// Sampling grid: the box [lo, hi) split into n_a cells per axis. By default n_a follows
// the thesis's sampling-cell volume V = (25/15)(25/15)(100/60) mm^3 = 4.63 mm^3 (about 20
// particles of 0.5 mm): with a = V^(1/3), an axis shorter than 2a gets one cell (a thin
// pseudo-2D slab keeps its whole depth), the other axes share cells of edge
// s = sqrt(V / L_thin) (one thin axis), V / (L_1 L_2) (two), or a (none), n = max(1, round(L/s)).
// The thesis box 25 x 25 x 100 mm gives 15 x 15 x 60 cells, the slab 25 x 2.5 x 100 mm
// 18 x 1 x 73. Particles outside the box are not sampled.
#include <array>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <vector>

namespace ect::sim::analytics {

// Particles of one snapshot as plain arrays (all of the same length n).
struct ParticleView {
  std::span<const double> x, y, z;     // centres [m]
  std::span<const double> vx, vy, vz;  // velocities [m/s]
  std::span<const double> diameter;    // [m], > 0; empty = GranularOptions::default_diameter_m for all
  long size() const { return static_cast<long>(x.size()); }
  void validate(const std::string& where, bool need_velocity) const;  // DataError naming the array
};

struct Box {
  std::array<double, 3> lo_m{0.0, 0.0, 0.0};
  std::array<double, 3> hi_m{0.0, 0.0, 0.0};
  void validate(const std::string& where) const;
};

inline constexpr double kThesisSamplingCellVolume = (25e-3 / 15) * (25e-3 / 15) * (100e-3 / 60);  // [m^3]

// Cells per axis of the sampling grid by the rule above.
std::array<long, 3> sampling_cells(const Box& box, double cell_volume_m3 = kThesisSamplingCellVolume);

struct GranularOptions {
  double cell_volume_m3 = kThesisSamplingCellVolume;  // > 0, used when cells is all zero
  std::array<long, 3> cells{0, 0, 0};                  // explicit sampling grid; all 0 = by volume
  double theta_class_min = 1e-5;   // lower edge of the first theta class [m^2/s^2], > 0
  double theta_class_log_width = 0.25;  // [decades], > 0
  int theta_classes = 16;               // >= 1
  double porosity_class_width = 0.1;    // (0, 1]
  double default_diameter_m = 0.0;      // used when the view has no diameters (> 0 then)
  void validate() const;                // OptionError naming the field
};

struct GranularSummary {
  std::array<long, 3> cells{0, 0, 0};
  long snapshots = 0;
  long cell_samples = 0;       // cells with >= 2 particles, over all snapshots
  long particle_samples = 0;   // particles in those cells
  double mean_theta = 0.0;     // <theta> [m^2/s^2] (NaN without samples)
  std::array<double, 3> mean_theta_axis{0.0, 0.0, 0.0};  // <theta_x>, <theta_y>, <theta_z>
  std::array<double, 3> anisotropy{0.0, 0.0, 0.0};       // <theta_a> / <theta>
  // Theta classes: lower edges (theta_classes + 1 edges) and sample counts; below/above.
  std::vector<double> theta_class_edges;
  std::vector<long> theta_class_counts;
  long theta_below = 0, theta_above = 0;
  // Porosity classes [k w, (k+1) w): cell samples and mean theta (NaN when empty).
  std::vector<double> porosity_class_edges;
  std::vector<long> porosity_class_counts;
  std::vector<double> porosity_class_mean_theta;
  // Velocity distributions per theta class: [class][component x, y, z, abs][25 bins] counts.
  std::vector<std::array<std::array<long, 25>, 4>> velocity_distribution;
};

// Accumulates snapshots; one object per analysis.
class GranularTemperature {
 public:
  GranularTemperature(Box box, GranularOptions options);
  void add_snapshot(const ParticleView& particles);
  GranularSummary summary() const;
  // Per-cell values of the last snapshot added (NaN for cells with < 2 particles), cell
  // order c = (iz ny + iy) nx + ix: theta, theta_x, theta_y, theta_z, porosity, count.
  struct CellValues {
    std::vector<double> theta, theta_x, theta_y, theta_z, porosity;
    std::vector<long> count;
  };
  const CellValues& last_cells() const { return last_; }

 private:
  Box box_;
  GranularOptions options_;
  std::array<long, 3> cells_{0, 0, 0};
  GranularSummary acc_;
  double sum_theta_ = 0.0;
  std::array<double, 3> sum_axis_{0.0, 0.0, 0.0};
  std::vector<double> porosity_sum_;
  CellValues last_;
};

nlohmann::json to_json(const GranularSummary& s);

}  // namespace ect::sim::analytics
