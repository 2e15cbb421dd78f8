// check_file on valid and damaged files of every kind.
#include <gtest/gtest.h>

#include <hdf5_hl.h>

#include <functional>

#include "ect/io/calibration_file.hpp"
#include "ect/io/check.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

}  // namespace

TEST(UnitCheckFile, ValidFilesOfEveryKindPass) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_recording(dir.path("r.h5"), make_recording(sensor, 40, 2));
  write_calibration(dir.path("c.h5"), make_calibration(sensor, 3));
  write_sensitivity(dir.path("s.h5"), make_sensitivity(sensor));
  write_tomogram(dir.path("t.h5"), make_tomogram(sensor, 30, 2));
  const std::pair<const char*, FileKind> files[] = {{"r.h5", FileKind::kRecording},
                                                    {"c.h5", FileKind::kCalibration},
                                                    {"s.h5", FileKind::kSensitivity},
                                                    {"t.h5", FileKind::kTomogram}};
  for (const auto& [name, kind] : files) {
    const auto r = check_file(dir.path(name));
    EXPECT_EQ(r.kind, kind) << name;
    EXPECT_TRUE(r.ok) << name << ": " << joined(r.problems);
    EXPECT_TRUE(r.problems.empty()) << name;
    EXPECT_EQ(r.summary.format_version, kind == FileKind::kTomogram ? 2 : 1) << name;
    EXPECT_EQ(r.summary.sensor_name, "pvc300-12e") << name;
  }
  const auto rec = check_file(dir.path("r.h5"));
  EXPECT_EQ(rec.summary.frames, 40);
  EXPECT_EQ(rec.summary.pair_count, 66);
  EXPECT_EQ(rec.summary.planes, (std::vector<std::string>{"P1", "P2"}));
  EXPECT_EQ(rec.summary.segments.size(), 3u);
  EXPECT_NEAR(rec.summary.duration_s, 0.39, 1e-12);
  EXPECT_TRUE(rec.warnings.empty()) << joined(rec.warnings);
  const auto tomo = check_file(dir.path("t.h5"));
  EXPECT_EQ(tomo.summary.mask_pixels, 812);
  EXPECT_EQ(tomo.summary.flagged_frames, 4);  // two flagged frames per plane
  const auto sens = check_file(dir.path("s.h5"));
  EXPECT_EQ(sens.summary.mask_pixels, 812);
  EXPECT_EQ(sens.summary.electrode_count, 12);

  const auto j = to_json(rec);
  EXPECT_EQ(j.at("kind"), "recording");
  EXPECT_EQ(j.at("ok"), true);
  EXPECT_EQ(j.at("summary").at("frames"), 40);
  EXPECT_EQ(j.at("summary").at("segments").at(1).at("name"), "analysis");
  EXPECT_NE(to_text(rec).find("valid"), std::string::npos);
}

TEST(BadInputCheckFile, ListsEveryStructuralProblem) {
  ScratchDir dir;
  write_recording(dir.path("r.h5"), make_recording(thesis_sensor(), 20, 2));
  {
    h5::Node root(open_rw(dir.path("r.h5")), dir.path("r.h5"), "/");
    H5Adelete(root.id(), "frame_rate_hz");
    H5Adelete(root.open_group("conditions").id(), "gas");
    H5Ldelete(root.id(), "/planes/P2/capacitance", H5P_DEFAULT);
    root.set_attr("electrode_count", 12.0);  // float, not integer
  }
  const auto r = check_file(dir.path("r.h5"));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.kind, FileKind::kRecording);
  EXPECT_TRUE(any_contains(r.problems, "missing attribute 'frame_rate_hz'")) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.problems, "/conditions: missing attribute 'gas'")) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.problems, "/planes/P2/capacitance: missing dataset")) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.problems, "'electrode_count' has type class floating point")) << joined(r.problems);
  EXPECT_GE(r.problems.size(), 4u);
  EXPECT_EQ(to_json(r).at("ok"), false);
  EXPECT_NE(to_text(r).find("INVALID"), std::string::npos);
}

TEST(BadInputCheckFile, SemanticProblemsComeFromTheReader) {
  ScratchDir dir;
  write_calibration(dir.path("c.h5"), make_calibration(thesis_sensor(), 1));
  {
    // C_H = C_L on every pair violates the calibration's constraint.
    h5::Node root(open_rw(dir.path("c.h5")), dir.path("c.h5"), "/");
    const auto low = root.open_dataset("planes/P1/c_low").read_all<double>();
    const h5::Node high = root.open_dataset("planes/P1/c_high");
    H5Dwrite(high.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, low.data());
  }
  const auto r = check_file(dir.path("c.h5"));
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(any_contains(r.problems, "C_H")) << joined(r.problems);
}

TEST(BadInputCheckFile, TimeMustBeAttachedDimensionScale) {
  ScratchDir dir;
  write_recording(dir.path("r.h5"), make_recording(thesis_sensor(), 20, 1));
  {
    h5::Node root(open_rw(dir.path("r.h5")), dir.path("r.h5"), "/");
    const h5::Node time = root.open_dataset("time");
    const h5::Node cap = root.open_dataset("planes/P1/capacitance");
    ASSERT_GE(H5DSdetach_scale(cap.id(), time.id(), 0), 0);
  }
  const auto r = check_file(dir.path("r.h5"));
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(any_contains(r.problems, "/planes/P1/capacitance: /time is not attached")) << joined(r.problems);
}

TEST(BadInputCheckFile, TomogramPixelsOutsideMaskMustBeNan) {
  ScratchDir dir;
  write_tomogram(dir.path("t.h5"), make_tomogram(thesis_sensor(), 10, 1));
  {
    h5::Node root(open_rw(dir.path("t.h5")), dir.path("t.h5"), "/");
    const h5::Node ds = root.open_dataset("planes/P1/porosity");
    std::vector<float> v = ds.read_all<float>();
    v[0] = 0.5f;  // corner pixel of frame 0: outside the mask
    v[1024 * 3 + 1] = 0.25f;
    H5Dwrite(ds.id(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
  const auto r = check_file(dir.path("t.h5"));
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(any_contains(r.problems, "/planes/P1: 2 pixel values outside the mask are not NaN")) << joined(r.problems);
}

TEST(BadInputCheckFile, ForeignAndUnreadableFiles) {
  ScratchDir dir;
  {
    // An HDF5 file that is not a libect file.
    h5::silence_error_stack();
    h5::Id f(H5Fcreate(dir.path("other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    ASSERT_TRUE(f.valid());
  }
  const auto r = check_file(dir.path("other.h5"));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.kind, FileKind::kUnknown);
  EXPECT_TRUE(any_contains(r.problems, "not a libect file"));
  EXPECT_EQ(detect_file_kind(dir.path("other.h5")), FileKind::kUnknown);
  write_text(dir.path("x.h5"), "not hdf5");
  EXPECT_THROW(check_file(dir.path("x.h5")), DataError);
  EXPECT_THROW(check_file(dir.path("nothing.h5")), DataError);
}

TEST(UnitCheckFile, WarnsWhenFrameRateDisagreesWithTime) {
  ScratchDir dir;
  auto rec = make_recording(thesis_sensor(), 20, 1);
  rec.frame_rate_hz = 200.0;  // /time is at 100 Hz
  write_recording(dir.path("r.h5"), rec);
  const auto r = check_file(dir.path("r.h5"));
  EXPECT_TRUE(r.ok);
  EXPECT_TRUE(any_contains(r.warnings, "frame_rate_hz = 200")) << joined(r.warnings);
}
