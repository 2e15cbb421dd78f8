#pragma once
// Shared scenes for the DEM tests (thesis Table 4.1 particles: d = 0.5 mm, rho = 925 kg/m^3).
#include <cmath>
#include <cstdint>
#include <random>

#include "ect/sim/dpm/dem.hpp"

namespace dem_test {

inline constexpr double kD = 0.5e-3;
inline constexpr double kR = 0.25e-3;
inline constexpr double kRho = 925.0;

// A loose jittered lattice of n particles in a box of side `side` with walls on all faces.
inline ect::sim::dpm::ParticleStore jittered_lattice(int n, double side, double spacing, double sigma_v,
                                                     std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jit(0.0, 0.08 * (spacing - kD));
  std::normal_distribution<double> vel(0.0, sigma_v);
  ect::sim::dpm::ParticleStore p;
  const int per_row = static_cast<int>((side - kD) / spacing);
  for (int k = 0; static_cast<int>(p.size()) < n; ++k)
    for (int j = 0; j < per_row && static_cast<int>(p.size()) < n; ++j)
      for (int i = 0; i < per_row && static_cast<int>(p.size()) < n; ++i) {
        const double x = kR + 1e-5 + i * spacing + jit(rng);
        const double y = kR + 1e-5 + j * spacing + jit(rng);
        const double z = kR + 1e-5 + k * spacing + jit(rng);
        p.add_sphere(x, y, z, kD, kRho, vel(rng), vel(rng), vel(rng));
      }
  return p;
}

// A column stack resting on the floor z = 0: nx * ny columns at lateral spacing `spacing`,
// layers one diameter apart (touching, no overlap), lateral jitter so the columns buckle into a
// packed bed with enduring, frictional contacts; random velocities of std sigma_v.
inline ect::sim::dpm::ParticleStore jittered_stack(int nx, int ny, int nz, double spacing, double sigma_v,
                                                   std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jit(0.0, 0.5 * (spacing - kD));
  std::normal_distribution<double> vel(0.0, sigma_v);
  ect::sim::dpm::ParticleStore p;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        p.add_sphere(kR + 1e-6 + i * spacing + jit(rng), kR + 1e-6 + j * spacing + jit(rng), kR * (1.0 + 1e-9) + k * kD * (1.0 + 1e-9),
                     kD, kRho, vel(rng), vel(rng), vel(rng));
  return p;
}

}  // namespace dem_test
