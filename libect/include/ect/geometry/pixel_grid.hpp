#pragma once
// Square image grid over [-R, R]^2, R = pipe inner radius.
//
// Pixel order: row 0 at the top (y = +R), column 0 at the left (x = -R),
// flat index p = row * n + col. Pixel (row, col) covers
//   x in [-R + col*h, -R + (col+1)*h],  y in [R - (row+1)*h, R - row*h],  h = 2R/n.
// The mask marks the pixels that are imaged (rule from the sensor file).
#include <Eigen/Core>
#include <vector>

#include "ect/geometry/sensor.hpp"

namespace ect::geometry {

class PixelGrid {
 public:
  PixelGrid(int n, double radius_m, PixelRule rule);
  explicit PixelGrid(const Sensor& sensor)
      : PixelGrid(sensor.grid_size, sensor.pipe_inner_radius_m, sensor.pixel_rule) {}

  int n() const { return n_; }
  int pixel_count() const { return n_ * n_; }
  double radius() const { return radius_; }
  double pixel_size() const { return h_; }
  int index(int row, int col) const { return row * n_ + col; }
  double centre_x(int p) const { return -radius_ + (p % n_ + 0.5) * h_; }
  double centre_y(int p) const { return radius_ - (p / n_ + 0.5) * h_; }
  // Pixel containing point (x, y), or -1 if outside the square.
  int pixel_at(double x, double y) const;

  const std::vector<bool>& mask() const { return mask_; }
  bool in_mask(int p) const { return mask_[p]; }
  int mask_count() const { return mask_count_; }
  // Flat indices of masked pixels, ascending.
  const std::vector<int>& masked_pixels() const { return masked_; }
  // Fraction of each pixel's area inside the pipe (circle of radius R), in [0, 1].
  const Eigen::VectorXd& inside_fraction() const { return inside_fraction_; }

 private:
  int n_;
  double radius_;
  double h_;
  std::vector<bool> mask_;
  std::vector<int> masked_;
  int mask_count_ = 0;
  Eigen::VectorXd inside_fraction_;
};

}  // namespace ect::geometry
