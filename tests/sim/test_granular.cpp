// Granular temperature on sampling cells (thesis 4.4.4, eq. 4.10-4.14).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/sim/analytics/granular.hpp"

namespace an = ect::sim::analytics;

namespace {
struct Cloud {
  std::vector<double> x, y, z, vx, vy, vz, d;
  an::ParticleView view() const { return {x, y, z, vx, vy, vz, d}; }
  void add(double px, double py, double pz, double ux, double uy, double uz) {
    x.push_back(px), y.push_back(py), z.push_back(pz), vx.push_back(ux), vy.push_back(uy), vz.push_back(uz);
    d.push_back(0.5e-3);
  }
};
an::Box box(double lx, double ly, double lz) { return {{0.0, 0.0, 0.0}, {lx, ly, lz}}; }
}  // namespace

TEST(KnownAnswerGranular, SamplingGridKeepsTheThesisCellVolume) {
  EXPECT_EQ(an::sampling_cells(box(0.025, 0.025, 0.1)), (std::array<long, 3>{15, 15, 60}));
  // The slab keeps its depth in one cell: s = sqrt(4.63 mm^3 / 2.5 mm) = 1.361 mm.
  EXPECT_EQ(an::sampling_cells(box(0.025, 0.0025, 0.1)), (std::array<long, 3>{18, 1, 73}));
  EXPECT_NEAR(an::kThesisSamplingCellVolume, 4.6296e-9, 1e-12);
}

TEST(KnownAnswerGranular, BalancedVelocitiesGiveThetaPerDirectionExactly) {
  // Cell 0 of a 2 x 1 x 1 grid: four particles, u_s = (0.1, 0, 0.2), fluctuations
  // (+-a, +-b, +-c) balanced per component, so theta_x = a^2 etc. exactly (eq. 4.11).
  const double a = 0.03, b = 0.05, c = 0.08;
  Cloud p;
  const int sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1}, sz[4] = {1, -1, -1, 1};
  for (int i = 0; i < 4; ++i) p.add(0.5e-3 + 0.2e-3 * i, 1e-3, 1e-3, 0.1 + sx[i] * a, sy[i] * b, 0.2 + sz[i] * c);
  p.add(3e-3, 1e-3, 1e-3, 5.0, 5.0, 5.0);  // alone in cell 1: no temperature
  an::GranularOptions o;
  o.cells = {2, 1, 1};
  an::GranularTemperature g(box(4e-3, 2e-3, 2e-3), o);
  g.add_snapshot(p.view());
  const auto s = g.summary();
  EXPECT_EQ(s.cell_samples, 1);
  EXPECT_EQ(s.particle_samples, 4);
  EXPECT_NEAR(s.mean_theta_axis[0], a * a, 1e-15);
  EXPECT_NEAR(s.mean_theta_axis[1], b * b, 1e-15);
  EXPECT_NEAR(s.mean_theta_axis[2], c * c, 1e-15);
  EXPECT_NEAR(s.mean_theta, (a * a + b * b + c * c) / 3.0, 1e-15);  // eq. 4.13
  // Table 4.4's rows sum to 3 by eq. 4.13.
  EXPECT_NEAR(s.anisotropy[0] + s.anisotropy[1] + s.anisotropy[2], 3.0, 1e-12);
  const double vcell = 2e-3 * 2e-3 * 2e-3;
  EXPECT_NEAR(g.last_cells().porosity[0], 1.0 - 4.0 * std::numbers::pi / 6.0 * 0.125e-9 / vcell, 1e-12);
  EXPECT_TRUE(std::isnan(g.last_cells().theta[1]));
  // theta = 3.27e-3 lies in class floor((log10(theta) + 5) / 0.25) = 10 (Fig. 4.11 classes).
  EXPECT_EQ(s.theta_class_counts[10], 1);
  EXPECT_NEAR(s.theta_class_edges[1], 1.778e-5, 1e-8);
  // eps = 0.98 falls in the porosity class 0.9-1.0.
  EXPECT_EQ(s.porosity_class_counts.back(), 1);
  EXPECT_NEAR(s.porosity_class_mean_theta.back(), s.mean_theta, 1e-15);
}

TEST(KnownAnswerGranular, MaxwellianSamplesGiveTheSetThetaPerDirection) {
  // 200 cells x 50 particles with Gaussian velocities of variances 1, 2, 4 x 1e-3 m^2/s^2
  // around a different mean per cell: the expectation of eq. 4.11 is (N-1)/N sigma^2
  // (the mean is taken from the same particles); the cell average has a relative
  // standard error of sqrt(2/49/200) = 1.4 %: 5 % is more than 3 sigma.
  const double var[3] = {1e-3, 2e-3, 4e-3};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nx(0.0, std::sqrt(var[0])), ny(0.0, std::sqrt(var[1])), nz(0.0, std::sqrt(var[2]));
  Cloud p;
  const int cells_x = 20, cells_z = 10, per = 50;
  for (int cz = 0; cz < cells_z; ++cz)
    for (int cx = 0; cx < cells_x; ++cx) {
      const double ux = 0.01 * cx, uz = -0.02 * cz;
      for (int i = 0; i < per; ++i)
        p.add((cx + 0.5) * 1e-3, 0.5e-3, (cz + 0.5) * 1e-3, ux + nx(rng), ny(rng), uz + nz(rng));
    }
  an::GranularOptions o;
  o.cells = {cells_x, 1, cells_z};
  an::GranularTemperature g(box(cells_x * 1e-3, 1e-3, cells_z * 1e-3), o);
  g.add_snapshot(p.view());
  const auto s = g.summary();
  ASSERT_EQ(s.cell_samples, cells_x * cells_z);
  const double bias = (per - 1.0) / per;
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(s.mean_theta_axis[a] / (bias * var[a]), 1.0, 0.05) << a;
  EXPECT_NEAR(s.anisotropy[2], 3.0 * 4.0 / 7.0, 0.05 * 3.0 * 4.0 / 7.0);
  long classed = s.theta_below + s.theta_above;
  for (long c : s.theta_class_counts) classed += c;
  EXPECT_EQ(classed, s.cell_samples);
  // Normalised x fluctuations C_x / sqrt(theta_k): classes 9..15 cover [-0.875, 0.875),
  // which holds 82 % of a normal of std sqrt(theta_x / theta) = sqrt(3/7) (62 % at std 1).
  long total = 0, centre = 0;
  for (const auto& dist : s.velocity_distribution)
    for (int b = 0; b < 25; ++b) total += dist[0][b], centre += (b >= 9 && b <= 15) ? dist[0][b] : 0;
  EXPECT_EQ(total, cells_x * cells_z * per);
  EXPECT_GT(static_cast<double>(centre) / total, 0.75);
}

TEST(BadInputGranular, ArraysAndOptionsAreChecked) {
  an::GranularOptions o;
  o.cells = {2, 0, 1};
  EXPECT_THROW(an::GranularTemperature(box(1e-3, 1e-3, 1e-3), o), ect::OptionError);
  EXPECT_THROW(an::GranularTemperature(box(1e-3, 0.0, 1e-3), {}), ect::OptionError);
  an::GranularTemperature g(box(4e-3, 4e-3, 4e-3), {});
  Cloud p;
  p.add(1e-3, 1e-3, 1e-3, 0, 0, 0);
  p.vz.clear();
  EXPECT_THROW(g.add_snapshot(p.view()), ect::DataError);
}
