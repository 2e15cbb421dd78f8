#pragma once
// Solids mixing indices of a particle bed (thesis section 5.3; Godlieb et al. 2007), for
// DPM particles or TFM tracers given as plain position arrays. A MixingReference holds
// what the indices need from the reference time t0 (the colours, the initial partners);
// indices(positions at t) then gives the five indices, each 0 for the reference state of a
// demixed bed and 1 (in expectation) for a fully mixed one. Particle i at t must be
// particle i at t0 (align snapshots by id first).
//
// Colouring (average height, Lacey, nearest neighbours): the particles are sorted by their
// coordinate along `axis` (z by default; x or y for the horizontal mixing of Fig. 5.14) at t0 (ties by index); the lower floor(N/2) are white, the rest
// black.
//   average height (eq. 5.20-5.21): zw = mean_white(z - lo) / mean_all(z - lo) with z the
//     coordinate along `axis` measured from the box's lower face; M = 2 (zw - 0.5);
//   Lacey (eq. 5.22-5.25): the box split into cells of lacey_cell_size_m (n = max(1,
//     round(L/size)) per axis; thesis 25 x 25 x 100 cells in 25 x 25 x 100 mm); N = cells
//     holding particles, phi_i = black fraction of cell i, phi_m = black fraction of all
//     particles in the box, n = particles in the box / N, S^2 = sum (phi_i - phi_m)^2/(N-1),
//     S0^2 = phi_m (1 - phi_m), SR^2 = S0^2 / n, M = (S^2 - S0^2)/(SR^2 - S0^2);
//   nearest neighbours (eq. 5.26): M = (1/N) sum_i 2 n_diff,i / n_nb over the n_nb = 12
//     nearest particles of i at t.
// Neighbour distance (eq. 5.27-5.28): j(i) = nearest particle of i at t0, k(i) = a random
//   particle != i (fixed at t0, seed); M = (mean |r_i - r_j| - d_p) / (mean |r_i - r_k| - d_p);
//   per axis a: M_a = (mean |a_i - a_j| - d0) / (mean |a_i - a_k| - d0), d0 =
//   axis_contact_fraction d_p. For touching spheres with an isotropic contact direction the
//   mean |cos| of the direction is 1/2 (uniform on the sphere), so d0 = d_p/2 by default;
//   the thesis's 4 d_p/pi^2 = 0.405 d_p is the value for polar and azimuthal angles
//   uniform instead (set axis_contact_fraction = 4/pi^2 to reproduce it).
// Sphere spreading (eq. 5.29-5.31): black = the particles within sphere_radius_m of the
//   centre of mass of all particles at t0 (default half the box's x width: a sphere as
//   wide as the bed; the thesis's "radius of the width of the bed" read as its diameter);
//   at t, with c_b the centre of mass of the black particles: R = mean_black |r - c_b|,
//   R_A = mean_all |r - c_b|, R0 = R at t0; M = (R - R0) / (R_A - R0).
// Known states: a rigid translation of the bed leaves the neighbour distance and sphere
// indices at 0 (the average height at its t0 value for a translation across `axis`, and
// the Lacey and nearest-neighbour indices at their t0 values for a translation by whole
// Lacey cells); a random permutation of the particles gives 1 in expectation for all five.
#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/sim/analytics/granular.hpp"
#include "ect/sim/analytics/mixing_fit.hpp"

namespace ect::sim::analytics {

enum class MixingIndex { kAverageHeight, kLacey, kNearestNeighbours, kNeighbourDistance, kSphereSpreading };
inline constexpr std::array<std::pair<MixingIndex, std::string_view>, 5> kMixingIndexNames{{
    {MixingIndex::kAverageHeight, "average-height"},
    {MixingIndex::kLacey, "lacey"},
    {MixingIndex::kNearestNeighbours, "nearest-neighbours"},
    {MixingIndex::kNeighbourDistance, "neighbour-distance"},
    {MixingIndex::kSphereSpreading, "sphere-spreading"},
}};
inline std::string to_string(MixingIndex m) { return enum_to_string(kMixingIndexNames, m); }
inline MixingIndex mixing_index_from_string(std::string_view s) {
  return enum_from_string(kMixingIndexNames, s, "index");
}
// Direction of the colouring and the average height (thesis Fig. 5.14: z vertical, x, y).
enum class MixingAxis { kX, kY, kZ };
inline constexpr std::array<std::pair<MixingAxis, std::string_view>, 3> kMixingAxisNames{{
    {MixingAxis::kX, "x"},
    {MixingAxis::kY, "y"},
    {MixingAxis::kZ, "z"},
}};
inline std::string to_string(MixingAxis a) { return enum_to_string(kMixingAxisNames, a); }
inline MixingAxis mixing_axis_from_string(std::string_view s) { return enum_from_string(kMixingAxisNames, s, "axis"); }

// Fit of each index, Table 5.1.
FitModel table_5_1_fit(MixingIndex index);

struct MixingOptions {
  MixingAxis axis = MixingAxis::kZ;  // colouring / average-height direction
  int neighbours = 12;           // n_nb of eq. 5.26, >= 1
  std::array<double, 3> lacey_cell_size_m{1e-3, 1e-3, 1e-3};  // > 0
  double particle_diameter_m = 0.0;    // d_p, > 0
  double axis_contact_fraction = 0.5;  // d0 / d_p of eq. 5.28, in [0, 1)
  double sphere_radius_m = 0.0;        // 0 = half the box's x width
  std::uint64_t seed = 1;              // random partners of eq. 5.27
  void validate() const;               // OptionError naming the field
};

struct MixingValues {
  double average_height = 0.0;
  double lacey = 0.0;
  double nearest_neighbours = 0.0;
  double neighbour_distance = 0.0;
  std::array<double, 3> neighbour_distance_axis{0.0, 0.0, 0.0};
  double sphere_spreading = 0.0;
  double value(MixingIndex index) const;
};

// Positions of n particles (the same n at every time).
struct Positions {
  std::span<const double> x, y, z;
  long size() const { return static_cast<long>(x.size()); }
};
// Owning positions (what a snapshot source returns to mixing_windows).
struct PositionArrays {
  std::vector<double> x, y, z;
  Positions view() const { return {x, y, z}; }
};

class MixingReference {
 public:
  // Needs >= neighbours + 1 particles and >= 1 black sphere particle (DataError).
  MixingReference(Box box, const Positions& at_t0, MixingOptions options);
  MixingValues indices(const Positions& at_t) const;
  const std::vector<std::uint8_t>& black() const { return black_; }         // colouring
  const std::vector<std::uint8_t>& sphere_black() const { return sphere_; }  // sphere colouring
  long particles() const { return n_; }

 private:
  Box box_;
  MixingOptions options_;
  long n_ = 0;
  std::vector<std::uint8_t> black_, sphere_;
  std::vector<long> partner_, random_;
  double r0_ = 0.0;  // sphere spreading R at t0
};

// Indices of the k nearest other points of each point (ascending distance; ties by index),
// by a uniform bin grid; k < n. Exposed for tests.
std::vector<std::vector<long>> nearest_neighbours(const Positions& p, int k);

// One analysis window: the indices from its first snapshot, the Table 5.1 fits and t95.
struct MixingWindow {
  double begin_s = 0.0, end_s = 0.0;
  std::vector<double> time_s;          // from the window's first snapshot
  std::vector<MixingValues> values;
  std::array<MixingFit, 5> fits{};     // per MixingIndex, Table 5.1 model
  std::array<bool, 5> fitted{};        // false when the window holds too few snapshots
};

struct MixingSummary {
  std::vector<MixingWindow> windows;
  // Over the windows: mean t95 and twice its sample standard deviation (thesis error
  // margin) per index; NaN where fewer than 1 (mean) or 2 (margin) windows fitted.
  std::array<double, 5> mean_t95_s{};
  std::array<double, 5> t95_margin_2sigma_s{};
  std::array<long, 5> windows_fitted{};
};

// Windows (thesis 5.3.6: 8 windows of 2 s starting every second after the first second):
// `windows` windows of length 2 step starting at begin_s + w step, step = (end_s -
// begin_s) / (windows + 1). Times of the snapshots strictly increasing.
struct MixingWindowOptions {
  double begin_s = 0.0;
  double end_s = 0.0;   // > begin_s
  int windows = 8;      // >= 1
  void validate() const;
};

// `positions(s)` returns snapshot s's PositionArrays aligned by particle (same order and count
// in every snapshot); `time_s` the snapshot times.
template <class PositionsOf>
MixingSummary mixing_windows(const Box& box, std::span<const double> time_s, PositionsOf positions,
                             const MixingOptions& options, const MixingWindowOptions& window_options);

// Summary statistics from the windows (fills mean_t95_s, margins, counts).
void summarise_windows(MixingSummary& summary);

nlohmann::json to_json(const MixingSummary& s);

// --- template ---------------------------------------------------------------------------
template <class PositionsOf>
MixingSummary mixing_windows(const Box& box, std::span<const double> time_s, PositionsOf positions,
                             const MixingOptions& options, const MixingWindowOptions& w) {
  w.validate();
  options.validate();
  MixingSummary out;
  const double step = (w.end_s - w.begin_s) / (w.windows + 1);
  for (int k = 0; k < w.windows; ++k) {
    MixingWindow win;
    win.begin_s = w.begin_s + k * step;
    win.end_s = win.begin_s + 2.0 * step;
    std::vector<std::size_t> in;
    for (std::size_t s = 0; s < time_s.size(); ++s)
      if (time_s[s] >= win.begin_s - 1e-12 && time_s[s] <= win.end_s + 1e-12) in.push_back(s);
    if (in.empty()) {
      out.windows.push_back(std::move(win));
      continue;
    }
    const auto p0 = positions(in.front());
    const MixingReference ref(box, p0.view(), options);
    for (std::size_t s : in) {
      const auto p = positions(s);
      win.time_s.push_back(time_s[s] - time_s[in.front()]);
      win.values.push_back(ref.indices(p.view()));
    }
    for (std::size_t m = 0; m < 5; ++m) {
      const auto index = static_cast<MixingIndex>(m);
      std::vector<double> y;
      for (const auto& v : win.values) y.push_back(v.value(index));
      const FitModel model = table_5_1_fit(index);
      if (y.size() >= (model == FitModel::kDampedOscillator ? 4u : 3u)) {
        win.fits[m] = fit_mixing(win.time_s, y, model);
        win.fitted[m] = true;
      }
    }
    out.windows.push_back(std::move(win));
  }
  summarise_windows(out);
  return out;
}

}  // namespace ect::sim::analytics
