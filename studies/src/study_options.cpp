// Study options: validation, the quick and full forms, phantom labels (method_study.hpp).
#include <cmath>
#include <map>
#include <set>

#include "ect/core/error.hpp"
#include "ect/studies/method_study.hpp"

namespace ect::studies {

void StudyOptions::validate() const {
  const std::string w = "StudyOptions";
  require(!cases.empty(), w, "cases", cases.size(), "at least one case");
  for (const auto& c : cases) {
    require(!c.name.empty(), w, "cases[].name", "''", "non-empty");
    require(std::isfinite(c.particle_permittivity) && c.particle_permittivity >= 0, w,
            "cases[" + c.name + "].particle_permittivity", c.particle_permittivity, "finite and >= 0");
  }
  std::set<std::string> names;
  for (const auto& c : cases) require(names.insert(c.name).second, w, "cases[].name", c.name, "unique");
  require(!phantoms.empty(), w, "phantoms", phantoms.size(), "at least one phantom");
  require(!noise_levels.empty(), w, "noise_levels", noise_levels.size(), "at least one level");
  for (double v : noise_levels) require(std::isfinite(v) && v >= 0 && v < 1, w, "noise_levels[]", v, "0 <= level < 1");
  require(noise_realisations >= 1 && noise_realisations <= 1000, w, "noise_realisations", noise_realisations,
          "1..1000");
  for (double v : {data_spacing_pixels, sensitivity_spacing_pixels, linear_spacing_pixels})
    require(std::isfinite(v) && v > 0.01 && v <= 4, w, "*_spacing_pixels", v, "0.01 < spacing <= 4 pixel sizes");
  require(!methods.empty(), w, "methods", methods.size(), "at least one method");
  require(!iterations.empty(), w, "iterations", iterations.size(), "at least one iteration count");
  for (int n : iterations) require(n >= 1 && n <= 1000000, w, "iterations[]", n, "1..1000000");
  require(!relaxations.empty(), w, "relaxations", relaxations.size(), "at least one relaxation");
  for (double v : relaxations) require(std::isfinite(v) && v > 0 && v < 1, w, "relaxations[]", v, "0 < L < 1 (relative)");
  require(!tikhonov_t.empty(), w, "tikhonov_t", tikhonov_t.size(), "at least one value");
  for (double v : tikhonov_t) require(std::isfinite(v) && v > 0, w, "tikhonov_t[]", v, "> 0 (relative)");
  require(std::isfinite(ilbp_gain) && ilbp_gain > 0 && ilbp_gain < 1, w, "ilbp_gain", ilbp_gain, "0 < g < 1 (relative)");
  require(std::isfinite(semiconvergence_relaxation) && semiconvergence_relaxation > 0 && semiconvergence_relaxation < 1,
          w, "semiconvergence_relaxation", semiconvergence_relaxation, "0 < L < 1 (relative)");
  require(std::isfinite(discrepancy_tau) && discrepancy_tau >= 1, w, "discrepancy_tau", discrepancy_tau, ">= 1");
  require(!thread_counts.empty(), w, "thread_counts", thread_counts.size(), "at least one");
  for (int t : thread_counts) require(t >= 1 && t <= 1024, w, "thread_counts[]", t, "1..1024");
  require(std::isfinite(timing_seconds) && timing_seconds >= 0, w, "timing_seconds", timing_seconds, ">= 0");
  require(timing_frames >= 1 && timing_frames <= 1000000, w, "timing_frames", timing_frames, "1..1000000");
  require(std::isfinite(pdf_bin_width) && pdf_bin_width > 0 && pdf_bin_width <= 1, w, "pdf_bin_width", pdf_bin_width,
          "0 < w <= 1");
  for (double k : linear_contrasts) require(std::isfinite(k) && k > 1 && k <= 1000, w, "linear_contrasts[]", k, "1 < K <= 1000");
  linear_setting.options().validate();
  // The linear-model sweep rescales the stored (tangent) S per contrast; a secant S would
  // be a different linear model, so only textbook settings are accepted there.
  require(!linear_setting.product_form, w, "linear_setting.product_form", "true", "false (textbook S only)");
  for (int n : product_iterations) require(n >= 1 && n <= 1000000, w, "product_iterations[]", n, "1..1000000");
}

StudyOptions full_study_options(const std::string& sensor_dir) {
  StudyOptions o;
  const std::string pvc = sensor_dir + "/pvc300-12e.toml", lab = sensor_dir + "/lab100-8e-guarded.toml";
  o.cases = {{"pvc300-lldpe", pvc, 0.0}, {"pvc300-glass", pvc, 6.0}, {"lab100-glass", lab, 0.0}};
  o.noise_realisations = 8;
  // More than one realisation of the seeded families.
  for (std::uint64_t seed : {2, 3}) {
    auto p = sim::default_parameters(sim::PhantomKind::kRandomSmooth);
    p.seed = seed;
    o.phantoms.emplace_back(sim::PhantomKind::kRandomSmooth, p);
  }
  auto many = sim::default_parameters(sim::PhantomKind::kManyBubbles);
  many.seed = 2;
  o.phantoms.emplace_back(sim::PhantomKind::kManyBubbles, many);
  return o;
}

StudyOptions quick_study_options(const std::string& sensor_dir) {
  StudyOptions o;
  const std::string pvc = sensor_dir + "/pvc300-12e.toml", lab = sensor_dir + "/lab100-8e-guarded.toml";
  o.cases = {{"pvc300-lldpe", pvc, 0.0}, {"pvc300-glass", pvc, 6.0}, {"lab100-glass", lab, 0.0}};
  const auto suite = sim::standard_suite();
  o.phantoms.clear();
  for (const auto& p : suite)
    if (p.name() == "central-bubble" || p.name() == "two-bubbles" || p.name() == "stratified-0.50" ||
        p.name() == "core-annulus")
      o.phantoms.push_back(p);
  o.noise_realisations = 2;
  o.timing_frames = 128;
  o.data_spacing_pixels = 0.55;         // ~5.2 mm on pvc300-12e
  o.sensitivity_spacing_pixels = 0.65;  // ~6.1 mm
  o.linear_spacing_pixels = 0.65;
  o.iterations = {1, 3, 10, 30, 100, 300, 1000};
  o.relaxations = {0.5};
  o.tikhonov_t = {1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0};
  o.timing_seconds = 0.05;
  o.linear_contrasts = {1.25, 1.75, 4.0, 10.0};
  return o;
}

std::vector<std::string> phantom_labels(const std::vector<sim::Phantom>& phantoms) {
  std::vector<std::string> out;
  std::map<std::string, int> seen;
  for (const auto& p : phantoms) {
    const int k = ++seen[p.name()];
    out.push_back(k == 1 ? p.name() : p.name() + "#" + std::to_string(k));
  }
  return out;
}

}  // namespace ect::studies
