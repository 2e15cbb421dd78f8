// ect::comparison: simulation porosity PDFs with known answers (bed-height cut, slab,
// window, bed-height rules), PDF features on analytic PDFs, distances, the comparison
// of a tomogram with a simulation, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>

#include "analysis/synthetic.hpp"
#include "comparison/synthetic_simulation.hpp"
#include "ect/comparison/compare.hpp"
#include "ect/core/error.hpp"
#include "ect/io/tomogram_file.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
namespace cmp = ect::comparison;
namespace ea = ect::analysis;
using ect::test::synthetic_simulation;

namespace {

// Mass of the bin holding `value` (0 if outside the PDF).
double mass_at(const ea::PorosityPdf& p, double value) {
  const long k = static_cast<long>(std::floor(value / p.bin_width + 1e-6)) - std::lround(p.lower_edge / p.bin_width);
  if (k < 0 || k >= p.bin_count()) return 0.0;
  return p.density[k] * p.bin_width;
}

// Expects `f` to throw E with a message containing `part`.
template <class E, class F>
void expect_throw_with(F&& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one containing '" << part << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// A PDF on bins of 0.01 from 0 to 1.2 with density given at the bin centres,
// normalised to unit mass.
template <class F>
ea::PorosityPdf analytic_pdf(F&& density) {
  ea::PorosityPdf p;
  p.bin_width = 0.01;
  p.lower_edge = 0.0;
  p.counts.assign(120, 0);
  p.density.resize(120);
  for (int k = 0; k < 120; ++k) p.density[k] = density(p.bin_centre(k));
  p.density /= p.density.sum() * p.bin_width;
  return p;
}
double gauss(double x, double mu, double s) {
  return std::exp(-0.5 * (x - mu) * (x - mu) / (s * s)) / (s * std::sqrt(2 * std::numbers::pi));
}

}  // namespace

// ------------------------------------------------------------ simulation PDF

TEST(KnownAnswerSimulationPdf, BedCutGivesEmulsionAndBubbleWeights) {
  // Default window from the scene's start-up (0.03 s): frames 3..9; bed height 0.06 m:
  // layers 0..5 = 96 cells per frame, 16 of them in the bubble (1.0): mass 1/6 at 1.00.
  const cmp::SimulationPdf r = cmp::simulation_porosity_pdf(synthetic_simulation(), {});
  EXPECT_EQ(r.selection.window_rule, "startup");
  EXPECT_EQ(r.selection.frame_begin, 3);
  EXPECT_EQ(r.selection.frame_end, 10);
  EXPECT_EQ(r.pdf.total_count, 7 * 96);
  EXPECT_DOUBLE_EQ(r.cells_per_frame, 96.0);
  EXPECT_NEAR(mass_at(r.pdf, 0.40), 5.0 / 6.0, 1e-12);
  EXPECT_NEAR(mass_at(r.pdf, 1.00), 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(r.pdf.integral(), 1.0, 1e-12);
  EXPECT_NEAR(r.pdf.mean, 0.4 + 0.6 / 6.0, 1e-6);
  EXPECT_DOUBLE_EQ(r.mean_bed_height_m, 0.06);
  EXPECT_EQ(r.bed_height_rule, "file");
  const cmp::PdfFeatures f = cmp::pdf_features(r.pdf);
  EXPECT_NEAR(f.emulsion_peak, 0.405, 1e-9);  // bin [0.40, 0.41)
  EXPECT_TRUE(f.bubble_peak_present);
  EXPECT_NEAR(f.bubble_peak, 1.005, 1e-9);    // bin [1.00, 1.01)
  EXPECT_DOUBLE_EQ(f.fraction_above_one, 0.0);  // 1.0 is not above 1
}

TEST(KnownAnswerSimulationPdf, WithoutBedCutTheFreeboardEnters) {
  cmp::SimulationPdfOptions o;
  o.bed_cut = false;
  const cmp::SimulationPdf r = cmp::simulation_porosity_pdf(synthetic_simulation(), o);
  // 160 cells per frame: 80 emulsion, 16 bubble + 64 freeboard at 1.0.
  EXPECT_EQ(r.pdf.total_count, 7 * 160);
  EXPECT_NEAR(mass_at(r.pdf, 1.00), 80.0 / 160.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.mean_bed_height_m));
  EXPECT_TRUE(r.sensitivity.empty());
}

TEST(KnownAnswerSimulationPdf, LowBedHeightCutsTheBubbleAway) {
  // h = 0.025 m: only layers 0, 1 (centres 0.005, 0.015) lie below it, all emulsion.
  const cmp::SimulationPdf r = cmp::simulation_porosity_pdf(synthetic_simulation(0.025), {});
  EXPECT_EQ(r.pdf.total_count, 7 * 32);
  EXPECT_NEAR(mass_at(r.pdf, 0.40), 1.0, 1e-12);
  EXPECT_FALSE(cmp::pdf_features(r.pdf).bubble_peak_present);
}

TEST(KnownAnswerSimulationPdf, SlabAndRelativeSlab) {
  // Slab [0.02, 0.04] m = layers 2, 3: 32 cells per frame, half of them bubble.
  cmp::SimulationPdfOptions o;
  o.slab = "0.02:0.04";
  const cmp::SimulationPdf r = cmp::simulation_porosity_pdf(synthetic_simulation(), o);
  EXPECT_EQ(r.pdf.total_count, 7 * 32);
  EXPECT_NEAR(mass_at(r.pdf, 1.00), 0.5, 1e-12);
  EXPECT_NEAR(mass_at(r.pdf, 0.40), 0.5, 1e-12);
  // The same slab as 0.4 H0 .. 0.8 H0 with H0 = 0.05 m from the scene.
  cmp::SimulationPdfOptions rel;
  rel.relative_slab = "0.4:0.8";
  const cmp::SimulationPdf q = cmp::simulation_porosity_pdf(synthetic_simulation(), rel);
  EXPECT_DOUBLE_EQ(q.selection.slab_lo_m, 0.02);
  EXPECT_DOUBLE_EQ(q.selection.slab_hi_m, 0.04);
  EXPECT_EQ(q.pdf.counts, r.pdf.counts);
  // Slab average: layers 2, 3 have mean 0.7 in every frame of the window: std 0.
  EXPECT_NEAR(r.slab_mean_porosity, 0.7, 1e-12);
  EXPECT_NEAR(r.slab_std_porosity, 0.0, 1e-12);
}

TEST(KnownAnswerSimulationPdf, WindowOption) {
  // Window 0:0.03 = frames 0..2, bed without bubble.
  cmp::SimulationPdfOptions o;
  o.window = "0:0.03";
  const cmp::SimulationPdf r = cmp::simulation_porosity_pdf(synthetic_simulation(), o);
  EXPECT_EQ(r.selection.window_rule, "option");
  EXPECT_EQ(r.selection.frames(), 3);
  EXPECT_NEAR(mass_at(r.pdf, 0.40), 1.0, 1e-12);
  // A scene without start-up time: all frames.
  const cmp::SimulationPdf all = cmp::simulation_porosity_pdf(synthetic_simulation(0.06, true, "name = \"x\"\n"), {});
  EXPECT_EQ(all.selection.window_rule, "all");
  EXPECT_EQ(all.selection.frames(), 10);
}

TEST(KnownAnswerSimulationPdf, SolidsVolumeBedHeight) {
  // Solids per layer: 9.6 (layers 0, 1, 4, 5), 4.8 (layers 2, 3 with the bubble), total 48
  // (frames 3..9). q = 0.99: 47.52 lies at 0.95 of layer 5 -> h = 0.0595 m; q = 0.95 ->
  // 0.0575 m; q = 0.995 -> 0.05975 m. All keep layer 5 (centre 0.055): same PDF.
  const auto sim = synthetic_simulation();
  EXPECT_NEAR(cmp::solids_bed_height(sim.header.grid, sim.porosity.col(5), 0.99), 0.0595, 1e-12);
  EXPECT_NEAR(cmp::solids_bed_height(sim.header.grid, sim.porosity.col(5), 0.95), 0.0575, 1e-12);
  EXPECT_NEAR(cmp::solids_bed_height(sim.header.grid, sim.porosity.col(5), 1.0), 0.06, 1e-12);
  cmp::SimulationPdfOptions o;
  o.bed_height = cmp::BedHeightSource::kSolidsVolume;
  const cmp::SimulationPdf r = cmp::simulation_porosity_pdf(sim, o);
  EXPECT_NEAR(r.mean_bed_height_m, 0.0595, 1e-12);
  EXPECT_EQ(r.pdf.total_count, 7 * 96);
  ASSERT_EQ(r.sensitivity.size(), 2u);
  EXPECT_DOUBLE_EQ(r.sensitivity[0].solids_quantile, 0.95);
  EXPECT_NEAR(r.sensitivity[0].mean_bed_height_m, 0.0575, 1e-12);
  EXPECT_NEAR(r.sensitivity[1].mean_bed_height_m, 0.05975, 1e-12);
  EXPECT_DOUBLE_EQ(r.sensitivity[0].l1_to_main, 0.0);
  EXPECT_DOUBLE_EQ(r.sensitivity[1].wasserstein1_to_main, 0.0);
}

TEST(KnownAnswerSimulationPdf, FileReaderReadsOnlyTheWindowAndAgrees) {
  const fs::path dir = ect::test::fresh_output_dir("comparison_file_pdf");
  const std::string path = (dir / "sim.h5").string();
  ect::io::write_simulation_file(path, synthetic_simulation());
  cmp::SimulationPdfOptions o;
  o.slab = "0.02:0.04";
  const cmp::SimulationPdf a = cmp::simulation_porosity_pdf(path, o);
  const cmp::SimulationPdf b = cmp::simulation_porosity_pdf(synthetic_simulation(), o);
  EXPECT_EQ(a.pdf.counts, b.pdf.counts);
  EXPECT_EQ(a.selection.frame_begin, 3);
  EXPECT_EQ(a.selection.frame_end, 10);
}

TEST(KnownAnswerSimulationPdf, PressureDropStats) {
  const auto sim = synthetic_simulation();
  const cmp::PressureDropStats s = cmp::pressure_drop_stats(sim, 0.03, 0.10);
  EXPECT_EQ(s.samples, 14);
  EXPECT_NEAR(s.mean_pa, 1000.0, 1e-9);
  EXPECT_NEAR(s.std_pa, 10.0, 1e-9);
}

// ------------------------------------------------------------ features

TEST(KnownAnswerPdfFeatures, TwoGaussiansPeaksAndBubbleDetection) {
  // Emulsion N(0.455, 0.04) with weight 0.8 and bubble N(0.975, 0.02) with weight 0.2.
  const auto pdf = analytic_pdf([](double x) { return 0.8 * gauss(x, 0.455, 0.04) + 0.2 * gauss(x, 0.975, 0.02); });
  const cmp::PdfFeatures f = cmp::pdf_features(pdf);
  EXPECT_NEAR(f.emulsion_peak, 0.455, 1e-9);
  EXPECT_TRUE(f.bubble_peak_present);
  EXPECT_NEAR(f.bubble_peak, 0.975, 1e-9);
  // Bubble height ~ 0.2 / (0.02 sqrt(2 pi)) = 3.99 over a valley ~ 0, emulsion 7.98: ratio ~ 0.5
  // (smoothing lowers both a little).
  EXPECT_NEAR(f.bubble_prominence_ratio, 0.5, 0.03);
  // The prominence criterion switches the bubble peak off.
  cmp::FeatureOptions strict;
  strict.min_prominence = 0.6;
  EXPECT_FALSE(cmp::pdf_features(pdf, strict).bubble_peak_present);
}

TEST(KnownAnswerPdfFeatures, SmallBubbleBumpIsBelowTheProminenceThreshold) {
  // Bubble weight 0.005: height ~ 0.1, 1.2 % of the emulsion peak: a local maximum, not a peak.
  const auto pdf = analytic_pdf([](double x) { return 0.995 * gauss(x, 0.455, 0.04) + 0.005 * gauss(x, 0.975, 0.02); });
  const cmp::PdfFeatures f = cmp::pdf_features(pdf);
  EXPECT_NEAR(f.emulsion_peak, 0.455, 1e-9);
  EXPECT_FALSE(f.bubble_peak_present);
  EXPECT_NEAR(f.bubble_peak, 0.975, 1e-9);
  EXPECT_GT(f.bubble_prominence_ratio, 0.005);
  EXPECT_LT(f.bubble_prominence_ratio, 0.02);
  cmp::FeatureOptions loose;
  loose.min_prominence = 0.005;
  EXPECT_TRUE(cmp::pdf_features(pdf, loose).bubble_peak_present);
}

TEST(KnownAnswerPdfFeatures, NoLocalMaximumInTheBubbleRange) {
  // One Gaussian: the density falls monotonically through [0.90, 1.05].
  const auto pdf = analytic_pdf([](double x) { return gauss(x, 0.5, 0.08); });
  const cmp::PdfFeatures f = cmp::pdf_features(pdf);
  EXPECT_NEAR(f.emulsion_peak, 0.495, 0.0051);  // 0.495 or 0.505 (equal densities)
  EXPECT_FALSE(f.bubble_peak_present);
  EXPECT_TRUE(std::isnan(f.bubble_peak));
  EXPECT_DOUBLE_EQ(f.bubble_prominence, 0.0);
}

TEST(UnitPdfFeatures, SmoothingIsAThreeBinMovingAverage) {
  ea::PorosityPdf p = analytic_pdf([](double) { return 1.0; });
  p.density.setZero();
  p.density[50] = 3.0;
  const Eigen::VectorXd s = cmp::smoothed_density(p, 3);
  EXPECT_DOUBLE_EQ(s[49], 1.0);
  EXPECT_DOUBLE_EQ(s[50], 1.0);
  EXPECT_DOUBLE_EQ(s[51], 1.0);
  EXPECT_DOUBLE_EQ(s[48], 0.0);
}

// ------------------------------------------------------------ distances

TEST(InvariantPdfDistances, SymmetricAndZeroForEqualPdfs) {
  const auto a = analytic_pdf([](double x) { return gauss(x, 0.45, 0.05); });
  const auto b = analytic_pdf([](double x) { return 0.7 * gauss(x, 0.5, 0.06) + 0.3 * gauss(x, 0.95, 0.03); });
  const cmp::PdfDistances ab = cmp::pdf_distances(a, b), ba = cmp::pdf_distances(b, a), aa = cmp::pdf_distances(a, a);
  EXPECT_DOUBLE_EQ(ab.l1, ba.l1);
  EXPECT_DOUBLE_EQ(ab.hellinger, ba.hellinger);
  EXPECT_NEAR(ab.wasserstein1, ba.wasserstein1, 1e-15);
  EXPECT_GT(ab.l1, 0.1);
  EXPECT_GT(ab.wasserstein1, 0.05);
  EXPECT_DOUBLE_EQ(aa.l1, 0.0);
  EXPECT_DOUBLE_EQ(aa.hellinger, 0.0);
  EXPECT_DOUBLE_EQ(aa.wasserstein1, 0.0);
}

TEST(KnownAnswerPdfDistances, DisjointDeltasOnDifferentRanges) {
  // Deltas at 0.40 and 0.45 from samples (PDFs with different bin ranges).
  ea::PdfOptions po;
  po.range_min = 0.3;
  po.range_max = 0.5;
  const std::vector<float> x(10, 0.405f), y(10, 0.455f);
  const auto a = ea::porosity_pdf(std::span<const float>(x), po);
  po.range_min = 0.0;
  po.range_max = 1.2;
  const auto b = ea::porosity_pdf(std::span<const float>(y), po);
  const cmp::PdfDistances d = cmp::pdf_distances(a, b);
  EXPECT_NEAR(d.l1, 2.0, 1e-12);
  EXPECT_NEAR(d.hellinger, 1.0, 1e-12);
  EXPECT_NEAR(d.wasserstein1, 0.05, 1e-12);
}

// ------------------------------------------------------------ comparison

namespace {

// A one-plane tomogram at 100 Hz over 0..0.09 s (the synthetic simulation's axis): a
// quarter of the pixels at 1.0, the rest at 0.455 (float 0.45 would fall in bin [0.44, 0.45)).
ect::data::Tomogram synthetic_tomogram(double time_offset_s = 0.0) {
  auto t = ect::test::make_tomogram(10, 1, [](int, int px, long) { return px % 4 == 0 ? 1.0f : 0.455f; });
  t.time_s.array() += time_offset_s;
  return t;
}

}  // namespace

TEST(KnownAnswerCompare, SharedAxisThreePdfsFeaturesAndDistances) {
  const auto sim = synthetic_simulation();
  const auto tomo = synthetic_tomogram();
  const auto truth = ect::test::make_tomogram(10, 1, [](int, int px, long) { return px % 6 == 0 ? 1.0f : 0.4f; });
  const cmp::ComparisonReport r = cmp::compare(tomo, sim, &truth, {});
  EXPECT_EQ(r.tomogram_frame_begin, 3);  // t >= 0.03 s
  EXPECT_EQ(r.tomogram_frame_end, 10);
  EXPECT_NEAR(r.pressure_drop.std_pa, 10.0, 1e-9);
  ASSERT_EQ(r.planes.size(), 1u);
  const cmp::PlaneComparison& p = r.planes[0];
  ASSERT_EQ(p.pdfs.size(), 3u);
  EXPECT_EQ(p.pdfs[0].source, "simulation");
  EXPECT_EQ(p.pdfs[1].source, "truth");
  EXPECT_EQ(p.pdfs[2].source, "tomogram");
  EXPECT_EQ(p.pdf("tomogram").pdf.frames_used, 7);
  EXPECT_NEAR(p.pdf("tomogram").features.emulsion_peak, 0.455, 1e-9);
  EXPECT_NEAR(p.pdf("truth").features.emulsion_peak, 0.405, 1e-9);
  ASSERT_EQ(p.distances.size(), 3u);
  // Simulation vs tomogram: emulsion moved 0.05 for the mass in both, bubble weights
  // 1/6 vs the tomogram's share of pixels px % 4 == 0.
  const double bubble = mass_at(p.pdf("tomogram").pdf, 1.0);
  const auto& d = p.distances[1];
  EXPECT_EQ(d.a, "simulation");
  EXPECT_EQ(d.b, "tomogram");
  // W1 = integral |F_sim - F_tomo|: 5/6 over [0.40, 0.45), |5/6 - (1 - b)| over [0.45, 1.00).
  EXPECT_NEAR(d.distances.wasserstein1, 5.0 / 6.0 * 0.05 + std::abs(5.0 / 6.0 - (1.0 - bubble)) * 0.55, 1e-9);
  EXPECT_NEAR(p.tomogram_fluctuation.std_porosity, 0.0, 1e-6);  // constant frames
  ASSERT_TRUE(p.truth_fluctuation.has_value());
  const nlohmann::json j = cmp::to_json(r);
  EXPECT_EQ(j["planes"][0]["pdfs"].size(), 3u);
  EXPECT_EQ(j["simulation"]["window_rule"], "startup");
}

TEST(KnownAnswerCompare, IndependentAxisForAMeasuredTomogram) {
  cmp::CompareOptions o;
  o.time_axis = cmp::TimeAxis::kIndependent;
  o.tomogram_window = "100.05:";
  const cmp::ComparisonReport r = cmp::compare(synthetic_tomogram(100.0), synthetic_simulation(), nullptr, o);
  EXPECT_EQ(r.tomogram_frame_begin, 5);
  EXPECT_EQ(r.tomogram_frame_end, 10);
  EXPECT_EQ(r.planes[0].pdfs.size(), 2u);
  EXPECT_EQ(r.planes[0].distances.size(), 1u);
}

TEST(KnownAnswerCompare, FilesAndOutputs) {
  const fs::path dir = ect::test::fresh_output_dir("comparison_files");
  const std::string sim = (dir / "sim.h5").string(), tomo = (dir / "tomo.h5").string();
  ect::io::write_simulation_file(sim, synthetic_simulation());
  ect::io::write_tomogram(tomo, synthetic_tomogram());
  const cmp::ComparisonReport r = cmp::compare(tomo, sim, "", {});
  const cmp::ComparisonReport m = cmp::compare(synthetic_tomogram(), synthetic_simulation(), nullptr, {});
  EXPECT_EQ(r.planes[0].pdfs[0].pdf.counts, m.planes[0].pdfs[0].pdf.counts);
  EXPECT_EQ(r.planes[0].pdfs[1].pdf.counts, m.planes[0].pdfs[1].pdf.counts);
  // Either order of the two inputs; other kinds are refused.
  EXPECT_EQ(cmp::to_json(cmp::compare(sim, tomo, "", {})), cmp::to_json(r));
  expect_throw_with<ect::DataError>([&] { cmp::compare(tomo, tomo, "", {}); },
                                    "is a tomogram file; compare needs a simulation file");
  expect_throw_with<ect::DataError>([&] { cmp::compare(tomo, sim, sim, {}); }, "the truth must be a tomogram file");
  const auto files = cmp::write_comparison(r, dir / "out", {}, {tomo, sim});
  EXPECT_EQ(files.size(), 3u + 3u + 1u);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  EXPECT_EQ(fs::path(files.back()).filename(), "compare.json");
  const auto j = nlohmann::json::parse(ect::test::read_text(dir / "out" / "compare.json"));
  EXPECT_EQ(j["files"].size(), files.size());
  EXPECT_NE(ect::test::read_text(dir / "out" / "pdfs.csv").find("P1,tomogram,"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir / "out"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// ------------------------------------------------------------ bad input

TEST(BadInputCompare, WindowOutsideTheData) {
  cmp::SimulationPdfOptions o;
  o.window = "5:6";
  expect_throw_with<ect::OptionError>([&] { cmp::simulation_porosity_pdf(synthetic_simulation(), o); },
                                      "holds no frame of the simulation, whose frames are at [0, 0.09] s");
  o.window = "0.5";
  expect_throw_with<ect::OptionError>([&] { o.validate(); }, "window = '0.5' violates the form a:b");
}

TEST(BadInputCompare, SlabOutsideTheDomain) {
  cmp::SimulationPdfOptions o;
  o.slab = "0.2:0.3";
  expect_throw_with<ect::OptionError>([&] { cmp::simulation_porosity_pdf(synthetic_simulation(), o); },
                                      "lies outside the grid's height [0, 0.1] m");
  o.slab = "0.021:0.024";
  expect_throw_with<ect::OptionError>([&] { cmp::simulation_porosity_pdf(synthetic_simulation(), o); },
                                      "holds no cell centre");
  o.slab = "0.07:0.09";  // inside the grid, above the bed
  expect_throw_with<ect::DataError>([&] { cmp::simulation_porosity_pdf(synthetic_simulation(), o); },
                                    "lies below the bed height");
  o.slab = "0.01:0.02";
  o.relative_slab = "0.1:0.2";
  expect_throw_with<ect::OptionError>([&] { o.validate(); }, "give one of them");
  cmp::SimulationPdfOptions r;
  r.relative_slab = "0.1:0.5";
  expect_throw_with<ect::OptionError>(
      [&] { cmp::simulation_porosity_pdf(synthetic_simulation(0.06, true, "name = \"x\"\n"), r); },
      "needs [particles] packed_height_m");
}

TEST(BadInputCompare, TomogramAndSimulationWithoutOverlap) {
  expect_throw_with<ect::DataError>(
      [&] { cmp::compare(synthetic_tomogram(100.0), synthetic_simulation(), nullptr, {}); },
      "do not overlap the simulation window [0.03, 0.1) s");
  cmp::CompareOptions o;
  o.tomogram_window = "1:2";
  expect_throw_with<ect::OptionError>([&] { o.validate(); }, "empty unless time_axis = independent");
}

TEST(BadInputCompare, MissingBedHeight) {
  const auto sim = synthetic_simulation(0.06, false);
  expect_throw_with<ect::DataError>([&] { cmp::simulation_porosity_pdf(sim, {}); },
                                    "/bed_height holds no samples");
  // The field rule and no cut need no series.
  cmp::SimulationPdfOptions o;
  o.bed_height = cmp::BedHeightSource::kSolidsVolume;
  EXPECT_EQ(cmp::simulation_porosity_pdf(sim, o).pdf.total_count, 7 * 96);
}

TEST(BadInputCompare, PlanesAndTruth) {
  cmp::CompareOptions o;
  o.planes = {"P9"};
  expect_throw_with<ect::OptionError>([&] { cmp::compare(synthetic_tomogram(), synthetic_simulation(), nullptr, o); },
                                      "'P9' is not a plane of the tomogram (P1)");
  const auto short_truth = ect::test::make_tomogram(5, 1, [](int, int, long) { return 0.4f; });
  expect_throw_with<ect::DataError>(
      [&] { cmp::compare(synthetic_tomogram(), synthetic_simulation(), &short_truth, {}); },
      "do not cover the tomogram's window");
}

TEST(BadInputCompare, RefusesToOverwriteAnInput) {
  const fs::path dir = ect::test::fresh_output_dir("comparison_overwrite");
  fs::create_directories(dir / "out");
  const std::string tomo = (dir / "out" / "compare.json").string();
  ect::io::write_tomogram(tomo, synthetic_tomogram());
  const cmp::ComparisonReport r = cmp::compare(synthetic_tomogram(), synthetic_simulation(), nullptr, {});
  expect_throw_with<ect::OptionError>([&] { cmp::write_comparison(r, dir / "out", {}, {tomo}); }, "is the input");
  EXPECT_NO_THROW(ect::io::read_tomogram(tomo));
}

TEST(UnitCompareRange, FormsOfARange) {
  const cmp::Range a = cmp::parse_range("0.1:0.5", "w", "slab");
  EXPECT_DOUBLE_EQ(*a.lo, 0.1);
  EXPECT_DOUBLE_EQ(*a.hi, 0.5);
  const cmp::Range b = cmp::parse_range(":2", "w", "window");
  EXPECT_FALSE(b.lo.has_value());
  EXPECT_DOUBLE_EQ(*b.hi, 2.0);
  EXPECT_FALSE(cmp::parse_range("", "w", "window").lo.has_value());
  expect_throw_with<ect::OptionError>([] { cmp::parse_range("0.5:0.1", "w", "slab"); }, "slab = '0.5:0.1' violates a < b");
  expect_throw_with<ect::OptionError>([] { cmp::parse_range("a:b", "w", "slab"); }, "violates the form a:b");
  expect_throw_with<ect::OptionError>([] { cmp::parse_range("1:2:3", "w", "slab"); }, "violates the form a:b");
}

TEST(BadInputCompare, SceneThatIsNotToml) {
  expect_throw_with<ect::DataError>([] { cmp::scene_facts("[time\nstartup_s = ", "sim.h5"); },
                                    "sim.h5: /scene is not valid TOML");
  const cmp::SceneFacts f = cmp::scene_facts(ect::test::kSyntheticScene, "sim.h5");
  EXPECT_DOUBLE_EQ(*f.startup_time_s, 0.03);
  EXPECT_DOUBLE_EQ(*f.packed_height_m, 0.05);
}

// A synthetic recording's tomogram has packed frames before the simulation's; its truth holds only
// the simulation's frames. The truth's frames are found by time: a truth of frames 3..9 alone gives
// the PDF of the full-length truth's frames 3..9.
TEST(KnownAnswerCompare, TruthFramesFoundByTime) {
  const auto sim = synthetic_simulation();
  const auto tomo = synthetic_tomogram();
  auto value = [](int, int px, long f) { return px % (3 + static_cast<int>(f)) == 0 ? 1.0f : 0.4f; };
  const auto full = ect::test::make_tomogram(10, 1, value);
  ect::data::Tomogram part = full;
  part.time_s = full.time_s.segment(3, 7);
  for (auto& p : part.planes) {
    p.porosity = Eigen::MatrixXf(p.porosity.middleCols(3, 7));
    p.permittivity = Eigen::MatrixXf(p.permittivity.middleCols(3, 7));
    p.frame_flags.assign(7, 0);
  }
  const auto a = cmp::compare(tomo, sim, &full, {});
  const auto b = cmp::compare(tomo, sim, &part, {});
  ASSERT_EQ(a.tomogram_frame_begin, 3);
  EXPECT_EQ(a.planes[0].pdf("truth").pdf.counts, b.planes[0].pdf("truth").pdf.counts);
  EXPECT_EQ(b.planes[0].pdf("truth").pdf.frames_used, 7);
  // A truth on another time axis is refused.
  ect::data::Tomogram shifted = full;
  shifted.time_s.array() += 0.005;
  expect_throw_with<ect::DataError>([&] { cmp::compare(tomo, sim, &shifted, {}); },
                                    "do not cover the tomogram's window");
}
