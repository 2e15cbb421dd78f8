// Pictures fit to publish: colour maps (viridis, cividis against matplotlib's published
// entries, monotone lightness), no silent clipping (extend triangles, the range of the
// data), tick labels per axis, journal-column SVG with real text at 8-9 pt, 300 dpi PNG,
// legends that hide no data, the pipe circle and electrodes, and the one heat-map renderer
// of the study grids.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/plot/chart.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/plot/png.hpp"
#include "support/support.hpp"

namespace ep = ect::plot;
namespace fs = std::filesystem;

namespace {

// One folder per test: ctest runs the tests of this file as parallel processes.
fs::path out_dir() {
  static fs::path d;
  static std::string test;
  const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  if (name != test) {
    test = name;
    d = ect::test::fresh_output_dir("plot-publish-" + name);
  }
  return d;
}

std::string slurp(const fs::path& p) { return ect::test::read_text(p); }

// "#rrggbb" of a colour, 8 bits per channel.
std::string hex(const ep::Colour& c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", static_cast<int>(std::lround(c.r * 255)),
                static_cast<int>(std::lround(c.g * 255)), static_cast<int>(std::lround(c.b * 255)));
  return buf;
}

double distance(const ep::Colour& a, const ep::Colour& b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

// 32 x 32 disc of porosity: left half 0.7, right half 1.0, with `low` / `high` cells outside [0.4, 1].
ep::Heatmap disc(double low, double high) {
  ep::Heatmap m;
  m.rows = m.cols = 32;
  m.values.resize(1024);
  m.mask.resize(1024);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 32; ++c) {
      const double x = (c + 0.5 - 16) / 16, y = (16 - r - 0.5) / 16;
      m.mask[r * 32 + c] = x * x + y * y < 1.0;
      m.values[r * 32 + c] = c < 16 ? 0.7 : 1.0;
    }
  m.values[16 * 32 + 8] = low;
  m.values[16 * 32 + 24] = high;
  m.x_min = m.y_min = -1;
  m.x_max = m.y_max = 1;
  m.colour_bar_label = "porosity [-]";
  return m;
}

}  // namespace

TEST(KnownAnswerColourMaps, ViridisAndCividisEndsAndMiddleAreMatplotlibs) {
  // matplotlib: viridis(0) #440154, entry 128 of 256 #21918c (what viridis(0.5) returns, its
  // lookup takes bin floor(0.5 * 256)), viridis(1) #fde725; cividis(0) #00224e, cividis(1) #fee838.
  // Here the entries sit at t = i / 255, linearly interpolated between.
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kViridis, 0.0)), "#440154");
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kViridis, 1.0)), "#fde725");
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kViridis, 128.0 / 255.0)), "#21918c");
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kCividis, 0.0)), "#00224e");
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kCividis, 1.0)), "#fee838");
  // Out of range and NaN clamp to the ends.
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kViridis, -3.0)), "#440154");
  EXPECT_EQ(hex(ep::map_colour(ep::ColourMap::kViridis, std::nan(""))), "#440154");
  for (const auto& [m, name] : ep::kColourMapNames) {
    EXPECT_EQ(ep::colour_map_from_string(name), m);
    EXPECT_EQ(ep::to_string(m), name);
  }
}

TEST(InvariantColourMaps, LightnessRisesMonotonicallyAlongTheSequentialMaps) {
  for (ep::ColourMap m : {ep::ColourMap::kGrey, ep::ColourMap::kViridis, ep::ColourMap::kCividis}) {
    SCOPED_TRACE(ep::to_string(m));
    double prev = -1.0;
    for (int i = 0; i <= 1000; ++i) {
      const double l = ep::lightness(ep::map_colour(m, i / 1000.0));
      EXPECT_GE(l, prev - 1e-9) << "t = " << i / 1000.0;
      prev = l;
    }
    EXPECT_LT(ep::lightness(ep::map_colour(m, 0.0)), 35.0);
    EXPECT_GT(ep::lightness(ep::map_colour(m, 1.0)), 85.0);
  }
  EXPECT_NEAR(ep::lightness({1, 1, 1, 1}), 100.0, 1e-9);
  EXPECT_NEAR(ep::lightness({0, 0, 0, 1}), 0.0, 1e-9);
}

TEST(UnitHeatmap, OutsideRangeCountsOnlyShownCellsAndDataRangeFollowsThem) {
  ep::Heatmap m = disc(0.2, 1.3);
  m.values[0] = -5.0;  // masked corner: not shown, not counted
  const auto o = ep::outside_range(m);
  EXPECT_EQ(o.below, 1);
  EXPECT_EQ(o.above, 1);
  const auto r = ep::data_range(m);
  ASSERT_TRUE(r);
  EXPECT_DOUBLE_EQ(r->first, 0.2);
  EXPECT_DOUBLE_EQ(r->second, 1.3);
  const auto inside = ep::outside_range(disc(0.5, 0.9));
  EXPECT_EQ(inside.below + inside.above, 0);
  ep::Heatmap empty = disc(0.5, 0.9);
  std::fill(empty.mask.begin(), empty.mask.end(), 0);
  EXPECT_FALSE(ep::data_range(empty));
}

TEST(VerificationHeatmap, ExtendTrianglesMarkValuesOutsideTheColourRange) {
  const ep::Size size{300, 240, 144};  // 2 px per point
  const double f = size.dpi / 72.0;
  auto triangle_colours = [&](const ep::Heatmap& m, const std::string& name) {
    const fs::path png = out_dir() / name;
    ep::write_png(m, png.string(), size);
    const auto img = ep::read_png(png.string());
    const auto l = ep::heatmap_layout(m, size);
    const double cx = l.colour_bar.x + 0.5 * l.colour_bar.width;
    // 2 pt beyond each end of the bar, on its centre line.
    return std::make_pair(img.at(static_cast<int>(cx * f), static_cast<int>((l.colour_bar.y - 2.5) * f)),
                          img.at(static_cast<int>(cx * f),
                                 static_cast<int>((l.colour_bar.y + l.colour_bar.height + 2.5) * f)));
  };
  const auto [top_in, bottom_in] = triangle_colours(disc(0.5, 0.9), "inside.png");
  EXPECT_LT(distance(top_in, {1, 1, 1, 1}), 0.02);      // white page: no triangle
  EXPECT_LT(distance(bottom_in, {1, 1, 1, 1}), 0.02);
  ep::Heatmap m = disc(0.2, 1.3);
  m.colour_map = ep::ColourMap::kViridis;
  const auto [top, bottom] = triangle_colours(m, "outside.png");
  EXPECT_LT(distance(top, ep::map_colour(ep::ColourMap::kViridis, 1.0)), 0.03);  // above: the top end colour
  EXPECT_LT(distance(bottom, ep::map_colour(ep::ColourMap::kViridis, 0.0)), 0.03);
}

TEST(UnitHeatmap, ReversedMapPutsTheLightEndAtValueMin) {
  ep::Heatmap m = disc(0.5, 0.9);
  m.reversed = true;
  const ep::Size size{300, 240, 72};
  const fs::path png = out_dir() / "reversed.png";
  ep::write_png(m, png.string(), size);
  const auto img = ep::read_png(png.string());
  const auto l = ep::heatmap_layout(m, size);
  const int cx = static_cast<int>(l.colour_bar.x + 0.5 * l.colour_bar.width);
  EXPECT_LT(ep::lightness(img.at(cx, static_cast<int>(l.colour_bar.y) + 2)), 5.0);  // value_max dark
  EXPECT_GT(ep::lightness(img.at(cx, static_cast<int>(l.colour_bar.y + l.colour_bar.height) - 2)), 95.0);
  // Right half (porosity 1.0 = value_max): dark.
  const double cell = l.image.width / 32;
  EXPECT_LT(ep::lightness(img.at(static_cast<int>(l.image.x + 20.5 * cell), static_cast<int>(l.image.y + 16.5 * cell))),
            5.0);
}

TEST(UnitPlot, TickLabelsShareOneFormatPerAxis) {
  EXPECT_EQ(ep::tick_labels({0.0, 0.5, 1.0}, false), (std::vector<std::string>{"0.0", "0.5", "1.0"}));
  EXPECT_EQ(ep::tick_labels({-0.2, 0.0, 0.2}, false), (std::vector<std::string>{"\u22120.2", "0.0", "0.2"}));
  EXPECT_EQ(ep::tick_labels({0, 20, 40}, false), (std::vector<std::string>{"0", "20", "40"}));
  EXPECT_EQ(ep::tick_labels({0.0, 2e5, 4e5}, false),
            (std::vector<std::string>{"0", "2\u00d710\u2075", "4\u00d710\u2075"}));
  EXPECT_EQ(ep::tick_labels({1e-4, 2e-4}, false), (std::vector<std::string>{"1\u00d710\u207b\u2074", "2\u00d710\u207b\u2074"}));
  EXPECT_EQ(ep::tick_labels({1e-3, 1e-2, 1e-1, 1, 10}, true),
            (std::vector<std::string>{"10\u207b\u00b3", "10\u207b\u00b2", "10\u207b\u00b9", "10\u2070", "10\u00b9"}));
  EXPECT_EQ(ep::tick_labels({0.2, 0.5, 1, 2}, true), (std::vector<std::string>{"0.2", "0.5", "1", "2"}));
  // The ticks nice_ticks makes for a log PSD axis are decades, labelled 10^n.
  for (const auto& s : ep::tick_labels(ep::nice_ticks(1e-6, 1e2, true), true)) EXPECT_EQ(s.rfind("10", 0), 0u) << s;
}

TEST(VerificationPlot, SvgIsAJournalColumnWithRealTextAt8To9Points) {
  ep::LineChart c;
  c.title = "porosity PDF";
  c.x.label = "porosity [-]";
  c.y.label = "density [-]";
  c.series.push_back({"P1 & <P2>", {0, 0.5, 1}, {0, 2, 1}});
  const fs::path svg = out_dir() / "column.svg", png = out_dir() / "column.png";
  ep::write_svg(c, svg.string());
  ep::write_png(c, png.string());
  const std::string s = slurp(svg);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(s, m, std::regex("<svg[^>]*width=\"([0-9.]+)pt\"[^>]*height=\"([0-9.]+)pt\"")))
      << s.substr(0, 400);
  EXPECT_NEAR(std::stod(m[1]) * 2.54 / 72.0, 8.5, 0.01);  // 8.5 cm
  EXPECT_NEAR(std::stod(m[2]) * 2.54 / 72.0, 6.5, 0.01);
  // Text is text: <text> elements with the strings (escaped), no glyph outlines.
  EXPECT_NE(s.find(">porosity PDF</text>"), std::string::npos);
  EXPECT_NE(s.find(">porosity [-]</text>"), std::string::npos);
  EXPECT_NE(s.find(">P1 &amp; &lt;P2&gt;</text>"), std::string::npos);
  EXPECT_EQ(s.find("glyph"), std::string::npos);
  int texts = 0;
  const std::regex font_size("<text [^>]*font-size=\"([0-9.]+)\"");
  for (std::sregex_iterator it(s.begin(), s.end(), font_size), end; it != end; ++it, ++texts) {
    const double pt = std::stod((*it)[1]);
    EXPECT_GE(pt, 8.0);
    EXPECT_LE(pt, 9.0);
  }
  EXPECT_GE(texts, 8);  // title, 2 axis labels, legend, ticks
  // PNG: 8.5 cm at 300 dpi, with the resolution stored (pHYs: 11811 px/m).
  const auto img = ep::read_png(png.string());
  EXPECT_EQ(img.width, 1004);
  EXPECT_EQ(img.height, 768);
  const std::string bytes = slurp(png);
  const auto at = bytes.find("pHYs");
  ASSERT_NE(at, std::string::npos);
  auto be32 = [&](std::size_t i) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 2])) << 8) |
           static_cast<unsigned char>(bytes[i + 3]);
  };
  EXPECT_EQ(be32(at + 4), 11811u);
  EXPECT_EQ(be32(at + 8), 11811u);
  EXPECT_EQ(bytes[at + 12], 1);  // unit: metre
}

namespace {
// Number of series points that fall inside the legend box (in picture coordinates).
int points_under_legend(const ep::LineChart& c, const ep::ChartLayout& l) {
  int n = 0;
  for (const auto& s : c.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double px = l.plot.x + (s.x[i] - l.x_lo) / (l.x_hi - l.x_lo) * l.plot.width;
      const double py = l.plot.y + l.plot.height - (s.y[i] - l.y_lo) / (l.y_hi - l.y_lo) * l.plot.height;
      n += px >= l.legend.x && px <= l.legend.x + l.legend.width && py >= l.legend.y &&
           py <= l.legend.y + l.legend.height;
    }
  return n;
}
}  // namespace

TEST(InvariantPlot, LegendGoesWhereItHidesNoData) {
  // A PDF-like peak at the right: the top-right corner is taken, another corner is free.
  ep::LineChart c;
  ep::Series a{"1 bar", {}, {}}, b{"20 bar", {}, {}};
  for (int i = 0; i <= 200; ++i) {
    const double x = i * 0.005;
    a.x.push_back(x);
    a.y.push_back(8 * std::exp(-0.5 * std::pow((x - 0.85) / 0.05, 2)));
    b.x.push_back(x);
    b.y.push_back(5 * std::exp(-0.5 * std::pow((x - 0.8) / 0.08, 2)));
  }
  c.series = {a, b};
  const ep::Size size;
  auto l = ep::chart_layout(c, size);
  ASSERT_GT(l.legend.width, 0);
  EXPECT_FALSE(l.legend_outside);
  EXPECT_EQ(points_under_legend(c, l), 0);
  EXPECT_LT(l.legend.x, l.plot.x + 0.5 * l.plot.width);  // moved off the peak to the left
  // The same chart mirrored: the legend follows to the right.
  for (auto& s : c.series)
    for (auto& x : s.x) x = 1.0 - x;
  l = ep::chart_layout(c, size);
  EXPECT_EQ(points_under_legend(c, l), 0);
  EXPECT_GT(l.legend.x, l.plot.x + 0.5 * l.plot.width);
  // Data everywhere: the legend goes below the plot area.
  ep::LineChart dense;
  ep::Series d{"scatter", {}, {}, ep::SeriesStyle::kMarkers};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 3000; ++i) {
    d.x.push_back(u(rng));
    d.y.push_back(u(rng));
  }
  dense.series = {d};
  const auto ld = ep::chart_layout(dense, size);
  EXPECT_TRUE(ld.legend_outside);
  EXPECT_GE(ld.legend.y, ld.plot.y + ld.plot.height);
  EXPECT_LE(ld.legend.y + ld.legend.height, size.height + 1e-9);
  EXPECT_NO_THROW(ep::write_png(dense, (out_dir() / "dense.png").string(), size));
}

TEST(VerificationHeatmap, PipeCircleAndElectrodesAreDrawnAtTheirAngles) {
  ep::Heatmap m = disc(0.5, 0.9);
  m.circle_radius = 1.0;
  m.margin = 0.25;
  m.electrodes.push_back({0.0, 0.4, "1"});                       // +x: right of the disc
  m.electrodes.push_back({0.5 * 3.14159265358979, 0.4, "2"});    // +y: above it
  const ep::Size size{300, 260, 144};
  const double f = size.dpi / 72.0;
  const fs::path png = out_dir() / "electrodes.png";
  ep::write_png(m, png.string(), size);
  ep::write_svg(m, (out_dir() / "electrodes.svg").string(), size);
  const auto img = ep::read_png(png.string());
  const auto l = ep::heatmap_layout(m, size);
  const double cx = l.image.x + 0.5 * l.image.width, cy = l.image.y + 0.5 * l.image.height;
  const double r = 0.5 * l.image.width;
  const ep::Colour copper{0.72, 0.45, 0.20, 1};
  EXPECT_LT(distance(img.at(static_cast<int>((cx + r + 2.5) * f), static_cast<int>(cy * f)), copper), 0.05);
  EXPECT_LT(distance(img.at(static_cast<int>(cx * f), static_cast<int>((cy - r - 2.5) * f)), copper), 0.05);
  // No electrode at -x; the wall circle is dark there.
  EXPECT_GT(distance(img.at(static_cast<int>((cx - r - 2.5) * f), static_cast<int>(cy * f)), copper), 0.3);
  EXPECT_LT(ep::lightness(img.at(static_cast<int>((cx - r) * f), static_cast<int>(cy * f))), 40.0);
  const std::string svg = slurp(out_dir() / "electrodes.svg");
  EXPECT_NE(svg.find("<image image-rendering=\"optimizeSpeed\""), std::string::npos);  // cells not smoothed
  EXPECT_NE(svg.find(">1</text>"), std::string::npos);
  EXPECT_NE(svg.find(">2</text>"), std::string::npos);
  m.circle_radius.reset();
  EXPECT_THROW(m.validate(), ect::OptionError);  // electrodes need the circle
}

TEST(VerificationHeatmap, GridPanelsShareTheRendererAndItsScale) {
  ep::HeatmapGrid g;
  g.title = "case, noise 1%";
  g.subtitle = "K on [0, 1]\nsecond line";
  g.panel_rows = 1;
  g.panel_cols = 2;
  g.cell_rows = g.cell_cols = 4;
  g.row_titles = {"truth"};
  g.column_titles = {"empty", "full"};
  g.reversed = true;  // K: gas (0) light
  g.panels.resize(2);
  g.panels[0] = ep::HeatmapPanel{std::vector<double>(16, 0.0), {}, "truth (X)"};
  g.panels[1] = ep::HeatmapPanel{std::vector<double>(16, 1.0), {}, "e 0.10\nr 0.90"};
  g.panels[1]->values[0] = 1.4;  // above the range: a triangle at the top of the bar
  const fs::path png = out_dir() / "grid.png";
  ep::write_png(g, png.string(), 144);
  ep::write_svg(g, (out_dir() / "grid.svg").string());
  const ep::Size size = ep::grid_size(g, 144);
  const auto img = ep::read_png(png.string());
  EXPECT_EQ(img.width, ep::png_pixels(size).width);
  EXPECT_EQ(img.height, ep::png_pixels(size).height);
  const std::string svg = slurp(out_dir() / "grid.svg");
  for (const char* t : {">truth (X)</text>", ">e 0.10</text>", ">r 0.90</text>", ">second line</text>", ">full</text>"})
    EXPECT_NE(svg.find(t), std::string::npos) << t;
  // Reversed grey: panel 1 (K = 1, packed) black across most of its 56 pt (112 px), on a
  // row through the panels; panel 0 (K = 0, gas) white like the page.
  int dark = 0;
  const int y = img.height / 2;
  for (int x = 0; x < img.width; ++x) {
    const auto c = img.at(x, y);
    dark += c.r < 0.02 && c.g < 0.02 && c.b < 0.02;
  }
  EXPECT_GT(dark, 90);
  EXPECT_LT(dark, 130);  // one panel, not two
  g.panels.pop_back();
  EXPECT_THROW(g.validate(), ect::OptionError);
}
