#pragma once
// A small twin-plane tomogram for the analyze / figures / CLI tests: plane P2
// sees plane P1's bubble signal `delay` frames later, plus noise. Porosity
// 1 - 0.6 x, normalised permittivity x; pixels outside the mask NaN. Per-pixel noise
// sd 0.05 (thesis: ~5 % noise) on the permittivity and, unless `porosity_pixel_noise` is
// false, on the porosity; plane-level noise sd 0.005 (does not average out over pixels).
#include <random>
#include <vector>

#include "synthetic.hpp"

namespace ect::test {

inline data::Tomogram twin_plane_tomogram(long frames, unsigned seed, double delay_frames = 4.3,
                                          double frame_rate_hz = 100.0, bool porosity_pixel_noise = true) {
  const BubbleSignal s(frames, 15.0, seed);
  std::mt19937 rng(seed + 100);
  std::normal_distribution<double> plane_noise(0.0, 0.005);
  std::vector<std::vector<double>> x(2, std::vector<double>(frames));
  for (long f = 0; f < frames; ++f) {
    x[0][f] = s(static_cast<double>(f)) + plane_noise(rng);
    x[1][f] = s(f - delay_frames) + plane_noise(rng);
  }
  std::normal_distribution<float> pixel_noise(0.0f, 0.05f);
  auto t = make_tomogram(
      frames, 2,
      [&](int k, int, long f) {
        const auto porosity = static_cast<float>(1.0 - 0.6 * x[k][f]);
        return porosity_pixel_noise ? porosity + 0.6f * pixel_noise(rng) : porosity;
      },
      [&](int k, int, long f) { return static_cast<float>(x[k][f]) + pixel_noise(rng); }, frame_rate_hz);
  t.sensor_name = "pvc300-12e";
  t.packing_fraction = 0.6;
  t.pressure_pa = 1e5;
  return t;
}

}  // namespace ect::test
