#include <gtest/gtest.h>
#include <iostream>
#include "ect/reconstruct/reconstructor.hpp"
#include "study_fixtures.hpp"
using namespace ect;
namespace rc = ect::reconstruct;
TEST(UnitScratch, Explore) {
  const auto& sensor = study_test::pvc();
  const geometry::PixelGrid grid(sensor);
  std::vector<sim::Phantom> ph = {sim::Phantom(sim::PhantomKind::kCentralBubble), sim::Phantom(sim::PhantomKind::kTwoBubbles)};
  double ds = 2.3e-3, ss = 2.3e-3;
    forward::MeshOptions md; md.spacing_m = ds; forward::MeshOptions ms; ms.spacing_m = ss;
    const forward::ForwardSolver dsol(sensor, md);
    const forward::ForwardSolver ssol(sensor, ms);
    const auto S0 = pipeline::masked_sensitivity(sensitivity::build_sensitivity(ssol));
    Eigen::MatrixXd S1 = (S0.rowwise().sum().cwiseInverse()).asDiagonal() * S0;
    for (double eh : {1.75}) for (int v = 0; v < 2; ++v) {
      const Eigen::MatrixXd& S = v ? S1 : S0;
      auto ref = sim::fd_reference(dsol, 1.0, eh);
      auto c = sim::fd_capacitances_batch(dsol, ph, 1.0, eh);
      auto cn = sim::normalised_capacitance(c, ref.c_low, ref.c_high);
      for (auto m : {rc::Method::kLbp, rc::Method::kLandweber, rc::Method::kTikhonov}) for (int n : {10, 100, 1000}) {
        if (m != rc::Method::kLandweber && n != 10) continue;
        rc::ReconstructionOptions o; o.method = m; o.iterations = n;
        rc::Reconstructor r(S, o); Eigen::MatrixXd k; r.reconstruct(cn, k);
        std::cout << (v ? "rowsum " : "fieldprod ") << " eps " << eh << " " << rc::to_string(m) << " N=" << n;
        for (int j = 0; j < 2; ++j) {
          auto t = sim::truth_masked(ph[j], grid);
          auto mm = sim::compare_images(k.col(j), t, grid);
          Eigen::VectorXd kt = k.col(j).cwiseMax(0.0).cwiseMin(1.0);
          auto mt = sim::compare_images(kt, t, grid);
          std::cout << "  e=" << mm.relative_error << " etr=" << mt.relative_error << " res=" << (S*t - cn.col(j)).norm();
        }
        std::cout << "\n";
      }
    }
}
