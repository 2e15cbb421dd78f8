#pragma once
// Shared, lazily built state of the pipeline known-answer tests: the pvc300-12e
// sensor, a coarse FD solver and its sensitivity matrix (built ONCE per test
// binary), the standard phantom suite, FD capacitances of every phantom and the
// reconstructions of every (contrast, noise, phantom, method) case.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ect/forward/solver.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/reconstruct/reconstructor.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "ect/sim/phantoms.hpp"
#include "support/support.hpp"

namespace ect::known_answer {

using ect::test::source_path;

// FD mesh spacing of the known-answer tests [m] (coarse, to keep the suite fast).
inline constexpr double kKnownAnswerSpacing = 4.5e-3;
inline constexpr double kGlassPackedBed = 4.0;  // glass beads 6.0 at packing 0.6 in gas 1.0
inline constexpr std::uint64_t kNoiseSeed = 777;

struct Contrast {
  std::string name;   // "lldpe" or "glass"
  double eps_low = 1.0;
  double eps_high = 1.75;
  Eigen::MatrixXd s;  // normalised sensitivity for this contrast, M x 812
  Eigen::VectorXd c_low, c_high;   // FD references [F]
  std::vector<int> phantoms;       // indices into World::suite
  Eigen::MatrixXd c_clean;         // M x phantoms.size() [F]
};

struct CaseResult {
  std::string contrast;
  double noise = 0.0;
  std::string phantom;
  reconstruct::Method method = reconstruct::Method::kLbp;
  sim::ImageMetrics metrics;
  double residual = 0.0;  // ||S K - Cn|| / ||Cn||
};

struct World {
  geometry::Sensor sensor;
  forward::ForwardSolver solver;
  data::SensitivityMatrix s;
  geometry::PixelGrid grid;
  std::vector<sim::Phantom> suite;
  std::vector<Eigen::VectorXd> truth;  // masked truth per phantom
  std::vector<Contrast> contrasts;
  std::vector<double> noise_levels;
  std::vector<reconstruct::Method> methods;
  std::vector<CaseResult> results;
  // Noisy normalised capacitances, per contrast and noise level: M x phantoms.
  std::vector<std::vector<Eigen::MatrixXd>> cn;

  World();
  const CaseResult& result(const std::string& contrast, double noise, const std::string& phantom,
                           reconstruct::Method method) const;
  int phantom_index(const std::string& name) const;
};

const World& world();
// Reconstruction options of the known-answer tests: defaults except the method.
reconstruct::ReconstructionOptions known_answer_options(reconstruct::Method method);

}  // namespace ect::known_answer
