// The method study (`ect bench`) run in-process on a tiny problem: files are produced,
// the numbers are sane, and the helpers behave.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/plot/png.hpp"
#include "ect/studies/method_study.hpp"
#include "ect/studies/study_output.hpp"
#include "study_fixtures.hpp"

using namespace ect;
using namespace ect::sim;
using namespace ect::studies;
namespace rc = ect::reconstruct;
namespace fs = std::filesystem;

namespace {

StudyOptions tiny_options() {
  StudyOptions o;
  o.cases = {{"pvc-lldpe", study_test::source_path("sensors/pvc300-12e.toml"), 0.0}};
  o.phantoms = {Phantom(PhantomKind::kCentralBubble), Phantom(PhantomKind::kTwoBubbles)};
  o.noise_levels = {0.0, 0.01};
  o.noise_realisations = 2;
  o.data_spacing_pixels = 0.55;
  o.sensitivity_spacing_pixels = 0.65;
  o.linear_spacing_pixels = 0.8;
  o.methods = {rc::Method::kLbp, rc::Method::kLandweber};
  o.iterations = {10, 100, 1000};
  o.relaxations = {0.5};
  o.thread_counts = {1};
  o.timing_seconds = 0.0;
  o.timing_frames = 64;
  o.concentration_method = rc::Method::kLandweber;
  o.linear_contrasts = {1.25, 4.0};
  return o;
}

const StudyResult& tiny_result() {
  static const StudyResult r = run_method_study(tiny_options());
  return r;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

long count_lines(const std::string& text) { return static_cast<long>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace

TEST(InvariantMethodStudy, TinyStudyNumbersAreSane) {
  const auto& r = tiny_result();
  ASSERT_EQ(r.cases.size(), 1u);
  EXPECT_EQ(r.cases[0].pairs, 66);
  EXPECT_EQ(r.cases[0].pixels, 812);
  EXPECT_NEAR(r.cases[0].eps_high, 1.75, 1e-12);
  EXPECT_GT(r.cases[0].condition_number, 1.0);
  // lbp + landweber N in {10, 100, 1000} plus the product default's textbook twin N=50,
  // and the same 4 as product forms (+prior), at 2 noise levels.
  ASSERT_EQ(r.points.size(), 18u);
  ASSERT_EQ(r.phantom_points.size(), 36u);
  for (const auto& p : r.points) {
    EXPECT_TRUE(std::isfinite(p.relative_error)) << p.setting.label();
    EXPECT_GT(p.relative_error, 0.0) << p.setting.label();
    EXPECT_TRUE(std::isfinite(p.truncated_error)) << p.setting.label();
    EXPECT_LE(p.truncated_error, p.relative_error + 1e-12) << p.setting.label();  // clamping towards [0,1] truth
    EXPECT_GE(p.correlation, -1.0);
    EXPECT_LE(p.correlation, 1.0);
    EXPECT_TRUE(std::isfinite(p.mean_porosity_error));
    EXPECT_GE(p.pdf_l1, 0.0);
    EXPECT_LE(p.pdf_l1, 2.0 + 1e-12);
    ASSERT_EQ(p.frames_per_second.size(), 1u);
    EXPECT_GT(p.frames_per_second[0], 0.0);
    EXPECT_TRUE(std::isfinite(p.frames_per_second[0]));
    EXPECT_FALSE(p.diverged);
    EXPECT_EQ(p.frames, p.noise > 0 ? 4 : 2);
  }
  // Noise costs accuracy: each setting is worse at 1% than at 0% on average.
  for (std::size_t i = 0; i < r.points.size(); ++i)
    for (std::size_t j = 0; j < r.points.size(); ++j)
      if (r.points[i].setting.label() == r.points[j].setting.label() && r.points[i].noise == 0 &&
          r.points[j].noise > 0) {
        EXPECT_LT(r.points[i].relative_error, r.points[j].relative_error + 0.02) << r.points[i].setting.label();
      }
}

TEST(KnownAnswerMethodStudy, LandweberBeatsLbpOnTheCentralBubble) {
  // The thesis compares images truncated to [0, 1] (Fig. 3.10); on FD data the unprojected
  // Landweber image is better than LBP only after that truncation (see the report).
  const auto& r = tiny_result();
  double lbp = -1, landweber = 1e300;
  for (const auto& q : r.phantom_points) {
    const auto& p = r.points[q.point];
    if (p.noise != 0.0 || q.phantom != "central-bubble") continue;
    if (p.setting.method == rc::Method::kLbp) lbp = q.relative_error;
    if (p.setting.method == rc::Method::kLandweber) landweber = std::min(landweber, q.truncated_error);
  }
  ASSERT_GT(lbp, 0);
  EXPECT_LT(landweber, lbp);
  EXPECT_LT(landweber, 0.95 * lbp);
}

TEST(InvariantMethodStudy, ParetoFrontIsNonEmptyAndNonDominated) {
  const auto& r = tiny_result();
  for (double level : r.options.noise_levels) {
    int front = 0;
    for (const auto& p : r.points) {
      if (p.noise != level || !p.pareto) continue;
      ++front;
      for (const auto& q : r.points) {
        if (q.noise != level || &q == &p) continue;
        const bool dominates = q.frames_per_second[0] >= p.frames_per_second[0] &&
                               q.relative_error <= p.relative_error &&
                               (q.frames_per_second[0] > p.frames_per_second[0] || q.relative_error < p.relative_error);
        EXPECT_FALSE(dominates) << q.setting.label() << " dominates front point " << p.setting.label();
      }
    }
    EXPECT_GE(front, 1) << "noise " << level;
  }
  // The most accurate point is always on the front.
  const long b = r.best_point("pvc-lldpe", 0.01);
  ASSERT_GE(b, 0);
  EXPECT_TRUE(r.points[static_cast<std::size_t>(b)].pareto);
}

TEST(InvariantMethodStudy, LinearModelErrorGrowsWithContrast) {
  const auto& r = tiny_result();
  ASSERT_EQ(r.linearity.size(), 4u);  // 2 contrasts x 2 phantoms
  for (const auto& a : r.linearity)
    for (const auto& b : r.linearity)
      if (a.phantom == b.phantom && a.contrast < b.contrast) {
        EXPECT_LT(a.rms_error, b.rms_error) << a.phantom;
        EXPECT_GT(a.rms_error, 0.0);
      }
  // Concentration study: 2 sharp phantoms x 4 models, finite errors.
  ASSERT_EQ(r.concentration.size(), 8u);
  for (const auto& c : r.concentration) {
    EXPECT_TRUE(std::isfinite(c.rms_porosity_error));
    EXPECT_EQ(c.data_rule, "sharp");
  }
}

TEST(InvariantMethodStudy, WritesTablesChartsGridAndReport) {
  const auto& r = tiny_result();
  const fs::path dir = fs::temp_directory_path() / ("ect-study-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  StudyWriteOptions w;
  w.output_dir = dir.string();
  w.report_path = (dir / "report" / "reconstruction.md").string();
  w.command = "test";
  w.method_doc = study_test::source_path("docs/method-study.md");
  const auto files = write_study(r, w);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  const std::string points = slurp(dir / "points.csv");
  EXPECT_EQ(count_lines(points), 1 + 18);
  EXPECT_EQ(points.rfind("case,noise,method,family,product_form,label,", 0), 0u) << points.substr(0, 80);
  EXPECT_NE(points.find(",landweber,landweber+prior,1,landweber N=50 L=0.5 +prior,"), std::string::npos);
  EXPECT_EQ(count_lines(slurp(dir / "phantoms.csv")), 1 + 36);
  EXPECT_EQ(count_lines(slurp(dir / "linearity.csv")), 1 + 4);
  for (const char* png : {"figures/pareto-pvc-lldpe-noise-1pct.png", "figures/pareto-truncated-pvc-lldpe-noise-0pct.png",
                          "figures/semiconvergence-pvc-lldpe-landweber.png", "figures/grid-pvc-lldpe-noise-0pct.png",
                          "figures/semiconvergence-pvc-lldpe-landweber-prior.png", "figures/linearity.png"}) {
    ASSERT_TRUE(fs::exists(dir / png)) << png;
    const auto img = plot::read_png((dir / png).string());
    EXPECT_GT(img.width, 100) << png;
    EXPECT_GT(img.height, 100) << png;
  }
  EXPECT_TRUE(fs::exists(dir / "figures/pareto-pvc-lldpe-noise-1pct.svg"));
  EXPECT_TRUE(fs::exists(dir / "figures/pareto-pvc-lldpe-noise-1pct.csv"));
  const std::string md = slurp(w.report_path);
  EXPECT_NE(md.find("## Which method to choose"), std::string::npos);
  EXPECT_NE(md.find("`test`"), std::string::npos);
  EXPECT_NE(md.find("## Product form against the textbook form"), std::string::npos);
  EXPECT_NE(md.find("| landweber+prior |"), std::string::npos);  // family column of the best-setting table
  // Figure links are relative to the report and resolve.
  const std::string link = "](../figures/grid-pvc-lldpe-noise-0pct.png)";
  EXPECT_NE(md.find(link), std::string::npos);
  // So does the link to the method description (the static prose of the report).
  const std::string doc = "[docs/method-study.md](";
  const auto at = md.find(doc);
  ASSERT_NE(at, std::string::npos);
  const auto target = md.substr(at + doc.size(), md.find(')', at) - at - doc.size());
  EXPECT_TRUE(fs::exists(dir / "report" / target)) << target;
  EXPECT_EQ(md.find("## How the study is built"), std::string::npos);  // prose lives in docs/
  fs::remove_all(dir);
}

// The PDF distance of the study is metrics::sample_pdfs + metrics::pdf_l1 (tests/metrics).
TEST(UnitMethodStudy, ParetoFront) {
  const auto f = pareto_front({100, 50, 10, 5, 80}, {0.5, 0.4, 0.1, 0.2, 0.6});
  ASSERT_EQ(f.size(), 3u);  // 100 (0.5), 50 (0.4), 10 (0.1); 80 and 5 are dominated
  EXPECT_EQ(f[0], 0u);
  EXPECT_EQ(f[1], 1u);
  EXPECT_EQ(f[2], 2u);
}

TEST(BadInputMethodStudy, InvalidOptionsNameTheField) {
  auto o = tiny_options();
  o.cases.clear();
  EXPECT_THROW(run_method_study(o), OptionError);
  o = tiny_options();
  o.relaxations = {1.2};
  try {
    run_method_study(o);
    ADD_FAILURE() << "relaxation 1.2 accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("relaxations[] = 1.2"), std::string::npos) << e.what();
  }
  o = tiny_options();
  o.cases[0].sensor_file = "/nonexistent/sensor.toml";
  EXPECT_THROW(run_method_study(o), Error);
}
