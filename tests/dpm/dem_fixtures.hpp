#pragma once
// Shared scenes for the DEM tests (thesis Table 4.1 particles: d = 0.5 mm, rho = 925 kg/m^3).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ect/core/error.hpp"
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

inline bool bit_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Positions, velocities and spins equal bit for bit.
inline void expect_same_state(const ect::sim::dpm::ParticleStore& a, const ect::sim::dpm::ParticleStore& b,
                              const std::string& what) {
  EXPECT_TRUE(bit_equal(a.x, b.x)) << what;
  EXPECT_TRUE(bit_equal(a.y, b.y)) << what;
  EXPECT_TRUE(bit_equal(a.z, b.z)) << what;
  EXPECT_TRUE(bit_equal(a.vx, b.vx)) << what;
  EXPECT_TRUE(bit_equal(a.vy, b.vy)) << what;
  EXPECT_TRUE(bit_equal(a.vz, b.vz)) << what;
  EXPECT_TRUE(bit_equal(a.wx, b.wx)) << what;
  EXPECT_TRUE(bit_equal(a.wy, b.wy)) << what;
  EXPECT_TRUE(bit_equal(a.wz, b.wz)) << what;
}

// The OptionError message of constructing a system, or "" if it constructs.
inline std::string message_of(const ect::sim::dpm::DemOptions& o, const ect::sim::dpm::ParticleStore& p) {
  try {
    ect::sim::dpm::DemSystem s(o, p);
  } catch (const ect::OptionError& e) {
    return e.what();
  }
  return "";
}

}  // namespace dem_test
