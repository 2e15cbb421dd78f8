// Tomograms of format_version 2 describe themselves: pixel coordinates as dimension
// scales, the sensor, the recording's conditions and segments, NeXus attributes, long
// names, NaN fill values and range counts; `ect check` (check_file) checks each of them,
// and files of format_version 1 are still read.
#include <gtest/gtest.h>

#include <hdf5_hl.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/check.hpp"
#include "ect/io/tomogram_file.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

// Writes a valid two-plane tomogram, changes it with `damage`, and returns the check.
CheckReport check_after(const std::function<void(const h5::Node& root)>& damage) {
  ScratchDir dir;
  const std::string path = dir.path("t.h5");
  write_tomogram(path, make_tomogram(thesis_sensor(), 12, 2));
  {
    const h5::Node root(open_rw(path), path, "/");
    damage(root);
  }
  return check_file(path);
}

std::string string_attr(const h5::Node& n, const char* name) { return n.attr_string(name); }

}  // namespace

TEST(UnitTomogramSelfDescribing, WritesCoordinatesSensorConditionsSegmentsAndNexus) {
  ScratchDir dir;
  const std::string path = dir.path("t.h5");
  const auto& sensor = thesis_sensor();
  const data::Tomogram t = make_tomogram(sensor, 12, 2);
  write_tomogram(path, t);
  const h5::Node root = h5::open_file(path);
  EXPECT_EQ(root.attr_int("format_version"), 2);
  EXPECT_EQ(string_attr(root, "NX_class"), "NXroot");
  EXPECT_EQ(string_attr(root, "default"), "planes");
  EXPECT_EQ(string_attr(root.open_group("planes"), "default"), "P1");

  // Pixel centres: the grid's, in metres; x increasing, y decreasing (row 0 at y = +R).
  const geometry::PixelGrid grid(sensor);
  const auto x = root.open_dataset("x").read_all<double>();
  const auto y = root.open_dataset("y").read_all<double>();
  ASSERT_EQ(x.size(), 32u);
  ASSERT_EQ(y.size(), 32u);
  for (int k = 0; k < 32; ++k) {
    EXPECT_DOUBLE_EQ(x[k], grid.centre_x(k));
    EXPECT_DOUBLE_EQ(y[k], grid.centre_y(k * 32));
  }
  EXPECT_LT(y.back(), y.front());
  const h5::Node xs = root.open_dataset("x"), ys = root.open_dataset("y");
  EXPECT_GT(H5DSis_scale(xs.id()), 0);
  for (const char* rel : {"planes/P1/porosity", "planes/P2/permittivity"}) {
    const h5::Node ds = root.open_dataset(rel);
    EXPECT_GT(H5DSis_attached(ds.id(), ys.id(), 1), 0) << rel;
    EXPECT_GT(H5DSis_attached(ds.id(), xs.id(), 2), 0) << rel;
    h5::Id dcpl(H5Dget_create_plist(ds.id()));
    float fill = 0.0f;
    ASSERT_GE(H5Pget_fill_value(dcpl.get(), H5T_NATIVE_FLOAT, &fill), 0);
    EXPECT_TRUE(std::isnan(fill)) << rel;
    EXPECT_FALSE(ds.attr_string("long_name").empty()) << rel;
  }
  const h5::Node g = root.open_group("planes/P2");
  EXPECT_EQ(string_attr(g, "NX_class"), "NXdata");
  EXPECT_EQ(string_attr(g, "signal"), "porosity");
  EXPECT_EQ(g.attr_strings("axes"), (std::vector<std::string>{"time", "y", "x"}));
  EXPECT_TRUE(g.has_dataset("time") && g.has_dataset("x") && g.has_dataset("y"));
  EXPECT_EQ(g.attr_int("out_of_range_values"), t.planes[1].range.out_of_range);
  EXPECT_EQ(g.attr_int("below_range_values"), t.planes[1].range.below);
  EXPECT_EQ(g.attr_int("converted_values"), t.planes[1].range.converted);

  const data::Tomogram back = read_tomogram(path);
  ASSERT_TRUE(back.sensor.has_value());
  EXPECT_EQ(back.sensor->name, sensor.name);
  EXPECT_EQ(back.sensor->pipe_inner_radius_m, sensor.pipe_inner_radius_m);
  ASSERT_EQ(back.sensor->planes.size(), sensor.planes.size());
  EXPECT_EQ(back.sensor->planes[1].z_m, sensor.planes[1].z_m);
  ASSERT_TRUE(back.conditions.has_value());
  EXPECT_EQ(back.conditions->temperature_k, t.conditions->temperature_k);
  EXPECT_EQ(back.conditions->superficial_velocity_m_s, t.conditions->superficial_velocity_m_s);
  EXPECT_EQ(back.conditions->gas, t.conditions->gas);
  ASSERT_EQ(back.segments.size(), t.segments.size());
  EXPECT_EQ(back.segment("analysis").end, t.segment("analysis").end);
  EXPECT_EQ(back.range_policy, "extrapolate");
  EXPECT_EQ(back.planes[0].range.below, t.planes[0].range.below);
  EXPECT_EQ(back.planes[0].range.above, t.planes[0].range.above);

  const auto r = check_file(path);
  EXPECT_TRUE(r.ok) << joined(r.problems);
  EXPECT_TRUE(r.warnings.empty()) << joined(r.warnings);
  ASSERT_EQ(r.summary.segments.size(), 1u);
  EXPECT_EQ(r.summary.segments[0].name, "analysis");
}

TEST(BadInputTomogramSelfDescribing, WriterRefusesInconsistentHeaders) {
  ScratchDir dir;
  const auto bad = [&](const std::function<void(data::Tomogram&)>& change, const std::string& needle) {
    data::Tomogram t = make_tomogram(thesis_sensor(), 6, 1);
    change(t);
    try {
      write_tomogram(dir.path("t.h5"), t);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  bad([](data::Tomogram& t) { t.range_policy = "squash"; }, "range_policy = 'squash'");
  bad([](data::Tomogram& t) { t.planes[0].range.out_of_range += 1; }, "out_of_range");
  bad([](data::Tomogram& t) { t.planes[0].range.below = -1; }, "range.below = -1");
  bad([](data::Tomogram& t) { t.conditions->pressure_pa *= 2; }, "conditions.pressure_pa");
  bad([](data::Tomogram& t) { t.segments.push_back({"late", 3, 7}); }, "segment late");
  bad([](data::Tomogram& t) { t.segments.push_back({"analysis", 0, 1}); }, "segment name 'analysis'");
  bad([](data::Tomogram& t) { t.mask[500] = 1 - t.mask[500]; }, "mask pixel 500");
  bad([](data::Tomogram& t) { t.sensor->name = "other"; }, "sensor name 'other'");
  EXPECT_FALSE(std::filesystem::exists(dir.path("t.h5")));
}

TEST(UnitTomogramSelfDescribing, WithoutSensorNoCoordinatesAndCheckWarns) {
  ScratchDir dir;
  data::Tomogram t = make_tomogram(thesis_sensor(), 6, 1);
  t.sensor.reset();
  t.conditions.reset();
  write_tomogram(dir.path("t.h5"), t);
  const h5::Node root = h5::open_file(dir.path("t.h5"));
  EXPECT_FALSE(root.has_dataset("x"));
  EXPECT_FALSE(root.has_group("sensor"));
  EXPECT_EQ(root.open_group("planes/P1").attr_strings("axes"), (std::vector<std::string>{"time", ".", "."}));
  const auto r = check_file(dir.path("t.h5"));
  EXPECT_TRUE(r.ok) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.warnings, "/sensor: missing")) << joined(r.warnings);
  EXPECT_TRUE(any_contains(r.warnings, "/conditions: missing")) << joined(r.warnings);
  const data::Tomogram back = read_tomogram(dir.path("t.h5"));
  EXPECT_FALSE(back.sensor.has_value());
  EXPECT_FALSE(back.conditions.has_value());
}

// Each new attribute, group and dataset property is required by check_file.
TEST(BadInputCheckFile, TomogramVersion2AttributesAreChecked) {
  struct Case {
    const char* what;
    std::function<void(const h5::Node&)> damage;
    const char* problem;
  };
  const auto del_attr = [](const char* obj, const char* name) {
    return [=](const h5::Node& root) { ASSERT_GE(H5Adelete_by_name(root.id(), obj, name, H5P_DEFAULT), 0); };
  };
  const std::vector<Case> cases = {
      {"root NX_class", del_attr("/", "NX_class"), "/: missing attribute 'NX_class'"},
      {"root default", [](const h5::Node& r) { r.set_attr("default", "elsewhere"); },
       "attribute default = 'elsewhere', expected 'planes'"},
      {"range_policy", del_attr("/", "range_policy"), "missing attribute 'range_policy'"},
      {"entry NX_class", del_attr("/planes", "NX_class"), "/planes: missing attribute 'NX_class'"},
      {"entry default", del_attr("/planes", "default"), "/planes: missing attribute 'default'"},
      {"NXdata class", [](const h5::Node& r) { r.open_group("planes/P2").set_attr("NX_class", "NXcollection"); },
       "/planes/P2: attribute NX_class = 'NXcollection', expected 'NXdata'"},
      {"signal", del_attr("/planes/P1", "signal"), "/planes/P1: missing attribute 'signal'"},
      {"axes", [](const h5::Node& r) {
         r.open_group("planes/P1").set_attr("axes", std::vector<std::string>{"time", "row", "col"});
       },
       "/planes/P1: attribute axes = [time, row, col], expected [time, y, x]"},
      {"axis link", [](const h5::Node& r) { ASSERT_GE(H5Ldelete(r.id(), "/planes/P1/x", H5P_DEFAULT), 0); },
       "/planes/P1: axis 'x' is not a dataset of the group"},
      {"range count", del_attr("/planes/P1", "below_range_values"),
       "/planes/P1: missing attribute 'below_range_values'"},
      {"converted count", del_attr("/planes/P2", "converted_values"),
       "/planes/P2: missing attribute 'converted_values'"},
      {"plane description", del_attr("/planes/P1", "description"), "/planes/P1: missing attribute 'description'"},
      {"long_name", del_attr("/planes/P1/porosity", "long_name"),
       "/planes/P1/porosity: missing attribute 'long_name'"},
      {"image description", del_attr("/planes/P2/permittivity", "description"),
       "/planes/P2/permittivity: missing attribute 'description'"},
      {"flags long_name", del_attr("/planes/P1/frame_flags", "long_name"),
       "/planes/P1/frame_flags: missing attribute 'long_name'"},
      {"mask long_name", del_attr("/mask", "long_name"), "/mask: missing attribute 'long_name'"},
      {"time long_name", del_attr("/time", "long_name"), "/time: missing attribute 'long_name'"},
      {"x units", del_attr("/x", "units"), "/x: missing attribute 'units'"},
      {"y description", del_attr("/y", "description"), "/y: missing attribute 'description'"},
      {"plane title", del_attr("/planes/P2", "title"), "/planes/P2: missing attribute 'title'"},
      {"y missing", [](const h5::Node& r) {
         ASSERT_GE(H5Ldelete(r.id(), "/y", H5P_DEFAULT), 0);
         ASSERT_GE(H5Ldelete(r.id(), "/planes/P1/y", H5P_DEFAULT), 0);
         ASSERT_GE(H5Ldelete(r.id(), "/planes/P2/y", H5P_DEFAULT), 0);
       },
       "/y: missing dataset"},
      {"x detached", [](const h5::Node& r) {
         const h5::Node ds = r.open_dataset("planes/P2/porosity");
         ASSERT_GE(H5DSdetach_scale(ds.id(), r.open_dataset("x").id(), 2), 0);
       },
       "/planes/P2/porosity: /x is not attached to dimension 2"},
      {"y detached from mask", [](const h5::Node& r) {
         ASSERT_GE(H5DSdetach_scale(r.open_dataset("mask").id(), r.open_dataset("y").id(), 0), 0);
       },
       "/mask: /y is not attached to dimension 0"},
      {"sensor attribute", del_attr("/sensor", "plane_z_m"), "/sensor: missing attribute 'plane_z_m'"},
      {"conditions attribute", del_attr("/conditions", "superficial_velocity_m_s"),
       "/conditions: missing attribute 'superficial_velocity_m_s'"},
      {"segments group", [](const h5::Node& r) { ASSERT_GE(H5Ldelete(r.id(), "/segments", H5P_DEFAULT), 0); },
       "/segments: missing group"},
      {"fill value", [](const h5::Node& r) {
         // The same images in a dataset created without a fill value (HDF5's default 0).
         const h5::Node old = r.open_dataset("planes/P1/porosity");
         const auto v = old.read_all<float>();
         const auto dims = old.shape();
         ASSERT_GE(H5Ldelete(r.id(), "/planes/P1/porosity", H5P_DEFAULT), 0);
         const h5::Node g = r.open_group("planes/P1");
         const h5::Node ds = g.write_dataset("porosity", v.data(), dims);
         for (const char* a : {"units", "long_name", "description"}) ds.set_attr(a, "1");
         ASSERT_GE(H5DSattach_scale(ds.id(), r.open_dataset("time").id(), 0), 0);
         ASSERT_GE(H5DSattach_scale(ds.id(), r.open_dataset("y").id(), 1), 0);
         ASSERT_GE(H5DSattach_scale(ds.id(), r.open_dataset("x").id(), 2), 0);
       },
       "/planes/P1/porosity: fill value is not NaN"},
  };
  for (const auto& c : cases) {
    const auto r = check_after(c.damage);
    EXPECT_FALSE(r.ok) << c.what;
    EXPECT_TRUE(any_contains(r.problems, c.problem)) << c.what << ": " << joined(r.problems);
  }
  // Semantic: a segment out of range, and conditions that contradict the root pressure.
  auto r = check_after([](const h5::Node& root) {
    root.open_group("segments").set_attr_int64("late", std::vector<long long>{5, 13});
  });
  EXPECT_TRUE(any_contains(r.problems, "segment late = [5, 13) violates")) << joined(r.problems);
  r = check_after([](const h5::Node& root) { root.open_group("conditions").set_attr("pressure_pa", 1.0e5); });
  EXPECT_TRUE(any_contains(r.problems, "/conditions: pressure_pa = 100000 differs")) << joined(r.problems);
}

// A file as libect wrote it before format_version 2: read, and checked with a warning.
TEST(UnitTomogramSelfDescribing, ReadsFormatVersion1) {
  ScratchDir dir;
  const std::string path = dir.path("v1.h5");
  write_tomogram(path, make_tomogram(thesis_sensor(), 8, 2));
  {
    const h5::Node root(open_rw(path), path, "/");
    root.set_attr_int32("format_version", 1);
    for (const char* a : {"range_policy", "NX_class", "default"}) H5Adelete(root.id(), a);
    for (const char* p : {"/planes/P1", "/planes/P2"}) {
      const h5::Node g = root.open_group(std::string(p).substr(1));
      g.set_attr_int64("clamped_pixels", 777);
      for (const char* a : {"converted_values", "below_range_values", "above_range_values", "out_of_range_values",
                            "non_finite_values"})
        H5Adelete(g.id(), a);
    }
    for (const char* l : {"/sensor", "/conditions", "/segments"}) H5Ldelete(root.id(), l, H5P_DEFAULT);
  }
  const data::Tomogram t = read_tomogram(path);
  EXPECT_FALSE(t.sensor.has_value());
  EXPECT_FALSE(t.conditions.has_value());
  EXPECT_TRUE(t.segments.empty());
  EXPECT_EQ(t.range_policy, "");
  EXPECT_EQ(t.planes[1].range.out_of_range, 777);
  EXPECT_FALSE(t.planes[1].range.recorded());
  EXPECT_EQ(t.planes[1].range.below, -1);
  const auto r = check_file(path);
  EXPECT_TRUE(r.ok) << joined(r.problems);
  EXPECT_EQ(r.summary.format_version, 1);
  EXPECT_TRUE(any_contains(r.warnings, "format_version 1")) << joined(r.warnings);
}

TEST(BadInputTomogramSelfDescribing, NewerVersionIsRefusedWithTheSupportedOnes) {
  ScratchDir dir;
  const std::string path = dir.path("v3.h5");
  write_tomogram(path, make_tomogram(thesis_sensor(), 4, 1));
  {
    const h5::Node root(open_rw(path), path, "/");
    root.set_attr_int32("format_version", 3);
  }
  try {
    read_tomogram_header(path);
    FAIL() << "version 3 accepted";
  } catch (const DataError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("format_version = 3"), std::string::npos) << m;
    EXPECT_NE(m.find("supported: 1, 2"), std::string::npos) << m;
    EXPECT_NE(m.find("newer libect"), std::string::npos) << m;
  }
  const auto r = check_file(path);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(any_contains(r.problems, "format_version = 3 is not supported (supported: 1, 2)")) << joined(r.problems);
}
