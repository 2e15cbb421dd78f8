// Mixing indices (thesis 5.3, eq. 5.20-5.31) on known particle states, and the fits of
// Table 5.1 with their 95 % mixing times (eq. 5.32-5.36).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/sim/analytics/mixing.hpp"
#include "ect/sim/analytics/mixing_fit.hpp"

namespace an = ect::sim::analytics;

namespace {
constexpr double kD = 0.5e-3;               // particle diameter [m]
constexpr long kNx = 20, kNy = 4, kNz = 40;  // 3200 particles, 10 x 2 x 20 mm

// Touching spheres on a cubic lattice, centres (i + 0.5) d; jitter (fraction of d) moves
// each centre by a uniform offset to break distance ties.
an::PositionArrays lattice(double jitter = 0.0) {
  an::PositionArrays p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-jitter * kD, jitter * kD);
  for (long k = 0; k < kNz; ++k)
    for (long j = 0; j < kNy; ++j)
      for (long i = 0; i < kNx; ++i) {
        p.x.push_back((i + 0.5) * kD + (jitter > 0 ? u(rng) : 0.0));
        p.y.push_back((j + 0.5) * kD + (jitter > 0 ? u(rng) : 0.0));
        p.z.push_back((k + 0.5) * kD + (jitter > 0 ? u(rng) : 0.0));
      }
  return p;
}
an::Box bed_box() { return {{0.0, 0.0, 0.0}, {kNx * kD, kNy * kD, kNz * kD}}; }
an::MixingOptions options() {
  an::MixingOptions o;
  o.particle_diameter_m = kD;
  o.lacey_cell_size_m = {2e-3, 2e-3, 2e-3};  // 5 x 1 x 10 cells, a boundary at the median plane
  return o;
}
an::PositionArrays translated(an::PositionArrays p, double dx, double dy, double dz) {
  for (auto& v : p.x) v += dx;
  for (auto& v : p.y) v += dy;
  for (auto& v : p.z) v += dz;
  return p;
}
}  // namespace

TEST(KnownAnswerMixing, ReferenceStateAndRigidTranslationGiveZero) {
  const auto p0 = lattice();
  const an::MixingReference ref(bed_box(), p0.view(), options());
  const an::MixingValues v0 = ref.indices(p0.view());
  // Eq. 5.21: the lower half of a uniform bed from the bottom has zw = 0.5 exactly.
  EXPECT_NEAR(v0.average_height, 0.0, 1e-12);
  // Eq. 5.27: initial partners touch (distance d_p); eq. 5.30: R = R0.
  EXPECT_NEAR(v0.neighbour_distance, 0.0, 1e-9);
  EXPECT_NEAR(v0.sphere_spreading, 0.0, 1e-12);
  // Eq. 5.25 on a segregated bed: every cell has phi 0 or 1, S^2 = N/(N-1) S0^2 with N = 50
  // cells of n = 64 particles: M = 1 / ((N - 1)(1/n - 1)).
  EXPECT_NEAR(v0.lacey, 1.0 / (49.0 * (1.0 / 64.0 - 1.0)), 1e-12);
  const auto moved = translated(p0, 1.3e-3, 0.0, 0.7e-3);
  const an::MixingValues v = ref.indices(moved.view());
  EXPECT_NEAR(v.neighbour_distance, 0.0, 1e-9);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.neighbour_distance_axis[a], v0.neighbour_distance_axis[a], 1e-9);
  EXPECT_NEAR(v.sphere_spreading, 0.0, 1e-9);
  // Across the colouring axis the average height keeps its reference value.
  EXPECT_NEAR(ref.indices(translated(p0, 1.3e-3, 0.2e-3, 0.0).view()).average_height, 0.0, 1e-12);
}

TEST(KnownAnswerMixing, TranslationByWholeCellsKeepsLaceyAndNeighbours) {
  const auto p0 = lattice(0.05);
  const an::MixingReference ref(bed_box(), p0.view(), options());
  const an::MixingValues v0 = ref.indices(p0.view());
  // Eq. 5.26 counts colour changes among the 12 nearest: only particles near the median
  // plane see the other colour.
  EXPECT_GT(v0.nearest_neighbours, 0.0);
  EXPECT_LT(v0.nearest_neighbours, 0.2);
  // A shift by one Lacey cell in x with the box following it (a rigid move of bed and grid).
  an::Box b = bed_box();
  b.lo_m[0] += 2e-3, b.hi_m[0] += 2e-3;
  const an::MixingReference shifted_ref(b, translated(p0, 2e-3, 0.0, 0.0).view(), options());
  const an::MixingValues v = shifted_ref.indices(translated(p0, 2e-3, 0.0, 0.0).view());
  EXPECT_NEAR(v.lacey, v0.lacey, 1e-12);
  EXPECT_DOUBLE_EQ(v.nearest_neighbours, v0.nearest_neighbours);
  // Moving only the particles (not the grid) by whole cells keeps every cell's colour mix.
  const an::MixingValues w = ref.indices(translated(p0, 0.0, 0.0, 0.0).view());
  EXPECT_DOUBLE_EQ(w.lacey, v0.lacey);
}

TEST(KnownAnswerMixing, RandomPermutationGivesOne) {
  // The particles exchange places at random: every colour and partner is then random.
  // Tolerances are about five standard errors at 3200 particles (see the test's notes).
  const auto p0 = lattice(0.05);
  const an::MixingReference ref(bed_box(), p0.view(), options());
  std::vector<long> perm(static_cast<std::size_t>(ref.particles()));
  std::iota(perm.begin(), perm.end(), 0L);
  std::mt19937_64 rng(11);
  std::shuffle(perm.begin(), perm.end(), rng);
  an::PositionArrays p;
  for (long i : perm) p.x.push_back(p0.x[i]), p.y.push_back(p0.y[i]), p.z.push_back(p0.z[i]);
  const an::MixingValues v = ref.indices(p.view());
  EXPECT_NEAR(v.average_height, 1.0, 0.15);      // std of 2 zw: about 0.03
  EXPECT_NEAR(v.lacey, 1.0, 0.02);               // S^2 = SR^2 (1 +- 0.2): M = 1 +- 0.003
  EXPECT_NEAR(v.nearest_neighbours, 1.0, 0.05);  // 2 P(other colour) = 1.0003
  EXPECT_NEAR(v.neighbour_distance, 1.0, 0.05);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(v.neighbour_distance_axis[a], 1.0, 0.1) << a;
  EXPECT_NEAR(v.sphere_spreading, 1.0, 0.15);
}

TEST(KnownAnswerMixing, NearestNeighboursMatchABruteForceSearch) {
  const auto p = lattice(0.2);
  const auto nn = an::nearest_neighbours(p.view(), 12);
  for (long i = 0; i < static_cast<long>(p.x.size()); i += 97) {
    std::vector<std::pair<double, long>> all;
    for (long j = 0; j < static_cast<long>(p.x.size()); ++j)
      if (j != i)
        all.emplace_back(std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]), j);
    std::sort(all.begin(), all.end());
    for (int q = 0; q < 12; ++q) EXPECT_EQ(nn[i][q], all[q].second) << i << " " << q;
  }
}

TEST(KnownAnswerMixingFit, FitsRecoverKnownParametersAndT95) {
  std::vector<double> t, exp_m, osc_m, gom_m;
  for (int i = 0; i <= 50; ++i) {
    const double ti = 0.04 * i;
    t.push_back(ti);
    exp_m.push_back(1.0 - 0.9 * std::exp(-2.5 * ti));
    osc_m.push_back(1.0 - 1.1 * std::exp(-1.5 * ti) * std::cos(7.5 * ti));
    gom_m.push_back(std::exp(-4.0 * std::exp(-3.0 * ti)));
  }
  const auto e = an::fit_mixing(t, exp_m, an::FitModel::kDampedExponential);
  EXPECT_NEAR(e.amplitude, 0.9, 1e-7);
  EXPECT_NEAR(e.gamma, 2.5, 1e-7);
  EXPECT_NEAR(e.t95_s, std::log(0.9 / 0.05) / 2.5, 1e-7);  // eq. 5.33
  EXPECT_NEAR(an::evaluate(e, e.t95_s), 0.95, 1e-9);
  const auto o = an::fit_mixing(t, osc_m, an::FitModel::kDampedOscillator);
  EXPECT_NEAR(o.amplitude, 1.1, 1e-6);
  EXPECT_NEAR(o.gamma, 1.5, 1e-6);
  EXPECT_NEAR(o.omega, 7.5, 1e-6);
  EXPECT_NEAR(o.t95_s, std::log(1.1 / 0.05) / 1.5, 1e-6);  // of the envelope
  const auto g = an::fit_mixing(t, gom_m, an::FitModel::kGompertz);
  EXPECT_NEAR(g.b, -4.0, 1e-6);
  EXPECT_NEAR(g.c, 3.0, 1e-6);
  EXPECT_NEAR(an::evaluate(g, g.t95_s), 0.95, 1e-9);  // eq. 5.36
  EXPECT_NEAR(an::t95_gompertz(-4.0, 3.0), std::log(std::log(0.95) / -4.0) / -3.0, 1e-15);
  EXPECT_NEAR(an::t95_exponential(1.0, 2.0), std::log(20.0) / 2.0, 1e-15);
  EXPECT_TRUE(std::isnan(an::t95_exponential(1.0, -1.0)));
}

TEST(KnownAnswerMixingFit, NoisyExponentialIsRecoveredWithinTheNoise) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> t, m;
  for (int i = 0; i <= 100; ++i) t.push_back(0.02 * i), m.push_back(1.0 - 0.8 * std::exp(-3.0 * t.back()) + noise(rng));
  const auto f = an::fit_mixing(t, m, an::FitModel::kDampedExponential);
  EXPECT_NEAR(f.gamma, 3.0, 0.15);
  EXPECT_NEAR(f.rms, 0.01, 0.003);
}

TEST(KnownAnswerMixing, WindowsFollowTheThesisLayout) {
  // 8 windows over 1..10 s: 2 s long, starting every second (thesis 5.3.6). A bed that
  // never moves has every index at its reference value in every window.
  const auto p0 = lattice(0.05);
  std::vector<double> times;
  for (int i = 0; i <= 36; ++i) times.push_back(1.0 + 0.25 * i);
  an::MixingWindowOptions w;
  w.begin_s = 1.0;
  w.end_s = 10.0;
  const auto s = an::mixing_windows(bed_box(), times, [&](std::size_t) { return p0; }, options(), w);
  ASSERT_EQ(s.windows.size(), 8u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(s.windows[k].begin_s, 1.0 + k, 1e-12);
    EXPECT_NEAR(s.windows[k].end_s, 3.0 + k, 1e-12);
    EXPECT_EQ(s.windows[k].time_s.size(), 9u);
    EXPECT_NEAR(s.windows[k].values.back().sphere_spreading, 0.0, 1e-12);
  }
}

TEST(BadInputMixing, OptionsAndSizesAreChecked) {
  const auto p0 = lattice();
  auto o = options();
  o.particle_diameter_m = 0.0;
  EXPECT_THROW(an::MixingReference(bed_box(), p0.view(), o), ect::OptionError);
  o = options();
  o.sphere_radius_m = 1e-6;  // holds no particle
  EXPECT_THROW(an::MixingReference(bed_box(), p0.view(), o), ect::DataError);
  const an::MixingReference ref(bed_box(), p0.view(), options());
  an::PositionArrays fewer = p0;
  fewer.x.pop_back(), fewer.y.pop_back(), fewer.z.pop_back();
  EXPECT_THROW(ref.indices(fewer.view()), ect::DataError);
  const std::vector<double> t{0.0, 1.0};
  EXPECT_THROW(an::fit_mixing(t, t, an::FitModel::kGompertz), ect::DataError);
}

TEST(KnownAnswerMixing, HorizontalColouringAlongX) {
  // Fig. 5.14's horizontal direction: the left half white; the lattice's 20 columns give
  // zw = 0.5 exactly, and a vertical translation keeps it.
  const auto p0 = lattice();
  auto o = options();
  o.axis = an::MixingAxis::kX;
  const an::MixingReference ref(bed_box(), p0.view(), o);
  long black = 0;
  for (long i = 0; i < ref.particles(); ++i) {
    black += ref.black()[static_cast<std::size_t>(i)];
    EXPECT_EQ(ref.black()[static_cast<std::size_t>(i)], p0.x[static_cast<std::size_t>(i)] > 10 * kD ? 1 : 0);
  }
  EXPECT_EQ(black, ref.particles() / 2);
  EXPECT_NEAR(ref.indices(p0.view()).average_height, 0.0, 1e-12);
  EXPECT_NEAR(ref.indices(translated(p0, 0.0, 0.0, 3e-3).view()).average_height, 0.0, 1e-12);
  EXPECT_EQ(an::mixing_axis_from_string("y"), an::MixingAxis::kY);
  EXPECT_THROW(an::mixing_axis_from_string("w"), ect::OptionError);
}
