#pragma once
// Relative permittivity of the imaging region (the pipe interior), in any of
// three forms. Wall and gap permittivities come from the sensor file.
#include <Eigen/Core>
#include <functional>
#include <memory>

#include "ect/geometry/pixel_grid.hpp"

namespace ect::forward {

class Medium {
 public:
  // Same permittivity everywhere inside the pipe.
  static Medium uniform(double eps_r);
  // One value per pixel of `grid` (all n*n, flat order p = row*n + col; rim
  // pixels outside the mask still cover part of the pipe and are used).
  static Medium pixel_image(const geometry::PixelGrid& grid, Eigen::VectorXd eps_r);
  // Any function eps_r(x, y) [x, y in m]; averaged over sub-samples of each mesh cell.
  static Medium function(std::function<double(double, double)> eps_r);

  enum class Kind { kUniform, kPixelImage, kFunction };
  Kind kind() const { return kind_; }
  double uniform_value() const { return uniform_; }
  const geometry::PixelGrid* grid() const { return grid_.get(); }
  const Eigen::VectorXd& pixels() const { return pixels_; }
  const std::function<double(double, double)>& func() const { return func_; }

 private:
  Kind kind_ = Kind::kUniform;
  double uniform_ = 1.0;
  std::shared_ptr<const geometry::PixelGrid> grid_;
  Eigen::VectorXd pixels_;
  std::function<double(double, double)> func_;
};

}  // namespace ect::forward
