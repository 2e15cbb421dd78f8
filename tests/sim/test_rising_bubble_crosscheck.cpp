// Cross-check of the two synthetic paths: the bubbles of a plain `ect synth` recording
// (sim::make_synthetic_run: FD capacitances of tabulated disc cuts, interpolated in area) written as a
// porosity field on a cylinder grid and sent through sim::synthesize_from_simulation (FD of the mapped
// field) give the same normalised capacitances within FD error, and the same twin-plane velocity as
// the cross-correlation analysis (analysis::cross_correlate) finds, within 2 % of the prescribed one.
#include <gtest/gtest.h>

#include <cmath>

#include "ect/analysis/cross_correlation.hpp"
#include "ect/sim/from_simulation.hpp"
#include "ect/sim/synthetic_recording.hpp"
#include "support/support.hpp"

using namespace ect;

namespace {

const geometry::Sensor& pvc() {
  static const geometry::Sensor s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  return s;
}

// Normalised capacitances of the analysis segment (noise-free recordings: C_L, C_H = first frames).
Eigen::MatrixXd analysis_cn(const data::Recording& run, const data::Recording& empty, const data::Recording& full,
                            int plane) {
  const auto& seg = run.segment(data::kSegmentAnalysis);
  const Eigen::VectorXd cl = empty.planes[plane].capacitance.col(0), ch = full.planes[plane].capacitance.col(0);
  Eigen::MatrixXd cn = run.planes[plane].capacitance.middleCols(seg.begin, seg.size());
  for (long f = 0; f < cn.cols(); ++f) cn.col(f) = (cn.col(f) - cl).cwiseQuotient(ch - cl);
  return cn;
}

}  // namespace

TEST(VerificationFromSimulation, RisingBubblesReproduceThePhantomRecording) {
  sim::SyntheticRunOptions po;
  po.packed_start_s = 0.1;
  po.ramp_s = 0.0;
  po.bubbling_s = 3.0;
  po.packed_end_s = 0.1;
  po.bubble_velocity_m_s = 0.5;  // 10 frames between the planes at 100 Hz
  po.mean_bubble_interval_s = 0.15;
  po.bubble_shapes = 2;
  po.noise_fraction = po.drift_fraction = po.jump_fraction = 0.0;
  po.mesh.spacing_m = 8e-3;
  const auto ph = sim::make_synthetic_run(pvc(), po);
  ASSERT_GE(ph.bubbles.size(), 2u);
  const auto& seg = ph.run.segment(data::kSegmentAnalysis);
  const double rate = po.frame_rate_hz, u = po.bubble_velocity_m_s, z_lower = pvc().planes[0].z_m;

  // The same bubbles as a porosity field: a cylinder of the pipe's diameter (similarity map, s = 1,
  // height map scale), 60 x 60 cells across, 1 cm layers (the 5 slice centres of each plane are
  // layer centres, as the phantom's 5 length samples), gas fraction = emulsion + (1 - emulsion) x
  // the cell's area fraction inside the bubble's disc cut.
  io::SimulationFile s;
  auto& h = s.header;
  h.scene_text = "[domain]\ncylinder_diameter_m = 0.3\n[particles]\n";
  h.grid.cells = {60, 60, 10};
  h.grid.lo_m = {-0.15, -0.15, 0.0};
  h.grid.hi_m = {0.15, 0.15, 0.1};
  h.pressure_pa = 1e5;
  h.temperature_k = 293.15;
  h.frame_interval_s = 1.0 / rate;
  const long nf = seg.size();
  s.frame_time_s = Eigen::VectorXd::LinSpaced(nf, seg.begin / rate, (seg.begin + nf - 1) / rate);
  const double hx = 0.3 / 60, hz = 0.01, emulsion = po.emulsion_porosity;
  s.porosity.setConstant(h.grid.cell_count(), nf, emulsion);
  const int q = 8;
  for (long f = 0; f < nf; ++f) {
    const double t = (seg.begin + f) / rate;
    for (const auto& b : ph.bubbles) {
      const double zc = z_lower + (t - b.t0_s) * u;
      for (long iz = 0; iz < 10; ++iz) {
        const double dz = (iz + 0.5) * hz - zc, rho2 = b.radius_m * b.radius_m - dz * dz;
        if (rho2 <= 0) continue;
        for (long iy = 0; iy < 60; ++iy)
          for (long ix = 0; ix < 60; ++ix) {
            int in = 0;
            for (int a = 0; a < q; ++a)
              for (int c = 0; c < q; ++c) {
                const double x = -0.15 + (ix + (a + 0.5) / q) * hx - b.x_m, y = -0.15 + (iy + (c + 0.5) / q) * hx - b.y_m;
                in += x * x + y * y < rho2;
              }
            if (in > 0) {
              double& v = s.porosity(h.grid.cell_index(ix, iy, iz), f);
              v = std::min(1.0, v + (1.0 - emulsion) * in / double(q * q));
            }
          }
      }
    }
  }
  sim::FromSimulationOptions o;
  o.rule = sim::MixingRule::kParallel;  // the phantom path's rule
  o.height_map = sim::HeightMap::kLengthScale;
  o.mesh.spacing_m = po.mesh.spacing_m;
  o.noise_fraction = 0.0;
  o.packed_start_s = o.packed_end_s = o.calibration_s = 0.05;
  o.truth_subsamples = 1;
  const auto fs = sim::synthesize_from_simulation(s, "bubbles", pvc(), o);
  EXPECT_EQ(fs.summary.map, "similarity s=1");
  EXPECT_GT(fs.summary.fd_reused, 0);
  RecordProperty("fd_solves", std::to_string(fs.summary.fd_solves));
  RecordProperty("fd_reused", std::to_string(fs.summary.fd_reused));

  // FD error of the phantom path's own tables: the depth of the deepest bubble signal.
  double worst_rms = 0.0, worst_plane_mean = 0.0, depth = 0.0;
  std::vector<Eigen::VectorXd> mean_ph, mean_fs;
  for (int p = 0; p < 2; ++p) {
    const Eigen::MatrixXd a = analysis_cn(ph.run, ph.empty, ph.full, p), b = analysis_cn(fs.run, fs.empty, fs.full, p);
    ASSERT_EQ(a.cols(), b.cols());
    mean_ph.push_back(a.colwise().mean().transpose());
    mean_fs.push_back(b.colwise().mean().transpose());
    for (long f = 0; f < a.cols(); ++f) {
      worst_rms = std::max(worst_rms, std::sqrt((a.col(f) - b.col(f)).squaredNorm() / a.rows()));
      worst_plane_mean = std::max(worst_plane_mean, std::abs(mean_ph[p][f] - mean_fs[p][f]));
    }
    depth = std::max(depth, mean_ph[p].maxCoeff() - mean_ph[p].minCoeff());
  }
  RecordProperty("worst_pair_rms_cn", std::to_string(worst_rms));
  RecordProperty("worst_plane_mean_cn", std::to_string(worst_plane_mean));
  RecordProperty("bubble_depth_cn", std::to_string(depth));
  EXPECT_GT(depth, 0.03);  // the bubbles are seen
  EXPECT_LT(worst_plane_mean, 0.05 * depth);
  EXPECT_LT(worst_rms, 0.1 * depth);

  // Twin-plane velocity of the plane-mean normalised capacitance series.
  analysis::CcfOptions co;
  co.max_lag = 30;
  const double spacing = pvc().planes[1].z_m - pvc().planes[0].z_m;
  const auto v_ph = analysis::cross_correlate(mean_ph[0], mean_ph[1], rate, spacing, co);
  const auto v_fs = analysis::cross_correlate(mean_fs[0], mean_fs[1], rate, spacing, co);
  ASSERT_TRUE(v_ph.valid) << v_ph.flag;
  ASSERT_TRUE(v_fs.valid) << v_fs.flag;
  RecordProperty("velocity_phantom", std::to_string(v_ph.velocity_m_s));
  RecordProperty("velocity_from_sim", std::to_string(v_fs.velocity_m_s));
  EXPECT_NEAR(v_fs.velocity_m_s, u, 0.02 * u);
  EXPECT_NEAR(v_fs.velocity_m_s, v_ph.velocity_m_s, 0.02 * v_ph.velocity_m_s);
}
