// Known-answer tests of the reconstruction chain on FD-simulated phantoms:
// FD capacitances (full solver, never S*K) -> eq. 3.3 normalisation -> reconstruction
// -> image metrics against the phantom's ground truth (docs/phantoms.md).
//
// The bounds below were set from MEASURED values (table in docs/phantoms.md,
// regenerated with ECT_PHANTOM_TABLE=<file> test_pipeline --gtest_filter='KnownAnswerPhantoms*'):
// per (contrast, phantom, method), with the worse of the 0 % and 1 % noise cases,
//   max_error       = 1.2 x measured relative error ||K - T|| / ||T - mean T||, rounded up,
//   min_correlation = measured - 0.2 x (1 - measured), rounded down, at least 0,
//   max_residual    = 1.2 x measured ||S K - Cn|| / ||Cn||, rounded up.
// Options: ReconstructionOptions defaults except the method, and for ilbp a relative gain
// 0.9 (the default absolute gain 1 exceeds this S's stability limit; known_answer_world.cpp).
// The bounds depend on S and the reconstructors: regenerate them when those change.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "ect/reconstruct/reconstructor.hpp"
#include "known_answer_world.hpp"

using namespace ect;
using ect::known_answer::world;
using reconstruct::Method;

namespace {

struct Bound {
  const char* contrast;
  const char* phantom;
  const char* method;
  double max_error;
  double min_correlation;
  double max_residual;
};

// clang-format off
constexpr Bound kBounds[] = {
// BEGIN MEASURED BOUNDS
    {"lldpe", "central-bubble", "lbp", 0.91, 0.65, 0.168},
    {"lldpe", "off-centre-bubble", "lbp", 0.93, 0.57, 0.120},
    {"lldpe", "two-bubbles", "lbp", 1.03, 0.42, 0.123},
    {"lldpe", "core-annulus", "lbp", 0.74, 0.80, 0.144},
    {"lldpe", "stratified-0.25", "lbp", 0.57, 0.86, 0.356},
    {"lldpe", "stratified-0.50", "lbp", 0.58, 0.86, 0.262},
    {"lldpe", "stratified-0.75", "lbp", 0.75, 0.80, 0.204},
    {"lldpe", "wall-bubble", "lbp", 1.15, 0.56, 0.118},
    {"lldpe", "many-bubbles", "lbp", 1.20, 0.08, 0.090},
    {"lldpe", "random-smooth", "lbp", 0.84, 0.71, 0.268},
    {"lldpe", "central-bubble", "ilbp", 0.46, 0.92, 0.027},
    {"lldpe", "off-centre-bubble", "ilbp", 0.48, 0.91, 0.023},
    {"lldpe", "two-bubbles", "ilbp", 0.58, 0.86, 0.025},
    {"lldpe", "core-annulus", "ilbp", 0.44, 0.92, 0.016},
    {"lldpe", "stratified-0.25", "ilbp", 0.46, 0.91, 0.092},
    {"lldpe", "stratified-0.50", "ilbp", 0.50, 0.89, 0.085},
    {"lldpe", "stratified-0.75", "ilbp", 0.59, 0.85, 0.055},
    {"lldpe", "wall-bubble", "ilbp", 0.66, 0.83, 0.011},
    {"lldpe", "many-bubbles", "ilbp", 1.16, 0.17, 0.011},
    {"lldpe", "random-smooth", "ilbp", 0.35, 0.95, 0.021},
    {"lldpe", "central-bubble", "tikhonov", 0.93, 0.71, 0.033},
    {"lldpe", "off-centre-bubble", "tikhonov", 1.14, 0.60, 0.030},
    {"lldpe", "two-bubbles", "tikhonov", 1.10, 0.53, 0.035},
    {"lldpe", "core-annulus", "tikhonov", 0.95, 0.68, 0.030},
    {"lldpe", "stratified-0.25", "tikhonov", 0.64, 0.82, 0.049},
    {"lldpe", "stratified-0.50", "tikhonov", 0.67, 0.82, 0.042},
    {"lldpe", "stratified-0.75", "tikhonov", 0.81, 0.77, 0.030},
    {"lldpe", "wall-bubble", "tikhonov", 2.03, 0.30, 0.024},
    {"lldpe", "many-bubbles", "tikhonov", 1.53, 0.00, 0.024},
    {"lldpe", "random-smooth", "tikhonov", 0.71, 0.81, 0.032},
    {"lldpe", "central-bubble", "landweber", 0.95, 0.70, 0.021},
    {"lldpe", "off-centre-bubble", "landweber", 1.16, 0.59, 0.021},
    {"lldpe", "two-bubbles", "landweber", 1.12, 0.51, 0.030},
    {"lldpe", "core-annulus", "landweber", 0.95, 0.68, 0.017},
    {"lldpe", "stratified-0.25", "landweber", 0.65, 0.82, 0.040},
    {"lldpe", "stratified-0.50", "landweber", 0.68, 0.81, 0.033},
    {"lldpe", "stratified-0.75", "landweber", 0.81, 0.77, 0.021},
    {"lldpe", "wall-bubble", "landweber", 2.03, 0.29, 0.011},
    {"lldpe", "many-bubbles", "landweber", 1.53, 0.00, 0.011},
    {"lldpe", "random-smooth", "landweber", 0.71, 0.81, 0.023},
    {"lldpe", "central-bubble", "projected-landweber", 0.46, 0.92, 0.031},
    {"lldpe", "off-centre-bubble", "projected-landweber", 0.50, 0.90, 0.026},
    {"lldpe", "two-bubbles", "projected-landweber", 0.63, 0.83, 0.031},
    {"lldpe", "core-annulus", "projected-landweber", 0.44, 0.92, 0.018},
    {"lldpe", "stratified-0.25", "projected-landweber", 0.44, 0.92, 0.093},
    {"lldpe", "stratified-0.50", "projected-landweber", 0.47, 0.91, 0.083},
    {"lldpe", "stratified-0.75", "projected-landweber", 0.54, 0.88, 0.052},
    {"lldpe", "wall-bubble", "projected-landweber", 0.70, 0.79, 0.012},
    {"lldpe", "many-bubbles", "projected-landweber", 1.17, 0.15, 0.012},
    {"lldpe", "random-smooth", "projected-landweber", 0.40, 0.93, 0.023},
    {"glass", "central-bubble", "lbp", 0.90, 0.64, 0.257},
    {"glass", "off-centre-bubble", "lbp", 0.91, 0.60, 0.204},
    {"glass", "core-annulus", "lbp", 0.71, 0.80, 0.223},
    {"glass", "stratified-0.50", "lbp", 0.63, 0.84, 0.390},
    {"glass", "central-bubble", "ilbp", 0.77, 0.82, 0.043},
    {"glass", "off-centre-bubble", "ilbp", 0.81, 0.81, 0.031},
    {"glass", "core-annulus", "ilbp", 0.63, 0.86, 0.018},
    {"glass", "stratified-0.50", "ilbp", 0.86, 0.70, 0.214},
    {"glass", "central-bubble", "tikhonov", 1.03, 0.72, 0.041},
    {"glass", "off-centre-bubble", "tikhonov", 1.24, 0.61, 0.037},
    {"glass", "core-annulus", "tikhonov", 1.02, 0.66, 0.036},
    {"glass", "stratified-0.50", "tikhonov", 1.00, 0.66, 0.075},
    {"glass", "central-bubble", "landweber", 1.06, 0.71, 0.025},
    {"glass", "off-centre-bubble", "landweber", 1.27, 0.59, 0.026},
    {"glass", "core-annulus", "landweber", 1.03, 0.66, 0.020},
    {"glass", "stratified-0.50", "landweber", 1.05, 0.64, 0.065},
    {"glass", "central-bubble", "projected-landweber", 0.68, 0.85, 0.048},
    {"glass", "off-centre-bubble", "projected-landweber", 0.74, 0.83, 0.035},
    {"glass", "core-annulus", "projected-landweber", 0.59, 0.87, 0.019},
    {"glass", "stratified-0.50", "projected-landweber", 0.78, 0.75, 0.192},
// END MEASURED BOUNDS
};
// clang-format on

// Gas centroid of the off-centre bubble: distance to the truth's centroid [units of R]
// per (contrast, method); measured x 1.2 rounded up, at least 0.02 R (a third of a pixel).
struct CentroidBound {
  const char* contrast;
  const char* method;
  double max_distance;
};
constexpr CentroidBound kCentroidBounds[] = {
// BEGIN MEASURED CENTROID BOUNDS
    {"lldpe", "lbp", 0.16},
    {"lldpe", "ilbp", 0.02},
    {"lldpe", "tikhonov", 0.22},
    {"lldpe", "landweber", 0.22},
    {"lldpe", "projected-landweber", 0.02},
    {"glass", "lbp", 0.12},
    {"glass", "ilbp", 0.03},
    {"glass", "tikhonov", 0.23},
    {"glass", "landweber", 0.24},
    {"glass", "projected-landweber", 0.07},
// END MEASURED CENTROID BOUNDS
};

const Bound* find_bound(const std::string& contrast, const std::string& phantom, const std::string& method) {
  for (const auto& b : kBounds)
    if (contrast == b.contrast && phantom == b.phantom && method == b.method) return &b;
  return nullptr;
}

}  // namespace

TEST(KnownAnswerPhantoms, EveryCaseWithinRecordedBounds) {
  const auto& w = world();
  // 10 LLDPE phantoms + 4 glass, 2 noise levels, 5 methods.
  ASSERT_EQ(w.results.size(), (10u + 4u) * 2u * 5u);
  for (const auto& r : w.results) {
    const std::string method = reconstruct::to_string(r.method);
    SCOPED_TRACE(r.contrast + " noise " + std::to_string(r.noise) + " " + r.phantom + " " + method);
    const Bound* b = find_bound(r.contrast, r.phantom, method);
    ASSERT_NE(b, nullptr) << "no recorded bound";
    EXPECT_LT(r.metrics.relative_error, b->max_error);
    EXPECT_GT(r.metrics.correlation, b->min_correlation);
    EXPECT_LT(r.residual, b->max_residual);
  }
}

// ilbp and projected Landweber fit the data under the [0, 1] constraint and beat the
// normalised LBP on every LLDPE phantom. With glass contrast the linear model is worse;
// they still win on the bubbles and the core-annulus but NOT on stratified-0.50
// (measured 0.709 / 0.646 against LBP 0.518 without noise), which is excluded and documented.
TEST(KnownAnswerPhantoms, ConstrainedIterativeMethodsBeatLbp) {
  const auto& w = world();
  for (const auto& c : w.contrasts)
    for (double noise : w.noise_levels)
      for (int j : c.phantoms) {
        const std::string& ph = w.suite[j].name();
        if (c.name == "glass" && ph == "stratified-0.50") continue;
        SCOPED_TRACE(c.name + " noise " + std::to_string(noise) + " " + ph);
        const double lbp = w.result(c.name, noise, ph, Method::kLbp).metrics.relative_error;
        EXPECT_LT(w.result(c.name, noise, ph, Method::kIlbp).metrics.relative_error, lbp);
        EXPECT_LT(w.result(c.name, noise, ph, Method::kProjectedLandweber).metrics.relative_error, lbp);
      }
}

// SVD-Landweber (50 iterations, relative relaxation 0.5) always fits the data better
// than LBP (lower residual), but its unconstrained image beats LBP's only on the random
// smooth field (LLDPE; measured error 0.580 vs 0.693 without noise). On the sharp phantoms its ringing and
// out-of-range values cost more than the sharper shape gains, and it does not even
// reproduce a uniform bed (test_reconstruct_run.cpp); table in docs/phantoms.md.
TEST(KnownAnswerPhantoms, LandweberFitsDataBetterThanLbp) {
  const auto& w = world();
  for (const auto& c : w.contrasts)
    for (double noise : w.noise_levels)
      for (int j : c.phantoms) {
        const std::string& ph = w.suite[j].name();
        SCOPED_TRACE(c.name + " noise " + std::to_string(noise) + " " + ph);
        EXPECT_LT(w.result(c.name, noise, ph, Method::kLandweber).residual,
                  w.result(c.name, noise, ph, Method::kLbp).residual);
      }
  for (double noise : w.noise_levels) {
    SCOPED_TRACE("random-smooth noise " + std::to_string(noise));
    EXPECT_LT(w.result("lldpe", noise, "random-smooth", Method::kLandweber).metrics.relative_error,
              w.result("lldpe", noise, "random-smooth", Method::kLbp).metrics.relative_error);
  }
}

TEST(KnownAnswerPhantoms, OffCentreBubbleCentroid) {
  const auto& w = world();
  const int j = w.phantom_index("off-centre-bubble");
  const auto& disc = w.suite[j].discs().at(0);
  for (const auto& b : kCentroidBounds)
    for (double noise : w.noise_levels) {
      const auto method = reconstruct::method_from_string(b.method);
      const auto& m = w.result(b.contrast, noise, "off-centre-bubble", method).metrics;
      SCOPED_TRACE(std::string(b.contrast) + " " + b.method + " noise " + std::to_string(noise));
      // The truth's centroid is the disc centre up to the pixelation.
      EXPECT_NEAR(m.truth_centroid_x, disc.x, 0.01);
      EXPECT_NEAR(m.truth_centroid_y, disc.y, 0.01);
      EXPECT_LT(m.centroid_distance, b.max_distance);
      // The reconstructed gas sits on the bubble's side of the pipe.
      EXPECT_GT(m.gas_centroid_x * disc.x + m.gas_centroid_y * disc.y, 0.0);
    }
}

// A block of frames gives, column by column, what frame-by-frame calls give.
TEST(KnownAnswerPhantoms, BatchedEqualsFrameByFrame) {
  const auto& w = world();
  const auto& c = w.contrasts[0];
  const Eigen::MatrixXd& cn = w.cn[0][1];  // LLDPE, 1 % noise, all phantoms
  for (auto method : w.methods) {
    SCOPED_TRACE(reconstruct::to_string(method));
    const reconstruct::Reconstructor rec(c.s, known_answer::known_answer_options(method));
    Eigen::MatrixXd block, single;
    rec.reconstruct(cn, block);
    ASSERT_EQ(block.cols(), cn.cols());
    for (Eigen::Index f = 0; f < cn.cols(); ++f) {
      rec.reconstruct(cn.col(f), single);
      EXPECT_LT((block.col(f) - single.col(0)).cwiseAbs().maxCoeff(), 1e-10) << "frame " << f;
    }
  }
}

// The FD references are the sensitivity's standing capacitances, and a phantom that is
// all packed bed (stratified, fill 1) or all gas (fill 0) normalises to 1 or 0.
TEST(KnownAnswerPhantoms, UniformPhantomsNormaliseToZeroAndOne) {
  const auto& w = world();
  const auto& c = w.contrasts[0];
  auto p = sim::default_parameters(sim::PhantomKind::kStratified);
  p.fill_level = 1.0;
  const sim::Phantom full(sim::PhantomKind::kStratified, p);
  p.fill_level = 0.0;
  const sim::Phantom empty(sim::PhantomKind::kStratified, p);
  const Eigen::MatrixXd cap = sim::fd_capacitances_batch(w.solver, {empty, full}, c.eps_low, c.eps_high);
  const Eigen::MatrixXd cn = sim::normalised_capacitance(cap, c.c_low, c.c_high);
  EXPECT_LT(cn.col(0).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((cn.col(1).array() - 1.0).abs().maxCoeff(), 1e-9);
}
