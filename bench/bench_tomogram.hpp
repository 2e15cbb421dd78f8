#pragma once
// The synthetic one-minute two-plane tomogram the benchmarks share (6000 frames x
// 1024 pixels x 2 planes, 812 masked pixels of pvc300-12e, NaN outside the mask).
// `permittivity(frame, plane, noise_sample)` gives K_EN of every masked pixel of a
// frame; porosity = 1 - 0.6 K.
#include <cmath>
#include <random>
#include <utility>

#include "ect/data/tomogram.hpp"
#include "ect/geometry/pixel_grid.hpp"

namespace ect::bench {

template <class PermittivityFn>
data::Tomogram make_bench_tomogram(unsigned seed, PermittivityFn permittivity) {
  data::Tomogram tomo;
  const geometry::PixelGrid grid(32, 0.15, geometry::PixelRule::kCentreInside);
  const long nf = 6000;
  tomo.sensor_name = "pvc300-12e";
  tomo.grid_size = 32;
  tomo.mask.resize(1024);
  for (int p = 0; p < 1024; ++p) tomo.mask[p] = grid.in_mask(p);
  tomo.frame_rate_hz = 100;
  tomo.time_s = Eigen::VectorXd::LinSpaced(nf, 0.0, (nf - 1) / 100.0);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  for (int pl = 0; pl < 2; ++pl) {
    data::PlaneTomogram p;
    p.name = pl == 0 ? "P1" : "P2";
    p.permittivity.setConstant(1024, nf, std::nanf(""));
    p.porosity.setConstant(1024, nf, std::nanf(""));
    p.frame_flags.assign(nf, 0);
    for (long f = 0; f < nf; ++f)
      for (int q : grid.masked_pixels()) {
        const float k = permittivity(f, pl, noise(rng));
        p.permittivity(q, f) = k;
        p.porosity(q, f) = 1.0f - 0.6f * k;
      }
    tomo.planes.push_back(std::move(p));
  }
  return tomo;
}

}  // namespace ect::bench
