#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/phantoms.hpp"
#include "support/support.hpp"

using namespace ect;
using namespace ect::sim;

namespace {


const geometry::Sensor& pvc() {
  static const geometry::Sensor s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  return s;
}

// Coarse FD solver for the capacitance tests (8 mm spacing: fast, still resolves
// the difference between phantoms).
const forward::ForwardSolver& coarse_solver() {
  static const forward::ForwardSolver solver(pvc(), [] {
    forward::MeshOptions m;
    m.spacing_m = 8e-3;
    return m;
  }());
  return solver;
}

// Gas area inside the pipe from a truth image: sum over masked pixels of
// (1 - X_p) * (in-pipe area of p) [m^2].
double gas_area(const Eigen::VectorXd& truth, const geometry::PixelGrid& grid) {
  const double h2 = grid.pixel_size() * grid.pixel_size();
  double a = 0.0;
  for (int p : grid.masked_pixels()) a += (1.0 - truth[p]) * grid.inside_fraction()[p] * h2;
  return a;
}

template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST(UnitPhantoms, KindAndMixingNamesRoundTrip) {
  for (const auto& [kind, name] : kPhantomKindNames) {
    EXPECT_EQ(to_string(kind), name);
    EXPECT_EQ(phantom_kind_from_string(name), kind);
  }
  EXPECT_EQ(to_string(PhantomKind::kOffCentreBubble), "off-centre-bubble");
}

TEST(BadInputPhantoms, UnknownNamesAndInvalidParametersAreRejected) {
  const std::string msg = error_of<OptionError>([] { phantom_kind_from_string("centre-bubble"); });
  EXPECT_NE(msg.find("central-bubble"), std::string::npos) << msg;  // lists the allowed names
  EXPECT_THROW(concentration::concentration_model_from_string("wiener"), OptionError);

  auto p = default_parameters(PhantomKind::kStratified);
  p.fill_level = 1.5;
  const std::string fill = error_of<OptionError>([&] { Phantom(PhantomKind::kStratified, p); });
  EXPECT_NE(fill.find("fill_level = 1.5"), std::string::npos) << fill;

  p = default_parameters(PhantomKind::kOffCentreBubble);
  p.centre_x = 0.8;  // 0.8^2 + 0.2^2 -> |c| + r > 1: the disc leaves the pipe
  EXPECT_THROW(Phantom(PhantomKind::kOffCentreBubble, p), OptionError);

  p = default_parameters(PhantomKind::kManyBubbles);
  p.count = 400;  // cannot fit
  const std::string many = error_of<OptionError>([&] { Phantom(PhantomKind::kManyBubbles, p); });
  EXPECT_NE(many.find("count = 400"), std::string::npos) << many;

  TruthOptions t;
  t.subsamples = 0;
  EXPECT_THROW(t.validate(), OptionError);
  EXPECT_THROW(phantom_medium(Phantom(PhantomKind::kCentralBubble), 0.1, 2.0, 1.0), OptionError);  // eps_high < eps_low
}

TEST(UnitPhantoms, SuiteHasTenNamedPhantoms) {
  const auto suite = standard_suite();
  ASSERT_EQ(suite.size(), 10u);
  std::vector<std::string> names;
  for (const auto& ph : suite) names.push_back(ph.name());
  const std::vector<std::string> expected = {"central-bubble",  "off-centre-bubble", "two-bubbles",
                                             "core-annulus",    "stratified-0.25",   "stratified-0.50",
                                             "stratified-0.75", "wall-bubble",       "many-bubbles",
                                             "random-smooth"};
  EXPECT_EQ(names, expected);
  EXPECT_FALSE(suite[3].two_phase());  // core-annulus with X = 0.3 in the core
  EXPECT_FALSE(suite[9].two_phase());
  EXPECT_TRUE(suite[0].two_phase());
}

TEST(InvariantPhantoms, TruthInUnitIntervalInsideMaskAndNaNOutside) {
  const geometry::PixelGrid grid(pvc());
  for (const auto& ph : standard_suite()) {
    SCOPED_TRACE(ph.name());
    const Eigen::VectorXd t = truth_on_grid(ph, grid);
    ASSERT_EQ(t.size(), grid.pixel_count());
    for (int p = 0; p < grid.pixel_count(); ++p) {
      if (grid.in_mask(p)) {
        ASSERT_TRUE(std::isfinite(t[p])) << p;
        EXPECT_GE(t[p], 0.0);
        EXPECT_LE(t[p], 1.0);
      } else {
        EXPECT_TRUE(std::isnan(t[p])) << p;
      }
    }
    // Every phantom has both phases somewhere (not a uniform image).
    const Eigen::VectorXd m = truth_masked(ph, grid);
    EXPECT_EQ(m.size(), grid.mask_count());
    EXPECT_GT(m.maxCoeff() - m.minCoeff(), 0.5);
  }
}

TEST(VerificationPhantoms, CentralBubbleAreaIsPiRSquared) {
  const geometry::PixelGrid grid(pvc());
  for (double r : {0.2, 0.4, 0.6}) {
    auto p = default_parameters(PhantomKind::kCentralBubble);
    p.bubble_radius = r;
    const Phantom ph(PhantomKind::kCentralBubble, p);
    const double exact = std::numbers::pi * std::pow(r * grid.radius(), 2);
    EXPECT_NEAR(gas_area(truth_on_grid(ph, grid), grid) / exact, 1.0, 0.01) << "r = " << r;
  }
}

TEST(VerificationPhantoms, StratifiedFillLevelMatchesParameter) {
  const geometry::PixelGrid grid(pvc());
  const int n = grid.n();
  for (double fill : {0.25, 0.5, 0.75}) {
    auto p = default_parameters(PhantomKind::kStratified);
    p.fill_level = fill;
    const Phantom ph(PhantomKind::kStratified, p);
    const Eigen::VectorXd t = truth_on_grid(ph, grid);
    // The two central columns span the full height (32 masked rows each): the packed
    // height there, sum_rows X * h, over the pipe height 2R is the fill level.
    for (int col : {n / 2 - 1, n / 2}) {
      double packed = 0.0;
      for (int row = 0; row < n; ++row) {
        const int q = grid.index(row, col);
        ASSERT_TRUE(grid.in_mask(q));
        packed += t[q] * grid.pixel_size();
      }
      EXPECT_NEAR(packed / (2.0 * grid.radius()), fill, 0.01) << "fill " << fill << " col " << col;
    }
    // Packed bed at the bottom, gas at the top, and rows are constant.
    EXPECT_EQ(t[grid.index(n - 1, n / 2)], 1.0);
    EXPECT_EQ(t[grid.index(0, n / 2)], 0.0);
    for (int row = 0; row < n; ++row)
      for (int col = 1; col < n; ++col) {
        const int a = grid.index(row, col - 1), b = grid.index(row, col);
        if (grid.in_mask(a) && grid.in_mask(b)) {
          EXPECT_NEAR(t[a], t[b], 1e-12) << row << "," << col;
        }
      }
  }
}

TEST(InvariantPhantoms, SeedsAreReproducibleAndDistinct) {
  const geometry::PixelGrid grid(pvc());
  for (auto kind : {PhantomKind::kManyBubbles, PhantomKind::kRandomSmooth}) {
    SCOPED_TRACE(to_string(kind));
    auto p = default_parameters(kind);
    p.seed = 42;
    const Eigen::VectorXd a = truth_masked(Phantom(kind, p), grid);
    const Eigen::VectorXd b = truth_masked(Phantom(kind, p), grid);
    EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
    p.seed = 43;
    const Eigen::VectorXd c = truth_masked(Phantom(kind, p), grid);
    EXPECT_GT((a - c).cwiseAbs().maxCoeff(), 0.5);
  }
  // Suites made with the same seed are identical.
  const auto s1 = standard_suite(7), s2 = standard_suite(7);
  EXPECT_EQ((truth_masked(s1[8], grid) - truth_masked(s2[8], grid)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(InvariantPhantoms, ManyBubblesAreDisjointAndInside) {
  const Phantom ph(PhantomKind::kManyBubbles);
  const auto& p = ph.parameters();
  ASSERT_EQ(static_cast<int>(ph.discs().size()), p.count);
  for (std::size_t i = 0; i < ph.discs().size(); ++i) {
    const auto& a = ph.discs()[i];
    EXPECT_LE(std::hypot(a.x, a.y) + a.radius, 1.0 - p.wall_gap + 1e-12);
    for (std::size_t j = i + 1; j < ph.discs().size(); ++j) {
      const auto& b = ph.discs()[j];
      EXPECT_GE(std::hypot(a.x - b.x, a.y - b.y), a.radius + b.radius + p.min_spacing - 1e-12);
    }
  }
}

TEST(InvariantPhantoms, RandomSmoothSpansUnitIntervalSmoothly) {
  const Phantom ph(PhantomKind::kRandomSmooth);
  double lo = 1, hi = 0, max_step = 0;
  const int ns = 400;
  const double d = 2.0 / ns;
  for (int a = 0; a <= ns; ++a)
    for (int b = 0; b <= ns; ++b) {
      const double x = -1 + a * d, y = -1 + b * d;
      if (x * x + y * y >= 0.99) continue;
      const double v = ph.fraction(x, y);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      max_step = std::max(max_step, std::abs(ph.fraction(x + d, y) - v));
    }
  EXPECT_LT(lo, 0.02);
  EXPECT_GT(hi, 0.98);
  // Smooth: with wave numbers <= 3 pi / R the change over d = R/200 stays small.
  EXPECT_LT(max_step, 0.1);
}

TEST(VerificationPhantoms, MediumUsesTheConcentrationMixingRule) {
  // Inside the core-annulus core (X = core_fraction) the medium is the concentration
  // module's mixture permittivity of that fraction, for every rule; gas and bed exact.
  const Phantom core(PhantomKind::kCoreAnnulus);
  const double lo = 1.00056, hi = 1.750224, r = 0.15, x = core.parameters().core_fraction;
  for (const auto& [rule, name] : concentration::kAllConcentrationModelNames) {
    const auto medium = phantom_medium(core, r, lo, hi, rule);
    EXPECT_EQ(medium.func()(0.0, 0.0), concentration::mixture_permittivity(rule, x, lo, hi)) << name;
    EXPECT_EQ(medium.func()(0.0, 0.9 * r), hi) << name;  // annulus: packed bed
  }
  const auto bubble = phantom_medium(Phantom(PhantomKind::kCentralBubble), r, lo, hi, ConcentrationModel::kSeries);
  EXPECT_EQ(bubble.func()(0.0, 0.0), lo);
}

TEST(UnitPhantoms, NormalisationIsTheCalibrationModulesEq33) {
  const int m = 66;
  const Eigen::VectorXd c_low = Eigen::VectorXd::LinSpaced(m, 1e-13, 2e-13);
  const Eigen::VectorXd c_high = c_low + Eigen::VectorXd::LinSpaced(m, 1e-14, 5e-14);
  const Eigen::MatrixXd c = Eigen::MatrixXd::Random(m, 5) * 1e-13 + c_low.replicate(1, 5);
  data::PlaneCalibration plane{"any", c_low, c_high, {}, {}};
  Eigen::MatrixXd expected = c;
  calibration::Normaliser(plane).apply(expected);
  EXPECT_EQ((normalised_capacitance(c, c_low, c_high) - expected).cwiseAbs().maxCoeff(), 0.0);
  // Bit-identical to the simulator's former own evaluation (C - C_L) * (1 / (C_H - C_L)).
  const Eigen::MatrixXd former =
      ((c.colwise() - c_low).array().colwise() * (c_high - c_low).array().inverse()).matrix();
  EXPECT_EQ((normalised_capacitance(c, c_low, c_high) - former).cwiseAbs().maxCoeff(), 0.0);
  Eigen::VectorXd bad = c_high;
  bad[4] = c_low[4];
  const std::string msg = error_of<DataError>([&] { normalised_capacitance(c, c_low, bad); });
  EXPECT_NE(msg.find("(1,6)"), std::string::npos) << msg;  // pair index 4 of 12 electrodes
}

TEST(UnitPhantoms, NormalisationAndNoise) {
  const int m = 66;
  const Eigen::VectorXd c_low = Eigen::VectorXd::LinSpaced(m, 1e-13, 2e-13);
  const Eigen::VectorXd c_high = c_low + Eigen::VectorXd::LinSpaced(m, 1e-14, 5e-14);
  Eigen::MatrixXd c(m, 3);
  c.col(0) = c_low;
  c.col(1) = c_high;
  c.col(2) = 0.5 * (c_low + c_high);
  const Eigen::MatrixXd cn = normalised_capacitance(c, c_low, c_high);
  EXPECT_LT(cn.col(0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((cn.col(1).array() - 1).abs().maxCoeff(), 1e-12);
  EXPECT_LT((cn.col(2).array() - 0.5).abs().maxCoeff(), 1e-12);
  EXPECT_THROW(normalised_capacitance(c, c_high, c_low), DataError);
  EXPECT_THROW(normalised_capacitance(c, c_low.head(10), c_high), DataError);

  // Noise: std = level in normalised units, per pair; seeded.
  const long frames = 4000;
  const Eigen::MatrixXd base = c_low.replicate(1, frames);
  EXPECT_EQ((add_noise(base, c_low, c_high, 0.0, 1) - base).cwiseAbs().maxCoeff(), 0.0);
  for (double level : {0.01, 0.05}) {
    const Eigen::MatrixXd z = normalised_capacitance(add_noise(base, c_low, c_high, level, 5), c_low, c_high);
    for (int pair : {0, 33, 65}) {
      const Eigen::ArrayXd row = z.row(pair).transpose().array();
      const double mean = row.mean();
      const double sd = std::sqrt((row - mean).square().sum() / (frames - 1));
      EXPECT_NEAR(sd / level, 1.0, 0.05) << "level " << level << " pair " << pair;
      EXPECT_NEAR(mean, 0.0, 4 * level / std::sqrt(frames)) << "level " << level << " pair " << pair;
    }
  }
  EXPECT_EQ((add_noise(base, c_low, c_high, 0.01, 9) - add_noise(base, c_low, c_high, 0.01, 9)).cwiseAbs().maxCoeff(),
            0.0);
  EXPECT_GT((add_noise(base, c_low, c_high, 0.01, 9) - add_noise(base, c_low, c_high, 0.01, 10)).cwiseAbs().maxCoeff(),
            0.0);
  EXPECT_THROW(add_noise(base, c_low, c_high, -0.01, 1), OptionError);
}

TEST(VerificationPhantoms, FdCapacitancesBatchAndReferences) {
  const auto& solver = coarse_solver();
  const double lo = 1.0, hi = pvc().full_permittivity();
  const auto ref = fd_reference(solver, lo, hi);
  // Stratified fill 0 / 1 is the empty / full sensor.
  auto p = default_parameters(PhantomKind::kStratified);
  p.fill_level = 0.0;
  const Phantom empty(PhantomKind::kStratified, p);
  p.fill_level = 1.0;
  const Phantom full(PhantomKind::kStratified, p);
  const Phantom bubble(PhantomKind::kCentralBubble);
  const Phantom core(PhantomKind::kCoreAnnulus);
  const Eigen::MatrixXd batch = fd_capacitances_batch(solver, {empty, full, bubble, core}, lo, hi);
  ASSERT_EQ(batch.rows(), pvc().pair_count());
  ASSERT_EQ(batch.cols(), 4);
  EXPECT_LT(((batch.col(0) - ref.c_low).array() / ref.c_low.array()).abs().maxCoeff(), 1e-10);
  EXPECT_LT(((batch.col(1) - ref.c_high).array() / ref.c_high.array()).abs().maxCoeff(), 1e-10);
  // The batch equals single solves.
  const Eigen::VectorXd single = fd_capacitances(solver, bubble, lo, hi);
  EXPECT_LT(((batch.col(2) - single).array() / single.array()).abs().maxCoeff(), 1e-10);
  // A capacitance is not monotone in the local permittivity (field-product sensitivity
  // is negative in places), so only the plane means are ordered: the central bubble
  // lies strictly between the empty and the full sensor.
  const Eigen::MatrixXd cn = normalised_capacitance(batch, ref.c_low, ref.c_high);
  EXPECT_GT(cn.col(2).mean(), 0.3);
  EXPECT_LT(cn.col(2).mean(), 0.99);
  // Mixing matters for the intermediate core value: series mixing (lower eps in the
  // core) gives a lower plane mean than parallel.
  const Eigen::VectorXd series = fd_capacitances(solver, core, lo, hi, ConcentrationModel::kSeries);
  const double cn_series = normalised_capacitance(series, ref.c_low, ref.c_high).mean();
  EXPECT_LT(cn_series, cn.col(3).mean() - 0.01);
  // Rotating a bubble by 180 deg (a symmetry of the 12-electrode sensor) maps pair
  // (a, b) onto (a + 6, b + 6): the FD capacitances follow the permutation.
  auto q = default_parameters(PhantomKind::kOffCentreBubble);
  const Phantom right(PhantomKind::kOffCentreBubble, q);
  q.centre_x = -q.centre_x;
  q.centre_y = -q.centre_y;
  const Phantom left(PhantomKind::kOffCentreBubble, q);
  const Eigen::MatrixXd lr = normalised_capacitance(fd_capacitances_batch(solver, {right, left}, lo, hi), ref.c_low,
                                                    ref.c_high);
  const auto pairs = pvc().pairs();
  double max_dev = 0.0;
  for (int m = 0; m < static_cast<int>(pairs.size()); ++m) {
    const int rotated = pvc().pair_index((pairs[m].first + 6) % 12, (pairs[m].second + 6) % 12);
    max_dev = std::max(max_dev, std::abs(lr(m, 0) - lr(rotated, 1)));
  }
  EXPECT_LT(max_dev, 2e-3);
  EXPECT_GT((lr.col(0) - lr.col(1)).cwiseAbs().maxCoeff(), 0.05);  // the pairs themselves differ
}

TEST(UnitPhantoms, CompareImagesMetrics) {
  const geometry::PixelGrid grid(pvc());
  const Phantom ph(PhantomKind::kOffCentreBubble);
  const Eigen::VectorXd t = truth_masked(ph, grid);
  const auto same = compare_images(t, t, grid);
  EXPECT_DOUBLE_EQ(same.relative_error, 0.0);
  EXPECT_NEAR(same.correlation, 1.0, 1e-12);
  EXPECT_NEAR(same.truth_centroid_x, 0.4, 0.01);
  EXPECT_NEAR(same.truth_centroid_y, 0.2, 0.01);
  EXPECT_DOUBLE_EQ(same.centroid_distance, 0.0);
  const Eigen::VectorXd flat = Eigen::VectorXd::Constant(t.size(), t.mean());
  EXPECT_NEAR(compare_images(flat, t, grid).relative_error, 1.0, 1e-12);
  // An affine image keeps correlation 1.
  EXPECT_NEAR(compare_images((0.5 * t.array() + 0.2).matrix(), t, grid).correlation, 1.0, 1e-12);
  EXPECT_THROW(compare_images(t.head(10), t, grid), DataError);
}
