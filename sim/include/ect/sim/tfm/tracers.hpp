#pragma once
// Massless tracers of the TFM (thesis 5.2.3, eq. 5.16-5.19): points moved with the solids velocity,
// interpolated (bilinear in 2-D, trilinear in 3-D) from the staggered faces, so that the mixing
// indices of the DPM's particles can be applied to a TFM run.
//
// Interpolation: component a lives on the faces normal to axis a, at x_a = i h_a and at cell centres
// across; a tracer's component is the multilinear interpolation of the surrounding faces, clamped to
// the face grid at the box sides (zero normal velocity at a wall face). An axis with one cell has no
// velocity component. Time stepping: Heun (explicit trapezoidal, second order, our choice: the thesis
// does not say), x* = x + dt u^n(x), x1 = x + dt/2 (u^n(x) + u^{n+1}(x*)) with the velocity fields of
// the start and the end of the flow step. Walls: a tracer that leaves the box is reflected at the wall
// plane; one that ends in a masked cell (outside a cylinder) keeps its old position (counted).
#include <array>
#include <cstdint>
#include <vector>

namespace ect::sim::tfm {

// The face velocities of one phase on a TfmSolver's grid (non-owning).
struct FaceVelocityField {
  std::array<int, 3> cells{1, 1, 1};
  std::array<double, 3> size_m{1, 1, 1};
  std::array<const std::vector<double>*, 3> u{nullptr, nullptr, nullptr};  // (n_a + 1) along a
  const std::vector<std::uint8_t>* mask = nullptr;                         // cell order, or null = all cells
};

// Velocity at point x [m] (inside the box).
std::array<double, 3> interpolate_velocity(const FaceVelocityField& field, const std::array<double, 3>& x);

struct TracerSummary {
  long steps = 0;
  long reflections = 0;     // wall reflections
  long held_in_mask = 0;    // steps a tracer kept its position because it would end in a masked cell
};

class TfmTracers {
 public:
  TfmTracers() = default;
  // Positions [m]; all three arrays of the same size.
  TfmTracers(std::vector<double> x, std::vector<double> y, std::vector<double> z);
  long size() const { return static_cast<long>(x_.size()); }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  const std::vector<double>& z() const { return z_; }
  // One Heun step of dt_s with the fields at the start (u0) and the end (u1) of the step.
  // Deterministic at any thread count (each tracer is independent).
  void advance(const FaceVelocityField& u0, const FaceVelocityField& u1, double dt_s, int threads = 1);
  // Velocity of every tracer in `field` (for the snapshots) [m/s].
  std::array<std::vector<double>, 3> velocities(const FaceVelocityField& field) const;
  const TracerSummary& summary() const { return summary_; }
  // For checkpoints.
  void set_positions(std::vector<double> x, std::vector<double> y, std::vector<double> z);
  void set_summary(const TracerSummary& s) { summary_ = s; }

 private:
  std::vector<double> x_, y_, z_;
  TracerSummary summary_;
};

}  // namespace ect::sim::tfm
