#include "ect/forward/medium.hpp"

#include <cmath>

#include "ect/core/error.hpp"

namespace ect::forward {

Medium Medium::uniform(double eps_r) {
  require(eps_r > 0.0 && std::isfinite(eps_r), "Medium::uniform", "eps_r", eps_r, "finite and > 0");
  Medium m;
  m.kind_ = Kind::kUniform;
  m.uniform_ = eps_r;
  return m;
}

Medium Medium::pixel_image(const geometry::PixelGrid& grid, Eigen::VectorXd eps_r) {
  require(eps_r.size() == grid.pixel_count(), "Medium::pixel_image", "pixel count", eps_r.size(),
          "== n*n = " + std::to_string(grid.pixel_count()));
  for (int p = 0; p < eps_r.size(); ++p)
    require(std::isfinite(eps_r[p]) && eps_r[p] > 0, "Medium::pixel_image", "eps_r[" + std::to_string(p) + "]",
            eps_r[p], "finite and > 0");
  Medium m;
  m.kind_ = Kind::kPixelImage;
  m.grid_ = std::make_shared<geometry::PixelGrid>(grid);
  m.pixels_ = std::move(eps_r);
  return m;
}

Medium Medium::function(std::function<double(double, double)> eps_r) {
  if (!eps_r) throw OptionError("Medium::function: empty permittivity function");
  Medium m;
  m.kind_ = Kind::kFunction;
  m.func_ = std::move(eps_r);
  return m;
}

}  // namespace ect::forward
