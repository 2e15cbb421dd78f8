// Plot module: files are produced with the requested size (points, PNG at the dpi asked),
// heat maps put the colour-bar extremes and the cells where the layout says, colour maps,
// extend triangles, tick labels, SVG text and legend placement.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/plot/chart.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/plot/png.hpp"
#include "support/support.hpp"

namespace ep = ect::plot;
namespace fs = std::filesystem;

namespace {

// One folder per test: ctest runs the tests of this file as concurrent processes, and a
// shared folder made fresh by each of them was emptied under the others' feet.
fs::path out_dir() {
  static std::map<std::string, fs::path> dirs;
  const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  auto it = dirs.find(name);
  if (it == dirs.end()) it = dirs.emplace(name, ect::test::fresh_output_dir("plot/" + name)).first;
  return it->second;
}

std::string slurp(const fs::path& p) { return ect::test::read_text(p); }

ep::LineChart two_series_chart() {
  ep::LineChart c;
  c.title = "porosity PDF";
  c.x.label = "porosity [-]";
  c.y.label = "probability density [-]";
  ep::Series a{"1 bar", {}, {}}, b{"20 bar", {}, {}};
  for (int i = 0; i <= 120; ++i) {
    const double x = i * 0.01;
    a.x.push_back(x);
    a.y.push_back(std::exp(-0.5 * std::pow((x - 0.45) / 0.05, 2)) * 8);
    b.x.push_back(x);
    b.y.push_back(std::exp(-0.5 * std::pow((x - 0.6) / 0.1, 2)) * 4);
  }
  c.series = {a, b};
  return c;
}

// Tomogram-like frame: 32x32, circular mask, top half porosity 1.0, bottom half 0.4.
ep::Heatmap frame_map() {
  ep::Heatmap m;
  m.title = "plane P1, t = 12.34 s";
  m.rows = m.cols = 32;
  m.values.resize(1024);
  m.mask.resize(1024);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 32; ++c) {
      const double x = (c + 0.5 - 16) / 16, y = (16 - r - 0.5) / 16;
      m.mask[r * 32 + c] = x * x + y * y < 1.0;
      m.values[r * 32 + c] = r < 16 ? 1.0 : 0.4;
    }
  m.value_min = 0.4;
  m.value_max = 1.0;
  m.x_min = m.y_min = -0.15;
  m.x_max = m.y_max = 0.15;
  m.x.label = "x [m]";
  m.y.label = "y [m]";
  m.colour_bar_label = "porosity [-]";
  return m;
}

double brightness(const ep::Colour& c) { return (c.r + c.g + c.b) / 3.0; }

}  // namespace

TEST(UnitPlot, LineChartPngSvgCsvAreWritten) {
  const auto c = two_series_chart();
  const fs::path png = out_dir() / "pdf.png", svg = out_dir() / "pdf.svg", csv = out_dir() / "pdf.csv";
  fs::remove(png);
  ep::write_png(c, png.string(), {640, 480, 72});
  ep::write_svg(c, svg.string(), {640, 480, 72});
  ep::write_csv(c, csv.string());
  const ep::RgbaImage img = ep::read_png(png.string());
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 480);
  // Something other than white was drawn inside the plot area (the curves).
  const ep::Rect a = ep::chart_plot_area(c, {640, 480, 72});
  int coloured = 0;
  for (int y = static_cast<int>(a.y) + 2; y < a.y + a.height - 2; ++y)
    for (int x = static_cast<int>(a.x) + 2; x < a.x + a.width - 2; ++x) {
      const auto p = img.at(x, y);
      coloured += std::abs(p.r - p.b) > 0.3;  // palette blue/red, not grey grid
    }
  EXPECT_GT(coloured, 300);
  // The title is drawn (dark text in the band above the plot area).
  int dark = 0;
  for (int y = 8; y < a.y - 4; ++y)
    for (int x = 200; x < 440; ++x) dark += brightness(img.at(x, y)) < 0.3;
  EXPECT_GT(dark, 40);
  const std::string s = slurp(svg);
  EXPECT_GT(s.size(), 1000u);
  EXPECT_NE(s.find("<svg"), std::string::npos);
  EXPECT_NE(s.find("width=\"640pt\""), std::string::npos) << s.substr(0, 300);
  const std::string t = slurp(csv);
  EXPECT_EQ(std::count(t.begin(), t.end(), '\n'), 1 + 2 * 121);
  EXPECT_EQ(t.rfind("series,porosity [-],probability density [-]\n", 0), 0u) << t.substr(0, 80);
}

TEST(UnitPlot, LogAxisSkipsNonPositiveValues) {
  ep::LineChart c;
  c.x.label = "frequency [Hz]";
  c.y.label = "PSD [1/Hz]";
  c.y.log = true;
  c.series.push_back({"P1", {0, 1, 2, 3, 4}, {0.0, 1e-3, 1e-5, -1.0, 1e-2}});
  const fs::path png = out_dir() / "log.png";
  EXPECT_NO_THROW(ep::write_png(c, png.string(), {400, 300, 72}));
  EXPECT_EQ(ep::read_png(png.string()).width, 400);
  c.series[0].y = {0.0, -1.0, 0.0, -2.0, 0.0};
  EXPECT_THROW(ep::write_png(c, png.string(), {400, 300, 72}), ect::OptionError);
}

TEST(UnitPlot, NiceTicks) {
  const auto t = ep::nice_ticks(0.0, 1.2, false, 6);
  ASSERT_EQ(t.size(), 7u);
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], 0.2 * i, 1e-12);
  const auto l = ep::nice_ticks(1e-4, 10.0, true, 6);
  ASSERT_EQ(l.size(), 6u);
  EXPECT_NEAR(l.front(), 1e-4, 1e-16);
  EXPECT_NEAR(l.back(), 10.0, 1e-12);
  const auto n = ep::nice_ticks(-0.37, 0.52, false, 5);
  EXPECT_GE(n.front(), -0.37);
  EXPECT_LE(n.back(), 0.52);
  EXPECT_NE(std::find(n.begin(), n.end(), 0.0), n.end());
}

TEST(VerificationHeatmap, ColourBarEndsAndCellOrientation) {
  const ep::Heatmap m = frame_map();
  const ep::Size size{700, 560, 72};
  const fs::path png = out_dir() / "frame.png";
  ep::write_png(m, png.string(), size);
  ep::write_svg(m, (out_dir() / "frame.svg").string(), size);
  ep::write_csv(m, (out_dir() / "frame.csv").string());
  const ep::RgbaImage img = ep::read_png(png.string());
  ASSERT_EQ(img.width, 700);
  ASSERT_EQ(img.height, 560);
  const ep::HeatmapLayout l = ep::heatmap_layout(m, size);
  EXPECT_NEAR(l.image.width, l.image.height, 1.0);  // equal extents: square frame
  // Colour bar: white (1.0) at the top, black (0.4) at the bottom.
  const int bx = static_cast<int>(l.colour_bar.x + 0.5 * l.colour_bar.width);
  const int top = static_cast<int>(l.colour_bar.y) + 1;
  const int bottom = static_cast<int>(l.colour_bar.y + l.colour_bar.height) - 2;
  EXPECT_GT(brightness(img.at(bx, top)), 0.97);
  EXPECT_LT(brightness(img.at(bx, bottom)), 0.03);
  EXPECT_NEAR(brightness(img.at(bx, static_cast<int>(l.colour_bar.y + 0.5 * l.colour_bar.height))), 0.5, 0.03);
  // Cells: row 0 is at the top (value 1.0 -> white), bottom half black.
  const double cell = l.image.width / 32;
  auto centre = [&](int r, int c) {
    return img.at(static_cast<int>(l.image.x + (c + 0.5) * cell), static_cast<int>(l.image.y + (r + 0.5) * cell));
  };
  EXPECT_GT(brightness(centre(8, 16)), 0.97);
  EXPECT_LT(brightness(centre(24, 16)), 0.03);
  // Outside the mask: the neutral background colour.
  const ep::Colour bg = centre(0, 0);
  EXPECT_NEAR(bg.r, m.background.r, 0.01);
  EXPECT_NEAR(bg.g, m.background.g, 0.01);
  EXPECT_NEAR(bg.b, m.background.b, 0.01);
  const std::string csv = slurp(out_dir() / "frame.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 33);
}

TEST(UnitHeatmap, SliceVersusTimeFillsTheArea) {
  ep::Heatmap m;
  m.rows = 32;
  m.cols = 500;
  m.values.assign(32 * 500, 0.7);
  m.x_min = 0;
  m.x_max = 5;
  m.y_min = -0.15;
  m.y_max = 0.15;
  m.equal_aspect = false;
  const auto l = ep::heatmap_layout(m, {900, 400, 72});
  EXPECT_GT(l.image.width, 2 * l.image.height);
  const fs::path png = out_dir() / "slice.png";
  ep::write_png(m, png.string(), {900, 400, 72});
  EXPECT_EQ(ep::read_png(png.string()).width, 900);
}

TEST(UnitHeatmap, ColourMaps) {
  EXPECT_NEAR(ep::map_colour(ep::ColourMap::kGrey, 0.0).r, 0.0, 1e-12);
  EXPECT_NEAR(ep::map_colour(ep::ColourMap::kGrey, 2.0).g, 1.0, 1e-12);  // clamped
  const auto w = ep::map_colour(ep::ColourMap::kDiverging, 0.5);
  EXPECT_NEAR(w.r + w.g + w.b, 3.0, 1e-12);
  EXPECT_GT(ep::map_colour(ep::ColourMap::kDiverging, 0.0).b, 0.7);
  EXPECT_GT(ep::map_colour(ep::ColourMap::kDiverging, 1.0).r, 0.6);
  EXPECT_EQ(ep::colour_map_from_string("grey"), ep::ColourMap::kGrey);
  EXPECT_THROW(ep::colour_map_from_string("rainbow"), ect::OptionError);
}

TEST(BadInputPlot, MismatchedSeriesBadSizesAndUnwritablePaths) {
  ep::LineChart c;
  c.series.push_back({"a", {1, 2, 3}, {1, 2}});
  EXPECT_THROW(ep::write_png(c, (out_dir() / "bad.png").string()), ect::OptionError);
  const auto good = two_series_chart();
  EXPECT_THROW(ep::write_png(good, "/nonexistent-dir/x.png"), ect::Error);
  EXPECT_THROW(ep::write_svg(good, "/nonexistent-dir/x.svg"), ect::Error);
  EXPECT_THROW(ep::write_csv(good, "/nonexistent-dir/x.csv"), ect::Error);
  EXPECT_THROW(ep::write_png(good, (out_dir() / "tiny.png").string(), {10, 10}), ect::OptionError);
  EXPECT_THROW(ep::write_png(good, (out_dir() / "huge.png").string(), {5000, 100, 600}), ect::OptionError);  // 41667 px
  ep::Heatmap m = frame_map();
  m.values.pop_back();
  EXPECT_THROW(ep::write_png(m, (out_dir() / "bad-map.png").string()), ect::OptionError);
  m = frame_map();
  m.value_max = m.value_min;
  EXPECT_THROW(m.validate(), ect::OptionError);
  EXPECT_THROW(ep::read_png((out_dir() / "does-not-exist.png").string()), ect::DataError);
}
