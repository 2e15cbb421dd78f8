#include "ect/geometry/pixel_grid.hpp"

#include <cmath>

#include "ect/core/error.hpp"

namespace ect::geometry {

PixelGrid::PixelGrid(int n, double radius_m, PixelRule rule)
    : n_(n), radius_(radius_m), h_(2.0 * radius_m / n) {
  require(n >= 2, "PixelGrid", "n", n, ">= 2");
  require(radius_m > 0, "PixelGrid", "radius_m", radius_m, "> 0");
  const int np = n * n;
  mask_.assign(np, false);
  inside_fraction_.setZero(np);
  // Inside fraction by sub-sampling; 64x64 samples per pixel gives ~1e-3 accuracy,
  // ample for the half-area rule and for ground-truth area fractions.
  constexpr int kSub = 64;
  const double r2 = radius_m * radius_m;
  for (int p = 0; p < np; ++p) {
    const double x0 = centre_x(p) - 0.5 * h_, y0 = centre_y(p) - 0.5 * h_;
    int inside = 0;
    for (int i = 0; i < kSub; ++i)
      for (int j = 0; j < kSub; ++j) {
        const double x = x0 + (i + 0.5) * h_ / kSub, y = y0 + (j + 0.5) * h_ / kSub;
        inside += (x * x + y * y < r2);
      }
    inside_fraction_[p] = static_cast<double>(inside) / (kSub * kSub);
    const double cx = centre_x(p), cy = centre_y(p);
    mask_[p] = rule == PixelRule::kCentreInside ? (cx * cx + cy * cy < r2) : (inside_fraction_[p] >= 0.5);
    if (mask_[p]) {
      masked_.push_back(p);
      ++mask_count_;
    }
  }
}

int PixelGrid::pixel_at(double x, double y) const {
  const int col = static_cast<int>(std::floor((x + radius_) / h_));
  const int row = static_cast<int>(std::floor((radius_ - y) / h_));
  if (col < 0 || col >= n_ || row < 0 || row >= n_) return -1;
  return index(row, col);
}

}  // namespace ect::geometry
