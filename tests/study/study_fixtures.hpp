#pragma once
// Shared, lazily built inputs of the study tests: pvc300-12e with a coarse
// sensitivity matrix (6 mm) and FD phantom data on a different, finer mesh
// (4 mm), so that the data never come from S*K and the two meshes differ.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ect/forward/solver.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "ect/sim/phantoms.hpp"
#include "support/support.hpp"

namespace ect::study_test {

using ect::test::source_path;

inline const geometry::Sensor& pvc() {
  static const geometry::Sensor s = geometry::load_sensor(source_path("sensors/pvc300-12e.toml"));
  return s;
}

inline const data::SensitivityMatrix& pvc_sensitivity() {
  static const data::SensitivityMatrix s = [] {
    sensitivity::SensitivityOptions o;
    o.mesh.spacing_m = 6e-3;
    return sensitivity::build_sensitivity(pvc(), o);
  }();
  return s;
}

inline const Eigen::MatrixXd& pvc_masked() {
  static const Eigen::MatrixXd s = pipeline::masked_sensitivity(pvc_sensitivity());
  return s;
}

inline const forward::ForwardSolver& pvc_data_solver() {
  static const forward::ForwardSolver solver(pvc(), [] {
    forward::MeshOptions m;
    m.spacing_m = 4e-3;
    return m;
  }());
  return solver;
}

// Clean FD capacitances and calibration references of a few phantoms (LLDPE contrast).
struct PhantomData {
  std::vector<sim::Phantom> phantoms;
  Eigen::MatrixXd c;  // M x P [F]
  sim::FdReference reference;
  std::vector<Eigen::VectorXd> truth;  // masked X per phantom
};

inline const PhantomData& pvc_phantom_data() {
  static const PhantomData d = [] {
    PhantomData out;
    out.phantoms = {sim::Phantom(sim::PhantomKind::kCentralBubble), sim::Phantom(sim::PhantomKind::kTwoBubbles)};
    const double lo = pvc().empty_permittivity, hi = pvc().full_permittivity();
    out.c = sim::fd_capacitances_batch(pvc_data_solver(), out.phantoms, lo, hi);
    out.reference = sim::fd_reference(pvc_data_solver(), lo, hi);
    const geometry::PixelGrid grid(pvc());
    for (const auto& p : out.phantoms) out.truth.push_back(sim::truth_masked(p, grid));
    return out;
  }();
  return d;
}

// `copies` noisy copies of every phantom's frame (column j*copies + r = phantom j,
// realisation r), normalised; noise std = level * (C_H - C_L) per pair.
inline Eigen::MatrixXd noisy_normalised(const PhantomData& d, double level, int copies, std::uint64_t seed) {
  Eigen::MatrixXd c(d.c.rows(), d.c.cols() * copies);
  for (Eigen::Index j = 0; j < d.c.cols(); ++j)
    for (int r = 0; r < copies; ++r) c.col(j * copies + r) = d.c.col(j);
  const Eigen::MatrixXd noisy = sim::add_noise(c, d.reference.c_low, d.reference.c_high, level, seed);
  return sim::normalised_capacitance(noisy, d.reference.c_low, d.reference.c_high);
}

}  // namespace ect::study_test
