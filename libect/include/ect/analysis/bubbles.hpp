#pragma once
// Bubble detection, tracking and rise velocity in a gridded gas-fraction field (thesis
// section 4.4.2, eq. 4.6-4.9). Applies to any uniform 3D grid of gas fraction eps (DPM or
// TFM cells, or a stack of tomogram planes), one frame at a time.
//
// Detection of one frame (thesis 4.4.2, Fig. 4.3):
//   1. eps_s = moving average of eps over smoothing_cells^3 cells (3 x 3 x 3);
//   2. eps_loc = max_{x in Omega} eps_s(x) + (eps_max - 1)        (eq. 4.7)
//      with Omega the threshold_window_cells^3 cells (9 x 9 x 9) around the cell;
//   3. eps_th = max(eps_min, eps_loc)                                (eq. 4.6)
//      (eps_min = 0.6, eps_max = 0.8: a window holding a cell without particles gives 0.8);
//   4. eps_th,s = moving average of eps_th over threshold_smoothing_cells^3 cells (9^3);
//   5. bubble cell: eps_s > eps_th,s;
//   6. bubble = a set of bubble cells connected through faces (6-connectivity);
//      centroid = mean of its cell centres, volume V = n V_cell, equivalent radius
//      r = (3 V / (4 pi))^(1/3) (sphere) or r = sqrt(V / (pi L_depth)) (circle: a
//      pseudo-2D bed of depth L_depth = the grid's y extent);
//   7. cells whose centre lies at or above the bed height h (above the grid bottom; a
//      frame's argument, default +inf) are not bubble cells: the freeboard above a bed is
//      gas-filled and would otherwise be one large "bubble" (the thesis analyses the bed);
//   8. bubbles with r < min_radius_m are dropped (the thesis does not count bubbles
//      smaller than 1 mm: they are of the size of a few cells).
// Windows are centred and clipped at the grid's faces; a moving average is the mean over
// the window's cells inside the domain (mask 1), so the walls do not pull the average
// towards the gas fraction 1 that cells outside the domain hold. Cells outside the domain
// are never bubble cells and do not enter the maximum of eq. 4.7.
//
// Tracking (thesis: "bubbles in two subsequent bubble maps that are less than one bubble
// radius apart are considered to constitute the same bubble"): bubble a of frame f and
// bubble b of frame f+1 are the same bubble when each is the other's nearest (centroid
// distance) and the distance is < r_a. Coalescence and break-up move a centroid by more
// than a radius or break the mutual nearest match, so those pairs give no velocity, as in
// the thesis. A matched pair gives the velocity v = (c_b - c_a) / (t_{f+1} - t_f) at the
// mean height and mean radius of the pair.
//
// Slip velocity (eq. 4.8): v_inf = v_b - v_e, with v_e the mean velocity of the particles
// whose centre lies in the one-cell layer around the bubble (the cells within one cell,
// faces, edges and corners, of a bubble cell that belong to no bubble), from the
// particles given with the frame. A pair gets a slip velocity when particles came with one
// of its two frames (the earlier one preferred) and its layer held at least one particle.
//
// Davidson and Harrison (1963), eq. 4.9: v_b = 0.711 sqrt(g d_b), d_b = 2 r, g = 9.81 m/s^2.
//
// Passage frequency (thesis Table 4.3): the number of matched pairs whose centroid height
// crosses the plane z_p upward (z_a < z_p <= z_b) divided by the duration of the frames
// analysed (last - first frame time). The thesis's plane is z = 0.03 m in a 0.05 m bed.
//
// Conventions: SI units, z vertical; cell (ix, iy, iz) spans lo + [i, i+1) h per axis, flat
// index c = (iz ny + iy) nx + ix (x fastest), as io/simulation_file.hpp.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::analysis {

// A uniform grid of cells (the field's geometry).
struct FieldGrid {
  std::array<long, 3> cells{0, 0, 0};           // nx, ny, nz, each >= 1
  std::array<double, 3> lo_m{0.0, 0.0, 0.0};     // lower corner [m]
  std::array<double, 3> cell_size_m{0.0, 0.0, 0.0};  // > 0 per axis [m]
  std::vector<std::uint8_t> mask;                // 1 = inside the domain; empty = all inside

  long cell_count() const { return cells[0] * cells[1] * cells[2]; }
  long cell_index(long ix, long iy, long iz) const { return (iz * cells[1] + iy) * cells[0] + ix; }
  double cell_volume_m3() const { return cell_size_m[0] * cell_size_m[1] * cell_size_m[2]; }
  bool inside(long c) const { return mask.empty() || mask[static_cast<std::size_t>(c)] != 0; }
  void validate(const std::string& where) const;  // OptionError naming the field
};

enum class EquivalentShape { kSphere, kCircle };
inline constexpr std::array<std::pair<EquivalentShape, std::string_view>, 2> kEquivalentShapeNames{{
    {EquivalentShape::kSphere, "sphere"},
    {EquivalentShape::kCircle, "circle"},
}};
inline std::string to_string(EquivalentShape s) { return enum_to_string(kEquivalentShapeNames, s); }
inline EquivalentShape equivalent_shape_from_string(std::string_view s) {
  return enum_from_string(kEquivalentShapeNames, s, "equivalent_shape");
}

struct BubbleOptions {
  int smoothing_cells = 3;            // step 1 window edge [cells], odd >= 1 (1 = no smoothing)
  int threshold_window_cells = 9;     // Omega of eq. 4.7 [cells], odd >= 1
  int threshold_smoothing_cells = 9;  // step 4 window edge [cells], odd >= 1
  double eps_min = 0.6;               // eq. 4.6 lower limit of the threshold, in (0, 1]
  double eps_max = 0.8;               // eq. 4.7 upper limit of the threshold, in [eps_min, 1]
  double min_radius_m = 1e-3;         // bubbles with a smaller equivalent radius are dropped, >= 0
  EquivalentShape equivalent_shape = EquivalentShape::kSphere;
  double gravity_m_s2 = 9.81;         // for eq. 4.9, > 0
  double radius_bin_m = 0.5e-3;       // bin width of the size PDF and of velocity-vs-radius, > 0
  double height_bin_m = 5e-3;         // bin height of size-vs-height, > 0
  // Plane of the passage frequency, height above the grid bottom [m]; NaN = not counted.
  double passage_height_m = std::numeric_limits<double>::quiet_NaN();
  void validate() const;  // OptionError naming the field, its value and the constraint
};

struct Bubble {
  long cells = 0;                          // number of cells
  double volume_m3 = 0.0;
  double radius_m = 0.0;                   // equivalent radius
  std::array<double, 3> centroid_m{0.0, 0.0, 0.0};  // mean cell centre
  std::vector<long> cell_indices;          // flat indices, ascending
  // Eq. 4.8's v_e: mean velocity of the particles in the one-cell layer (emulsion_velocities).
  long emulsion_particles = 0;             // 0 = no particles given or none in the layer
  std::array<double, 3> emulsion_velocity_m_s{0.0, 0.0, 0.0};
};

// Particles at a frame's time, plain arrays of equal length (centres [m], velocities [m/s]).
struct FrameParticles {
  std::span<const double> x, y, z, vx, vy, vz;
};

// Fills emulsion_particles and emulsion_velocity_m_s of each bubble (DataError for arrays
// of different lengths or non-finite values); particles outside the grid are ignored.
void emulsion_velocities(const FieldGrid& grid, std::vector<Bubble>& bubbles, const FrameParticles& particles);

// Intermediate fields of one frame (for tests and pictures), each in cell order.
struct BubbleFields {
  Eigen::VectorXd smoothed;           // eps_s
  Eigen::VectorXd threshold;          // eps_th (eq. 4.6) before its smoothing
  Eigen::VectorXd smoothed_threshold; // eps_th,s
  std::vector<std::uint8_t> bubble;   // 1 = bubble cell (after the bed cut, before min_radius_m)
};

// Bubbles of one frame, sorted by centroid height, then x, then y. `gas_fraction` has
// grid.cell_count() finite values (DataError otherwise); `fields`, when given, receives the
// intermediate fields.
std::vector<Bubble> detect_bubbles(const FieldGrid& grid, std::span<const double> gas_fraction,
                                   const BubbleOptions& options, BubbleFields* fields = nullptr,
                                   double bed_height_m = std::numeric_limits<double>::infinity());

// Centred moving average of edge `width` cells (odd) over the cells inside the domain,
// clipped at the grid's faces (exposed for tests). Cells outside the domain keep their value.
Eigen::VectorXd moving_average(const FieldGrid& grid, std::span<const double> values, int width);

struct BubbleVelocity {
  double time_s = 0.0;           // mean time of the pair
  double height_m = 0.0;         // mean centroid height above the grid bottom
  double radius_m = 0.0;         // mean equivalent radius of the pair
  std::array<double, 3> velocity_m_s{0.0, 0.0, 0.0};
  double davidson_harrison_m_s = 0.0;  // eq. 4.9 at d_b = 2 radius
  bool has_slip = false;               // eq. 4.8 available for this pair
  std::array<double, 3> emulsion_velocity_m_s{0.0, 0.0, 0.0};
  std::array<double, 3> slip_velocity_m_s{0.0, 0.0, 0.0};  // velocity - emulsion velocity
};

// Mutual-nearest matches between two frames closer than the earlier bubble's radius:
// pairs (index in a, index in b).
std::vector<std::pair<long, long>> match_bubbles(const std::vector<Bubble>& a, const std::vector<Bubble>& b);

struct HistogramBin {
  double lo = 0.0, hi = 0.0;
  long count = 0;
  double value = 0.0;  // density [1/m] (size PDF) or mean (profiles); NaN when empty
  double value2 = 0.0; // second quantity of a profile (DH velocity at the bin centre); NaN when empty
};

struct BubbleSummary {
  long frames = 0;
  double duration_s = 0.0;            // last - first frame time
  long bubbles = 0;                   // detected over all frames
  double mean_bubbles_per_frame = 0.0;
  double mean_radius_m = 0.0;         // over all detected bubbles (NaN without bubbles)
  long matched_pairs = 0;
  double mean_rise_velocity_m_s = 0.0;         // mean vz of the pairs (NaN without pairs)
  double mean_davidson_harrison_m_s = 0.0;     // mean eq. 4.9 of the pairs
  long slip_pairs = 0;                         // pairs with a slip velocity (eq. 4.8)
  double mean_slip_velocity_m_s = 0.0;         // mean slip vz of those (NaN without)
  double passage_height_m = 0.0;      // NaN when not counted
  long passages = 0;
  double passage_frequency_hz = 0.0;  // passages / duration (NaN when not counted)
  std::vector<HistogramBin> size_pdf;            // radius bins: density of the radius [1/m]
  std::vector<HistogramBin> radius_vs_height;    // height bins: mean radius [m]
  std::vector<HistogramBin> velocity_vs_radius;  // radius bins: mean vz [m/s], value2 = eq. 4.9
  std::vector<HistogramBin> slip_vs_radius;      // radius bins: mean slip vz [m/s], value2 = eq. 4.9
  std::vector<BubbleVelocity> velocities;        // every matched pair
  // Per frame: bubble count (for the frame series).
  std::vector<long> bubbles_per_frame;
  // Every bubble: frame index, time, centroid, radius (for the CSV).
  struct Row {
    long frame = 0;
    double time_s = 0.0;
    std::array<double, 3> centroid_m{0.0, 0.0, 0.0};
    double radius_m = 0.0;
    long cells = 0;
  };
  std::vector<Row> rows;
};

// Detection of every frame added, tracking between consecutive frames, and the statistics.
class BubbleAnalysis {
 public:
  BubbleAnalysis(FieldGrid grid, BubbleOptions options);
  // Adds the next frame (times strictly increasing, else DataError), bed height h above
  // the grid bottom (step 7).
  // `particles` (optional): the particles at this frame's time, for eq. 4.8.
  void add_frame(double time_s, std::span<const double> gas_fraction,
                 double bed_height_m = std::numeric_limits<double>::infinity(),
                 const FrameParticles* particles = nullptr);
  BubbleSummary summary() const;

 private:
  FieldGrid grid_;
  BubbleOptions options_;
  long frames_ = 0;
  double first_time_ = 0.0, last_time_ = 0.0;
  std::vector<Bubble> previous_;
  std::vector<BubbleSummary::Row> rows_;
  std::vector<BubbleVelocity> velocities_;
  std::vector<long> per_frame_;
  long passages_ = 0;
};

// Eq. 4.9.
double davidson_harrison_velocity(double radius_m, double gravity_m_s2 = 9.81);

// Scalars and bins of a summary (the per-bubble rows and velocities go to CSV).
nlohmann::json to_json(const BubbleSummary& s);

}  // namespace ect::analysis
