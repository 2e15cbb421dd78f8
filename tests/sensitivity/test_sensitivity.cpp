#include <gtest/gtest.h>

#include <cmath>

#include "ect/sensitivity/sensitivity.hpp"
#include "support/support.hpp"

using namespace ect;

namespace {

struct Fixture {
  geometry::Sensor sensor;
  forward::ForwardSolver solver;
  data::SensitivityMatrix s;
  explicit Fixture(const std::string& file)
      : sensor(geometry::load_sensor(test::source_path(file))),
        solver(sensor, [] {
          forward::MeshOptions m;
          m.spacing_m = 5e-3;
          return m;
        }()),
        s(sensitivity::build_sensitivity(solver)) {}
};

const Fixture& pvc() {
  static const Fixture f("sensors/pvc300-12e.toml");
  return f;
}
}  // namespace

TEST(InvariantSensitivity, FieldProductEqualsExplicitPerturbation) {
  const auto& f = pvc();
  geometry::PixelGrid grid(f.sensor);
  // Centre, near an electrode, near a gap, a rim pixel outside the mask.
  std::vector<int> pixels = {grid.index(16, 16), grid.index(16, 30), grid.index(2, 12), grid.index(0, 0)};
  const auto res = sensitivity::check_perturbation(f.solver, f.s, pixels);
  for (const auto& r : res) {
    EXPECT_LT(r.max_relative_error, 1e-4) << "pixel " << r.pixel;
  }
}

TEST(InvariantSensitivity, SumRuleForSmallUniformChange) {
  const auto& f = pvc();
  const double d = 1e-3;
  const auto a = f.solver.solve(forward::Medium::uniform(f.sensor.empty_permittivity + d), false);
  const auto b = f.solver.solve(forward::Medium::uniform(f.sensor.empty_permittivity - d), false);
  for (int m = 0; m < f.sensor.pair_count(); ++m) {
    const double dc = (a.pair_capacitance[m] - b.pair_capacitance[m]) / (2 * d);
    // Normalised with the small change, the sensitivities of all pixels sum to 1.
    EXPECT_NEAR(f.s.raw.row(m).sum() / dc, 1.0, 1e-4) << "pair " << m;
  }
}

TEST(InvariantSensitivity, NormalisedIsZeroOutsideMaskAndPositiveForAdjacent) {
  const auto& f = pvc();
  geometry::PixelGrid grid(f.sensor);
  for (int p = 0; p < grid.pixel_count(); ++p)
    if (!grid.in_mask(p)) EXPECT_EQ(f.s.normalised.col(p).cwiseAbs().maxCoeff(), 0.0);
  // Adjacent pair (1,2): strongly positive near its gap, and the map integrates to
  // about the linearisation ratio (below 1: C grows sub-linearly with permittivity).
  const int m = f.sensor.pair_index(0, 1);
  EXPECT_GT(f.s.normalised.row(m).maxCoeff(), 0);
  const double sum = f.s.normalised.row(m).sum();
  EXPECT_GT(sum, 0.5);
  EXPECT_LT(sum, 1.5);
  // Opposite pair (1,7) has negative sensitivity somewhere (thesis Figure 3.8).
  EXPECT_LT(f.s.normalised.row(f.sensor.pair_index(0, 6)).minCoeff(), 0);
}

TEST(InvariantSensitivity, RotatingThePhantomRotatesThePairs) {
  // Sensitivity of pair (1,2) at a pixel equals that of pair (4,5) at the pixel rotated by 90 degrees.
  const auto& f = pvc();
  geometry::PixelGrid grid(f.sensor);
  const int m12 = f.sensor.pair_index(0, 1), m45 = f.sensor.pair_index(3, 4);
  const int n = grid.n();
  double worst = 0, scale = f.s.raw.row(m12).cwiseAbs().maxCoeff();
  for (int row = 0; row < n; ++row)
    for (int col = 0; col < n; ++col) {
      // Rotation by +90 degrees CCW: (x, y) -> (-y, x); in grid indices (row, col) -> (n-1-col, row).
      const int p = grid.index(row, col), q = grid.index(n - 1 - col, row);
      worst = std::max(worst, std::abs(f.s.raw(m12, p) - f.s.raw(m45, q)));
    }
  EXPECT_LT(worst / scale, 1e-6);
}

TEST(InvariantSensitivity, GuardedClockwiseSensorWorks) {
  const Fixture f("sensors/lab100-8e-guarded.toml");
  EXPECT_EQ(f.s.normalised.rows(), 28);
  for (int m = 0; m < 28; ++m) EXPECT_GT(f.s.pair_full[m], f.s.pair_empty[m]);
  geometry::PixelGrid grid(f.sensor);
  const auto res = sensitivity::check_perturbation(f.solver, f.s, {grid.index(10, 20)});
  EXPECT_LT(res[0].max_relative_error, 1e-4);
}

TEST(InvariantSensitivity, RimAttributionKeepsTheSumAndTheMask) {
  // kNearest moves the rim slivers into masked pixels: rows of `normalised` then sum to the
  // linearisation ratio over ALL pixels; with kDrop they sum to less by the sliver share.
  const auto& f = pvc();
  const auto drop = sensitivity::build_sensitivity(f.solver, nullptr, {}, sensitivity::RimAttribution::kDrop);
  geometry::PixelGrid grid(f.sensor);
  for (int m = 0; m < f.sensor.pair_count(); ++m) {
    const double scale = (f.sensor.full_permittivity() - f.sensor.empty_permittivity) /
                         (f.s.pair_full[m] - f.s.pair_empty[m]);
    EXPECT_NEAR(f.s.normalised.row(m).sum(), f.s.raw.row(m).sum() * scale, 1e-12);
    double masked_raw = 0;
    for (int p : grid.masked_pixels()) masked_raw += f.s.raw(m, p);
    EXPECT_NEAR(drop.normalised.row(m).sum(), masked_raw * scale, 1e-12);
  }
  // Only pixels next to the rim change: interior columns are identical.
  int changed = 0;
  for (int p : grid.masked_pixels()) {
    const double r = std::hypot(grid.centre_x(p), grid.centre_y(p));
    const double diff = (drop.normalised.col(p) - f.s.normalised.col(p)).cwiseAbs().maxCoeff();
    if (r < grid.radius() - 1.5 * grid.pixel_size()) EXPECT_EQ(diff, 0.0) << p;
    changed += diff > 0;
  }
  EXPECT_GE(changed, 24);  // 40 on pvc300-12e at 32x32
  EXPECT_EQ(f.s.rim_attribution, "nearest");
  EXPECT_EQ(drop.rim_attribution, "drop");
}
