// Readers and writers faced with missing, foreign, damaged or inconsistent files.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

// Runs `f`, expecting a DataError whose message contains every needle.
void expect_data_error(const std::function<void()>& f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const DataError& e) {
    const std::string msg = e.what();
    for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

using Reader = std::function<void(const std::string&)>;
const std::vector<std::pair<std::string, Reader>>& all_readers() {
  static const std::vector<std::pair<std::string, Reader>> readers = {
      {"recording", [](const std::string& p) { (void)read_recording(p); }},
      {"calibration", [](const std::string& p) { (void)read_calibration(p); }},
      {"sensitivity", [](const std::string& p) { (void)read_sensitivity(p); }},
      {"tomogram", [](const std::string& p) { (void)read_tomogram(p); }},
  };
  return readers;
}

void truncate_to_half(const std::string& path) {
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
}

}  // namespace

TEST(BadInputFiles, MissingFileIsNamed) {
  for (const auto& [kind, read] : all_readers())
    expect_data_error([&] { read("/nonexistent/dir/x.h5"); }, {"/nonexistent/dir/x.h5", "does not exist"});
}

TEST(BadInputFiles, NonHdf5FileCannotBeOpened) {
  ScratchDir dir;
  write_text(dir.path("x.h5"), "time,c1\n0,1\n");
  for (const auto& [kind, read] : all_readers())
    expect_data_error([&] { read(dir.path("x.h5")); }, {dir.path("x.h5"), "cannot open as HDF5 (truncated or corrupt?)"});
}

TEST(BadInputFiles, TruncatedFilesAreDataErrors) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_recording(dir.path("r.h5"), make_recording(sensor, 400, 2));
  write_calibration(dir.path("c.h5"), make_calibration(sensor, 2));
  write_sensitivity(dir.path("s.h5"), make_sensitivity(sensor));
  write_tomogram(dir.path("t.h5"), make_tomogram(sensor, 100, 1));
  const std::vector<std::string> names = {"r.h5", "c.h5", "s.h5", "t.h5"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    truncate_to_half(dir.path(names[i]));
    expect_data_error([&] { all_readers()[i].second(dir.path(names[i])); }, {dir.path(names[i])});
  }
}

TEST(BadInputFiles, WrongFormatAttributeIsNamed) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_calibration(dir.path("c.h5"), make_calibration(sensor, 1));
  expect_data_error([&] { (void)read_recording(dir.path("c.h5")); },
                    {dir.path("c.h5"), "not a libect recording", "format = 'libect-calibration'"});
  expect_data_error([&] { (void)read_tomogram(dir.path("c.h5")); }, {"not a libect tomogram"});
  {
    auto f = open_rw(dir.path("c.h5"));
    ASSERT_TRUE(f.valid());
    H5Adelete(f.get(), "format");
  }
  expect_data_error([&] { (void)read_calibration(dir.path("c.h5")); }, {"not a libect calibration", "no 'format'"});
}

TEST(BadInputFiles, UnsupportedVersionIsRejected) {
  ScratchDir dir;
  write_recording(dir.path("r.h5"), make_recording(thesis_sensor(), 10, 1));
  {
    h5::Node root(open_rw(dir.path("r.h5")), dir.path("r.h5"), "/");
    root.set_attr_int32("format_version", 2);
  }
  expect_data_error([&] { (void)read_recording(dir.path("r.h5")); }, {"format_version = 2"});
}

TEST(BadInputFiles, MissingDatasetIsNamed) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_recording(dir.path("r.h5"), make_recording(sensor, 10, 2));
  write_sensitivity(dir.path("s.h5"), make_sensitivity(sensor));
  write_tomogram(dir.path("t.h5"), make_tomogram(sensor, 10, 1));
  {
    auto f = open_rw(dir.path("r.h5"));
    ASSERT_GE(H5Ldelete(f.get(), "/planes/P2/capacitance", H5P_DEFAULT), 0);
    auto g = open_rw(dir.path("s.h5"));
    ASSERT_GE(H5Ldelete(g.get(), "/sensitivity/normalised", H5P_DEFAULT), 0);
    auto h = open_rw(dir.path("t.h5"));
    ASSERT_GE(H5Ldelete(h.get(), "/time", H5P_DEFAULT), 0);
  }
  expect_data_error([&] { (void)read_recording(dir.path("r.h5")); },
                    {dir.path("r.h5"), "missing dataset /planes/P2/capacitance"});
  expect_data_error([&] { (void)read_sensitivity(dir.path("s.h5")); }, {"missing dataset /sensitivity/normalised"});
  expect_data_error([&] { (void)read_tomogram(dir.path("t.h5")); }, {"missing dataset /time"});
}

TEST(BadInputFiles, WrongPairCountIsRejected) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_recording(dir.path("r.h5"), make_recording(sensor, 10, 1));
  {
    // Replace P1's capacitance by a 10 x 65 block: one pair short.
    h5::Node root(open_rw(dir.path("r.h5")), dir.path("r.h5"), "/");
    ASSERT_GE(H5Ldelete(root.id(), "/planes/P1/capacitance", H5P_DEFAULT), 0);
    const Eigen::MatrixXd c = Eigen::MatrixXd::Constant(65, 10, 1e-14);
    root.open_group("planes/P1").write_dataset("capacitance", c.data(), {10, 65});
  }
  expect_data_error([&] { (void)read_recording(dir.path("r.h5")); },
                    {"/planes/P1/capacitance", "shape 10x65", "expected 10x66"});
  // A calibration claiming 13 electrodes has the wrong /pairs.
  write_calibration(dir.path("c.h5"), make_calibration(sensor, 1));
  {
    h5::Node root(open_rw(dir.path("c.h5")), dir.path("c.h5"), "/");
    root.set_attr_int32("electrode_count", 13);
  }
  expect_data_error([&] { (void)read_calibration(dir.path("c.h5")); }, {"/pairs", "shape 66x2", "expected 78x2"});
}

TEST(BadInputFiles, PairOrderIsChecked) {
  ScratchDir dir;
  write_calibration(dir.path("c.h5"), make_calibration(thesis_sensor(), 1));
  {
    h5::Node root(open_rw(dir.path("c.h5")), dir.path("c.h5"), "/");
    ASSERT_GE(H5Ldelete(root.id(), "/pairs", H5P_DEFAULT), 0);
    std::vector<std::int32_t> pairs;
    for (int a = 1; a <= 12; ++a)
      for (int b = a + 1; b <= 12; ++b) {
        pairs.push_back(b);  // reversed
        pairs.push_back(a);
      }
    root.write_dataset("pairs", pairs.data(), {66, 2});
  }
  expect_data_error([&] { (void)read_calibration(dir.path("c.h5")); }, {"/pairs", "row 0 = (2,1)", "expected (1,2)"});
}

TEST(BadInputFiles, SensitivityMaskMustMatchSensor) {
  ScratchDir dir;
  write_sensitivity(dir.path("s.h5"), make_sensitivity(thesis_sensor()));
  {
    // Mark the corner pixel (outside the pipe) as imaged.
    h5::Node root(open_rw(dir.path("s.h5")), dir.path("s.h5"), "/");
    const h5::Node mask = root.open_dataset("mask");
    auto v = mask.read_all<std::uint8_t>();
    v[0] = 1;
    ASSERT_GE(H5Dwrite(mask.id(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  expect_data_error([&] { (void)read_sensitivity(dir.path("s.h5")); },
                    {"/mask", "pixel 0 (row 0, col 0) differs from the mask"});
}

TEST(BadInputFiles, SensitivityWithInvalidStoredSensorIsRejected) {
  ScratchDir dir;
  write_sensitivity(dir.path("s.h5"), make_sensitivity(thesis_sensor()));
  {
    h5::Node root(open_rw(dir.path("s.h5")), dir.path("s.h5"), "/");
    root.open_group("sensor").set_attr("screen_radius_m", 0.1);
  }
  expect_data_error([&] { (void)read_sensitivity(dir.path("s.h5")); }, {"/sensor", "screen.radius_m"});
}

TEST(BadInputFiles, SegmentOutOfRangeIsRejectedOnRead) {
  ScratchDir dir;
  write_recording(dir.path("r.h5"), make_recording(thesis_sensor(), 10, 1));
  {
    h5::Node root(open_rw(dir.path("r.h5")), dir.path("r.h5"), "/");
    root.open_group("segments").set_attr_int64("analysis", std::vector<long long>{2, 11});
  }
  expect_data_error([&] { (void)read_recording(dir.path("r.h5")); }, {"segment 'analysis'", "[2, 11)"});
}

TEST(BadInputFiles, WrongAttributeTypeIsNamed) {
  ScratchDir dir;
  write_recording(dir.path("r.h5"), make_recording(thesis_sensor(), 10, 1));
  {
    h5::Node root(open_rw(dir.path("r.h5")), dir.path("r.h5"), "/");
    root.set_attr("electrode_count", std::string("twelve"));
  }
  expect_data_error([&] { (void)read_recording(dir.path("r.h5")); },
                    {"attribute 'electrode_count'", "type class string", "expected integer"});
}

TEST(BadInputWriters, FailureLeavesNoFileAndNoTemporary) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  const auto rec = make_recording(sensor, 10, 1);
  // 1. Directory does not exist: creating the temporary fails.
  EXPECT_THROW(write_recording(dir.path("missing/r.h5"), rec), Error);
  EXPECT_TRUE(dir.entries().empty());
  // 2. The final rename fails (target is a non-empty directory) after the
  //    whole file was written: the temporary must be removed.
  std::filesystem::create_directories(dir.path("busy/sub"));
  for (const auto& write : std::vector<std::function<void(const std::string&)>>{
           [&](const std::string& p) { write_recording(p, rec); },
           [&](const std::string& p) { write_calibration(p, make_calibration(sensor, 1)); },
           [&](const std::string& p) { write_sensitivity(p, make_sensitivity(sensor)); },
           [&](const std::string& p) { write_tomogram(p, make_tomogram(sensor, 5, 1)); }}) {
    try {
      write(dir.path("busy"));
      ADD_FAILURE() << "no exception";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot rename"), std::string::npos) << e.what();
    }
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"busy"});
  }
  // 3. Invalid data is refused before anything is created.
  auto bad = rec;
  bad.planes[0].capacitance.conservativeResize(65, Eigen::NoChange);
  EXPECT_THROW(write_recording(dir.path("r.h5"), bad), DataError);
  auto dup = make_recording(sensor, 10, 2);
  dup.planes[1].name = dup.planes[0].name;
  EXPECT_THROW(write_recording(dir.path("r.h5"), dup), DataError);
  auto badcal = make_calibration(sensor, 1);
  badcal.planes[0].c_high = badcal.planes[0].c_low;
  EXPECT_THROW(write_calibration(dir.path("c.h5"), badcal), DataError);
  auto badsens = make_sensitivity(sensor);
  badsens.raw.conservativeResize(Eigen::NoChange, 1000);
  EXPECT_THROW(write_sensitivity(dir.path("s.h5"), badsens), Error);
  auto badtomo = make_tomogram(sensor, 5, 1);
  badtomo.parameters_json = "{iterations: 5";
  EXPECT_THROW(write_tomogram(dir.path("t.h5"), badtomo), DataError);
  badtomo = make_tomogram(sensor, 5, 1);
  badtomo.mask.pop_back();
  EXPECT_THROW(write_tomogram(dir.path("t.h5"), badtomo), DataError);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"busy"});
}

TEST(BadInputWriters, OverwritesAnExistingOutputAtomically) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_recording(dir.path("r.h5"), make_recording(sensor, 10, 1));
  write_recording(dir.path("r.h5"), make_recording(sensor, 20, 2));
  const auto back = read_recording(dir.path("r.h5"));
  EXPECT_EQ(back.frame_count(), 20);
  EXPECT_EQ(back.planes.size(), 2u);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"r.h5"});
}
