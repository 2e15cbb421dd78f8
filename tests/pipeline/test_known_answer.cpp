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
    {"lldpe", "central-bubble", "lbp", 0.91, 0.65, 0.168},
    {"lldpe", "off-centre-bubble", "lbp", 0.93, 0.57, 0.120},
    {"lldpe", "two-bubbles", "lbp", 1.03, 0.42, 0.125},
    {"lldpe", "core-annulus", "lbp", 0.74, 0.80, 0.155},
    {"lldpe", "stratified-0.25", "lbp", 0.57, 0.86, 0.343},
    {"lldpe", "stratified-0.50", "lbp", 0.58, 0.86, 0.242},
    {"lldpe", "stratified-0.75", "lbp", 0.75, 0.80, 0.186},
    {"lldpe", "wall-bubble", "lbp", 1.15, 0.56, 0.111},
    {"lldpe", "many-bubbles", "lbp", 1.20, 0.08, 0.093},
    {"lldpe", "random-smooth", "lbp", 0.84, 0.71, 0.250},
    {"lldpe", "central-bubble", "ilbp", 0.42, 0.93, 0.031},
    {"lldpe", "off-centre-bubble", "ilbp", 0.43, 0.92, 0.027},
    {"lldpe", "two-bubbles", "ilbp", 0.52, 0.89, 0.030},
    {"lldpe", "core-annulus", "ilbp", 0.38, 0.94, 0.026},
    {"lldpe", "stratified-0.25", "ilbp", 0.46, 0.91, 0.112},
    {"lldpe", "stratified-0.50", "ilbp", 0.48, 0.90, 0.097},
    {"lldpe", "stratified-0.75", "ilbp", 0.55, 0.87, 0.061},
    {"lldpe", "wall-bubble", "ilbp", 0.47, 0.90, 0.016},
    {"lldpe", "many-bubbles", "ilbp", 1.15, 0.20, 0.018},
    {"lldpe", "random-smooth", "ilbp", 0.34, 0.95, 0.021},
    {"lldpe", "central-bubble", "tikhonov", 0.84, 0.75, 0.032},
    {"lldpe", "off-centre-bubble", "tikhonov", 1.03, 0.65, 0.027},
    {"lldpe", "two-bubbles", "tikhonov", 1.01, 0.59, 0.032},
    {"lldpe", "core-annulus", "tikhonov", 0.87, 0.72, 0.027},
    {"lldpe", "stratified-0.25", "tikhonov", 0.63, 0.83, 0.045},
    {"lldpe", "stratified-0.50", "tikhonov", 0.65, 0.83, 0.041},
    {"lldpe", "stratified-0.75", "tikhonov", 0.76, 0.79, 0.028},
    {"lldpe", "wall-bubble", "tikhonov", 1.76, 0.37, 0.022},
    {"lldpe", "many-bubbles", "tikhonov", 1.44, 0.00, 0.022},
    {"lldpe", "random-smooth", "tikhonov", 0.63, 0.85, 0.030},
    {"lldpe", "central-bubble", "landweber", 0.85, 0.74, 0.023},
    {"lldpe", "off-centre-bubble", "landweber", 1.04, 0.64, 0.018},
    {"lldpe", "two-bubbles", "landweber", 1.03, 0.57, 0.026},
    {"lldpe", "core-annulus", "landweber", 0.87, 0.73, 0.014},
    {"lldpe", "stratified-0.25", "landweber", 0.64, 0.82, 0.036},
    {"lldpe", "stratified-0.50", "landweber", 0.66, 0.82, 0.034},
    {"lldpe", "stratified-0.75", "landweber", 0.76, 0.79, 0.020},
    {"lldpe", "wall-bubble", "landweber", 1.76, 0.36, 0.010},
    {"lldpe", "many-bubbles", "landweber", 1.44, 0.00, 0.011},
    {"lldpe", "random-smooth", "landweber", 0.64, 0.84, 0.023},
    {"lldpe", "central-bubble", "projected-landweber", 0.44, 0.92, 0.033},
    {"lldpe", "off-centre-bubble", "projected-landweber", 0.46, 0.91, 0.029},
    {"lldpe", "two-bubbles", "projected-landweber", 0.59, 0.85, 0.034},
    {"lldpe", "core-annulus", "projected-landweber", 0.41, 0.93, 0.027},
    {"lldpe", "stratified-0.25", "projected-landweber", 0.44, 0.92, 0.111},
    {"lldpe", "stratified-0.50", "projected-landweber", 0.44, 0.92, 0.095},
    {"lldpe", "stratified-0.75", "projected-landweber", 0.51, 0.89, 0.059},
    {"lldpe", "wall-bubble", "projected-landweber", 0.57, 0.86, 0.018},
    {"lldpe", "many-bubbles", "projected-landweber", 1.15, 0.18, 0.020},
    {"lldpe", "random-smooth", "projected-landweber", 0.39, 0.93, 0.023},
    {"glass", "central-bubble", "lbp", 0.90, 0.64, 0.215},
    {"glass", "off-centre-bubble", "lbp", 0.91, 0.60, 0.162},
    {"glass", "core-annulus", "lbp", 0.71, 0.80, 0.173},
    {"glass", "stratified-0.50", "lbp", 0.63, 0.84, 0.352},
    {"glass", "central-bubble", "ilbp", 0.70, 0.85, 0.042},
    {"glass", "off-centre-bubble", "ilbp", 0.71, 0.85, 0.029},
    {"glass", "core-annulus", "ilbp", 0.55, 0.89, 0.016},
    {"glass", "stratified-0.50", "ilbp", 0.84, 0.71, 0.223},
    {"glass", "central-bubble", "tikhonov", 0.93, 0.77, 0.037},
    {"glass", "off-centre-bubble", "tikhonov", 1.11, 0.67, 0.032},
    {"glass", "core-annulus", "tikhonov", 0.91, 0.71, 0.030},
    {"glass", "stratified-0.50", "tikhonov", 1.01, 0.66, 0.073},
    {"glass", "central-bubble", "landweber", 0.96, 0.75, 0.026},
    {"glass", "off-centre-bubble", "landweber", 1.13, 0.66, 0.023},
    {"glass", "core-annulus", "landweber", 0.92, 0.71, 0.016},
    {"glass", "stratified-0.50", "landweber", 1.07, 0.64, 0.064},
    {"glass", "central-bubble", "projected-landweber", 0.64, 0.87, 0.046},
    {"glass", "off-centre-bubble", "projected-landweber", 0.67, 0.85, 0.032},
    {"glass", "core-annulus", "projected-landweber", 0.54, 0.89, 0.018},
    {"glass", "stratified-0.50", "projected-landweber", 0.78, 0.75, 0.197},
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
    {"lldpe", "lbp", 0.16},  {"lldpe", "ilbp", 0.02},      {"lldpe", "tikhonov", 0.12},
    {"lldpe", "landweber", 0.12}, {"lldpe", "projected-landweber", 0.02},
    {"glass", "lbp", 0.12},  {"glass", "ilbp", 0.03},      {"glass", "tikhonov", 0.19},
    {"glass", "landweber", 0.20}, {"glass", "projected-landweber", 0.02},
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
// (measured 0.696 / 0.640 against LBP 0.518), which is excluded and documented.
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
// than LBP (lower residual), but its unconstrained image is better than LBP's only for
// the central bubble and the random smooth field (LLDPE contrast; measured errors
// 0.706 vs 0.754 and 0.515 vs 0.694); on the others its ringing and out-of-range values
// cost more than the sharper shape gains (table in docs/phantoms.md).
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
  for (double noise : w.noise_levels)
    for (const char* ph : {"central-bubble", "random-smooth"}) {
      SCOPED_TRACE(std::string(ph) + " noise " + std::to_string(noise));
      EXPECT_LT(w.result("lldpe", noise, ph, Method::kLandweber).metrics.relative_error,
                w.result("lldpe", noise, ph, Method::kLbp).metrics.relative_error);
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
