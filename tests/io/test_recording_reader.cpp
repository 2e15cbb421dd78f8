// io::RecordingReader: the recording file read block by block (what `ect reconstruct`
// streams from). Partial reads are slices of the whole read; bad planes and ranges are
// named; read_recording is the reader reading everything.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "ect/core/error.hpp"
#include "ect/io/recording_file.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(UnitRecordingFile, ReaderBlocksAreSlicesOfTheWholeRead) {
  ScratchDir dir;
  const auto rec = make_recording(thesis_sensor(), 600, 2);  // 600 frames: three chunks of 256
  const std::string path = dir.path("rec.h5");
  write_recording(path, rec);
  const RecordingReader reader(path);
  const data::Recording& h = reader.header();
  EXPECT_EQ(h.frame_count(), 600);
  ASSERT_EQ(h.planes.size(), 2u);
  EXPECT_EQ(h.planes[1].name, rec.planes[1].name);
  EXPECT_EQ(h.planes[1].capacitance.size(), 0);  // a header: no capacitances
  EXPECT_TRUE(bit_equal(h.time_s, rec.time_s));
  ASSERT_EQ(h.segments.size(), rec.segments.size());
  EXPECT_EQ(h.segments[0].end, rec.segments[0].end);
  EXPECT_EQ(h.description, rec.description);
  EXPECT_EQ(h.conditions.gas, rec.conditions.gas);
  const auto whole = read_recording(path);
  // Within a chunk, across chunk boundaries, the last frame (a single frame).
  const std::pair<long, long> ranges[] = {{0, 600}, {3, 17}, {250, 270}, {255, 513}, {599, 600}};
  for (std::size_t p = 0; p < 2; ++p)
    for (const auto& [b, e] : ranges) {
      Eigen::MatrixXd block(rec.pair_count(), e - b);
      reader.read_frames(p, b, block);
      EXPECT_TRUE(bit_equal(block, Eigen::MatrixXd(whole.planes[p].capacitance.middleCols(b, e - b))))
          << "plane " << p << " frames [" << b << ", " << e << ")";
      EXPECT_TRUE(bit_equal(block, Eigen::MatrixXd(rec.planes[p].capacitance.middleCols(b, e - b))));
    }
  Eigen::MatrixXd nothing(rec.pair_count(), 0);
  EXPECT_NO_THROW(reader.read_frames(0, 600, nothing));  // an empty block at the end is no error
  // Into the left columns of a larger buffer (what the pipeline does).
  Eigen::MatrixXd buffer = Eigen::MatrixXd::Zero(rec.pair_count(), 64);
  auto left = buffer.leftCols(10);
  reader.read_frames(1, 590, left);
  EXPECT_TRUE(bit_equal(Eigen::MatrixXd(buffer.leftCols(10)), Eigen::MatrixXd(rec.planes[1].capacitance.rightCols(10))));
  EXPECT_EQ(buffer.rightCols(54).cwiseAbs().maxCoeff(), 0.0);  // nothing beyond the block written
}

TEST(BadInputRecordingFile, ReaderNamesTheBadPlaneOrRange) {
  ScratchDir dir;
  const auto rec = make_recording(thesis_sensor(), 300, 2);
  const std::string path = dir.path("rec.h5");
  write_recording(path, rec);
  const RecordingReader reader(path);
  Eigen::MatrixXd block(rec.pair_count(), 10);
  std::string msg = message_of([&] { reader.read_frames(2, 0, block); });
  EXPECT_NE(msg.find("file " + path), std::string::npos) << msg;
  EXPECT_NE(msg.find("plane index 2 violates < planes = 2"), std::string::npos) << msg;
  msg = message_of([&] { reader.read_frames(1, 295, block); });
  EXPECT_NE(msg.find("plane " + rec.planes[1].name + ": frames [295, 305)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("frames = 300"), std::string::npos) << msg;
  msg = message_of([&] { reader.read_frames(0, -1, block); });
  EXPECT_NE(msg.find("frames [-1, 9)"), std::string::npos) << msg;
  Eigen::MatrixXd wrong_rows(rec.pair_count() - 1, 10);
  msg = message_of([&] { reader.read_frames(0, 0, wrong_rows); });
  EXPECT_NE(msg.find("expected pairs = " + std::to_string(rec.pair_count())), std::string::npos) << msg;
  EXPECT_THROW(reader.read_frames(1, 295, block), DataError);
}

TEST(BadInputRecordingFile, ReaderChecksTheHeaderOnOpening) {
  ScratchDir dir;
  auto rec = make_recording(thesis_sensor(), 300, 2);
  const std::string path = dir.path("rec.h5");
  write_recording(path, rec);
  {  // a segment beyond the frames, written behind the writer's back
    auto root = h5::Node(h5::Id(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)), path, "/");
    root.open_group("segments").set_attr_int64("late", std::vector<long long>{250, 400});
  }
  const std::string msg = message_of([&] { const RecordingReader reader(path); });
  EXPECT_NE(msg.find("file " + path + ": segment 'late' = [250, 400) violates"), std::string::npos) << msg;
  EXPECT_EQ(message_of([&] { (void)read_recording(path); }), msg);  // the same checks
  EXPECT_NE(message_of([&] { const RecordingReader reader(dir.path("missing.h5")); }).find("does not exist"),
            std::string::npos);
}
