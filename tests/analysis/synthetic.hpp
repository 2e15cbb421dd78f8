#pragma once
// Synthetic tomograms for the analysis tests: the 32x32 centre-inside mask of
// the 30 cm sensor (812 pixels), pixels outside the mask NaN.
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ect/data/tomogram.hpp"
#include "ect/geometry/pixel_grid.hpp"

namespace ect::test {

inline std::vector<unsigned char> centre_inside_mask(int n = 32) {
  const geometry::PixelGrid grid(n, 0.15, geometry::PixelRule::kCentreInside);
  std::vector<unsigned char> m(n * n);
  for (int p = 0; p < n * n; ++p) m[p] = grid.in_mask(p) ? 1 : 0;
  return m;
}

// Tomogram with `planes` planes of `frames` frames; value(plane, pixel, frame)
// fills both porosity and permittivity unless `perm` is given.
using PixelValue = std::function<float(int plane, int pixel, long frame)>;
inline data::Tomogram make_tomogram(long frames, int planes, const PixelValue& por, const PixelValue& perm = {},
                                    double frame_rate_hz = 100.0) {
  data::Tomogram t;
  t.grid_size = 32;
  t.mask = centre_inside_mask(32);
  t.frame_rate_hz = frame_rate_hz;
  t.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) / frame_rate_hz);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int k = 0; k < planes; ++k) {
    data::PlaneTomogram p;
    p.name = "P" + std::to_string(k + 1);
    p.porosity.setConstant(1024, frames, nan);
    p.permittivity.setConstant(1024, frames, nan);
    for (long f = 0; f < frames; ++f)
      for (int px = 0; px < 1024; ++px) {
        if (!t.mask[px]) continue;
        p.porosity(px, f) = por(k, px, f);
        p.permittivity(px, f) = perm ? perm(k, px, f) : por(k, px, f);
      }
    p.frame_flags.assign(frames, 0);
    t.planes.push_back(std::move(p));
  }
  return t;
}

// Band-limited random "bubble" signal: x(t) = base - sum_i a_i exp(-(t - t_i)^2 / (2 s^2)),
// t in frames, pulses at Poisson times (mean spacing `spacing` frames). Evaluated
// analytically so that a copy delayed by a NON-INTEGER number of frames is exact.
struct BubbleSignal {
  std::vector<double> times, amps;
  double base = 0.9, sigma = 3.0;
  BubbleSignal(long frames, double spacing, unsigned seed, double sigma_frames = 3.0) : sigma(sigma_frames) {
    std::mt19937 rng(seed);
    std::exponential_distribution<double> gap(1.0 / spacing);
    std::uniform_real_distribution<double> amp(0.1, 0.3);
    for (double t = -20.0; t < frames + 20.0; t += gap(rng)) {
      times.push_back(t);
      amps.push_back(amp(rng));
    }
  }
  double operator()(double t) const {
    double x = base;
    for (std::size_t i = 0; i < times.size(); ++i) {
      const double d = t - times[i];
      if (std::abs(d) < 8 * sigma) x -= amps[i] * std::exp(-0.5 * d * d / (sigma * sigma));
    }
    return x;
  }
};

}  // namespace ect::test
