// Bubble detection (eq. 4.6-4.8), tracking and rise velocity (eq. 4.9) on synthetic
// gas-fraction fields whose bubbles are known.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <vector>

#include "ect/analysis/bubbles.hpp"
#include "ect/core/error.hpp"

namespace ea = ect::analysis;

namespace {

constexpr double kH = 1.25e-3;  // cell size [m]

ea::FieldGrid grid(long nx, long ny, long nz) {
  ea::FieldGrid g;
  g.cells = {nx, ny, nz};
  g.lo_m = {0.0, 0.0, 0.0};
  g.cell_size_m = {kH, kH, kH};
  return g;
}

// Gas fraction 1 in the cells [x0, x0+s) x [y0, y0+s) x [z0, z0+s).
void add_cube(const ea::FieldGrid& g, std::vector<double>& eps, long x0, long y0, long z0, long s) {
  for (long iz = z0; iz < z0 + s; ++iz)
    for (long iy = y0; iy < y0 + s; ++iy)
      for (long ix = x0; ix < x0 + s; ++ix) eps[static_cast<std::size_t>(g.cell_index(ix, iy, iz))] = 1.0;
}

// Gas fraction 1 in the cells whose centre lies within `r_cells` of the corner point
// (cx, cy, cz) (in cell units): a sphere symmetric about that point.
void add_ball(const ea::FieldGrid& g, std::vector<double>& eps, long cx, long cy, long cz, double r_cells) {
  for (long iz = 0; iz < g.cells[2]; ++iz)
    for (long iy = 0; iy < g.cells[1]; ++iy)
      for (long ix = 0; ix < g.cells[0]; ++ix) {
        const double dx = ix + 0.5 - cx, dy = iy + 0.5 - cy, dz = iz + 0.5 - cz;
        if (dx * dx + dy * dy + dz * dz <= r_cells * r_cells)
          eps[static_cast<std::size_t>(g.cell_index(ix, iy, iz))] = 1.0;
      }
}

double sphere_radius(long cells) { return std::cbrt(3.0 * cells * kH * kH * kH / (4.0 * std::numbers::pi)); }

ea::BubbleOptions unsmoothed() {
  ea::BubbleOptions o;
  o.smoothing_cells = 1;
  o.threshold_smoothing_cells = 1;
  o.min_radius_m = 0.0;
  return o;
}

}  // namespace

TEST(KnownAnswerBubbles, UnsmoothedDetectionGivesTheCellSetsExactly) {
  const auto g = grid(24, 24, 48);
  std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.4);
  add_cube(g, eps, 2, 3, 4, 3);     // 27 cells, centre (3.5, 4.5, 5.5) h
  add_cube(g, eps, 14, 12, 30, 4);  // 64 cells, centre (16, 14, 32) h
  ea::BubbleFields f;
  const auto bubbles = ea::detect_bubbles(g, eps, unsmoothed(), &f);
  ASSERT_EQ(bubbles.size(), 2u);
  EXPECT_EQ(bubbles[0].cells, 27);
  EXPECT_EQ(bubbles[1].cells, 64);
  EXPECT_DOUBLE_EQ(bubbles[0].radius_m, sphere_radius(27));
  EXPECT_DOUBLE_EQ(bubbles[1].radius_m, sphere_radius(64));
  EXPECT_NEAR(bubbles[0].centroid_m[0], 3.5 * kH, 1e-15);
  EXPECT_NEAR(bubbles[0].centroid_m[1], 4.5 * kH, 1e-15);
  EXPECT_NEAR(bubbles[0].centroid_m[2], 5.5 * kH, 1e-15);
  EXPECT_NEAR(bubbles[1].centroid_m[0], 16.0 * kH, 1e-15);
  EXPECT_NEAR(bubbles[1].centroid_m[2], 32.0 * kH, 1e-15);
  // Eq. 4.6-4.7: within 4 cells (the 9^3 window) of a gas-filled cell the threshold is
  // 1 + (0.8 - 1) = 0.8; further away max = 0.4 gives 0.2, limited to eps_min = 0.6.
  EXPECT_DOUBLE_EQ(f.threshold[g.cell_index(8, 3, 4)], 0.8);  // 4 cells from x = 4
  EXPECT_DOUBLE_EQ(f.threshold[g.cell_index(9, 3, 4)], 0.6);  // 5 cells
  EXPECT_DOUBLE_EQ(f.threshold[g.cell_index(20, 20, 20)], 0.6);
}

TEST(KnownAnswerBubbles, CircleEquivalentRadiusUsesTheDepth) {
  const auto g = grid(24, 2, 24);
  std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.4);
  for (long iz = 10; iz < 14; ++iz)
    for (long iy = 0; iy < 2; ++iy)
      for (long ix = 10; ix < 14; ++ix) eps[static_cast<std::size_t>(g.cell_index(ix, iy, iz))] = 1.0;
  auto o = unsmoothed();
  o.equivalent_shape = ea::EquivalentShape::kCircle;
  const auto b = ea::detect_bubbles(g, eps, o);
  ASSERT_EQ(b.size(), 1u);
  // Area 16 h^2 through the whole depth: r = sqrt(16 h^2 / pi).
  EXPECT_DOUBLE_EQ(b[0].radius_m, std::sqrt(16.0 * kH * kH / std::numbers::pi));
}

TEST(KnownAnswerBubbles, SmoothingWithinTheBubbleKeepsUniformFieldsFree) {
  // A uniform emulsion has no bubble at any smoothing; a uniform empty column is one bubble.
  const auto g = grid(10, 10, 20);
  std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.45);
  EXPECT_TRUE(ea::detect_bubbles(g, eps, {}).empty());
  std::fill(eps.begin(), eps.end(), 1.0);
  const auto all = ea::detect_bubbles(g, eps, {});
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].cells, g.cell_count());
}

TEST(KnownAnswerBubbles, TheFreeboardAboveTheBedHeightIsNoBubble) {
  // Emulsion up to 30 cells, gas above; one 4^3 bubble at 10..13 cells.
  const auto g = grid(24, 24, 48);
  std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.4);
  for (long c = g.cell_index(0, 0, 30); c < g.cell_count(); ++c) eps[static_cast<std::size_t>(c)] = 1.0;
  add_cube(g, eps, 10, 10, 10, 4);
  const auto all = ea::detect_bubbles(g, eps, unsmoothed());
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].cells, 24 * 24 * 18);  // the freeboard
  const auto bed = ea::detect_bubbles(g, eps, unsmoothed(), nullptr, 30.0 * kH);
  ASSERT_EQ(bed.size(), 1u);
  EXPECT_EQ(bed[0].cells, 64);
}

TEST(KnownAnswerBubbles, MaskedCellsAreNeitherAveragedNorBubbles) {
  auto g = grid(8, 8, 8);
  g.mask.assign(static_cast<std::size_t>(g.cell_count()), 1);
  std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.4);
  for (long c = 0; c < g.cell_count(); ++c)
    if (c % 8 == 0) g.mask[static_cast<std::size_t>(c)] = 0, eps[static_cast<std::size_t>(c)] = 1.0;
  const Eigen::VectorXd avg = ea::moving_average(g, eps, 3);
  for (long c = 0; c < g.cell_count(); ++c)
    if (g.inside(c)) EXPECT_DOUBLE_EQ(avg[c], 0.4) << c;
  EXPECT_TRUE(ea::detect_bubbles(g, eps, {}).empty());
}

TEST(KnownAnswerBubbles, DefaultDetectionTracksATranslatingBubbleExactly) {
  // With the thesis's windows the detected cell set depends on the field within
  // 1 + 4 + 4 cells of a cell; a bubble at least that far from the walls, moved by whole
  // cells, is detected identically in each frame: the same count and radius, a centroid
  // on its symmetry axis, and the velocity = shift / interval exactly.
  const auto g = grid(30, 30, 64);
  const long shift = 2;  // cells per frame
  const double dt = 0.01;
  ea::BubbleOptions o;
  o.passage_height_m = 21.0 * kH;
  ea::BubbleAnalysis analysis(g, o);
  long cells0 = -1;
  for (int f = 0; f < 4; ++f) {
    std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.4);
    add_ball(g, eps, 15, 15, 16 + shift * f, 3.2);
    const auto b = ea::detect_bubbles(g, eps, o);
    ASSERT_EQ(b.size(), 1u) << f;
    if (f == 0) cells0 = b[0].cells;
    EXPECT_EQ(b[0].cells, cells0);
    EXPECT_NEAR(b[0].centroid_m[0], 15.0 * kH, 1e-14);
    EXPECT_NEAR(b[0].centroid_m[1], 15.0 * kH, 1e-14);
    EXPECT_NEAR(b[0].centroid_m[2], (16.0 + shift * f) * kH, 1e-14);
    analysis.add_frame(f * dt, eps);
  }
  EXPECT_GT(cells0, 50);  // the smoothed ball keeps most of its ~137 cells
  const ea::BubbleSummary s = analysis.summary();
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.bubbles, 4);
  ASSERT_EQ(s.matched_pairs, 3);
  for (const auto& v : s.velocities) {
    EXPECT_NEAR(v.velocity_m_s[2], shift * kH / dt, 1e-12);
    EXPECT_NEAR(v.velocity_m_s[0], 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(v.radius_m, sphere_radius(cells0));
    EXPECT_DOUBLE_EQ(v.davidson_harrison_m_s, 0.711 * std::sqrt(9.81 * 2.0 * sphere_radius(cells0)));
  }
  EXPECT_NEAR(s.mean_rise_velocity_m_s, 0.25, 1e-12);
  // z = 16, 18, 20, 22 cells: one upward crossing of 21 cells, over 0.03 s.
  EXPECT_EQ(s.passages, 1);
  EXPECT_NEAR(s.passage_frequency_hz, 1.0 / 0.03, 1e-9);
  // Size PDF: one bin holds every bubble, density integrates to 1.
  double integral = 0.0;
  for (const auto& b : s.size_pdf) integral += b.value * (b.hi - b.lo);
  EXPECT_NEAR(integral, 1.0, 1e-12);
  EXPECT_EQ(s.size_pdf.back().count, 4);
  const auto j = ea::to_json(s);
  EXPECT_EQ(j["matched_pairs"], 3);
}

TEST(KnownAnswerBubbles, TwoBubblesAreTrackedApartAndAJumpIsNotMatched) {
  std::vector<ea::Bubble> a(2), b(2);
  a[0].centroid_m = {0.005, 0.005, 0.010}, a[0].radius_m = 0.003;
  a[1].centroid_m = {0.020, 0.005, 0.012}, a[1].radius_m = 0.003;
  b[0].centroid_m = {0.005, 0.005, 0.012};  // moved 2 mm < r: matched
  b[1].centroid_m = {0.020, 0.005, 0.017};  // moved 5 mm > r: not matched
  const auto m = ea::match_bubbles(a, b);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], (std::pair<long, long>(0, 0)));
  // Two bubbles merging into one: only the mutual nearest pair (the nearer one, 1.4 mm
  // against 2 mm) is kept.
  std::vector<ea::Bubble> merged(1);
  merged[0].centroid_m = {0.006, 0.005, 0.011};
  a[1].centroid_m = {0.008, 0.005, 0.011};
  const auto mm = ea::match_bubbles(a, merged);
  ASSERT_EQ(mm.size(), 1u);
  EXPECT_EQ(mm[0].first, 0);
}

TEST(BadInputBubbles, OptionsAndSizesAreChecked) {
  const auto g = grid(4, 4, 4);
  std::vector<double> eps(64, 0.4);
  ea::BubbleOptions o;
  o.smoothing_cells = 4;
  EXPECT_THROW(ea::detect_bubbles(g, eps, o), ect::OptionError);
  o = {};
  o.eps_max = 0.5;  // below eps_min
  EXPECT_THROW(ea::detect_bubbles(g, eps, o), ect::OptionError);
  EXPECT_THROW(ea::detect_bubbles(g, std::vector<double>(63, 0.4), {}), ect::DataError);
  eps[5] = std::nan("");
  EXPECT_THROW(ea::detect_bubbles(g, eps, {}), ect::DataError);
  ea::BubbleAnalysis an(g, {});
  an.add_frame(1.0, std::vector<double>(64, 0.4));
  EXPECT_THROW(an.add_frame(1.0, std::vector<double>(64, 0.4)), ect::DataError);
}

TEST(KnownAnswerBubbles, SlipVelocitySubtractsTheEmulsionLayerVelocity) {
  // A 4^3 bubble rising 2 cells per 10 ms (0.25 m/s). Particles in the one-cell layer around
  // it move at 0.05 m/s upward; particles inside the bubble and two cells away move at 1 m/s
  // and must not count: eq. 4.8 gives 0.25 - 0.05 = 0.20 m/s.
  const auto g = grid(24, 24, 48);
  ea::BubbleAnalysis an(g, unsmoothed());
  for (int f = 0; f < 2; ++f) {
    std::vector<double> eps(static_cast<std::size_t>(g.cell_count()), 0.4);
    const long z0 = 10 + 2 * f;
    add_cube(g, eps, 10, 10, z0, 4);
    std::vector<double> x, y, z, vx, vy, vz;
    auto put = [&](double cx, double cy, double cz, double w) {
      x.push_back(cx * kH), y.push_back(cy * kH), z.push_back(cz * kH), vx.push_back(0.0), vy.push_back(0.0),
          vz.push_back(w);
    };
    put(9.5, 12.0, z0 + 2.0, 0.05);   // layer, -x side
    put(14.5, 12.0, z0 + 2.0, 0.05);  // layer, +x side
    put(12.0, 12.0, z0 + 4.5, 0.05);  // layer, above
    put(9.5, 9.5, z0 - 0.5, 0.05);    // layer, corner cell
    put(12.0, 12.0, z0 + 2.0, 1.0);   // inside the bubble
    put(7.5, 12.0, z0 + 2.0, 1.0);    // two cells away
    const ea::FrameParticles p{x, y, z, vx, vy, vz};
    an.add_frame(0.01 * f, eps, std::numeric_limits<double>::infinity(), f == 0 ? &p : nullptr);
  }
  const auto s = an.summary();
  ASSERT_EQ(s.matched_pairs, 1);
  ASSERT_TRUE(s.velocities[0].has_slip);
  EXPECT_NEAR(s.velocities[0].velocity_m_s[2], 0.25, 1e-12);
  EXPECT_NEAR(s.velocities[0].emulsion_velocity_m_s[2], 0.05, 1e-15);
  EXPECT_NEAR(s.velocities[0].slip_velocity_m_s[2], 0.20, 1e-12);
  EXPECT_EQ(s.slip_pairs, 1);
  EXPECT_NEAR(s.mean_slip_velocity_m_s, 0.20, 1e-12);
}
