// pipeline::reconstruct_run and prepare_run reading the recording block by block from
// its file (io::RecordingReader), as `ect reconstruct` and `ect validate` do: the same
// tomogram, bit for bit, as the recording in memory, and the same verdict as the drift
// check on the whole recording.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include "ect/calibration/build.hpp"
#include "ect/calibration/median.hpp"
#include "ect/calibration/validation.hpp"
#include "ect/core/error.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sim/synthetic_recording.hpp"
#include "known_answer_world.hpp"
#include "support/support.hpp"

using namespace ect;
using ect::known_answer::world;

namespace {

struct StreamRun {
  sim::SyntheticRun synth;
  data::Calibration calibration;
  data::Recording bad;   // non-finite frames in the analysis segment of both planes
  data::Recording dead;  // pair (1,7) of P1 dead (0 F), a NaN on (1,8)
  StreamRun()
      : synth(sim::make_synthetic_run(world().sensor, test::short_synthetic_run(0.015, 2))),
        calibration(calibration::calibration_from_recordings(synth.empty, synth.full)) {
    bad = synth.run;
    const auto& a = bad.segment(data::kSegmentAnalysis);
    bad.planes[0].capacitance(5, a.begin + 3) = std::numeric_limits<double>::quiet_NaN();
    bad.planes[1].capacitance(7, a.end - 2) = std::numeric_limits<double>::infinity();
    dead = bad;
    dead.planes[0].capacitance.row(5).setZero();
    dead.planes[0].capacitance(6, a.begin + 3) = std::numeric_limits<double>::quiet_NaN();  // seen through a median
  }
};
const StreamRun& stream_run() {
  static const StreamRun r;
  return r;
}

// A recording written to a scratch file, removed at the end of the test.
class RecordingOnDisk {
 public:
  explicit RecordingOnDisk(const data::Recording& rec) {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("ect-pipeline-stream-rec-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "rec.h5").string();
    io::write_recording(path_, rec);
  }
  ~RecordingOnDisk() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::filesystem::path dir_;
  std::string path_;
};

// Same bits, NaN where NaN.
bool same_bits(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

std::string summary_without_seconds(const pipeline::ReconstructRunSummary& s) {
  auto j = nlohmann::json::parse(s.to_json());
  j.erase("seconds");
  return j.dump();
}

void expect_same_tomogram(const pipeline::ReconstructRunResult& a, const pipeline::ReconstructRunResult& b) {
  EXPECT_EQ(a.tomogram.time_s, b.tomogram.time_s);
  EXPECT_EQ(a.tomogram.frame_rate_hz, b.tomogram.frame_rate_hz);
  ASSERT_EQ(a.tomogram.planes.size(), b.tomogram.planes.size());
  ASSERT_EQ(a.tomogram.segments.size(), b.tomogram.segments.size());
  for (std::size_t k = 0; k < a.tomogram.segments.size(); ++k) {
    EXPECT_EQ(a.tomogram.segments[k].begin, b.tomogram.segments[k].begin);
    EXPECT_EQ(a.tomogram.segments[k].end, b.tomogram.segments[k].end);
  }
  for (std::size_t p = 0; p < a.tomogram.planes.size(); ++p) {
    EXPECT_EQ(a.tomogram.planes[p].name, b.tomogram.planes[p].name);
    EXPECT_TRUE(same_bits(a.tomogram.planes[p].permittivity, b.tomogram.planes[p].permittivity)) << "plane " << p;
    EXPECT_TRUE(same_bits(a.tomogram.planes[p].porosity, b.tomogram.planes[p].porosity)) << "plane " << p;
    EXPECT_EQ(a.tomogram.planes[p].frame_flags, b.tomogram.planes[p].frame_flags) << "plane " << p;
  }
}

}  // namespace

TEST(InvariantPipeline, RecordingFileStreamsTheTomogramOfTheRecordingInMemory) {
  const auto& r = stream_run();
  const RecordingOnDisk bad_file(r.bad), dead_file(r.dead);
  const io::RecordingReader bad_reader(bad_file.path()), dead_reader(dead_file.path());
  struct Case {
    const char* name;
    bool dead;
    pipeline::ReconstructRunOptions o;
  };
  std::vector<Case> cases;
  cases.push_back({"every frame, every plane", false, {}});
  cases.push_back({"analysis segment", false, {}});
  cases.back().o.segment = data::kSegmentAnalysis;
  cases.push_back({"plane P2, blocks of 7 frames", false, {}});
  cases.back().o.planes = {"P2"};
  cases.back().o.stream_frames = 7;
  cases.push_back({"median 5, decimate", false, {}});
  cases.back().o.preparation.median_window = 5;
  cases.push_back({"median 3, sliding, analysis segment", false, {}});
  cases.back().o.preparation.median_window = 3;
  cases.back().o.preparation.median_mode = calibration::MedianMode::kSliding;
  cases.back().o.segment = data::kSegmentAnalysis;
  cases.push_back({"dead pair excluded", true, {}});
  cases.back().o.exclude_dead = true;
  cases.push_back({"dead pair excluded, median 5, analysis segment, drift reference both", true, {}});
  cases.back().o.exclude_dead = true;
  cases.back().o.preparation.median_window = 5;
  cases.back().o.segment = data::kSegmentAnalysis;
  cases.back().o.drift_reference = calibration::DriftReference::kBoth;
  cases.push_back({"dead pair forced", true, {}});
  cases.back().o.force = true;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const data::Recording& rec = c.dead ? r.dead : r.bad;
    const io::RecordingReader& reader = c.dead ? dead_reader : bad_reader;
    const auto mem = pipeline::reconstruct_run(rec, world().s, r.calibration, c.o);
    data::TomogramCollector collector;
    pipeline::ReconstructRunResult file;
    file.summary = pipeline::reconstruct_run(reader, world().s, r.calibration, c.o, collector);
    file.tomogram = std::move(collector.tomogram());
    expect_same_tomogram(file, mem);
    EXPECT_EQ(file.tomogram.parameters_json, mem.tomogram.parameters_json);
    EXPECT_EQ(summary_without_seconds(file.summary), summary_without_seconds(mem.summary));
    long flagged = 0;
    for (const auto& p : file.summary.planes) flagged += p.flagged_frames;
    EXPECT_GT(flagged, 0);  // the bad frames are seen
    if (c.dead) {
      EXPECT_NE(file.tomogram.parameters_json.find("(1,7)"), std::string::npos) << file.tomogram.parameters_json;
    }
  }
  // Refused alike: the dead pair, neither excluded nor forced.
  data::TomogramCollector unused;
  EXPECT_THROW((void)pipeline::reconstruct_run(dead_reader, world().s, r.calibration, {}, unused), DataError);
}

TEST(InvariantPipeline, StreamedMedianImagesTheFilteredRecording) {
  // The median applied block by block while streaming (calibration::MedianFrames) against
  // the whole recording filtered first (calibration::median_filter) and imaged unfiltered.
  const auto& r = stream_run();
  const RecordingOnDisk file(r.bad);
  const io::RecordingReader reader(file.path());
  for (const auto mode : {calibration::MedianMode::kDecimate, calibration::MedianMode::kSliding}) {
    SCOPED_TRACE(calibration::to_string(mode));
    pipeline::ReconstructRunOptions o;
    o.preparation.median_window = 5;
    o.preparation.median_mode = mode;
    o.stream_frames = 64;
    data::TomogramCollector collector;
    pipeline::ReconstructRunResult streamed;
    streamed.summary = pipeline::reconstruct_run(reader, world().s, r.calibration, o, collector);
    streamed.tomogram = std::move(collector.tomogram());
    calibration::MedianOptions mo;
    mo.window = 5;
    mo.mode = mode;
    pipeline::ReconstructRunOptions unfiltered = o;
    unfiltered.preparation.median_window = 1;
    const auto whole = pipeline::reconstruct_run(calibration::median_filter(r.bad, mo).recording, world().s,
                                                 r.calibration, unfiltered);
    expect_same_tomogram(streamed, whole);
    EXPECT_EQ(streamed.summary.validation.to_json(), whole.summary.validation.to_json());
  }
}

TEST(InvariantPrepareRun, PackedBedFramesAloneGiveTheVerdictOfTheWholeRecording) {
  const auto& r = stream_run();
  const RecordingOnDisk file(r.bad);
  const io::RecordingReader reader(file.path());
  const pipeline::RunPreparationOptions o;
  const auto prep = pipeline::prepare_run(reader, r.calibration, &world().s, o);
  ASSERT_TRUE(prep.validated);
  const auto& start = r.bad.segment(data::kSegmentPackedStart);
  const auto& end = r.bad.segment(data::kSegmentPackedEnd);
  EXPECT_EQ(prep.packed_beds.frame_count(), start.size() + end.size());
  EXPECT_LT(prep.packed_beds.frame_count(), r.bad.frame_count());
  // The drift check of calibration/validation.hpp on the whole recording in memory.
  const auto whole = calibration::validate_calibration(r.bad, r.calibration, o.validation);
  EXPECT_EQ(prep.validation.to_json(), whole.to_json());
  EXPECT_EQ(prep.validation.to_json(), pipeline::prepare_run(r.bad, r.calibration, &world().s, o).validation.to_json());
  EXPECT_THROW((void)prep.recording(), Error);  // prepared from a file: no recording in memory
}

TEST(BadInputPipeline, NonFinitePackedBedFrameIsNamedByItsFrameOfTheRun) {
  const auto& r = stream_run();
  data::Recording rec = r.synth.run;
  const auto& end = rec.segment(data::kSegmentPackedEnd);
  const long frame = end.begin + 4;
  rec.planes[1].capacitance(2, frame) = std::numeric_limits<double>::quiet_NaN();
  const RecordingOnDisk file(rec);
  const io::RecordingReader reader(file.path());
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string whole = message([&] { (void)calibration::validate_calibration(rec, r.calibration, {}); });
  EXPECT_NE(whole.find("at frame " + std::to_string(frame) + " of segment 'packed-end'"), std::string::npos) << whole;
  EXPECT_EQ(message([&] {
              data::TomogramCollector c;
              (void)pipeline::reconstruct_run(reader, world().s, r.calibration, {}, c);
            }),
            whole);
  EXPECT_EQ(message([&] { (void)pipeline::prepare_run(rec, r.calibration, &world().s, {}); }), whole);
}
