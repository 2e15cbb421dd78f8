// Comparison measures (libect/include/ect/metrics/metrics.hpp): known answers of the
// image error, the correlation and the three PDF distances, and refused inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ect/core/error.hpp"
#include "ect/metrics/metrics.hpp"

using namespace ect;
using namespace ect::metrics;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

// Unit mass in bin k of n bins.
Eigen::VectorXd delta(Eigen::Index n, Eigen::Index k) {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n);
  p[k] = 1.0;
  return p;
}

}  // namespace

// --- Image error and correlation ------------------------------------------------------

TEST(KnownAnswerImageError, ExactFlatAndScaledImages) {
  const auto t = vec({0.0, 1.0, 1.0, 0.0, 0.5, 1.0});
  EXPECT_EQ(relative_image_error(t, t), 0.0);
  // The flat image mean(T) is the reference: e = 1.
  EXPECT_NEAR(relative_image_error(Eigen::VectorXd::Constant(t.size(), t.mean()), t), 1.0, 1e-15);
  // K = T + d (T - mean T): e = |d|.
  const Eigen::VectorXd k = (t.array() + 0.3 * (t.array() - t.mean())).matrix();
  EXPECT_NEAR(relative_image_error(k, t), 0.3, 1e-15);
  // Hand value: T = (0, 1), K = (0.5, 0.5): ||K - T|| = sqrt(0.5), ||T - mean|| = sqrt(0.5).
  EXPECT_NEAR(relative_image_error(vec({0.5, 0.5}), vec({0.0, 1.0})), 1.0, 1e-15);
  // Independent of an offset of truth and image together.
  EXPECT_NEAR(relative_image_error((k.array() + 7.0).matrix(), (t.array() + 7.0).matrix()), 0.3, 1e-14);
}

TEST(KnownAnswerCorrelation, AffineAndAntiCorrelatedImages) {
  const auto a = vec({0.1, 0.9, 0.4, 0.7, 0.2});
  EXPECT_NEAR(correlation(a, a), 1.0, 1e-15);
  EXPECT_NEAR(correlation((2.5 * a.array() - 3.0).matrix(), a), 1.0, 1e-15);
  EXPECT_NEAR(correlation((-a.array() + 1.0).matrix(), a), -1.0, 1e-15);
  // Hand value: a = (1, 2, 3), b = (1, 3, 2): da = (-1, 0, 1), db = (-1, 1, 0), r = 1 / sqrt(2 * 2).
  EXPECT_NEAR(correlation(vec({1, 2, 3}), vec({1, 3, 2})), 0.5, 1e-15);
  // A flat image has no correlation: NaN, not an exception.
  EXPECT_TRUE(std::isnan(correlation(Eigen::VectorXd::Constant(5, 0.3), a)));
}

TEST(BadInputImageMetrics, SizesNonFiniteAndConstantTruthAreRefused) {
  const auto t = vec({0.0, 1.0, 0.5});
  EXPECT_THROW(relative_image_error(vec({0.0, 1.0}), t), DataError);
  EXPECT_THROW(relative_image_error(Eigen::VectorXd(), Eigen::VectorXd()), DataError);
  EXPECT_THROW(relative_image_error(vec({0.0, kNaN, 1.0}), t), DataError);
  EXPECT_THROW(relative_image_error(t, vec({0.5, 0.5, 0.5})), DataError);
  EXPECT_THROW(correlation(vec({0.0, 1.0}), t), DataError);
  EXPECT_THROW(correlation(t, vec({0.0, std::numeric_limits<double>::infinity(), 1.0})), DataError);
}

// --- PDF distances --------------------------------------------------------------------

TEST(KnownAnswerPdfDistance, IdenticalPdfsAreAtZero) {
  const auto p = vec({0.1, 0.2, 0.3, 0.4});
  EXPECT_EQ(pdf_l1(p, p), 0.0);
  EXPECT_EQ(pdf_hellinger(p, p), 0.0);
  EXPECT_EQ(pdf_wasserstein1(p, p, 0.01), 0.0);
}

TEST(KnownAnswerPdfDistance, DisjointPdfsAreAtTheMaximum) {
  const auto p = vec({0.5, 0.5, 0.0, 0.0}), q = vec({0.0, 0.0, 0.25, 0.75});
  EXPECT_NEAR(pdf_l1(p, q), 2.0, 1e-15);
  EXPECT_NEAR(pdf_hellinger(p, q), 1.0, 1e-15);
  // Cumulative P - Q over the three inner bin edges: 0.5, 1, 0.75.
  EXPECT_NEAR(pdf_wasserstein1(p, q, 0.1), 0.1 * (0.5 + 1.0 + 0.75), 1e-15);
}

TEST(KnownAnswerPdfDistance, ShiftedDeltaMovesByTheShift) {
  const double w = 0.02;
  for (Eigen::Index s : {1, 3, 7}) {
    const auto p = delta(10, 2), q = delta(10, 2 + s);
    EXPECT_NEAR(pdf_wasserstein1(p, q, w), static_cast<double>(s) * w, 1e-15) << s;
    EXPECT_NEAR(pdf_wasserstein1(q, p, w), static_cast<double>(s) * w, 1e-15) << s;
    // L1 and Hellinger do not see how far the mass moved.
    EXPECT_EQ(pdf_l1(p, q), 2.0) << s;
    EXPECT_EQ(pdf_hellinger(p, q), 1.0) << s;
  }
}

TEST(KnownAnswerPdfDistance, HandValuesOfPartialOverlap) {
  // p = (1/2, 1/2, 0), q = (0, 1/2, 1/2): L1 = 1, H^2 = 1 - 1/2, W1 = w (half the mass moves 2 bins).
  const auto p = vec({0.5, 0.5, 0.0}), q = vec({0.0, 0.5, 0.5});
  EXPECT_NEAR(pdf_l1(p, q), 1.0, 1e-15);
  EXPECT_NEAR(pdf_hellinger(p, q), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(pdf_wasserstein1(p, q, 0.05), 0.05, 1e-15);
  // L1 is homogeneous: densities (mass / w) times w give the L1 of the masses.
  EXPECT_NEAR(pdf_l1(p / 0.05, q / 0.05) * 0.05, 1.0, 1e-14);
}

TEST(BadInputPdfDistance, SizeMismatchNegativeMassAndUnnormalisedAreRefused) {
  const auto p = vec({0.5, 0.5}), q = vec({0.2, 0.3, 0.5});
  EXPECT_THROW(pdf_l1(p, q), DataError);
  EXPECT_THROW(pdf_hellinger(p, q), DataError);
  EXPECT_THROW(pdf_wasserstein1(p, q, 0.01), DataError);
  const auto neg = vec({1.2, -0.2});
  EXPECT_THROW(pdf_l1(neg, p), DataError);
  EXPECT_THROW(pdf_hellinger(p, neg), DataError);
  EXPECT_THROW(pdf_wasserstein1(neg, p, 0.01), DataError);
  EXPECT_THROW(pdf_l1(vec({kNaN, 1.0}), p), DataError);
  // L1 accepts sub-normalised PDFs; Hellinger and Wasserstein need unit mass.
  EXPECT_NEAR(pdf_l1(vec({0.5, 0.0}), p), 0.5, 1e-15);
  EXPECT_THROW(pdf_hellinger(vec({0.5, 0.0}), p), DataError);
  EXPECT_THROW(pdf_wasserstein1(vec({0.5, 0.0}), p, 0.01), DataError);
  EXPECT_THROW(pdf_wasserstein1(p, p, 0.0), OptionError);
  EXPECT_THROW(pdf_wasserstein1(p, p, kNaN), OptionError);
  try {
    pdf_l1(neg, p);
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("p[1] = -0.2"), std::string::npos) << e.what();
  }
}

TEST(KnownAnswerSamplePdfs, BinsAtMultiplesOfTheWidthAndUnitMass) {
  // Bin width 0.02: 0.41 and 0.43 are bins 20 and 21; 0.95, 0.97 bins 47, 48; b in bins 5..8.
  const auto a = vec({0.41, 0.43, 0.95, 0.97}), b = vec({0.11, 0.13, 0.15, 0.17, kNaN});
  const auto s = sample_pdfs(a, b, 0.02);
  EXPECT_EQ(s.first_bin, 5);
  ASSERT_EQ(s.p.size(), 48 - 5 + 1);
  EXPECT_NEAR(s.p.sum(), 1.0, 1e-15);
  EXPECT_NEAR(s.q.sum(), 1.0, 1e-15);  // the NaN is ignored
  EXPECT_EQ(s.p[20 - 5], 0.25);
  EXPECT_EQ(s.q[0], 0.25);
  EXPECT_EQ(pdf_l1(s.p, s.q), 2.0);
  const auto same = sample_pdfs(a, a, 0.02);
  EXPECT_EQ(pdf_l1(same.p, same.q), 0.0);
  // Negative values fall in negative bins (floor, not truncation).
  EXPECT_EQ(sample_pdfs(vec({-0.01}), vec({0.01}), 0.02).first_bin, -1);
}

TEST(BadInputSamplePdfs, EmptySampleAndBadWidthAreRefused) {
  const auto a = vec({0.1, 0.2});
  EXPECT_THROW(sample_pdfs(a, vec({kNaN}), 0.02), DataError);
  EXPECT_THROW(sample_pdfs(Eigen::VectorXd(), a, 0.02), DataError);
  EXPECT_THROW(sample_pdfs(a, a, 0.0), OptionError);
  EXPECT_THROW(sample_pdfs(a, a, -1.0), OptionError);
  // A runaway value would need 10^10 bins.
  EXPECT_THROW(sample_pdfs(a, vec({1e8}), 0.01), DataError);
}
