#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "ect/core/error.hpp"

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

namespace {
// tests/data/pvc300-12e-fem-reference.csv: FreeFem++ P2 pair capacitances (empty, full) [F].
std::vector<std::array<double, 2>> fem_reference() {
  std::istringstream in(test::read_text(test::source_path("tests/data/pvc300-12e-fem-reference.csv")));
  std::vector<std::array<double, 2>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("pair", 0) == 0) continue;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    out.push_back({std::stod(f.at(3)), std::stod(f.at(4))});
  }
  return out;
}

// Observed order of C(h) = C* + a h^p through three spacings (bisection on the ratio of differences).
double observed_order(const std::array<double, 3>& c, const std::array<double, 3>& h) {
  const double ratio = (c[0] - c[1]) / (c[1] - c[2]);
  const auto f = [&](double p) {
    return (std::pow(h[0], p) - std::pow(h[1], p)) / (std::pow(h[1], p) - std::pow(h[2], p)) - ratio;
  };
  double lo = 0.25, hi = 6.0;
  if (f(lo) * f(hi) > 0) return std::nan("");
  for (int k = 0; k < 80; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(lo) * f(mid) <= 0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

// The extrapolated mode against an independent solution (FreeFem++ P2, 724 k dofs, its own error
// about 1e-5): every pair's estimate bounds its true error (up to the reference's own 2e-5), the
// largest error is within the 0.1 % target, and extrapolation removed most of the finest mesh's error.
TEST(VerificationExtrapolated, EstimateBoundsTheErrorAgainstTheFemReference) {
  const auto& sensor = test::thesis_sensor();
  sensitivity::SensitivityOptions opt;
  opt.extrapolation.enabled = true;
  sensitivity::SensitivitySummary sum;
  const auto s = sensitivity::build_sensitivity(sensor, opt, &sum);
  const auto ref = fem_reference();
  ASSERT_EQ(static_cast<int>(ref.size()), sensor.pair_count());
  const auto& xs = sum.extrapolation;
  ASSERT_TRUE(xs.used);
  EXPECT_TRUE(xs.accuracy_met);
  EXPECT_LE(xs.estimated_error, opt.extrapolation.accuracy);
  double worst = 0.0;
  for (int m = 0; m < sensor.pair_count(); ++m)
    for (int state = 0; state < 2; ++state) {
      const double c = state == 0 ? s.pair_empty[m] : s.pair_full[m];
      const double est = state == 0 ? xs.pair_error_empty[m] : xs.pair_error_full[m];
      const double err = std::abs(c - ref[m][state]) / ref[m][state];
      worst = std::max(worst, err);
      EXPECT_LE(err, est + 2e-5) << "pair " << m << " state " << state;
    }
  RecordProperty("max_error_vs_fem", std::to_string(worst));
  EXPECT_LE(worst, xs.estimated_error);
  EXPECT_LE(worst, opt.extrapolation.accuracy);
  // The matrix carries the estimate (stored in the sensitivity file).
  EXPECT_TRUE(s.resolution.extrapolated);
  EXPECT_EQ(s.resolution.estimated_error(), xs.estimated_error);
  EXPECT_EQ(s.resolution.base_spacing_m, xs.base_spacing_m);
  EXPECT_LT(worst, 0.1 * xs.correction);
  // The map is formed from the extrapolated values like a single build.
  geometry::PixelGrid grid(sensor);
  for (int p = 0; p < grid.pixel_count(); ++p)
    if (!grid.in_mask(p)) EXPECT_EQ(s.normalised.col(p).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(sum.min_linearity_ratio, 0.99);
  EXPECT_LT(sum.max_linearity_ratio, 1.1);
}

// Why fixed exponents: the observed order of the dominant pair rises towards 2 from below as the mesh
// is refined (an h^3 term of opposite sign), so an order estimated on coarse meshes is too low.
TEST(VerificationExtrapolated, ObservedOrderApproachesTwoFromBelow) {
  const auto& sensor = test::thesis_sensor();
  std::array<double, 4> c{};
  for (int r = 1; r <= 4; ++r) {
    forward::MeshOptions m;
    m.spacing_m = 16e-3;
    m.refinement = r;
    const forward::ForwardSolver solver(sensor, m);
    c[r - 1] = solver.solve(forward::Medium::uniform(sensor.empty_permittivity), false).pair_capacitance[0];
  }
  const double p124 = observed_order({c[0], c[1], c[3]}, {1.0, 1.0 / 2, 1.0 / 4});
  const double p234 = observed_order({c[1], c[2], c[3]}, {1.0 / 2, 1.0 / 3, 1.0 / 4});
  RecordProperty("orders", std::to_string(p124) + "," + std::to_string(p234));
  EXPECT_GT(p124, 1.4);
  EXPECT_GT(p234, p124);
  EXPECT_GT(p234, 1.7);
  EXPECT_LT(p234, 2.1);
}

// Rounds: a target the first round misses shrinks H and builds again; the last round's figures are
// reported, and a target never met is reported as such (not thrown).
TEST(VerificationExtrapolated, RoundsShrinkTheSpacingUntilTheTargetIsMet) {
  const auto& sensor = test::thesis_sensor();
  sensitivity::SensitivityOptions opt;
  opt.extrapolation.enabled = true;
  opt.extrapolation.base_spacing_m = 32e-3;
  opt.extrapolation.max_rounds = 1;
  opt.extrapolation.accuracy = 1e-6;
  sensitivity::SensitivitySummary one;
  (void)sensitivity::build_sensitivity(sensor, opt, &one);
  EXPECT_EQ(one.extrapolation.rounds, 1);
  EXPECT_FALSE(one.extrapolation.accuracy_met);
  EXPECT_GT(one.extrapolation.estimated_error, 1e-6);
  opt.extrapolation.max_rounds = 3;
  opt.extrapolation.accuracy = 0.5 * one.extrapolation.estimated_error;
  sensitivity::SensitivitySummary more;
  (void)sensitivity::build_sensitivity(sensor, opt, &more);
  EXPECT_GE(more.extrapolation.rounds, 2);
  EXPECT_LT(more.extrapolation.base_spacing_m, 32e-3);
  EXPECT_TRUE(more.extrapolation.accuracy_met);
  EXPECT_LE(more.extrapolation.estimated_error, opt.extrapolation.accuracy);
  EXPECT_GT(more.extrapolation.level_nodes[2], one.extrapolation.level_nodes[2]);
}

// The three levels are built concurrently; the result is the Richardson combination of the
// same three levels built one after the other (1/21, -12/21, 32/21 on H, H/2, H/4), bit for bit.
TEST(InvariantExtrapolated, ConcurrentLevelsEqualSerialBuilds) {
  const auto& sensor = test::thesis_sensor();
  sensitivity::SensitivityOptions opt;
  opt.extrapolation.enabled = true;
  opt.extrapolation.base_spacing_m = 32e-3;
  opt.extrapolation.max_rounds = 1;
  const auto x = sensitivity::build_sensitivity(sensor, opt);
  std::array<data::SensitivityMatrix, 3> lv;
  for (int k = 0; k < 3; ++k) {
    forward::MeshOptions mesh = opt.mesh;
    mesh.spacing_m = 32e-3;
    mesh.refinement = 1 << k;
    lv[k] = sensitivity::build_sensitivity(forward::ForwardSolver(sensor, mesh));
  }
  const Eigen::VectorXd pe = 1.0 / 21.0 * lv[0].pair_empty + -12.0 / 21.0 * lv[1].pair_empty + 32.0 / 21.0 * lv[2].pair_empty;
  const Eigen::MatrixXd raw = 1.0 / 21.0 * lv[0].raw + -12.0 / 21.0 * lv[1].raw + 32.0 / 21.0 * lv[2].raw;
  EXPECT_EQ((x.pair_empty - pe).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((x.raw - raw).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(x.resolution.nodes, lv[2].resolution.nodes);
}

// The rotated field products (E-1 pairs per cell) equal the products of all M pairs, both from the
// symmetric solve and from the general E-right-hand-side solve of the same medium.
TEST(InvariantSensitivity, RotatedProductsEqualAllPairs) {
  const auto& f = pvc();
  ASSERT_TRUE(f.solver.rotation_symmetric());
  const auto cells = f.solver.cell_permittivity(forward::Medium::uniform(f.sensor.empty_permittivity));
  const long ni = f.solver.mesh().interior_cell_count();
  const double scale = f.s.raw.cwiseAbs().maxCoeff();
  for (bool symmetric : {true, false}) {
    SCOPED_TRACE(symmetric ? "symmetric solve" : "general solve");
    const auto sol = f.solver.solve_cells(cells, true, symmetric);
    const Eigen::MatrixXd cell_s = f.solver.cell_sensitivity(sol.potential, ni);
    Eigen::MatrixXd raw = Eigen::MatrixXd::Zero(f.s.raw.rows(), f.s.raw.cols());
    const auto& w = f.solver.cell_pixel_weights();
    for (long c = 0; c < ni; ++c)
      for (const auto& e : w[c]) raw.col(e.pixel) += static_cast<double>(e.fraction) * cell_s.col(c);
    EXPECT_LT((raw - f.s.raw).cwiseAbs().maxCoeff() / scale, symmetric ? 1e-12 : 1e-8);
  }
  // Off a symmetric mesh the rotated products are refused.
  forward::MeshOptions tied;
  tied.spacing_m = 10e-3;
  tied.tie_electrodes = true;
  const forward::ForwardSolver t(f.sensor, tied);
  EXPECT_THROW((void)t.rotated_cell_products(Eigen::MatrixXd::Zero(t.mesh().node_count(), 12), 1), OptionError);
}

TEST(BadInputSensitivity, ExtrapolationOptionsAreValidated) {
  const auto expect_bad = [](auto set, const std::string& field) {
    sensitivity::SensitivityOptions o;
    set(o.extrapolation);
    try {
      o.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_bad([](auto& x) { x.accuracy = 0.0; }, "accuracy = 0");
  expect_bad([](auto& x) { x.accuracy = 0.5; }, "accuracy = 0.5");
  expect_bad([](auto& x) { x.accuracy = std::nan(""); }, "accuracy");
  expect_bad([](auto& x) { x.base_spacing_m = 0.0; }, "base_spacing_m = 0");
  expect_bad([](auto& x) { x.base_spacing_m = 0.2; }, "base_spacing_m = 0.2");
  expect_bad([](auto& x) { x.max_rounds = 0; }, "max_rounds = 0");
  expect_bad([](auto& x) { x.max_rounds = 11; }, "max_rounds = 11");
  sensitivity::SensitivityOptions ok;
  EXPECT_NO_THROW(ok.validate());
}
