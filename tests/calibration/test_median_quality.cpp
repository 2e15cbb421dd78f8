#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ect/calibration/median.hpp"
#include "ect/calibration/quality.hpp"
#include "ect/core/error.hpp"

using namespace ect::calibration;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
Eigen::MatrixXd row(std::initializer_list<double> v) {
  Eigen::MatrixXd m(1, static_cast<Eigen::Index>(v.size()));
  Eigen::Index j = 0;
  for (double x : v) m(0, j++) = x;
  return m;
}
MedianOptions opts(int n, MedianMode mode) {
  MedianOptions o;
  o.window = n;
  o.mode = mode;
  return o;
}
}  // namespace

TEST(KnownAnswerMedian, DecimateNonOverlappingWindows) {
  const auto r = median_filter(row({1, 5, 2, 8, 3, 9, 9, 0, 1, 2, 7}), opts(5, MedianMode::kDecimate));
  ASSERT_EQ(r.frames.cols(), 2);
  EXPECT_EQ(r.frames(0, 0), 3);
  EXPECT_EQ(r.frames(0, 1), 2);
  EXPECT_EQ(r.summary.input_frames, 11);
  EXPECT_EQ(r.summary.output_frames, 2);
  EXPECT_EQ(r.summary.dropped_frames, 1);
  EXPECT_EQ(r.summary.nan_outputs, 0);
}

TEST(KnownAnswerMedian, SlidingShrinksSymmetricallyAtTheEnds) {
  const auto in = row({5, 1, 4, 2, 3});
  const auto r3 = median_filter(in, opts(3, MedianMode::kSliding));
  const double e3[] = {5, 4, 2, 3, 3};
  for (int j = 0; j < 5; ++j) EXPECT_EQ(r3.frames(0, j), e3[j]) << j;
  const auto r5 = median_filter(in, opts(5, MedianMode::kSliding));
  const double e5[] = {5, 4, 3, 3, 3};
  for (int j = 0; j < 5; ++j) EXPECT_EQ(r5.frames(0, j), e5[j]) << j;
  EXPECT_EQ(r5.summary.dropped_frames, 0);
}

TEST(KnownAnswerMedian, RowsAreIndependentAndWindowOneIsIdentity) {
  Eigen::MatrixXd in(2, 5);
  in << 1, 2, 3, 4, 5, 50, 40, 30, 20, 10;
  const auto r = median_filter(in, opts(5, MedianMode::kDecimate));
  EXPECT_EQ(r.frames(0, 0), 3);
  EXPECT_EQ(r.frames(1, 0), 30);
  EXPECT_EQ(median_filter(in, opts(1, MedianMode::kDecimate)).frames, in);
  EXPECT_EQ(median_filter(in, opts(1, MedianMode::kSliding)).frames, in);
}

TEST(InvariantMedian, RemovesIsolatedSpikesAndPropagatesNaN) {
  Eigen::MatrixXd in = Eigen::MatrixXd::Constant(3, 50, 2.0);
  for (int j = 3; j < 50; j += 7) in(0, j) = 1e3;   // isolated spikes
  in(1, 12) = kNaN;
  const auto s = median_filter(in, opts(5, MedianMode::kSliding));
  for (int j = 0; j < 50; ++j) EXPECT_EQ(s.frames(0, j), 2.0);
  for (int j = 0; j < 50; ++j) EXPECT_EQ(std::isnan(s.frames(1, j)), j >= 10 && j <= 14) << j;
  EXPECT_EQ(s.summary.nan_outputs, 5);
  const auto d = median_filter(in, opts(5, MedianMode::kDecimate));
  EXPECT_TRUE(std::isnan(d.frames(1, 2)));
  EXPECT_EQ(d.summary.nan_outputs, 1);
  for (int j = 0; j < 10; ++j) EXPECT_EQ(d.frames(0, j), 2.0);
}

TEST(UnitMedian, RecordingRateTimesAndSegments) {
  ect::data::Recording r;
  r.electrode_count = 3;
  r.frame_rate_hz = 100.0;
  r.time_s = Eigen::VectorXd::LinSpaced(52, 0.0, 0.51);
  r.planes.push_back({"P1", Eigen::MatrixXd::Random(3, 52)});
  r.segments = {{"packed-start", 0, 10}, {"analysis", 10, 33}, {"packed-end", 41, 44}};
  const auto m = median_filter(r, opts(5, MedianMode::kDecimate));
  EXPECT_EQ(m.recording.frame_count(), 10);
  EXPECT_EQ(m.recording.planes[0].capacitance.cols(), 10);
  EXPECT_DOUBLE_EQ(m.recording.frame_rate_hz, 20.0);
  EXPECT_NEAR(m.recording.time_s[0], 0.02, 1e-12);  // centre frame 2
  EXPECT_NEAR(m.recording.time_s[3], 0.17, 1e-12);  // centre frame 17
  ASSERT_EQ(m.recording.segments.size(), 2u);
  EXPECT_EQ(m.recording.segments[0].begin, 0);
  EXPECT_EQ(m.recording.segments[0].end, 2);
  EXPECT_EQ(m.recording.segments[1].begin, 2);  // [10,33) holds windows 2..5
  EXPECT_EQ(m.recording.segments[1].end, 6);
  ASSERT_EQ(m.dropped_segments.size(), 1u);
  EXPECT_EQ(m.dropped_segments[0], "packed-end");
  EXPECT_EQ(m.summary.dropped_frames, 2);
  EXPECT_NO_THROW(m.recording.validate("test"));
  const auto s = median_filter(r, opts(5, MedianMode::kSliding));
  EXPECT_EQ(s.recording.frame_count(), 52);
  EXPECT_EQ(s.recording.segments.size(), 3u);
  EXPECT_DOUBLE_EQ(s.recording.frame_rate_hz, 100.0);
}

TEST(BadInputMedian, WindowShapeAndOverlap) {
  Eigen::MatrixXd in = Eigen::MatrixXd::Zero(2, 10);
  for (int n : {0, -1, 2, 4}) EXPECT_THROW(median_filter(in, opts(n, MedianMode::kDecimate)), ect::OptionError);
  Eigen::MatrixXd out(2, 3);
  EXPECT_THROW(median_filter(in, out, opts(5, MedianMode::kDecimate)), ect::DataError);
  EXPECT_THROW(median_filter(in, in.leftCols(2), opts(5, MedianMode::kDecimate)), ect::Error);
  EXPECT_EQ(median_mode_from_string("sliding"), MedianMode::kSliding);
  EXPECT_THROW(median_mode_from_string("mean"), ect::OptionError);
}

TEST(UnitQuality, FlagsNonFiniteSaturatedAndDeadChannels) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1e-16);
  Eigen::MatrixXd raw(6, 20);
  for (int j = 0; j < 20; ++j)
    for (int m = 0; m < 6; ++m) raw(m, j) = 1e-14 * (m + 1) + noise(rng);
  QualityOptions o;
  o.saturation_high_f = 1e-13;
  EXPECT_TRUE(assess_quality(raw, o).all_ok());

  raw.row(2).setConstant(3e-14);               // dead: constant channel
  raw(4, 7) = kNaN;                            // non-finite in frame 7
  raw(5, 11) = std::numeric_limits<double>::infinity();
  raw(1, 15) = 1e-13;                          // at the saturation limit in frame 15
  const FrameQuality q = assess_quality(raw, o);
  EXPECT_FALSE(q.all_ok());
  EXPECT_EQ(q.frame_flags[7], kFrameNonFinite);
  EXPECT_EQ(q.frame_flags[11], kFrameNonFinite);
  EXPECT_EQ(q.frame_flags[15], kFrameSaturated);
  EXPECT_TRUE(q.frame_ok(0));
  EXPECT_EQ(q.non_finite_values, 2);
  EXPECT_EQ(q.non_finite_frames, 2);
  EXPECT_EQ(q.saturated_frames, 1);
  EXPECT_EQ(q.flagged_frames, 3);
  EXPECT_EQ(q.dead_pairs, std::vector<int>{2});
  EXPECT_EQ(q.saturated_pairs, std::vector<int>{1});
  EXPECT_EQ(q.pair_flags[2], kPairDead);
  EXPECT_EQ(q.pair_flags[1], kPairSaturated);
  EXPECT_EQ(q.pair_saturated_frames[1], 1);
  EXPECT_EQ(q.pair_flags[4], 0);  // a NaN does not make the channel dead

  QualityOptions tol;
  tol.dead_tolerance_f = 1e-14;  // larger than the noise: constant except the saturating pair 1
  EXPECT_EQ(assess_quality(raw, tol).dead_pairs, (std::vector<int>{0, 2, 3, 4, 5}));
}

TEST(BadInputQuality, Options) {
  Eigen::MatrixXd raw = Eigen::MatrixXd::Zero(3, 4);
  QualityOptions o;
  o.saturation_low_f = 1.0;
  o.saturation_high_f = 0.5;
  EXPECT_THROW(assess_quality(raw, o), ect::OptionError);
  QualityOptions t;
  t.dead_tolerance_f = -1.0;
  EXPECT_THROW(assess_quality(raw, t), ect::OptionError);
  QualityOptions n;
  n.saturation_high_f = kNaN;
  EXPECT_THROW(assess_quality(raw, n), ect::OptionError);
}

// The saturation limits of the runs (SaturationOptions): by default one calibration span
// beyond C_L and C_H of each pair, plus the instrument's range when given.
TEST(UnitQuality, SaturationLimitsFromTheCalibrationSpan) {
  ect::data::PlaneCalibration plane;
  plane.name = "P1";
  plane.c_low = Eigen::Vector2d(1e-12, 2e-12);
  plane.c_high = Eigen::Vector2d(1.1e-12, 2.5e-12);  // spans 0.1 pF and 0.5 pF
  Eigen::MatrixXd raw(2, 5);
  raw << 1.05e-12, 0.95e-12, 1.19e-12, 1.21e-12, 1.05e-12,  // frame 3: above C_H + span
      2.2e-12, 2.2e-12, 2.2e-12, 2.2e-12, 1.4e-12;         // frame 4: below C_L - span
  SaturationOptions s;
  const FrameQuality q = assess_quality(raw, quality_options(s, plane));
  EXPECT_EQ(q.frame_flags, (std::vector<unsigned char>{0, 0, 0, kFrameSaturated, kFrameSaturated}));
  EXPECT_EQ(q.saturated_pairs, (std::vector<int>{0, 1}));
  s.span_margin = 2.0;  // [C_L - 2 span, C_H + 2 span]
  EXPECT_EQ(assess_quality(raw, quality_options(s, plane)).saturated_frames, 0);
  s.span_margin = std::numeric_limits<double>::infinity();  // off
  s.low_f = 0.96e-12;                                        // the instrument's range
  EXPECT_EQ(assess_quality(raw, quality_options(s, plane)).frame_flags,
            (std::vector<unsigned char>{0, kFrameSaturated, 0, 0, 0}));
  // Per-pair limits must match the block.
  QualityOptions wrong = quality_options(SaturationOptions{}, plane);
  EXPECT_THROW((void)assess_quality(Eigen::MatrixXd::Zero(3, 2), wrong), ect::OptionError);
  s.span_margin = 0.0;
  EXPECT_THROW(s.validate(), ect::OptionError);
  s.span_margin = 1.0;
  s.high_f = 0.5e-12;  // below low_f
  EXPECT_THROW(s.validate(), ect::OptionError);
}

TEST(InvariantMedian, BlockwiseFramesEqualTheWholeFilter) {
  // MedianFrames (the filter `ect reconstruct` streams through) gives the header and the
  // values of median_filter(Recording) for any block size, NaN included, at both ends.
  ect::data::Recording r;
  r.electrode_count = 3;
  r.frame_rate_hz = 100.0;
  r.time_s = Eigen::VectorXd::LinSpaced(53, 0.0, 0.52);
  r.planes.push_back({"P1", Eigen::MatrixXd::Random(3, 53)});
  r.planes.push_back({"P2", Eigen::MatrixXd::Random(3, 53)});
  r.planes[1].capacitance(2, 20) = kNaN;
  r.segments = {{"packed-start", 0, 10}, {"analysis", 10, 33}, {"packed-end", 41, 44}};
  r.provenance = "test";
  const auto source = std::make_shared<const ect::data::RecordingFrames>(r);
  for (const auto mode : {MedianMode::kDecimate, MedianMode::kSliding})
    for (const int n : {3, 5}) {
      SCOPED_TRACE(to_string(mode) + " " + std::to_string(n));
      const auto whole = median_filter(r, opts(n, mode));
      const MedianFrames frames(source, opts(n, mode));
      const auto& h = frames.header();
      EXPECT_EQ(h.time_s, whole.recording.time_s);
      EXPECT_EQ(h.frame_rate_hz, whole.recording.frame_rate_hz);
      EXPECT_EQ(h.provenance, whole.recording.provenance);
      ASSERT_EQ(h.segments.size(), whole.recording.segments.size());
      for (std::size_t k = 0; k < h.segments.size(); ++k) {
        EXPECT_EQ(h.segments[k].begin, whole.recording.segments[k].begin);
        EXPECT_EQ(h.segments[k].end, whole.recording.segments[k].end);
      }
      EXPECT_EQ(frames.dropped_segments(), whole.dropped_segments);
      const long out = h.frame_count();
      for (const long block : {1L, 4L, 7L, out})
        for (std::size_t p = 0; p < 2; ++p) {
          Eigen::MatrixXd got(3, out);
          for (long b = 0; b < out; b += block) {
            auto cols = got.middleCols(b, std::min(block, out - b));
            frames.read_frames(p, b, cols);
          }
          const auto& want = whole.recording.planes[p].capacitance;
          EXPECT_TRUE(((got.array() == want.array()) || (got.array().isNaN() && want.array().isNaN())).all())
              << "plane " << p << ", block " << block;
        }
    }
  const MedianFrames frames(source, opts(5, MedianMode::kDecimate));
  Eigen::MatrixXd block(3, 4);
  try {
    frames.read_frames(0, 8, block);  // 10 output frames
    FAIL() << "expected DataError";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("plane P1: frames [8, 12) violate"), std::string::npos) << e.what();
  }
}
