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
  EXPECT_EQ(ccf.series[0].marker_size, 3.0);
  EXPECT_EQ(ccf.series[1].marker_size, 10.0);
  EXPECT_DOUBLE_EQ(ccf.series[1].x[0], v.overall.peak_lag / 100.0);
  EXPECT_EQ(ccf.y.label, "normalised CCF [-]");
  EXPECT_EQ(ef::ccf_chart(run, v, ea::CcfKind::kRaw).series[0].y[7], v.overall.raw[7]);

  // No fitted peak: only the CCF, whose markers stay small.
  ea::VelocityAnalysis flat = v;
  flat.overall.peak_lag = std::numeric_limits<double>::quiet_NaN();
  const auto nopeak = ef::ccf_chart(run, flat, ea::CcfKind::kNormalised);
  ASSERT_EQ(nopeak.series.size(), 1u);
  EXPECT_EQ(nopeak.series[0].marker_size, 3.0);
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
  fo.size = {640, 480};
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
  const auto img = ect::plot::read_png((dir / "one" / "spectrum.png").string());
  EXPECT_EQ(img.width, 800);
  EXPECT_EQ(img.height, 600);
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
  fo.size.width = 50;
  const fs::path dir = scratch("bad");
  try {
    ef::write_analysis(report(ea::AnalysisKind::kPdf), dir, fo);
    FAIL() << "no OptionError";
  } catch (const ect::OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("width = 50 violates in [100, 20000] px"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir));
}
