#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/geometry/sensor.hpp"
#include "support/support.hpp"

using namespace ect::geometry;

namespace {
using ect::test::sensor_path;
}  // namespace

TEST(UnitSensor, LoadsThesisRig) {
  const Sensor s = load_sensor(sensor_path("pvc300-12e.toml"));
  EXPECT_EQ(s.name, "pvc300-12e");
  EXPECT_EQ(s.electrode_count, 12);
  EXPECT_EQ(s.pair_count(), 66);
  EXPECT_NEAR(s.electrode_span_rad, 25.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NEAR(s.electrode_angle(3), 90.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_EQ(s.planes.size(), 6u);
  EXPECT_NEAR(s.planes[1].z_m - s.planes[0].z_m, 0.05, 1e-12);
  EXPECT_NEAR(s.full_permittivity(), 2.25 * 0.6 + 0.4, 1e-12);
  EXPECT_EQ(s.source_sha256.size(), 64u);
}

TEST(UnitSensor, PairOrderAndIndex) {
  const Sensor s = load_sensor(sensor_path("pvc300-12e.toml"));
  const auto pairs = s.pairs();
  ASSERT_EQ(pairs.size(), 66u);
  EXPECT_EQ(pairs[0], std::make_pair(0, 1));
  EXPECT_EQ(pairs[10], std::make_pair(0, 11));
  EXPECT_EQ(pairs[11], std::make_pair(1, 2));
  EXPECT_EQ(pairs[65], std::make_pair(10, 11));
  for (int m = 0; m < 66; ++m) {
    EXPECT_EQ(s.pair_index(pairs[m].first, pairs[m].second), m);
    EXPECT_EQ(s.pair_index(pairs[m].second, pairs[m].first), m);
  }
}

TEST(UnitSensor, ClockwiseNumbering) {
  const Sensor s = load_sensor(sensor_path("lab100-8e-guarded.toml"));
  EXPECT_EQ(s.numbering, Numbering::kClockwise);
  EXPECT_NEAR(s.electrode_angle(0), std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(s.electrode_angle(2), 0.0, 1e-12);  // 90 - 2*45 degrees
  EXPECT_TRUE(s.radial_guards);
  EXPECT_EQ(s.pair_count(), 28);
}

TEST(UnitPixelGrid, ThesisMaskHas812Pixels) {
  const PixelGrid g(32, 0.15, PixelRule::kCentreInside);
  EXPECT_EQ(g.mask_count(), 812);
  EXPECT_EQ(g.pixel_count(), 1024);
  // Row 0 is at the top, column 0 at the left.
  EXPECT_GT(g.centre_y(g.index(0, 5)), 0.14);
  EXPECT_LT(g.centre_x(g.index(5, 0)), -0.14);
  EXPECT_EQ(g.pixel_at(g.centre_x(77), g.centre_y(77)), 77);
  // Inside fractions add up to the pipe area.
  const double area = g.inside_fraction().sum() * g.pixel_size() * g.pixel_size();
  EXPECT_NEAR(area, std::numbers::pi * 0.15 * 0.15, 2e-4 * area);
}

TEST(BadInputSensor, EachBrokenFileGivesItsError) {
  std::ifstream list(sensor_path("invalid/EXPECTED.tsv"));
  ASSERT_TRUE(list.good());
  std::string line;
  int n = 0;
  while (std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto tab = line.find('\t');
    const std::string file = line.substr(0, tab), expected = line.substr(tab + 1);
    SCOPED_TRACE(file);
    try {
      load_sensor(sensor_path("invalid/" + file));
      ADD_FAILURE() << "no error for " << file;
    } catch (const ect::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(expected), std::string::npos) << msg;
      EXPECT_NE(msg.find(file), std::string::npos) << "message must name the file: " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    }
    ++n;
  }
  EXPECT_GE(n, 10);
}

TEST(BadInputSensor, MissingFile) {
  EXPECT_THROW(load_sensor("/nonexistent/sensor.toml"), ect::DataError);
}
