// io::write_tomogram_vtkhdf: the VTKHDF 2.0 ImageData view of one plane links the tomogram's
// images and times (HDF5 external links, read through here with the io layer) and copies only
// the mask; the geometry puts cell (i, j) at the pixel centre (x_i, y_j) of the plane.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "ect/core/error.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/io/tomogram_vtkhdf.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

H5L_type_t link_type(const h5::Node& root, const std::string& path) {
  H5L_info_t info;
  EXPECT_GE(H5Lget_info(root.id(), path.c_str(), &info, H5P_DEFAULT), 0) << path;
  return info.type;
}

bool same_bytes(const std::vector<float>& a, const Eigen::MatrixXf& b) {
  return a.size() == static_cast<std::size_t>(b.size()) && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST(UnitTomogramVtkhdf, LinksThePlanesImagesAndTimesAndPlacesThePixels) {
  ScratchDir dir;
  const std::string tomo = dir.path("run.h5");
  const auto sensor = thesis_sensor();
  write_tomogram(tomo, make_tomogram(sensor, 12, 2));
  const data::Tomogram t = read_tomogram(tomo);  // NaN outside the mask, as stored
  const std::string out = dir.path("run_P2.vtkhdf");
  const VtkhdfSummary sum = write_tomogram_vtkhdf(tomo, "P2", out);
  EXPECT_EQ(sum.data_file, "run.h5");  // beside the tomogram: by name
  EXPECT_EQ(sum.frames, 12);
  EXPECT_EQ(sum.plane, "P2");
  const int n = sensor.grid_size;
  ASSERT_EQ(sum.grid_size, n);

  const h5::Node root = h5::open_file(out);
  const h5::Node v = root.open_group("VTKHDF");
  EXPECT_EQ(v.attr_ints("Version"), (std::vector<long long>{2, 0}));
  EXPECT_EQ(v.attr_string("Type"), "ImageData");
  EXPECT_EQ(v.attr_ints("WholeExtent"), (std::vector<long long>{0, n, 0, n, 0, 0}));
  const geometry::PixelGrid grid(sensor);
  const auto origin = v.attr_doubles("Origin"), spacing = v.attr_doubles("Spacing");
  const auto direction = v.attr_doubles("Direction");
  ASSERT_EQ(origin.size(), 3u);
  ASSERT_EQ(direction.size(), 9u);
  EXPECT_EQ(origin[2], sensor.planes[1].z_m);
  // Cell (i, j) centre = Origin + Direction ((i + 1/2) h, (j + 1/2) h, 0) = pixel (row j, col i).
  for (int k : {0, n / 2, n - 1}) {
    const int p = grid.index(k, k);
    EXPECT_NEAR(origin[0] + direction[0] * (k + 0.5) * spacing[0], grid.centre_x(p), 1e-15);
    EXPECT_NEAR(origin[1] + direction[4] * (k + 0.5) * spacing[1], grid.centre_y(p), 1e-15);
  }

  for (const char* q : {"porosity", "permittivity"}) {
    const std::string path = std::string("/VTKHDF/CellData/") + q;
    EXPECT_EQ(link_type(root, path), H5L_TYPE_EXTERNAL) << q;
    const h5::Node ds = root.open_dataset(path.substr(1));  // resolved into run.h5
    EXPECT_EQ(ds.shape(), (std::vector<hsize_t>{12, static_cast<hsize_t>(n), static_cast<hsize_t>(n)}));
    const auto& plane = t.planes[1];
    EXPECT_TRUE(same_bytes(ds.read_all<float>(), q == std::string("porosity") ? plane.porosity : plane.permittivity))
        << q;
  }
  const auto mask = root.open_dataset("VTKHDF/CellData/mask");
  EXPECT_EQ(link_type(root, "/VTKHDF/CellData/mask"), H5L_TYPE_HARD);  // the one copy
  EXPECT_EQ(mask.shape(), (std::vector<hsize_t>{1, static_cast<hsize_t>(n), static_cast<hsize_t>(n)}));
  const auto m = mask.read_all<std::uint8_t>();
  EXPECT_TRUE(std::equal(m.begin(), m.end(), t.mask.begin()));
  const h5::Node steps = v.open_group("Steps");
  EXPECT_EQ(steps.attr_int("NSteps"), 12);
  EXPECT_EQ(link_type(root, "/VTKHDF/Steps/Values"), H5L_TYPE_EXTERNAL);
  const auto time = steps.open_dataset("Values").read_all<double>();
  EXPECT_TRUE(std::equal(time.begin(), time.end(), t.time_s.data()));
  const auto offsets = steps.open_dataset("CellDataOffsets/mask").read_all<std::int64_t>();
  EXPECT_EQ(offsets, std::vector<std::int64_t>(12, 0));
  EXPECT_LT(std::filesystem::file_size(out), std::filesystem::file_size(tomo));
}

TEST(UnitTomogramVtkhdf, ElsewhereTheTomogramIsLinkedByItsAbsolutePath) {
  ScratchDir dir;
  const std::string tomo = dir.path("run.h5");
  write_tomogram(tomo, make_tomogram(thesis_sensor(), 5, 1));
  std::filesystem::create_directories(dir.dir() / "view");
  const std::string out = dir.path("view/p1.vtkhdf");
  const VtkhdfSummary sum = write_tomogram_vtkhdf(tomo, "P1", out);
  EXPECT_EQ(sum.data_file, std::filesystem::absolute(tomo).lexically_normal().string());
  const h5::Node root = h5::open_file(out);
  EXPECT_EQ(root.open_dataset("VTKHDF/CellData/porosity").shape()[0], 5u);
}

TEST(BadInputTomogramVtkhdf, AnUnknownPlaneIsRefusedNamingThePlanesAndNothingIsWritten) {
  ScratchDir dir;
  const std::string tomo = dir.path("run.h5");
  write_tomogram(tomo, make_tomogram(thesis_sensor(), 5, 2));
  const std::string out = dir.path("x.vtkhdf");
  try {
    write_tomogram_vtkhdf(tomo, "P9", out);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no plane 'P9' (planes: P1, P2)"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"run.h5"});
}
