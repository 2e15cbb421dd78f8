// Mapping window: conservation (design note 1.10.8), momentum exchange (1.10.9), mirroring.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/mapping.hpp"

using namespace ect::sim::dpm;

namespace {

constexpr double kD = 0.5e-3;
const double kVolume = std::numbers::pi / 6.0 * kD * kD * kD;

// Thesis cells (1.25 mm) on a small domain; particles everywhere, many near walls and corners.
struct Cloud {
  std::vector<double> x, y, z, v;
};

Cloud cloud(const MappingGrid& g, int n, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  Cloud c;
  for (int i = 0; i < n; ++i) {
    double p[3];
    for (int a = 0; a < 3; ++a) {
      std::uniform_real_distribution<double> u(g.lo_m[a], g.hi_m[a]);
      p[a] = u(rng);
      if (i % 4 == 0) p[a] = (i % 8 == 0) ? g.lo_m[a] + 1e-6 * (i % 7) : g.hi_m[a] - 1e-6 * (i % 5);  // corners
    }
    c.x.push_back(p[0]), c.y.push_back(p[1]), c.z.push_back(p[2]);
    c.v.push_back(kVolume * (1.0 + 0.1 * (i % 3)));
  }
  return c;
}

MappingGrid grid(GridBoundary by) {
  MappingGrid g;
  g.cells = {8, 2, 16};
  g.lo_m = {0, 0, 0};
  g.hi_m = {0.01, 0.0025, 0.02};
  g.boundary = {GridBoundary::kWall, by, GridBoundary::kWall};
  return g;
}

}  // namespace

TEST(UnitMapping, WeightsOfOneParticleSumToOne) {
  const MappingWindow w(grid(GridBoundary::kWall), 2.5 * kD);
  std::vector<std::pair<std::size_t, double>> st;
  for (double x : {0.0, 1e-7, 0.6e-3, 5.0e-3, 0.01}) {
    w.stencil(x, 0.3e-3, 0.0199, st);
    double s = 0;
    for (const auto& [c, wt] : st) {
      EXPECT_GE(wt, 0.0);
      s += wt;
    }
    EXPECT_NEAR(s, 1.0, 1e-15) << x;
  }
  // A particle at a cell centre, window = cell: weights 1/8, 3/4, 1/8 per axis (exact hat integral).
  int cells[MappingWindow::kMaxCellsPerAxis];
  double wts[MappingWindow::kMaxCellsPerAxis];
  MappingGrid g = grid(GridBoundary::kWall);
  const double h = g.spacing(0);
  const MappingWindow cellwide(g, h);
  const int n = cellwide.weights_1d(0, 3.5 * h, cells, wts);
  ASSERT_EQ(n, 3);
  EXPECT_EQ(cells[0], 2);
  EXPECT_NEAR(wts[0], 0.125, 1e-15);
  EXPECT_NEAR(wts[1], 0.75, 1e-15);
  EXPECT_NEAR(wts[2], 0.125, 1e-15);
  for (const auto& [b, name] : kGridBoundaryNames) EXPECT_EQ(grid_boundary_from_string(name), b);
}

TEST(VerificationMapping, SolidsVolumeConservedWithWallsCornersAndWrap) {
  for (GridBoundary by : {GridBoundary::kWall, GridBoundary::kPeriodic}) {
    const MappingGrid g = grid(by);
    const MappingWindow w(g, 2.5 * kD);  // the window (2.5 mm) spans the whole periodic depth
    const Cloud c = cloud(g, 3000, 5);
    const std::vector<double> phi = w.solids_fraction(c.x, c.y, c.z, c.v);
    double grid_volume = 0, particle_volume = 0;
    for (double f : phi) grid_volume += f * g.cell_volume();
    for (double v : c.v) particle_volume += v;
    EXPECT_NEAR(grid_volume / particle_volume - 1.0, 0.0, 1e-12) << to_string(by);
    for (double f : phi) EXPECT_GE(f, 0.0);
  }
}

TEST(VerificationMapping, MirroringKeepsALatticeUniformUpToTheWalls) {
  // Particles on a lattice of spacing h/4, offset h/8 from the walls: the image particles
  // continue the lattice, so every cell (wall and corner cells included) gets the same volume.
  // The window (semi-width 2 cells) reaches two cells beyond the walls, so lumping the outside
  // part into the wall cell instead of mirroring it would fail here.
  MappingGrid g;
  g.cells = {6, 6, 6};
  g.hi_m = {0.0075, 0.0075, 0.0075};
  const double h = g.spacing(0);
  const MappingWindow w(g, 2.0 * h);
  Cloud c;
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        c.x.push_back((i + 0.5) * h / 4), c.y.push_back((j + 0.5) * h / 4), c.z.push_back((k + 0.5) * h / 4);
        c.v.push_back(kVolume);
      }
  const std::vector<double> phi = w.solids_fraction(c.x, c.y, c.z, c.v);
  const double expected = 64.0 * kVolume / g.cell_volume();
  for (double f : phi) EXPECT_NEAR(f / expected, 1.0, 1e-13);
}

TEST(VerificationMapping, MomentumExchangeSumsToZero) {
  // A given per-particle drag force F_i; the gas receives -sum_i F_i W_ic in cell c.
  for (GridBoundary by : {GridBoundary::kWall, GridBoundary::kPeriodic}) {
    const MappingGrid g = grid(by);
    const MappingWindow w(g, 2.5 * kD);
    const Cloud c = cloud(g, 2000, 9);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> f(0.0, 1e-6);
    for (int comp = 0; comp < 3; ++comp) {
      std::vector<double> force(c.x.size()), minus(c.x.size());
      double particle_sum = 0, scale = 0;
      for (std::size_t i = 0; i < force.size(); ++i) {
        force[i] = f(rng) + 2e-7;
        minus[i] = -force[i];
        particle_sum += force[i];
        scale += std::abs(force[i]);
      }
      std::vector<double> gas;
      w.deposit(c.x, c.y, c.z, minus, gas);
      double gas_sum = 0;
      for (double v : gas) gas_sum += v;
      EXPECT_LT(std::abs(gas_sum + particle_sum) / scale, 1e-12) << to_string(by) << " component " << comp;
    }
  }
}

TEST(InvariantMapping, InterpolationIsTheAdjointOfDeposition) {
  const MappingGrid g = grid(GridBoundary::kPeriodic);
  const MappingWindow w(g, 2.5 * kD);
  const Cloud c = cloud(g, 500, 2);
  std::vector<double> field(g.cell_count());
  for (std::size_t k = 0; k < field.size(); ++k) field[k] = std::sin(0.37 * k) + 2.0;
  std::vector<double> at_particles, deposited;
  w.interpolate(field, c.x, c.y, c.z, at_particles);
  w.deposit(c.x, c.y, c.z, c.v, deposited);
  double lhs = 0, rhs = 0;
  for (std::size_t k = 0; k < field.size(); ++k) lhs += field[k] * deposited[k];
  for (std::size_t i = 0; i < c.v.size(); ++i) rhs += c.v[i] * at_particles[i];
  EXPECT_NEAR(lhs / rhs, 1.0, 1e-13);
  // A uniform field interpolates to itself (weights sum to one).
  std::vector<double> ones(g.cell_count(), 0.7), out;
  w.interpolate(ones, c.x, c.y, c.z, out);
  for (double v : out) EXPECT_NEAR(v, 0.7, 1e-15);
}

TEST(BadInputMapping, RejectsBadGridAndWindow) {
  MappingGrid g = grid(GridBoundary::kWall);
  EXPECT_THROW(MappingWindow(g, 0.0), ect::OptionError);
  EXPECT_THROW(MappingWindow(g, 1.0), ect::OptionError);  // window of 2 m over 1.25 mm cells
  g.cells[2] = 0;
  EXPECT_THROW(MappingWindow(g, 2.5 * kD), ect::OptionError);
  g = grid(GridBoundary::kWall);
  const MappingWindow w(g, 2.5 * kD);
  std::vector<double> a{0.001}, b{0.001, 0.002}, field;
  EXPECT_THROW(w.deposit(a, b, a, a, field), ect::OptionError);
}
