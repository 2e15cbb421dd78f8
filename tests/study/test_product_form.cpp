// The product form of the method study (prior = lbp with secant row scaling, the
// `ect reconstruct` default) as its own dimension: settings, labels, and a known answer
// on the quick study's LLDPE case.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ect/core/error.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/studies/method_study.hpp"
#include "study_fixtures.hpp"

using namespace ect;
using namespace ect::sim;
using namespace ect::studies;
namespace rc = ect::reconstruct;

namespace {

MethodSetting landweber(int n, double l, bool product) {
  MethodSetting s;
  s.method = rc::Method::kLandweber;
  s.iterations = n;
  s.relaxation = l;
  s.product_form = product;
  return s;
}

}  // namespace

TEST(UnitProductForm, LabelFamilyAndOptionsTellTheFormsApart) {
  const auto text = landweber(50, 0.5, false), prod = landweber(50, 0.5, true);
  EXPECT_EQ(text.label(), "landweber N=50 L=0.5");
  EXPECT_EQ(prod.label(), "landweber N=50 L=0.5 +prior");
  EXPECT_EQ(text.family(), "landweber");
  EXPECT_EQ(prod.family(), "landweber+prior");
  EXPECT_FALSE(text.secant_rows());
  EXPECT_TRUE(prod.secant_rows());
  EXPECT_EQ(text.options().prior, rc::StartImage::kZero);
  EXPECT_EQ(prod.options().prior, rc::StartImage::kLbp);
  MethodSetting t;
  t.method = rc::Method::kTikhonov;
  t.product_form = true;
  EXPECT_EQ(t.family(), "tikhonov+prior");
  EXPECT_EQ(t.label(), "tikhonov t=0.01 +prior");
  // Methods without a product form keep their textbook meaning.
  for (auto m : {rc::Method::kLbp, rc::Method::kIlbp, rc::Method::kProjectedLandweber}) {
    MethodSetting s;
    s.method = m;
    s.product_form = true;
    EXPECT_EQ(s.family(), rc::to_string(m));
    EXPECT_FALSE(s.secant_rows());
    EXPECT_EQ(s.label().find("+prior"), std::string::npos);
  }
}

TEST(UnitProductForm, ProductDefaultIsThePipelineDefault) {
  const auto d = product_default_setting();
  const auto o = pipeline::default_run_reconstruction();
  EXPECT_EQ(d.method, o.method);
  EXPECT_EQ(d.iterations, o.iterations);
  EXPECT_EQ(d.relaxation, o.relaxation);
  EXPECT_TRUE(d.product_form);
  EXPECT_EQ(pipeline::ReconstructRunOptions{}.row_scaling, pipeline::RowScaling::kSecant);
  EXPECT_EQ(d.label(), "landweber N=50 L=0.5 +prior");
}

TEST(InvariantProductForm, QuickStudySweepsBothFormsOverTheSameGrid) {
  const auto o = quick_study_options(study_test::source_path("sensors"));
  ASSERT_TRUE(o.product_forms);
  const auto settings = study_settings(o);
  auto count = [&](const std::string& family) {
    return std::count_if(settings.begin(), settings.end(), [&](const MethodSetting& s) { return s.family() == family; });
  };
  EXPECT_EQ(count("tikhonov+prior"), count("tikhonov"));
  EXPECT_GT(count("tikhonov+prior"), 0);
  EXPECT_GT(count("landweber+prior"), 0);
  EXPECT_EQ(count("projected-landweber+prior"), 0);
  EXPECT_EQ(count("ilbp+prior"), 0);
  // The product default and its textbook twin are both swept, labels unique.
  auto has = [&](const std::string& label) {
    return std::any_of(settings.begin(), settings.end(), [&](const MethodSetting& s) { return s.label() == label; });
  };
  EXPECT_TRUE(has(product_default_setting().label()));
  EXPECT_TRUE(has("landweber N=50 L=0.5"));
  for (std::size_t i = 0; i < settings.size(); ++i)
    for (std::size_t j = i + 1; j < settings.size(); ++j)
      EXPECT_NE(settings[i].label(), settings[j].label());
  // Each family's settings are contiguous (charts and tables list them in sweep order).
  for (std::size_t i = 1; i + 1 < settings.size(); ++i)
    if (settings[i].family() != settings[i - 1].family())
      for (std::size_t j = i; j < settings.size(); ++j) EXPECT_NE(settings[j].family(), settings[i - 1].family());

  auto off = o;
  off.product_forms = false;
  for (const auto& s : study_settings(off)) EXPECT_FALSE(s.product_form) << s.label();
}

TEST(KnownAnswerProductForm, DefaultBeatsTextbookLandweberOnQuickLldpe) {
  // The quick study's meshes and phantoms on its LLDPE case, noise 0, landweber only.
  auto o = quick_study_options(study_test::source_path("sensors"));
  o.cases.resize(1);
  ASSERT_EQ(o.cases[0].name, "pvc300-lldpe");
  o.noise_levels = {0.0};
  o.methods = {rc::Method::kLandweber};
  o.iterations = {50};
  o.thread_counts = {1};
  o.timing_seconds = 0.0;
  o.timing_frames = 64;
  o.discrepancy = false;
  o.concentration_study = false;
  o.linear_contrasts.clear();
  const auto r = run_method_study(o);
  const long t = r.find_point("pvc300-lldpe", 0.0, landweber(50, 0.5, false));
  const long p = r.find_point("pvc300-lldpe", 0.0, product_default_setting());
  ASSERT_GE(t, 0);
  ASSERT_GE(p, 0);
  const auto& text = r.points[static_cast<std::size_t>(t)];
  const auto& prod = r.points[static_cast<std::size_t>(p)];
  EXPECT_LT(prod.relative_error, 0.8 * text.relative_error)
      << "textbook " << text.relative_error << ", product " << prod.relative_error;
  EXPECT_GT(prod.correlation, text.correlation);
}

TEST(BadInputProductForm, ProductFormLinearSettingAndBadCountsAreRefused) {
  auto o = quick_study_options(study_test::source_path("sensors"));
  o.linear_setting = landweber(50, 0.5, true);
  try {
    o.validate();
    ADD_FAILURE() << "product-form linear_setting accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("linear_setting.product_form"), std::string::npos) << e.what();
  }
  o = quick_study_options(study_test::source_path("sensors"));
  o.product_iterations = {0};
  EXPECT_THROW(o.validate(), OptionError);
}
