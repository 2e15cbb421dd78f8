// JSON of the analysis results, and the decisions of `ect analyze` in the
// library (analysis/analyze.hpp): options, windows, labels, velocity planning,
// pictured frame, report JSON.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "ect/analysis/analyze.hpp"
#include "ect/analysis/fluctuation.hpp"
#include "ect/analysis/format.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/sensor.hpp"
#include "support/support.hpp"
#include "twin_plane.hpp"

namespace ea = ect::analysis;
using nlohmann::json;

namespace {

const std::string kSensor = ect::test::sensor_path("pvc300-12e.toml");

// Through text, as a file reader sees it.
json round_trip(const json& j) { return json::parse(j.dump()); }

const ect::data::Tomogram& tomo() {
  static const auto t = ect::test::twin_plane_tomogram(1200, 5);
  return t;
}

ea::AnalysisReport analyse(ea::AnalysisKind kind, ea::AnalyzeOptions o, std::vector<std::string> files = {"a.h5"},
                           const ect::geometry::Sensor* sensor = nullptr) {
  return ea::analyse(kind, o, files, [](const ea::RunSpec&) { return tomo(); }, sensor);
}

template <class F>
std::string option_error(F&& f) {
  try {
    f();
  } catch (const ect::OptionError& e) {
    return e.what();
  }
  return "(no OptionError)";
}

}  // namespace

TEST(UnitAnalysisJson, PdfRadialFluctuationKeyFieldsRoundTrip) {
  ea::PdfOptions po;
  const auto pdf = ea::porosity_pdf(tomo(), "P1", po);
  const json p = round_trip(ea::to_json(pdf));
  EXPECT_EQ(p.at("plane"), "P1");
  EXPECT_EQ(p.at("bins").get<int>(), pdf.bin_count());
  EXPECT_EQ(p.at("total_count").get<std::int64_t>(), pdf.total_count);
  EXPECT_EQ(p.at("mean_porosity").get<double>(), pdf.mean);
  EXPECT_EQ(p.at("variance").get<double>(), pdf.variance);
  EXPECT_EQ(p.at("lower_edge").get<double>(), pdf.lower_edge);
  EXPECT_EQ(p.at("fraction_above_one").get<double>(), pdf.fraction_above_one);
  EXPECT_EQ(p.at("frames_used").get<long>(), 1200);

  const auto rp = ea::radial_profile(tomo(), "P2", {});
  const json r = round_trip(ea::to_json(rp));
  ASSERT_EQ(r.at("porosity").size(), 14u);
  EXPECT_EQ(r.at("rings").get<int>(), 14);
  for (int k = 0; k < 14; ++k) {
    EXPECT_EQ(r["porosity"][k].get<double>(), rp.porosity[k]);
    EXPECT_EQ(r["mean_radius_r_over_R"][k].get<double>(), rp.mean_radius[k]);
    EXPECT_EQ(r["pixel_count"][k].get<int>(), 58);
  }
  EXPECT_FALSE(r.contains("mean_image"));

  const auto f = ea::plane_fluctuation(tomo(), "P1", {});
  const json fj = round_trip(ea::to_json(f));
  EXPECT_EQ(fj.at("std_porosity").get<double>(), f.std_porosity);
  EXPECT_EQ(fj.at("mean_permittivity").get<double>(), f.mean_permittivity);
  const std::string csv = ea::fluctuation_csv({f});
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "plane,mean_porosity,std_porosity,mean_permittivity,std_permittivity,frames_used,frames_skipped");
  EXPECT_NE(csv.find("P1," + ea::csv_number(f.mean_porosity) + ","), std::string::npos) << csv;
}

TEST(UnitAnalysisJson, VelocityAndSpectrumKeyFieldsRoundTripAndNaNIsNull) {
  ea::VelocityOptions vo;
  vo.region = ea::CcfRegion::kRing;
  const auto v = ea::twin_plane_velocity(tomo(), "P1", "P2", 0.05, vo);
  ASSERT_TRUE(v.overall.valid) << v.overall.flag;
  const json j = round_trip(ea::to_json(v));
  EXPECT_EQ(j.at("overall").at("velocity_m_s").get<double>(), v.overall.velocity_m_s);
  EXPECT_EQ(j.at("overall").at("peak_lag_frames").get<double>(), v.overall.peak_lag);
  EXPECT_EQ(j.at("overall").at("correlation_strength").get<double>(), v.overall.strength);
  EXPECT_EQ(j.at("overall").at("fit"), "parabolic");
  EXPECT_EQ(j.at("region"), "ring");
  EXPECT_EQ(j.at("window_frames"), json({0, 1200}));
  ASSERT_EQ(j.at("rings").size(), v.regions.size());
  EXPECT_EQ(j["rings"][3].at("ring").get<int>(), v.region_ids[3]);
  EXPECT_TRUE(j.at("sliding_median_velocity_m_s").is_null());  // NaN: no sliding windows

  ea::CcfResult bad;  // all NaN
  const json b = round_trip(ea::to_json(bad));
  EXPECT_TRUE(b.at("velocity_m_s").is_null());
  EXPECT_FALSE(b.at("valid").get<bool>());

  ea::SpectrumOptions so;
  so.welch.segment_length = 256;
  const auto s = ea::plane_spectrum(tomo(), "P2", so);
  const json sj = round_trip(ea::to_json(s));
  EXPECT_EQ(sj.at("quantity"), "permittivity");
  EXPECT_EQ(sj.at("segment_length").get<int>(), 256);
  EXPECT_EQ(sj.at("segments").get<int>(), s.spectrum.segments);
  EXPECT_EQ(sj.at("peak_frequency_hz").get<double>(), s.spectrum.peak_frequency_hz);
  EXPECT_EQ(sj.at("total_power").get<double>(), s.spectrum.total_power);
}

TEST(UnitAnalyze, KindsComputeWhatTheirOutputsNeed) {
  ea::AnalyzeOptions o;
  o.plane_spacing_m = 0.05;
  const auto pdf = analyse(ea::AnalysisKind::kPdf, o);
  ASSERT_EQ(pdf.runs.size(), 1u);
  EXPECT_EQ(pdf.runs[0].analysis.pdfs.size(), 2u);
  EXPECT_TRUE(pdf.runs[0].analysis.spectra.empty());
  EXPECT_FALSE(pdf.runs[0].analysis.velocity);
  EXPECT_TRUE(pdf.runs[0].pictures.empty());
  const auto vel = analyse(ea::AnalysisKind::kVelocity, o);
  ASSERT_TRUE(vel.runs[0].analysis.velocity);
  EXPECT_TRUE(vel.runs[0].analysis.velocity->overall.valid);
  const auto all = analyse(ea::AnalysisKind::kAll, o);
  EXPECT_EQ(all.runs[0].analysis.spectra.size(), 2u);
  EXPECT_TRUE(all.runs[0].analysis.velocity);
  EXPECT_EQ(all.runs[0].pictures.size(), 2u);
  ASSERT_EQ(all.series.size(), 2u);
  EXPECT_EQ(all.series[0].plane, "P1");
  // The radial mean images are not kept in the report.
  EXPECT_EQ(all.runs[0].analysis.radial[0].mean_image.size(), 0);
}

TEST(UnitAnalyze, OptionsBecomeTheRunOptions) {
  ea::AnalyzeOptions o;
  o.window = "1.995:7.995";  // mid-frame bounds: frame times are k * 11.99 / 1199 s
  o.bin_width = 0.02;
  o.rings = 7;
  o.sliding_s = 3.0;
  o.sliding_step_s = 1.5;
  o.max_lag = 20;
  o.peak_fit = ea::PeakFit::kGaussian;
  o.segment_length = 128;
  o.quantity = ea::Quantity::kPorosity;
  o.plane_spacing_m = 0.05;
  const ea::RunSpec spec{"a.h5", "a", std::nullopt};
  const auto plan = ea::plan_run(tomo(), spec, ea::AnalysisKind::kAll, o, nullptr);
  EXPECT_EQ(plan.run.window.begin, 200);
  EXPECT_EQ(plan.run.window.end, 800);
  EXPECT_EQ(plan.run.pdf.bin_width, 0.02);
  EXPECT_DOUBLE_EQ(plan.run.pdf.packed_porosity, 0.4);
  EXPECT_EQ(plan.run.radial.ring_count, 7);
  EXPECT_EQ(plan.run.velocity.ring_count, 7);
  EXPECT_EQ(plan.run.velocity.sliding_length, 300);
  EXPECT_EQ(plan.run.velocity.sliding_step, 150);
  EXPECT_EQ(plan.run.velocity.ccf.max_lag, 20);
  EXPECT_EQ(plan.run.velocity.ccf.fit, ea::PeakFit::kGaussian);
  EXPECT_EQ(plan.run.spectra.welch.segment_length, 128);
  EXPECT_EQ(plan.run.spectra.quantity, ea::Quantity::kPorosity);
  EXPECT_TRUE(plan.run.spectrum);
  EXPECT_EQ(plan.run.lower_plane, "P1");
  EXPECT_EQ(plan.run.upper_plane, "P2");
  ASSERT_TRUE(plan.run.plane_spacing_m);
  EXPECT_EQ(*plan.run.plane_spacing_m, 0.05);
  EXPECT_FALSE(ea::plan_run(tomo(), spec, ea::AnalysisKind::kPdf, o, nullptr).run.spectrum);
  EXPECT_FALSE(ea::plan_run(tomo(), spec, ea::AnalysisKind::kPdf, o, nullptr).run.plane_spacing_m);
}

TEST(UnitAnalyze, PlaneSpacingFromTheSensorAndVelocitySkippedWithANote) {
  const auto sensor = ect::geometry::load_sensor(kSensor);
  const ea::RunSpec spec{"a.h5", "a", std::nullopt};
  const auto plan = ea::plan_run(tomo(), spec, ea::AnalysisKind::kVelocity, {}, &sensor);
  ASSERT_TRUE(plan.run.plane_spacing_m);
  EXPECT_NEAR(*plan.run.plane_spacing_m, 0.05, 1e-12);
  // all without spacing: note, no velocity; velocity without spacing: error.
  const auto all = analyse(ea::AnalysisKind::kAll, {});
  EXPECT_FALSE(all.runs[0].analysis.velocity);
  ASSERT_EQ(all.notes.size(), 1u);
  EXPECT_NE(all.notes[0].find("velocity skipped"), std::string::npos);
  EXPECT_NE(option_error([] { analyse(ea::AnalysisKind::kVelocity, {}); }).find("plane spacing"), std::string::npos);
  // A sensor of another name is refused.
  auto other = tomo();
  other.sensor_name = "another";
  EXPECT_THROW(ea::plan_run(other, spec, ea::AnalysisKind::kVelocity, {}, &sensor), ect::DataError);
}

TEST(UnitAnalyze, TomogramsSensorAndSegmentsNeedNoSensorFile) {
  // A tomogram of format_version 2 carries its sensor and the recording's segments.
  auto t = tomo();
  t.sensor = ect::geometry::load_sensor(kSensor);
  t.segments = {{"packed-start", 0, 100}, {"analysis", 200, 1000}};
  const ea::RunSpec spec{"a.h5", "a", std::nullopt};
  ea::AnalyzeOptions o;
  o.segment = "analysis";
  const auto plan = ea::plan_run(t, spec, ea::AnalysisKind::kVelocity, o, nullptr);
  ASSERT_TRUE(plan.run.plane_spacing_m);
  const auto& z = t.sensor->planes;
  EXPECT_DOUBLE_EQ(*plan.run.plane_spacing_m, z[1].z_m - z[0].z_m);
  EXPECT_EQ(plan.run.window.begin, 200);
  EXPECT_EQ(plan.run.window.end, 1000);
  // The given spacing still wins over the stored sensor.
  o.plane_spacing_m = 0.07;
  EXPECT_DOUBLE_EQ(*ea::plan_run(t, spec, ea::AnalysisKind::kVelocity, o, nullptr).run.plane_spacing_m, 0.07);
  // A missing segment names the ones there are; segment and window together are refused.
  o.segment = "bubbling";
  try {
    ea::plan_run(t, spec, ea::AnalysisKind::kPdf, o, nullptr);
    ADD_FAILURE() << "missing segment accepted";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no segment 'bubbling' (segments: packed-start, analysis)"),
              std::string::npos)
        << e.what();
  }
  o.window = "1:2";
  EXPECT_NE(option_error([&] { o.validate(); }).find("segment"), std::string::npos);
}

TEST(UnitAnalyze, PicturedFrameIsTheHighestPlanePorosityOrTheNearestToFrameS) {
  ea::AnalyzeOptions o;
  o.window = "0.995:8.995";
  o.slice_s = 2.5;
  const auto r = analyse(ea::AnalysisKind::kAll, o);
  ASSERT_EQ(r.runs[0].pictures.size(), 2u);
  const auto& pic = r.runs[0].pictures[0];
  const auto s = ea::plane_series(tomo(), "P1", ea::Quantity::kPorosity, {100, 900}, ea::NonFinitePolicy::kSkip);
  Eigen::Index k = 0;
  s.values.maxCoeff(&k);
  EXPECT_EQ(pic.frame, 100 + k);
  EXPECT_EQ(pic.slice_begin, 100);
  EXPECT_EQ(pic.slice_end, 350);
  EXPECT_EQ(pic.slice.cols(), 250);
  EXPECT_EQ(pic.slice(3, 7), tomo().planes[0].porosity(16 * 32 + 3, 107));
  EXPECT_EQ(pic.frame_porosity[500], tomo().planes[0].porosity(500, pic.frame));
  o.frame_s = 4.004;
  EXPECT_EQ(analyse(ea::AnalysisKind::kAll, o).runs[0].pictures[1].frame, 400);
  o.frame_s = 30.0;
  EXPECT_NE(option_error([&] { analyse(ea::AnalysisKind::kAll, o); }).find("frame_s = 30"), std::string::npos);
}

TEST(UnitAnalyze, LabelsDefaultToFileStemsAndMustGiveDistinctFolders) {
  ea::AnalyzeOptions o;
  auto runs = ea::plan_runs({"/x/run-1.h5", "/y/run 2.h5"}, o);
  EXPECT_EQ(runs[0].label, "run-1");
  EXPECT_EQ(runs[1].label, "run 2");
  EXPECT_EQ(ea::file_label(runs[1].label), "run_2");
  EXPECT_EQ(ea::file_label(""), "run");
  EXPECT_FALSE(runs[0].pressure_pa);
  o.labels = {"a", "b"};
  o.pressures_bar = {1, 20};
  runs = ea::plan_runs({"/x/run-1.h5", "/y/run 2.h5"}, o);
  EXPECT_EQ(runs[1].label, "b");
  EXPECT_EQ(*runs[1].pressure_pa, 20e5);
  o.labels = {"a b", "a_b"};
  EXPECT_NE(option_error([&] { ea::plan_runs({"1.h5", "2.h5"}, o); }).find("share the label"), std::string::npos);
  o.labels = {"a"};
  EXPECT_NE(option_error([&] { ea::plan_runs({"1.h5", "2.h5"}, o); }).find("labels count = 1"), std::string::npos);
}

TEST(BadInputAnalyze, OptionsNameTheFieldValueAndConstraint) {
  auto msg = [](auto set) {
    ea::AnalyzeOptions o;
    set(o);
    return option_error([&] { o.validate(); });
  };
  EXPECT_NE(msg([](auto& o) { o.bin_width = 0; }).find("bin_width = 0 violates > 0"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.rings = 0; }).find("rings = 0 violates >= 1"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.max_lag = 0; }).find("max_lag = 0"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.sliding_s = -1; }).find("sliding_s = -1"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.segment_length = 4; }).find("segment_length = 4 violates >= 8"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.slice_s = 0; }).find("slice_s = 0 violates > 0"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.plane_spacing_m = -0.05; }).find("plane_spacing_m = -0.05"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.pressures_bar = {1, 0}; }).find("pressures_bar = 0"), std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.window = "30-90"; }).find("window = '30-90' violates the form begin:end"),
            std::string::npos);
  EXPECT_NE(msg([](auto& o) { o.window = "3x:9"; }).find("window = '3x:9'"), std::string::npos);
  EXPECT_EQ(msg([](auto&) {}), "(no OptionError)");
}

TEST(UnitAnalyze, TimeWindowSidesMayBeOpen) {
  EXPECT_FALSE(ea::parse_time_window("").begin_s);
  const auto w = ea::parse_time_window(":5.5");
  EXPECT_FALSE(w.begin_s);
  EXPECT_EQ(*w.end_s, 5.5);
  const auto fw = ea::frame_window(tomo(), ea::parse_time_window("9.995:"));
  EXPECT_EQ(fw.begin, 1000);
  EXPECT_EQ(fw.end, 1200);
  EXPECT_THROW(ea::frame_window(tomo(), ea::parse_time_window("20:30")), ect::OptionError);
}

TEST(UnitAnalysisJson, ReportJsonHasTheKeysOfAnalysisJson) {
  ea::AnalyzeOptions o;
  o.plane_spacing_m = 0.05;
  o.labels = {"low", "high"};
  o.pressures_bar = {1, 20};
  const auto rep = analyse(ea::AnalysisKind::kAll, o, {"a.h5", "b.h5"});
  const json j = round_trip(ea::to_json(rep));
  EXPECT_EQ(j.at("command"), "analyze all");
  ASSERT_EQ(j.at("runs").size(), 2u);
  const json& run = j["runs"][1];
  for (const char* key : {"label", "file", "pressure_bar", "sensor", "frames", "frame_rate_hz", "window_frames",
                          "window_s", "planes", "pdf", "radial", "fluctuation", "spectrum", "velocity", "pictures"})
    EXPECT_TRUE(run.contains(key)) << key;
  EXPECT_EQ(run.at("label"), "high");
  EXPECT_EQ(run.at("pressure_bar").get<double>(), 20.0);
  EXPECT_EQ(run.at("window_s")[0].get<double>(), 0.0);
  EXPECT_NEAR(run.at("window_s")[1].get<double>(), 12.0, 1e-9);
  EXPECT_EQ(run.at("velocity").at("overall").at("velocity_m_s").get<double>(),
            rep.runs[1].analysis.velocity->overall.velocity_m_s);
  ASSERT_EQ(j.at("series").at("P1").size(), 2u);
  EXPECT_EQ(j["series"]["P1"][1].at("label"), "high");
  EXPECT_EQ(j["series"]["P2"][0].at("std_porosity").get<double>(), rep.series[1].rows[0].std_porosity);
  EXPECT_TRUE(j.at("notes").empty());
  // pdf: no velocity, spectrum or pictures keys; fluctuation is there (fluctuation.csv).
  const json p = round_trip(ea::to_json(analyse(ea::AnalysisKind::kPdf, o, {"a.h5", "b.h5"})));
  for (const char* key : {"radial", "spectrum", "velocity", "pictures"}) EXPECT_FALSE(p["runs"][0].contains(key)) << key;
  EXPECT_TRUE(p["runs"][0].contains("fluctuation"));
  const std::string text = ea::summary_text(rep);
  EXPECT_NE(text.find("low (1 bar)\n  plane P1: gas fraction "), std::string::npos) << text;
  EXPECT_NE(text.find("  velocity P1->P2: "), std::string::npos) << text;
}
