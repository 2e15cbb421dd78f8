// The reference image ("prior") of the linear regularised methods.
#include <gtest/gtest.h>

#include "ect/reconstruct/reconstructor.hpp"
#include "synthetic.hpp"

using namespace ect::reconstruct;

namespace {
Eigen::MatrixXd row_normalised(Eigen::MatrixXd s) {
  for (Eigen::Index m = 0; m < s.rows(); ++m) s.row(m) /= s.row(m).sum();
  return s;
}
}  // namespace

TEST(InvariantPrior, CompiledLandweberFromLbpEqualsExplicitIteration) {
  const auto g = ect::reconstruct::testing::make_synthetic_sensor();
  const Eigen::MatrixXd s = g.s;
  Eigen::MatrixXd cn = Eigen::MatrixXd::Random(s.rows(), 3) * 0.5 + Eigen::MatrixXd::Constant(s.rows(), 3, 0.5);
  ReconstructionOptions o;
  o.method = Method::kLandweber;
  o.prior = StartImage::kLbp;
  o.iterations = 30;
  const Reconstructor r(s, o);
  Eigen::MatrixXd k;
  r.reconstruct(cn, k);
  // Explicit: K0 = D^-1 S^T Cn, K += L S^T (Cn - S K).
  const Eigen::VectorXd d = s.colwise().sum().transpose();
  Eigen::MatrixXd ke = d.cwiseInverse().asDiagonal() * (s.transpose() * cn);
  for (int i = 0; i < o.iterations; ++i) ke += r.relaxation() * s.transpose() * (cn - s * ke);
  EXPECT_LT((k - ke).cwiseAbs().maxCoeff(), 1e-9 * ke.cwiseAbs().maxCoeff());
}

TEST(InvariantPrior, UniformBedsAreExactWithRowNormalisedS) {
  const auto g = ect::reconstruct::testing::make_synthetic_sensor();
  const Eigen::MatrixXd s = row_normalised(g.s);
  for (Method m : {Method::kLandweber, Method::kTikhonov}) {
    for (StartImage prior : {StartImage::kZero, StartImage::kLbp}) {
      ReconstructionOptions o;
      o.method = m;
      o.prior = prior;
      const Reconstructor r(s, o);
      Eigen::MatrixXd cn(s.rows(), 2);
      cn.col(0).setOnes();
      cn.col(1).setConstant(0.5);
      Eigen::MatrixXd k;
      r.reconstruct(cn, k);
      const double dev = std::max((k.col(0).array() - 1).abs().maxCoeff(), (k.col(1).array() - 0.5).abs().maxCoeff());
      if (prior == StartImage::kLbp) {
        EXPECT_LT(dev, 1e-9) << to_string(m);
      } else {
        EXPECT_GT(dev, 1e-3) << to_string(m) << ": the textbook form does not reproduce a uniform bed";
      }
    }
  }
}
