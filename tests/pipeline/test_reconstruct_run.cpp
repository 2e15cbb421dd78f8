// End-to-end known answers of pipeline::reconstruct_run on short synthetic
// recordings (sim::make_synthetic_run, FD capacitances) with the cached
// pvc300-12e sensitivity of known_answer_world.hpp.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "ect/calibration/build.hpp"
#include "ect/calibration/quality.hpp"
#include "ect/core/error.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sim/synthetic_recording.hpp"
#include "known_answer_world.hpp"
#include "support/support.hpp"

using namespace ect;
using ect::known_answer::world;

namespace {

sim::SyntheticRunOptions short_run(double drift_fraction) { return ect::test::short_synthetic_run(drift_fraction); }

struct Run {
  sim::SyntheticRun synth;
  data::Calibration calibration;
  explicit Run(double drift_fraction)
      : synth(sim::make_synthetic_run(world().sensor, short_run(drift_fraction))),
        calibration(calibration::calibration_from_recordings(synth.empty, synth.full)) {}
};

const Run& default_run() {
  static const Run r(sim::SyntheticRunOptions{}.drift_fraction);
  return r;
}

const Run& drifted_run() {
  static const Run r(0.2);
  return r;
}

// Mean and maximum |value - target| over the masked pixels of the given frames.
struct PixelStats {
  double mean = 0.0;
  double max_dev = 0.0;
  long count = 0;
};
PixelStats stats(const Eigen::MatrixXf& img, const std::vector<unsigned char>& mask, long f0, long f1, double target) {
  PixelStats s;
  double sum = 0.0;
  for (long f = f0; f < f1; ++f)
    for (int p = 0; p < img.rows(); ++p)
      if (mask[p]) {
        sum += img(p, f);
        s.max_dev = std::max(s.max_dev, std::abs(img(p, f) - target));
        ++s.count;
      }
  s.mean = sum / s.count;
  return s;
}

}  // namespace

TEST(KnownAnswerPipeline, DefaultDriftPassesValidationAndImagesEveryFrame) {
  const auto& r = default_run();
  const auto res = pipeline::reconstruct_run(r.synth.run, world().s, r.calibration, {});
  EXPECT_TRUE(res.summary.validated);
  EXPECT_TRUE(res.summary.validation.passed);
  EXPECT_FALSE(res.summary.forced);
  EXPECT_LT(res.summary.validation.worst_statistic, 0.05);
  ASSERT_EQ(res.tomogram.planes.size(), 2u);
  EXPECT_EQ(res.summary.frames, r.synth.run.frame_count());
  for (const auto& pl : res.tomogram.planes) {
    EXPECT_EQ(pl.permittivity.cols(), r.synth.run.frame_count());
    for (long f = 0; f < pl.permittivity.cols(); ++f) {
      EXPECT_EQ(pl.frame_flags[f], 0) << pl.name << " frame " << f;
      for (int p = 0; p < pl.permittivity.rows(); ++p)
        if (res.tomogram.mask[p]) {
          ASSERT_TRUE(std::isfinite(pl.porosity(p, f))) << pl.name << " " << f << " " << p;
        }
    }
  }
}

TEST(KnownAnswerPipeline, LargeDriftFailsValidationUnlessForced) {
  const auto& r = drifted_run();
  try {
    pipeline::reconstruct_run(r.synth.run, world().s, r.calibration, {});
    FAIL() << "expected ValidationFailed for drift_fraction 0.2";
  } catch (const pipeline::ValidationFailed& e) {
    EXPECT_FALSE(e.report().passed);
    EXPECT_GT(e.report().worst_statistic, 0.05);
    EXPECT_NE(std::string(e.what()).find("drift check failed"), std::string::npos) << e.what();
  }
  pipeline::ReconstructRunOptions o;
  o.force = true;
  const auto res = pipeline::reconstruct_run(r.synth.run, world().s, r.calibration, o);
  EXPECT_TRUE(res.summary.forced);
  EXPECT_FALSE(res.summary.validation.passed);
  EXPECT_EQ(res.summary.frames, r.synth.run.frame_count());
}

TEST(KnownAnswerPipeline, InjectedNaNFramesAreFlaggedAndNaN) {
  const auto& r = default_run();
  data::Recording rec = r.synth.run;
  const auto& analysis = rec.segment(data::kSegmentAnalysis);
  const long bad0 = analysis.begin + 20, bad1 = analysis.begin + 21;
  rec.planes[0].capacitance(5, bad0) = std::numeric_limits<double>::quiet_NaN();
  rec.planes[0].capacitance(40, bad1) = std::numeric_limits<double>::infinity();
  const auto res = pipeline::reconstruct_run(rec, world().s, r.calibration, {});
  const auto& p1 = res.tomogram.planes[0];
  const auto& p2 = res.tomogram.planes[1];
  EXPECT_EQ(res.summary.planes[0].flagged_frames, 2);
  EXPECT_EQ(res.summary.planes[1].flagged_frames, 0);
  for (long f : {bad0, bad1}) {
    EXPECT_TRUE(p1.frame_flags[f] & calibration::kFrameNonFinite) << "frame " << f;
    for (int p = 0; p < p1.permittivity.rows(); ++p) {
      EXPECT_TRUE(std::isnan(p1.permittivity(p, f))) << "frame " << f << " pixel " << p;
      EXPECT_TRUE(std::isnan(p1.porosity(p, f))) << "frame " << f << " pixel " << p;
    }
    // The other plane and the neighbouring frames are imaged normally.
    EXPECT_EQ(p2.frame_flags[f], 0);
  }
  for (long f : {bad0 - 1, bad1 + 1}) {
    EXPECT_EQ(p1.frame_flags[f], 0);
    for (int p = 0; p < p1.permittivity.rows(); ++p)
      if (res.tomogram.mask[p]) {
        EXPECT_TRUE(std::isfinite(p1.permittivity(p, f)));
      }
  }
}

TEST(KnownAnswerPipeline, SensitivityOfAnotherSensorIsRejected) {
  const auto& r = default_run();
  // A real sensitivity matrix of the 8-electrode lab sensor.
  const auto lab = geometry::load_sensor(known_answer::source_path("sensors/lab100-8e-guarded.toml"));
  sensitivity::SensitivityOptions so;
  so.mesh.spacing_m = 6e-3;
  const auto s_lab = sensitivity::build_sensitivity(lab, so);
  try {
    pipeline::check_same_sensor(r.synth.run, r.calibration, s_lab);
    FAIL() << "expected DataError for the lab100 sensitivity matrix";
  } catch (const DataError& e) {
    const std::string msg = e.what();
    // The electrode counts differ, which check_same_sensor reports first.
    EXPECT_NE(msg.find("lab100-8e-guarded"), std::string::npos) << msg;
    EXPECT_NE(msg.find("12"), std::string::npos) << msg;
    EXPECT_NE(msg.find("8"), std::string::npos) << msg;
  }
  EXPECT_THROW(pipeline::reconstruct_run(r.synth.run, s_lab, r.calibration, {}), DataError);

  // Same electrode count, different sensor file (another wall permittivity): the hash
  // check must fire with "sensor mismatch".
  std::string toml = "name = \"pvc300-12e-modified\"\n[electrodes]\ncount = 12\nspan_deg = 25.0\n"
                     "first_angle_deg = 0.0\ndirection = \"counter-clockwise\"\nradius_m = 0.160\nlength_m = 0.05\n"
                     "[pipe]\ninner_radius_m = 0.150\nouter_radius_m = 0.160\nwall_permittivity = 3.5\n"
                     "[screen]\nradius_m = 0.200\ngap_permittivity = 1.0\n"
                     "[[planes]]\nname = \"P1\"\nz_m = 0.025\n[[planes]]\nname = \"P2\"\nz_m = 0.075\n"
                     "[image]\ngrid_size = 32\npixel_rule = \"centre-inside\"\n";
  data::SensitivityMatrix other = world().s;
  other.sensor = geometry::parse_sensor(toml, "modified-pvc300");
  ASSERT_NE(other.sensor.source_sha256, r.synth.run.sensor_sha256);
  try {
    pipeline::check_same_sensor(r.synth.run, r.calibration, other);
    FAIL() << "expected DataError for a sensitivity matrix of another 12-electrode sensor";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor mismatch"), std::string::npos) << e.what();
  }
  // The matching matrix passes.
  EXPECT_NO_THROW(pipeline::check_same_sensor(r.synth.run, r.calibration, world().s));
}

// Full bed -> porosity 1 - alpha, empty vessel -> porosity 1 (inverted Maxwell model).
// Normalised LBP maps Cn = 1 to K = 1 exactly, so only the 1 % noise remains; the
// default SVD-Landweber does not reproduce a uniform bed (the uniform image is not in
// its well-resolved subspace). Bounds = measured values (recorded as test properties,
// docs/phantoms.md) + ~20 %.
TEST(KnownAnswerPipeline, PackedBedAndEmptyVesselPorosity) {
  const auto& r = default_run();
  const double alpha = world().sensor.packing_fraction;
  struct Expectation {
    reconstruct::Method method;
    double full_mean_tol, full_max_dev, empty_mean_tol, empty_max_dev;
  };
  // Measured (worse plane): lbp full |mean - 0.4| 3e-6, max dev 0.0292; empty |mean - 1|
  // 5e-6, max dev 0.0502. landweber with the pipeline defaults (prior lbp, secant rows):
  // full mean 0.40002, max dev 0.0593; empty mean 1.00004, max dev 0.0865. (The textbook
  // form, prior zero and tangent rows, gave full mean 0.4356 and max dev 0.539.)
  const Expectation cases[] = {
      {reconstruct::Method::kLbp, 0.002, 0.035, 0.002, 0.06},
      {reconstruct::Method::kLandweber, 0.002, 0.075, 0.002, 0.11},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(reconstruct::to_string(c.method));
    pipeline::ReconstructRunOptions o;
    o.reconstruction.method = c.method;
    o.segment = data::kSegmentPackedStart;
    const auto full = pipeline::reconstruct_run(r.synth.run, world().s, r.calibration, o);
    for (const auto& pl : full.tomogram.planes) {
      const auto s = stats(pl.porosity, full.tomogram.mask, 0, pl.porosity.cols(), 1.0 - alpha);
      // Measured values go to the XML report (--gtest_output=xml) for docs/phantoms.md.
      const std::string key = reconstruct::to_string(c.method) + "_" + pl.name;
      RecordProperty("full_mean_" + key, detail::to_text(s.mean));
      RecordProperty("full_max_dev_" + key, detail::to_text(s.max_dev));
      EXPECT_NEAR(s.mean, 1.0 - alpha, c.full_mean_tol) << pl.name;
      EXPECT_LT(s.max_dev, c.full_max_dev) << pl.name;
    }
    o.segment.clear();  // the empty-vessel recording has no segments
    const auto empty = pipeline::reconstruct_run(r.synth.empty, world().s, r.calibration, o);
    for (const auto& pl : empty.tomogram.planes) {
      const auto s = stats(pl.porosity, empty.tomogram.mask, 0, pl.porosity.cols(), 1.0);
      const std::string key = reconstruct::to_string(c.method) + "_" + pl.name;
      RecordProperty("empty_mean_" + key, detail::to_text(s.mean));
      RecordProperty("empty_max_dev_" + key, detail::to_text(s.max_dev));
      EXPECT_NEAR(s.mean, 1.0, c.empty_mean_tol) << pl.name;
      EXPECT_LT(s.max_dev, c.empty_max_dev) << pl.name;
    }
  }
}

namespace {
// Largest |a - b| over values finite in both; -1 if the NaN patterns differ.
double max_diff(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return -1;
  double d = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const float x = a.data()[i], y = b.data()[i];
    if (std::isnan(x) != std::isnan(y)) return -1;
    if (!std::isnan(x)) d = std::max(d, static_cast<double>(std::abs(x - y)));
  }
  return d;
}

data::Recording recording_with_bad_frames() {
  data::Recording rec = default_run().synth.run;
  const auto& a = rec.segment(data::kSegmentAnalysis);  // the drift check rejects bad packed-bed frames
  rec.planes[0].capacitance(5, a.begin + 3) = std::numeric_limits<double>::quiet_NaN();
  rec.planes[1].capacitance(7, a.end - 2) = std::numeric_limits<double>::infinity();
  return rec;
}
}  // namespace

TEST(InvariantPipeline, StreamBlockSizeDoesNotChangeTheTomogramOrTheSummary) {
  // The run is streamed in blocks of stream_frames (rounded up to whole GEMM blocks of
  // the reconstructor): frames are grouped as in one call, so results are bit-identical.
  const auto& r = default_run();
  const data::Recording rec = recording_with_bad_frames();
  pipeline::ReconstructRunOptions big;
  big.stream_frames = 100000;
  const auto ref = pipeline::reconstruct_run(rec, world().s, r.calibration, big);
  for (const long block : {1L, 7L, 64L, 100L, 1024L}) {
    pipeline::ReconstructRunOptions o;
    o.stream_frames = block;
    const auto res = pipeline::reconstruct_run(rec, world().s, r.calibration, o);
    ASSERT_EQ(res.tomogram.planes.size(), 2u);
    for (std::size_t p = 0; p < 2; ++p) {
      const auto& a = res.tomogram.planes[p];
      const auto& b = ref.tomogram.planes[p];
      EXPECT_EQ(max_diff(a.permittivity, b.permittivity), 0.0) << "block " << block;
      EXPECT_EQ(max_diff(a.porosity, b.porosity), 0.0) << "block " << block;
      EXPECT_EQ(a.frame_flags, b.frame_flags) << "block " << block;
      const auto& sa = res.summary.planes[p];
      const auto& sb = ref.summary.planes[p];
      EXPECT_EQ(sa.flagged_frames, 1) << "block " << block;
      EXPECT_EQ(sa.flagged_frames, sb.flagged_frames);
      EXPECT_EQ(sa.reconstruction.frames, sb.reconstruction.frames);
      EXPECT_EQ(sa.reconstruction.nonfinite_frame_indices, sb.reconstruction.nonfinite_frame_indices);
      EXPECT_EQ(sa.reconstruction.out_of_range_pixels, sb.reconstruction.out_of_range_pixels);
      EXPECT_EQ(sa.concentration.values, sb.concentration.values);
      EXPECT_EQ(sa.concentration.clamped(), sb.concentration.clamped()) << "block " << block;
      EXPECT_EQ(sa.concentration.non_finite, sb.concentration.non_finite);
    }
  }
}

TEST(BadInputPipeline, RejectPolicyNamesTheRecordingFrameAndPair) {
  // With nonfinite = reject the message gives the frame number in the recording,
  // not in the current stream block.
  const auto& r = default_run();
  const data::Recording rec = recording_with_bad_frames();
  const auto& a = rec.segment(data::kSegmentAnalysis);
  pipeline::ReconstructRunOptions o;
  o.stream_frames = 64;
  o.reconstruction.nonfinite = reconstruct::NonFinitePolicy::kReject;
  try {
    pipeline::reconstruct_run(rec, world().s, r.calibration, o);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("plane P1, frame " + std::to_string(a.begin + 3) + " of the recording, pair (1,7)"),
              std::string::npos)
        << msg;
  }
}

TEST(InvariantPipeline, StreamedFileEqualsTheInMemoryTomogram) {
  const auto& r = default_run();
  const data::Recording rec = recording_with_bad_frames();
  const auto dir = std::filesystem::temp_directory_path() / ("ect-pipeline-stream-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "t.h5").string();
  pipeline::ReconstructRunOptions o;
  o.segment = data::kSegmentAnalysis;
  o.recording_source = "rec.h5 sha256:00";
  const auto mem = pipeline::reconstruct_run(rec, world().s, r.calibration, o);
  pipeline::ReconstructRunSummary sum;
  {
    io::TomogramWriter w(path);
    sum = pipeline::reconstruct_run(rec, world().s, r.calibration, o, w);
  }
  const auto file = io::read_tomogram(path);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(file.recording_source, "rec.h5 sha256:00");
  EXPECT_EQ(file.parameters_json, mem.tomogram.parameters_json);
  EXPECT_EQ(file.time_s, mem.tomogram.time_s);
  ASSERT_EQ(file.planes.size(), 2u);
  for (std::size_t p = 0; p < 2; ++p) {
    EXPECT_EQ(max_diff(file.planes[p].permittivity, mem.tomogram.planes[p].permittivity), 0.0);
    EXPECT_EQ(max_diff(file.planes[p].porosity, mem.tomogram.planes[p].porosity), 0.0);
    EXPECT_EQ(file.planes[p].frame_flags, mem.tomogram.planes[p].frame_flags);
    EXPECT_EQ(file.planes[p].range.out_of_range, sum.planes[p].concentration.clamped());
    EXPECT_EQ(file.planes[p].range.below, sum.planes[p].concentration.clamped_low);
    EXPECT_EQ(file.planes[p].range.above, sum.planes[p].concentration.clamped_high);
    EXPECT_EQ(file.planes[p].range.converted, sum.planes[p].concentration.values);
    EXPECT_EQ(sum.planes[p].concentration.clamped(), mem.summary.planes[p].concentration.clamped());
  }
}

namespace {
// A sink that only counts the calls it receives.
struct CountingSink final : data::TomogramSink {
  int begins = 0, blocks = 0, finishes = 0;
  void begin(const data::Tomogram&) override { ++begins; }
  void write_block(std::size_t, long, const Eigen::Ref<const Eigen::MatrixXf>&, const Eigen::Ref<const Eigen::MatrixXf>&,
                   const unsigned char*) override {
    ++blocks;
  }
  void finish(const std::vector<data::RangeCounts>&) override { ++finishes; }
};
}  // namespace

TEST(InvariantPipeline, FailedValidationSendsNothingToTheSink) {
  CountingSink refused;
  EXPECT_THROW(pipeline::reconstruct_run(drifted_run().synth.run, world().s, drifted_run().calibration, {}, refused),
               pipeline::ValidationFailed);
  EXPECT_EQ(refused.begins + refused.blocks + refused.finishes, 0);
  CountingSink ok;  // the same sink type does see a passing run: the count can fail
  pipeline::ReconstructRunOptions o;
  o.stream_frames = 256;
  pipeline::reconstruct_run(default_run().synth.run, world().s, default_run().calibration, o, ok);
  EXPECT_EQ(ok.begins, 1);
  EXPECT_EQ(ok.blocks, 2 * 3);  // 550 frames in blocks of 256, two planes
  EXPECT_EQ(ok.finishes, 1);
}

TEST(InvariantPipeline, RunStoppedMidwayLeavesNoOutput) {
  // `ect reconstruct` stops on Ctrl-C by throwing from its progress callback; the
  // exception unwinds through the writer, which removes its temporary file.
  const auto& r = default_run();
  const auto dir = std::filesystem::temp_directory_path() / ("ect-pipeline-stop-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  pipeline::ReconstructRunOptions o;
  o.stream_frames = 64;
  int calls = 0;
  const auto stop_after_two = [&calls](double) {
    if (++calls == 2) throw std::runtime_error("stopped");
  };
  {
    io::TomogramWriter w((dir / "t.h5").string());
    EXPECT_THROW(pipeline::reconstruct_run(r.synth.run, world().s, r.calibration, o, w, stop_after_two),
                 std::runtime_error);
  }
  EXPECT_EQ(calls, 2);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  std::filesystem::remove_all(dir);
}

// Saturation limits default to +-inf in calibration::QualityOptions; the runs judge frames
// against the calibration span (one span beyond C_L and C_H): a pair far above C_H in a
// few bubbling frames flags exactly those frames, which are imaged as NaN.
TEST(BadInputPipeline, SaturatedFramesAreFlaggedAgainstTheCalibrationSpan) {
  const auto& r = default_run();
  data::Recording rec = r.synth.run;
  const auto& pc = r.calibration.plane(rec.planes[0].name);
  const long a = rec.segment(data::kSegmentAnalysis).begin + 50;
  for (long f = a; f < a + 5; ++f) rec.planes[0].capacitance(3, f) = pc.c_high[3] + 3.0 * (pc.c_high[3] - pc.c_low[3]);
  const auto res = pipeline::reconstruct_run(rec, world().s, r.calibration, {});
  const auto& p1 = res.tomogram.planes[0];
  for (long f = 0; f < p1.porosity.cols(); ++f) {
    const bool hit = f >= a && f < a + 5;
    EXPECT_EQ(p1.frame_flags[f], hit ? calibration::kFrameSaturated : 0) << "frame " << f;
    EXPECT_EQ(std::isnan(p1.porosity(p1.porosity.rows() / 2 + world().sensor.grid_size / 2, f)), hit) << f;
  }
  EXPECT_EQ(res.summary.planes[0].saturated_frames, 5);
  EXPECT_EQ(res.summary.planes[0].flagged_frames, 5);
  EXPECT_EQ(res.summary.planes[1].saturated_frames, 0);
  bool noted = false;
  for (const auto& n : res.summary.notes) noted = noted || n.find("5 frames flagged saturated") != std::string::npos;
  EXPECT_TRUE(noted);
  EXPECT_NE(res.tomogram.parameters_json.find(R"("saturation":{"high_f":null,"low_f":null,"span_margin":1.0})"),
            std::string::npos)
      << res.tomogram.parameters_json;
  // Without the span limit (inf) nothing is flagged; a limit of 4 spans passes these frames too.
  pipeline::ReconstructRunOptions off;
  off.preparation.saturation.span_margin = std::numeric_limits<double>::infinity();
  EXPECT_EQ(pipeline::reconstruct_run(rec, world().s, r.calibration, off).summary.planes[0].flagged_frames, 0);
  off.preparation.saturation.span_margin = 4.0;
  EXPECT_EQ(pipeline::reconstruct_run(rec, world().s, r.calibration, off).summary.planes[0].flagged_frames, 0);
  // A saturated packed-bed frame fails the drift check (nothing is imaged).
  rec.planes[1].capacitance(7, 3) = pc.c_high[7] * 10.0;
  try {
    (void)pipeline::reconstruct_run(rec, world().s, r.calibration, {});
    ADD_FAILURE() << "no ValidationFailed";
  } catch (const pipeline::ValidationFailed& e) {
    EXPECT_NE(std::string(e.what()).find("packed-bed segments are at a saturation limit"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.report().planes[1].saturated_frames, 1);
  }
}

// A dead pair (0 F in every frame) is refused; --exclude-dead leaves its row out of the
// plane's reconstruction (a reconstructor of the reduced S) and records it. Then what the
// dead channel reads cannot matter: the image is the same, bit for bit, for a channel at 0 F
// or stuck at 1 nF, and the other plane equals the undamaged run's.
TEST(BadInputPipeline, ExcludedDeadPairIsLeftOutAndRecorded) {
  const auto& r = default_run();
  data::Recording rec = r.synth.run;
  rec.planes[0].capacitance.row(5).setZero();  // pair index 5 = (1,7)
  EXPECT_THROW((void)pipeline::reconstruct_run(rec, world().s, r.calibration, {}), DataError);
  const auto clean = pipeline::reconstruct_run(r.synth.run, world().s, r.calibration, {});
  pipeline::ReconstructRunOptions ex;
  ex.exclude_dead = true;
  const auto excluded = pipeline::reconstruct_run(rec, world().s, r.calibration, ex);
  EXPECT_TRUE(excluded.summary.validation.passed);  // the pair is not judged either
  EXPECT_EQ(excluded.summary.planes[0].excluded_pairs, std::vector<int>{5});
  EXPECT_TRUE(excluded.summary.planes[1].excluded_pairs.empty());
  EXPECT_EQ(excluded.summary.planes[0].flagged_frames, 0);
  EXPECT_NE(excluded.tomogram.parameters_json.find(R"x("dead_pairs_excluded":{"P1":["(1,7)"]})x"), std::string::npos)
      << excluded.tomogram.parameters_json;
  data::Recording stuck = r.synth.run;
  stuck.planes[0].capacitance.row(5).setConstant(1e-9);
  const auto excluded_stuck = pipeline::reconstruct_run(stuck, world().s, r.calibration, ex);
  EXPECT_EQ(excluded_stuck.summary.planes[0].flagged_frames, 0);
  EXPECT_TRUE(excluded_stuck.tomogram.planes[0].porosity.cwiseEqual(excluded.tomogram.planes[0].porosity).count() ==
              (excluded.tomogram.planes[0].porosity.array() == excluded.tomogram.planes[0].porosity.array()).count())
      << "the excluded pair's readings changed the image";
  const auto& a = excluded.tomogram.planes[0].porosity;
  const auto& c = clean.tomogram.planes[0].porosity;
  double diff = 0.0;
  for (long f = 0; f < a.cols(); ++f)
    for (long p = 0; p < a.rows(); ++p)
      if (std::isfinite(a(p, f)) && std::isfinite(c(p, f))) diff = std::max<double>(diff, std::abs(a(p, f) - c(p, f)));
  EXPECT_GT(diff, 0.0);  // one pair fewer: a different image
  // The other plane uses the full S: identical to the undamaged run (NaN outside the mask in both).
  const auto& b = excluded.tomogram.planes[1].porosity;
  const auto& d = clean.tomogram.planes[1].porosity;
  EXPECT_EQ((b.array() == d.array()).count(), (d.array() == d.array()).count());
}
