// Charts of the analysis results (ect::figures): content of the charts, the
// output layout of write_analysis, and written PNGs that decode at the size asked.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../analysis/twin_plane.hpp"
#include "ect/analysis/analyze.hpp"
#include "ect/core/error.hpp"
#include "ect/figures/analysis_figures.hpp"
#include "ect/plot/png.hpp"

namespace ea = ect::analysis;
namespace ef = ect::figures;
namespace fs = std::filesystem;

namespace {

const ect::data::Tomogram& tomo() {
  static const auto t = ect::test::twin_plane_tomogram(1000, 9);
  return t;
}

ea::AnalysisReport report(ea::AnalysisKind kind, ea::AnalyzeOptions o = {}) {
  o.plane_spacing_m = 0.05;
  o.pressures_bar = {1, 20};
  return ea::analyse(kind, o, {"one.h5", "two.h5"}, [](const ea::RunSpec&) { return tomo(); });
}

fs::path scratch_root() { return fs::temp_directory_path() / ("ect-figures-" + std::to_string(::getpid())); }

struct RemoveScratch : ::testing::Environment {
  void TearDown() override { fs::remove_all(scratch_root()); }
};
[[maybe_unused]] const auto* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

fs::path scratch(const std::string& name) {
  const fs::path d = scratch_root() / name;
  fs::remove_all(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(UnitFigures, RunChartsCarryTheResults) {
  const auto rep = report(ea::AnalysisKind::kAll);
  const auto& run = rep.runs[0];
  const auto pdf = ef::pdf_chart(run);
  ASSERT_EQ(pdf.series.size(), 2u);
  EXPECT_EQ(pdf.title, "one: porosity PDF");
  EXPECT_EQ(pdf.series[1].label, "P2");
  ASSERT_EQ(pdf.series[0].y.size(), static_cast<std::size_t>(run.analysis.pdfs[0].bin_count()));
  EXPECT_EQ(pdf.series[0].y[3], run.analysis.pdfs[0].density[3]);
  EXPECT_EQ(pdf.series[0].x[3], run.analysis.pdfs[0].bin_centre(3));

  const auto radial = ef::radial_chart(run, 14);
  EXPECT_EQ(radial.title, "one: radial porosity profile (14 equal-area rings)");
  EXPECT_EQ(radial.series[0].y.size(), 14u);

  const auto spec = ef::spectrum_chart(run, ea::Quantity::kPermittivity);
  EXPECT_TRUE(spec.y.log);
  EXPECT_EQ(spec.series[0].x.size(), static_cast<std::size_t>(run.analysis.spectra[0].spectrum.psd.size()));

  const auto& v = *run.analysis.velocity;
  ASSERT_TRUE(v.overall.valid);
  const auto ccf = ef::ccf_chart(run, v, ea::CcfKind::kNormalised);
  ASSERT_EQ(ccf.series.size(), 2u);  // CCF and the fitted peak
  EXPECT_EQ(ccf.series[0].y.size(), 101u);
  EXPECT_EQ(ccf.series[0].marker_size, 1.5);
  EXPECT_EQ(ccf.series[1].marker_size, 5.0);
  EXPECT_DOUBLE_EQ(ccf.series[1].x[0], v.overall.peak_lag / 100.0);
  EXPECT_EQ(ccf.y.label, "normalised CCF [-]");
  EXPECT_EQ(ef::ccf_chart(run, v, ea::CcfKind::kRaw).series[0].y[7], v.overall.raw[7]);

  // No fitted peak: only the CCF, whose markers stay small.
  ea::VelocityAnalysis flat = v;
  flat.overall.peak_lag = std::numeric_limits<double>::quiet_NaN();
  const auto nopeak = ef::ccf_chart(run, flat, ea::CcfKind::kNormalised);
  ASSERT_EQ(nopeak.series.size(), 1u);
  EXPECT_EQ(nopeak.series[0].marker_size, 1.5);
}

TEST(UnitFigures, FrameAndSliceHeatmapsShowTheTomogramPixels) {
  const auto rep = report(ea::AnalysisKind::kAll);
  const auto& run = rep.runs[0];
  const auto& pic = run.pictures[1];
  const auto axes = ef::image_axes(std::nullopt);
  const auto frame = ef::frame_heatmap(run, pic, axes);
  EXPECT_EQ(frame.rows, 32);
  EXPECT_EQ(frame.values[517], tomo().planes[1].porosity(517, pic.frame));
  EXPECT_DOUBLE_EQ(frame.value_min, 0.4);
  EXPECT_EQ(frame.x.label, "x/R [-]");
  EXPECT_EQ(frame.x_max, 1.0);
  const auto slice = ef::slice_heatmap(run, pic, ef::image_axes(0.15));
  EXPECT_EQ(slice.cols, static_cast<int>(pic.slice_end - pic.slice_begin));
  // Picture row i shows pixel (row 16, col 31 - i).
  EXPECT_EQ(slice.values[2 * slice.cols + 5], tomo().planes[1].porosity(16 * 32 + 29, pic.slice_begin + 5));
  EXPECT_EQ(slice.y.label, "x [m]");
  EXPECT_EQ(slice.y_max, 0.15);
}

TEST(InvariantFigures, WriteAnalysisWritesDecodablePicturesOfTheAskedSize) {
  const auto rep = report(ea::AnalysisKind::kAll);
  const fs::path dir = scratch("all");
  ef::FigureOptions fo;
  fo.size = {640, 480, 72};  // 1 px per point
  const auto files = ef::write_analysis(rep, dir, fo);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  const std::vector<std::string> expected_run = {"pdf.png", "pdf.svg", "pdf.csv", "radial.png", "fluctuation.csv",
                                                 "spectrum.png", "ccf.png", "ccf_raw.png", "frame_P1.png",
                                                 "slice_P2.csv"};
  for (const auto& name : expected_run) {
    EXPECT_TRUE(fs::exists(dir / "one" / name)) << name;
    EXPECT_TRUE(fs::exists(dir / "two" / name)) << name;
  }
  for (const char* name : {"pdf_P1.png", "radial_P2.png", "fluctuation_P1.png", "gas_fraction_P2.png",
                           "velocity_P1.png", "strength_P1.png", "table_P1.csv", "table_P2.csv"})
    EXPECT_TRUE(fs::exists(dir / "series" / name)) << name;
  EXPECT_FALSE(fs::exists(dir / "series" / "velocity_P2.png"));  // one velocity per run
  EXPECT_FALSE(fs::exists(dir / "one" / "velocity_sliding.png"));  // no sliding windows asked
  // 2 runs x ((pdf, radial, spectrum, ccf, ccf_raw + 2 planes x 2 pictures) x 3 files + fluctuation.csv);
  // series: (2 planes x (pdf, radial, fluctuation, gas fraction) + velocity, strength) x 3 + 2 tables.
  EXPECT_EQ(files.size(), 2u * ((5 + 4) * 3 + 1) + (2 * 4 + 2) * 3 + 2);
  for (const char* p : {"one/pdf.png", "one/frame_P2.png", "series/velocity_P1.png"}) {
    const auto img = ect::plot::read_png((dir / p).string());
    EXPECT_EQ(img.width, 640) << p;
    EXPECT_EQ(img.height, 480) << p;
    // Not blank: some pixel differs from the top-left corner.
    const auto c0 = img.at(0, 0);
    bool differs = false;
    for (int y = 0; y < img.height && !differs; y += 7)
      for (int x = 0; x < img.width && !differs; x += 7) {
        const auto c = img.at(x, y);
        differs = c.r != c0.r || c.g != c0.g || c.b != c0.b;
      }
    EXPECT_TRUE(differs) << p;
  }
  const std::string table = slurp(dir / "series" / "table_P1.csv");
  EXPECT_EQ(table.substr(0, table.find('\n')),
            "label,pressure_bar,mean_porosity,std_porosity,std_permittivity,fraction_above_one,pdf_l1_to_first,"
            "velocity_m_s,correlation_strength,velocity_valid,velocity_flag");
  EXPECT_NE(table.find("\"one\",1,"), std::string::npos) << table;
  fs::remove_all(dir);
}

TEST(InvariantFigures, EachKindWritesOnlyItsOwnOutputs) {
  const fs::path dir = scratch("spectrum");
  const auto files = ef::write_analysis(report(ea::AnalysisKind::kSpectrum), dir, {});
  EXPECT_TRUE(fs::exists(dir / "one" / "spectrum.png"));
  for (const char* name : {"pdf.png", "radial.png", "fluctuation.csv", "ccf.png", "frame_P1.png"})
    EXPECT_FALSE(fs::exists(dir / "one" / name)) << name;
  EXPECT_TRUE(fs::exists(dir / "series" / "table_P1.csv"));
  EXPECT_FALSE(fs::exists(dir / "series" / "pdf_P1.png"));
  EXPECT_EQ(files.size(), 2u * 3 + 2);
  // Default: one journal column, 8.5 cm x 6.5 cm at 300 dpi.
  const auto img = ect::plot::read_png((dir / "one" / "spectrum.png").string());
  EXPECT_EQ(img.width, 1004);
  EXPECT_EQ(img.height, 768);
  fs::remove_all(dir);

  ea::AnalyzeOptions o;
  o.region = ea::CcfRegion::kPixel;
  const fs::path vdir = scratch("velocity");
  ef::write_analysis(report(ea::AnalysisKind::kVelocity, o), vdir, {});
  EXPECT_TRUE(fs::exists(vdir / "one" / "velocity_pixels.png"));
  EXPECT_TRUE(fs::exists(vdir / "series" / "velocity_P1.csv"));
  EXPECT_FALSE(fs::exists(vdir / "one" / "fluctuation.csv"));
  fs::remove_all(vdir);
}

TEST(BadInputFigures, PictureSizeOutsidePlotLimitsIsRefusedBeforeWriting) {
  ef::FigureOptions fo;
  fo.size.width = 50;  // [pt]: 1.76 cm
  const fs::path dir = scratch("bad");
  try {
    ef::write_analysis(report(ea::AnalysisKind::kPdf), dir, fo);
    FAIL() << "no OptionError";
  } catch (const ect::OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("width [cm] = 1.76"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in [2, 100] cm"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir));
}

TEST(UnitFigures, OneRunVersusPressureIsALabelledMarkerNotALoneDot) {
  ea::AnalyzeOptions o;
  o.plane_spacing_m = 0.05;
  o.pressures_bar = {1};
  const auto one = ea::analyse(ea::AnalysisKind::kFluctuation, o, {"one.h5"}, [](const ea::RunSpec&) { return tomo(); });
  const auto c = ef::versus_pressure_chart(one.series[0], "porosity fluctuation", "std [-]",
                                           [](const ea::SeriesRow& r) { return r.std_porosity; });
  ASSERT_EQ(c.series.size(), 1u);
  EXPECT_EQ(c.series[0].style, ect::plot::SeriesStyle::kMarkers);
  EXPECT_TRUE(c.series[0].label_points);
  const auto two = ef::versus_pressure_chart(report(ea::AnalysisKind::kFluctuation).series[0], "porosity fluctuation",
                                             "std [-]", [](const ea::SeriesRow& r) { return r.std_porosity; });
  EXPECT_EQ(two.series[0].style, ect::plot::SeriesStyle::kLineMarkers);
  EXPECT_FALSE(two.series[0].label_points);
}

TEST(UnitFigures, PdfChartsHaveDistinctDashesAndALogOption) {
  const auto rep = report(ea::AnalysisKind::kPdf);
  const auto c = ef::pdf_chart(rep.runs[0]);
  ASSERT_EQ(c.series.size(), 2u);
  EXPECT_NE(c.series[0].dash, c.series[1].dash);
  EXPECT_FALSE(c.y.log);
  EXPECT_TRUE(ef::pdf_chart(rep.runs[0], true).y.log);
  const auto s = ef::series_pdf_chart(rep.series[0], true);
  EXPECT_TRUE(s.y.log);
  EXPECT_NE(s.series[0].dash, s.series[1].dash);
  const fs::path dir = scratch("logpdf");
  ef::FigureOptions fo;
  fo.log_pdf = true;
  fo.size = {300, 220, 72};
  EXPECT_NO_THROW(ef::write_analysis(rep, dir, fo));
  EXPECT_NE(slurp(dir / "one" / "pdf.svg").find("10\u207b"), std::string::npos);  // 10^-n ticks
  fs::remove_all(dir);
}

TEST(UnitFigures, FramesCarryThePipeCircleAndTheSensorsElectrodes) {
  auto rep = report(ea::AnalysisKind::kAll);
  const auto& run = rep.runs[0];
  const auto bare = ef::frame_heatmap(run, run.pictures[0], ef::image_axes(rep));
  ASSERT_TRUE(bare.circle_radius);
  EXPECT_DOUBLE_EQ(*bare.circle_radius, 1.0);  // units of R
  for (int k = 0; k < 12; ++k) rep.electrode_angles_rad.push_back(k * 2 * 3.141592653589793 / 12);
  rep.electrode_span_rad = 0.4;
  rep.pipe_radius_m = 0.15;
  const auto frame = ef::frame_heatmap(run, run.pictures[0], ef::image_axes(rep));
  ASSERT_EQ(frame.electrodes.size(), 12u);
  EXPECT_EQ(frame.electrodes[0].label, "1");
  EXPECT_EQ(frame.electrodes[11].label, "12");
  EXPECT_DOUBLE_EQ(frame.electrodes[3].angle_rad, rep.electrode_angles_rad[3]);
  EXPECT_DOUBLE_EQ(*frame.circle_radius, 0.15);
  EXPECT_GT(frame.margin, 0.0);
  // The frame's colour range is the packed-bed range; what lies outside is counted for the triangles.
  EXPECT_DOUBLE_EQ(frame.value_min, 0.4);
  EXPECT_DOUBLE_EQ(frame.value_max, 1.0);
  const auto o = ect::plot::outside_range(frame);
  long expected_above = 0;
  for (std::size_t i = 0; i < frame.values.size(); ++i) expected_above += frame.mask[i] && frame.values[i] > 1.0;
  EXPECT_EQ(o.above, expected_above);
  // The chosen colour map reaches the written pictures.
  const fs::path dir = scratch("viridis");
  ef::FigureOptions fo;
  fo.colour_map = ect::plot::ColourMap::kViridis;
  fo.size = {300, 240, 72};
  ef::write_analysis(rep, dir, fo);
  const auto img = ect::plot::read_png((dir / "one" / "frame_P1.png").string());
  const auto l = ect::plot::heatmap_layout(frame, fo.size);
  const auto top = img.at(static_cast<int>(l.colour_bar.x + 4), static_cast<int>(l.colour_bar.y + 1));
  EXPECT_NEAR(top.r, 0.99, 0.03);  // viridis yellow, not white
  EXPECT_LT(top.b, 0.3);
  fs::remove_all(dir);
}
