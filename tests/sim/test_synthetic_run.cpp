// Tests of sim::make_synthetic_run (short runs, coarse FD mesh).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ect/core/error.hpp"
#include "ect/sim/synthetic_recording.hpp"
#include "support/support.hpp"

using namespace ect;

namespace {


const geometry::Sensor& pvc() {
  static const geometry::Sensor s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  return s;
}

sim::SyntheticRunOptions short_options() {
  sim::SyntheticRunOptions o;
  o.packed_start_s = 1.0;
  o.ramp_s = 0.5;
  o.bubbling_s = 4.0;
  o.packed_end_s = 1.0;
  o.bubble_shapes = 3;
  o.mesh.spacing_m = 6e-3;
  o.bubble_velocity_m_s = 0.5;
  o.mean_bubble_interval_s = 0.3;
  return o;
}

const sim::SyntheticRun& short_run() {
  static const sim::SyntheticRun r = sim::make_synthetic_run(pvc(), short_options());
  return r;
}

// Plane-mean normalised capacitance per frame, with C_L / C_H the means of the
// run's own empty / full calibration recordings.
Eigen::VectorXd plane_mean_cn(const sim::SyntheticRun& r, int plane) {
  const Eigen::VectorXd c_low = r.empty.planes[plane].capacitance.rowwise().mean();
  const Eigen::VectorXd c_high = r.full.planes[plane].capacitance.rowwise().mean();
  const auto& c = r.run.planes[plane].capacitance;
  Eigen::VectorXd out(c.cols());
  for (long f = 0; f < c.cols(); ++f)
    out[f] = ((c.col(f) - c_low).array() / (c_high - c_low).array()).mean();
  return out;
}

}  // namespace

TEST(UnitSyntheticRun, FrameCountsSegmentsAndCalibrationRecordings) {
  const auto& r = short_run();
  const auto o = short_options();
  const long frames = std::lround((o.packed_start_s + o.ramp_s + o.bubbling_s + o.packed_end_s) * o.frame_rate_hz);
  EXPECT_EQ(r.run.frame_count(), frames);
  EXPECT_NO_THROW(r.run.validate("synthetic run"));
  ASSERT_EQ(r.run.planes.size(), 2u);
  EXPECT_EQ(r.run.planes[0].name, "P1");
  EXPECT_EQ(r.run.planes[1].name, "P2");
  EXPECT_EQ(r.run.sensor_sha256, pvc().source_sha256);
  EXPECT_EQ(r.run.electrode_count, 12);
  for (const auto& pl : r.run.planes) {
    EXPECT_EQ(pl.capacitance.rows(), 66);
    EXPECT_EQ(pl.capacitance.cols(), frames);
    EXPECT_TRUE(pl.capacitance.allFinite());
  }
  ASSERT_EQ(r.run.segments.size(), 4u);
  const auto& s0 = r.run.segment(data::kSegmentPackedStart);
  const auto& s1 = r.run.segment("ramp");
  const auto& s2 = r.run.segment(data::kSegmentAnalysis);
  const auto& s3 = r.run.segment(data::kSegmentPackedEnd);
  EXPECT_EQ(s0.begin, 0);
  EXPECT_EQ(s0.size(), std::lround(o.packed_start_s * o.frame_rate_hz));
  EXPECT_EQ(s1.begin, s0.end);
  EXPECT_EQ(s1.size(), std::lround(o.ramp_s * o.frame_rate_hz));
  EXPECT_EQ(s2.begin, s1.end);
  EXPECT_EQ(s2.size(), std::lround(o.bubbling_s * o.frame_rate_hz));
  EXPECT_EQ(s3.begin, s2.end);
  EXPECT_EQ(s3.end, frames);
  // 2 s calibration recordings at 1 bar.
  EXPECT_EQ(r.empty.frame_count(), 200);
  EXPECT_EQ(r.full.frame_count(), 200);
  EXPECT_NEAR(r.run.time_s[1] - r.run.time_s[0], 1.0 / o.frame_rate_hz, 1e-12);
  EXPECT_NEAR(r.plane_spacing_m, pvc().planes[1].z_m - pvc().planes[0].z_m, 1e-12);
  EXPECT_GE(r.bubbles.size(), 3u);
  EXPECT_GT(r.fd_solves, 0);
}

TEST(InvariantSyntheticRun, PackedBedNormalisesToOneAndBubblesLowerIt) {
  const auto& r = short_run();
  const auto& packed = r.run.segment(data::kSegmentPackedStart);
  const auto& analysis = r.run.segment(data::kSegmentAnalysis);
  for (int plane = 0; plane < 2; ++plane) {
    const Eigen::VectorXd cn = plane_mean_cn(r, plane);
    // Packed start: 1 up to the noise (1 % per pair / sqrt(66) on the mean) and the small drift.
    EXPECT_NEAR(cn.segment(packed.begin, packed.size()).mean(), 1.0, 0.01) << plane;
    // Bubbling: the emulsion (porosity 0.45 > 0.4) and the bubbles lower Cn below the packed bed.
    const Eigen::VectorXd bub = cn.segment(analysis.begin, analysis.size());
    EXPECT_LT(bub.mean(), 0.95) << plane;
    EXPECT_LT(bub.minCoeff(), bub.mean() - 0.05) << plane;  // bubble passages stand out
  }
}

// The delay between the planes' plane-mean signals is plane spacing / velocity: the
// lag of the maximum of the cross-correlation over the analysis segment is within one
// frame of it.
TEST(VerificationSyntheticRun, TwinPlaneDelayMatchesBubbleVelocity) {
  const auto& r = short_run();
  const auto o = short_options();
  const auto& seg = r.run.segment(data::kSegmentAnalysis);
  Eigen::VectorXd a = plane_mean_cn(r, 0).segment(seg.begin, seg.size());
  Eigen::VectorXd b = plane_mean_cn(r, 1).segment(seg.begin, seg.size());
  a.array() -= a.mean();
  b.array() -= b.mean();
  const double expected = r.plane_spacing_m / o.bubble_velocity_m_s * o.frame_rate_hz;  // frames
  ASSERT_NEAR(expected, 10.0, 1e-9);
  int best_lag = 0;
  double best = -1e300;
  const long n = a.size();
  for (int lag = 0; lag <= 40; ++lag) {
    // The upper plane P2 sees a bubble `lag` frames after the lower plane P1.
    const double ccf = a.head(n - lag).dot(b.segment(lag, n - lag)) / (n - lag);
    if (ccf > best) best = ccf, best_lag = lag;
  }
  RecordProperty("lag_frames", best_lag);
  EXPECT_LE(std::abs(best_lag - expected), 1.0) << "lag " << best_lag << " frames, expected " << expected;
}

TEST(InvariantSyntheticRun, SeedReproducible) {
  auto o = short_options();
  o.bubbling_s = 1.5;
  o.bubble_shapes = 1;
  o.slice_samples = 3;
  o.mesh.spacing_m = 10e-3;
  const auto a = sim::make_synthetic_run(pvc(), o);
  const auto b = sim::make_synthetic_run(pvc(), o);
  EXPECT_EQ((a.run.planes[0].capacitance - b.run.planes[0].capacitance).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(a.bubbles.size(), b.bubbles.size());
  o.seed += 1;
  const auto c = sim::make_synthetic_run(pvc(), o);
  EXPECT_GT((a.run.planes[0].capacitance - c.run.planes[0].capacitance).cwiseAbs().maxCoeff(), 0.0);
}

TEST(BadInputSyntheticRun, InvalidOptionsAreRejected) {
  auto o = short_options();
  o.bubbling_s = 0.0;
  EXPECT_THROW(sim::make_synthetic_run(pvc(), o), OptionError);
  o = short_options();
  o.max_bubble_radius_m = 0.2;  // beyond 0.9 R
  EXPECT_THROW(sim::make_synthetic_run(pvc(), o), OptionError);
  o = short_options();
  o.planes = {"P1", "P9"};
  EXPECT_THROW(sim::make_synthetic_run(pvc(), o), OptionError);
}

// ramp_s = 0 (a bubbling bed from the first unpacked frame) used to leave an empty
// "ramp" segment, which the recording's own validation refuses.
TEST(UnitSyntheticRun, NoRampLeavesNoEmptySegment) {
  auto o = short_options();
  o.ramp_s = 0.0;
  o.bubbling_s = 1.0;
  o.bubble_shapes = 1;
  const auto r = sim::make_synthetic_run(pvc(), o);
  EXPECT_NO_THROW(r.run.validate("synthetic run"));
  EXPECT_FALSE(r.run.has_segment("ramp"));
  EXPECT_EQ(r.run.segment(data::kSegmentAnalysis).begin, r.run.segment(data::kSegmentPackedStart).end);
}
