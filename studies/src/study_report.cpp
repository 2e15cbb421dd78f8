// The markdown report of the method study: measured numbers, figure links and the
// conclusions computed from them (study_report.hpp). The prose that does not depend on a
// run (how the study is built, measures, limits, failure tests) is docs/method-study.md.
#include "ect/studies/study_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "ect/studies/study_charts.hpp"
#include "study_text.hpp"

namespace ect::studies {
namespace {

namespace rc = reconstruct;
using text::fmt;
using text::percent;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// References into docs/method-study.md: a link if its path relative to the report is
// known, else the repository path.
struct DocRef {
  std::string link;
  std::string ref(const std::string& anchor, const std::string& title) const {
    const std::string name = "docs/method-study.md" + (title.empty() ? std::string() : ", " + title);
    if (link.empty()) return "`docs/method-study.md`" + (title.empty() ? std::string() : " (" + title + ")");
    return "[" + name + "](" + link + (anchor.empty() ? "" : "#" + anchor) + ")";
  }
};

const MethodPoint* point_at(const StudyResult& r, long i) {
  return i < 0 ? nullptr : &r.points[static_cast<std::size_t>(i)];
}

// Fastest point (1 thread) whose error is within `factor` of the best of its case/noise.
const MethodPoint* fastest_within(const StudyResult& r, const std::string& c, double level, double factor) {
  const MethodPoint* best = point_at(r, r.best_point(c, level));
  if (!best) return nullptr;
  const MethodPoint* out = nullptr;
  for (const auto& p : r.points)
    if (p.case_name == c && p.noise == level && std::isfinite(p.relative_error) &&
        p.relative_error <= factor * best->relative_error &&
        (!out || p.frames_per_second.front() > out->frames_per_second.front()))
      out = &p;
  return out;
}

std::string fps_text(double fps) {
  if (!std::isfinite(fps)) return "n/a";
  if (fps >= 10000) return fmt(fps / 1000.0, "%.0f") + " k";
  if (fps >= 1000) return fmt(fps / 1000.0, "%.1f") + " k";
  return fmt(fps, "%.0f");
}

std::string fps_cells(const MethodPoint& p) {
  std::string s;
  for (std::size_t t = 0; t < p.frames_per_second.size(); ++t)
    s += (t ? " / " : "") + fps_text(p.frames_per_second[t]);
  return s;
}

// "1 / 2": the thread counts of the timing.
std::string thread_list(const StudyResult& r) {
  std::string s;
  for (std::size_t t = 0; t < r.options.thread_counts.size(); ++t)
    s += (t ? " / " : "") + std::to_string(r.options.thread_counts[t]);
  return s;
}

std::string thread_header(const StudyResult& r) { return "frames/s (" + thread_list(r) + " thr.)"; }

std::string image_link(const std::string& prefix, const std::string& file, const std::string& alt) {
  return "![" + alt + "](" + prefix + "/" + file + ")\n";
}

// Largest contrast whose mean RMS S*K error is below `level` (NaN if none).
double largest_contrast_below(const StudyResult& r, const std::string& sensor, double level) {
  double out = kNaN;
  for (const auto& [k, v] : text::linearity_curve(r, sensor, &LinearityPoint::rms_error, false)) {
    if (v < level) out = k;
    else break;
  }
  return out;
}

// Signed relative change of `to` against `from`, "-45%".
std::string change_text(double from, double to) {
  if (!(from > 0) || !std::isfinite(to)) return "-";
  return fmt(100.0 * (to / from - 1.0), "%+.0f") + "%";
}

// Range "a to b" of signed percentages (already in %), or "-" if empty.
std::string range_text(const std::vector<double>& v) {
  if (v.empty()) return "-";
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return fmt(*lo, "%+.0f") + "% to " + fmt(*hi, "%+.0f") + "%";
}

// The product form (prior = lbp, secant rows) against the textbook form, and the
// `ect reconstruct` default against the best projected Landweber. Empty without product forms.
std::string product_form_section(const StudyResult& r) {
  const auto& o = r.options;
  const auto fams = r.families();
  auto swept = [&](const std::string& f) { return std::find(fams.begin(), fams.end(), f) != fams.end(); };
  if (!o.product_forms || !swept("landweber+prior")) return "";
  const MethodSetting def = product_default_setting();
  MethodSetting twin = def;
  twin.product_form = false;
  const std::string pl = rc::to_string(rc::Method::kProjectedLandweber);
  std::ostringstream md;
  md << "## Product form against the textbook form\n\n";
  md << "`ect reconstruct` reconstructs by default with `" << def.label()
     << "` (`pipeline::default_run_reconstruction()`: prior = lbp and secant row scaling, docs/reconstruction.md "
        "\"Reference image and row scaling\"). Per case and noise level: the best textbook landweber against the "
        "best landweber+prior of the same grid, the default against its textbook twin `"
     << twin.label() << "`, and the default against the best projected-landweber (the most accurate iterative "
        "method; textbook S). Change = e(second) / e(first) - 1; frames/s on 1 thread.\n\n";
  md << "| case | noise | best landweber | e | best landweber+prior | e | change | " << twin.label() << " e | "
     << def.label() << " e / eP | change | on front | frames/s | best " << pl
     << " | e | frames/s | default e / PL e | default speed / PL speed |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::vector<double> best_change, default_change, vs_pl, speedup;
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, "landweber"));
      const MethodPoint* bp = point_at(r, r.best_point_of_family(c.name, level, "landweber+prior"));
      const MethodPoint* tw = point_at(r, r.find_point(c.name, level, twin));
      const MethodPoint* d = point_at(r, r.find_point(c.name, level, def));
      const MethodPoint* p = point_at(r, r.best_point_of_family(c.name, level, pl));
      if (!bt || !bp) continue;
      auto e = [](const MethodPoint* q) { return q ? fmt(q->relative_error, "%.3f") : std::string("-"); };
      auto f1 = [](const MethodPoint* q) { return q ? fps_text(q->frames_per_second.front()) : std::string("-"); };
      best_change.push_back(100.0 * (bp->relative_error / bt->relative_error - 1.0));
      if (tw && d) default_change.push_back(100.0 * (d->relative_error / tw->relative_error - 1.0));
      if (d && p) {
        vs_pl.push_back(100.0 * (d->relative_error / p->relative_error - 1.0));
        speedup.push_back(d->frames_per_second.front() / p->frames_per_second.front());
      }
      md << "| " << c.name << " | " << percent(level) << " | " << bt->setting.label() << " | " << e(bt) << " | "
         << bp->setting.label() << " | " << e(bp) << " | " << change_text(bt->relative_error, bp->relative_error)
         << " | " << e(tw) << " | " << (d ? e(d) + " / " + fmt(d->truncated_error, "%.3f") : "-") << " | "
         << (tw && d ? change_text(tw->relative_error, d->relative_error) : "-") << " | "
         << (d ? (d->pareto ? "yes" : "no") : "-") << " | " << f1(d) << " | " << (p ? p->setting.label() : "-")
         << " | " << e(p) << " | " << f1(p) << " | "
         << (d && p ? fmt(d->relative_error / p->relative_error, "%.2f") : "-") << " | "
         << (d && p ? fmt(d->frames_per_second.front() / p->frames_per_second.front(), "%.0f") + "x" : "-")
         << " |\n";
    }
  if (swept("tikhonov+prior")) {
    md << "\n| case | noise | best tikhonov | e | best tikhonov+prior | e | change |\n|---|---|---|---|---|---|---|\n";
    for (const auto& c : r.cases)
      for (double level : o.noise_levels) {
        const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, "tikhonov"));
        const MethodPoint* bp = point_at(r, r.best_point_of_family(c.name, level, "tikhonov+prior"));
        if (!bt || !bp) continue;
        md << "| " << c.name << " | " << percent(level) << " | " << bt->setting.label() << " | "
           << fmt(bt->relative_error, "%.3f") << " | " << bp->setting.label() << " | " << fmt(bp->relative_error, "%.3f")
           << " | " << change_text(bt->relative_error, bp->relative_error) << " |\n";
      }
  }
  md << "\nOver all cases and noise levels: best landweber+prior against best textbook landweber "
     << range_text(best_change) << "; the default `" << def.label() << "` against `" << twin.label() << "` "
     << range_text(default_change) << "; the default's error against the best projected-landweber "
     << range_text(vs_pl);
  if (!speedup.empty()) {
    const auto [lo, hi] = std::minmax_element(speedup.begin(), speedup.end());
    md << ", at " << fmt(*lo, "%.0f") << "x to " << fmt(*hi, "%.0f") << "x its frames/s";
  }
  md << ".\n\n";
  return md.str();
}

void header_section(std::ostringstream& md, const StudyResult& r, const std::string& command, const DocRef& doc) {
  const auto& o = r.options;
  md << "# Reconstruction methods: accuracy, speed and failure modes\n\n";
  md << "Generated by `ect bench` (library: `ect::studies::run_method_study`, "
        "`studies/include/ect/studies/method_study.hpp`) from measured numbers; every table below is recomputed "
        "when the command is run again. How the study is built, the measures and the limits: "
     << doc.ref("", "") << ".\n\n";
  md << "* Command: `" << (command.empty() ? "(library call)" : command) << "`\n";
  md << "* Date (UTC): " << r.environment.date_utc << ", libect " << r.environment.toolkit_version << "\n";
  md << "* Machine: " << r.environment.cpu_model << ", " << r.environment.hardware_threads
     << " hardware threads (`nproc`), vector extensions " << r.environment.simd_flags
     << "; shared with other jobs, so speeds are indicative (best of repeated calls)\n";
  md << "* Build: " << r.environment.compiler << "\n";
  md << "* Wall time of the whole study: " << fmt(r.total_seconds, "%.0f") << " s\n";
  md << "* Data: FD capacitances (never S K); noise "
     << [&] {
          std::string s;
          for (std::size_t i = 0; i < o.noise_levels.size(); ++i) s += (i ? ", " : "") + percent(o.noise_levels[i]);
          return s;
        }()
     << " of each pair's C_H - C_L (Gaussian, seed " << o.seed << ", " << o.noise_realisations
     << " realisations per phantom and noise level > 0).\n\n";
}

void cases_section(std::ostringstream& md, const StudyResult& r, const DocRef& doc) {
  const auto& o = r.options;
  md << "## Cases\n\n| case | sensor | eps gas / packed | pairs x pixels | sigma_max | condition | data mesh | "
        "S mesh | S build [s] | FD data [s] (solves) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.cases)
    md << "| " << c.name << " | " << c.sensor_name << " | " << fmt(c.eps_low, "%.3g") << " / " << fmt(c.eps_high, "%.3g")
       << " | " << c.pairs << " x " << c.pixels << " | " << fmt(c.sigma_max, "%.3g") << " | "
       << fmt(c.condition_number, "%.3g") << " | " << fmt(c.data_spacing_m * 1e3, "%.2f") << " mm, " << c.data_nodes
       << " nodes | " << fmt(c.sensitivity_spacing_m * 1e3, "%.2f") << " mm, " << c.sensitivity_nodes << " nodes | "
       << fmt(c.sensitivity_seconds, "%.2f") << " | " << fmt(c.data_seconds, "%.1f") << " (" << c.data_solves << ") |\n";
  md << "\nPixel size: ";
  for (std::size_t i = 0; i < r.cases.size(); ++i)
    md << (i ? ", " : "") << r.cases[i].name << " " << fmt(r.cases[i].pixel_size_m * 1e3, "%.2f") << " mm";
  md << ". Phantoms (`sim/include/ect/sim/phantoms.hpp`): ";
  const auto labels = phantom_labels(o.phantoms);
  for (std::size_t i = 0; i < o.phantoms.size(); ++i)
    md << (i ? ", " : "") << "`" << labels[i] << "` (" << o.phantoms[i].description() << ")";
  md << ".\n\n";
  md << "Measures (" << doc.ref("measures", "measures") << "): **e** relative image error, **eP** the same for "
        "K truncated to [0, 1], **r** correlation, **dP** plane-mean porosity error (alpha = "
     << fmt(r.cases.empty() ? 0.6 : r.cases.front().packing_fraction, "%g")
     << "), **PDF** L1 distance of the porosity histograms (bin " << fmt(o.pdf_bin_width, "%g")
     << "). Frames/s: blocks of " << o.timing_frames << " frames (iterative methods: "
     << std::max(64, o.timing_frames / 2) << "), best of calls lasting >= " << fmt(o.timing_seconds, "%g") << " s.\n\n";

  md << "## Settings of this run\n\n";
  md << "* Meshes: data " << fmt(o.data_spacing_pixels, "%g") << " pixel sizes, sensitivity matrix "
     << fmt(o.sensitivity_spacing_pixels, "%g") << " pixel sizes, linear-model sweep "
     << fmt(o.linear_spacing_pixels, "%g") << " pixel sizes.\n";
  md << "* Sweeps (relative parameters): lbp; tikhonov t/sigma_max^2 in {";
  for (std::size_t i = 0; i < o.tikhonov_t.size(); ++i) md << (i ? ", " : "") << fmt(o.tikhonov_t[i], "%g");
  md << "}; landweber and projected-landweber N in {";
  for (std::size_t i = 0; i < o.iterations.size(); ++i) md << (i ? ", " : "") << o.iterations[i];
  md << "} x L/(2/sigma_max^2) in {";
  for (std::size_t i = 0; i < o.relaxations.size(); ++i) md << (i ? ", " : "") << fmt(o.relaxations[i], "%g");
  md << "}; ilbp the same N at gain " << fmt(o.ilbp_gain, "%g") << " of its stability limit.\n";
  if (o.product_forms) {
    md << "* Product forms (`+prior`): tikhonov and landweber over the same grid";
    if (!o.product_iterations.empty()) {
      md << " (landweber N in {";
      for (std::size_t i = 0; i < o.product_iterations.size(); ++i) md << (i ? ", " : "") << o.product_iterations[i];
      md << "})";
    }
    md << ", plus the product default `" << product_default_setting().label() << "` and its textbook twin.\n";
  }
  md << "* Semiconvergence at L = " << fmt(o.semiconvergence_relaxation, "%g") << " x 2/sigma_max^2; discrepancy "
     << (o.discrepancy ? "tau = " + fmt(o.discrepancy_tau, "%g") : std::string("not run")) << "; concentration models "
     << (o.concentration_study ? "on " + rc::to_string(o.concentration_method) : std::string("not run"))
     << "; linear model at contrasts {";
  for (std::size_t i = 0; i < o.linear_contrasts.size(); ++i) md << (i ? ", " : "") << fmt(o.linear_contrasts[i], "%g");
  md << "} with " << o.linear_setting.label() << ".\n\n";
}

void conclusions_section(std::ostringstream& md, const StudyResult& r) {
  const auto& o = r.options;
  const rc::Method lbp = rc::Method::kLbp;
  md << "## Conclusions (computed from the tables below)\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      const MethodPoint* b = point_at(r, r.best_point(c.name, level));
      const MethodPoint* bt = point_at(r, r.best_point(c.name, level, nullptr, true));
      const MethodPoint* f = fastest_within(r, c.name, level, 1.1);
      const MethodPoint* l = point_at(r, r.best_point(c.name, level, &lbp));
      if (!b) continue;
      md << "* **" << c.name << ", noise " << percent(level) << "**: most accurate `" << b->setting.label()
         << "` (e = " << fmt(b->relative_error, "%.3f") << ", " << fps_text(b->frames_per_second.front())
         << " frames/s on 1 thread)";
      if (l) md << ", " << fmt(100.0 * (1.0 - b->relative_error / l->relative_error), "%.0f") << "% below LBP (e = "
                << fmt(l->relative_error, "%.3f") << ")";
      if (f && f != b)
        md << "; within 10% of it and fastest: `" << f->setting.label() << "` (e = " << fmt(f->relative_error, "%.3f")
           << ", " << fps_text(f->frames_per_second.front()) << " frames/s)";
      if (bt && bt->setting.family() != b->setting.family())
        md << "; if the image is truncated to [0, 1] afterwards: `" << bt->setting.label() << "` (e of P(K) = "
           << fmt(bt->truncated_error, "%.3f") << ")";
      md << ".\n";
    }
  // Linear (compiled) methods against LBP on the raw image.
  for (const auto& c : r.cases) {
    const double level = o.noise_levels.front();
    const MethodPoint* l = point_at(r, r.best_point(c.name, level, &lbp));
    for (const std::string f : {"tikhonov", "tikhonov+prior", "landweber", "landweber+prior"}) {
      const MethodPoint* b = point_at(r, r.best_point_of_family(c.name, level, f));
      const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, f, true));
      if (!b || !l || !bt) continue;
      md << "* " << c.name << ", noise " << percent(level) << ": best " << f << " e = "
         << fmt(b->relative_error, "%.3f") << " raw, " << fmt(bt->truncated_error, "%.3f")
         << " truncated to [0, 1], against LBP " << fmt(l->relative_error, "%.3f") << ".\n";
    }
  }
  for (const auto& d : r.discrepancy)
    if (d.method == rc::Method::kProjectedLandweber || d.method == rc::Method::kLandweber)
      md << "* Semiconvergence, " << d.case_name << " " << rc::to_string(d.method) << " noise " << percent(d.noise)
         << ": minimum at N = " << d.optimal_iterations << " (e = " << fmt(d.minimum_error, "%.3f") << "), "
         << fmt(d.final_error / d.minimum_error, "%.2f") << "x at N = " << o.iterations.back()
         << "; the discrepancy principle stopped at N = " << fmt(d.iterations_mean, "%.0f") << " on average with e = "
         << fmt(d.error, "%.3f") << ".\n";
  // Concentration: the model with the lowest RMS porosity error, per case and data rule.
  for (const auto& c : r.cases) {
    std::map<std::string, std::map<std::string, int>> wins;  // data rule -> model -> rows won
    std::map<std::pair<std::string, std::string>, const ConcentrationPoint*> best;
    for (const auto& p : r.concentration) {
      if (p.case_name != c.name) continue;
      auto& b = best[{p.phantom, p.data_rule}];
      if (!b || p.rms_porosity_error < b->rms_porosity_error) b = &p;
    }
    for (const auto& [key, p] : best) wins[key.second][concentration::to_string(p->model)]++;
    for (const auto& [rule, models] : wins) {
      md << "* Concentration, " << c.name << ", data `" << rule << "`: lowest RMS porosity error with ";
      bool first = true;
      for (const auto& [model, n] : models) {
        md << (first ? "" : ", ") << model << " (" << n << " phantom" << (n > 1 ? "s" : "") << ")";
        first = false;
      }
      md << ".\n";
    }
  }
  for (const auto& sensor : text::linearity_sensors(r))
    for (double level : o.noise_levels)
      if (level > 0) {
        const double k = largest_contrast_below(r, sensor, level);
        md << "* Linear model, " << sensor << ": the RMS error of S K against the FD capacitances is below the "
           << percent(level) << " noise level up to K = "
           << (std::isfinite(k) ? fmt(k, "%g") : std::string("(none of the swept contrasts)")) << ".\n";
      }
  md << "\n";

}

void recommendations_section(std::ostringstream& md, const StudyResult& r) {
  const auto& o = r.options;
  const rc::Method lbp = rc::Method::kLbp;
  md << "## Which method to choose\n\n";
  md << "Most accurate setting per case and noise level (by e), the fastest setting within 10% of that error (the "
        "practical choice on the Pareto front), the most accurate setting if the image is truncated to [0, 1] "
        "afterwards (by eP), and LBP for reference.\n\n";
  md << "| case | noise | most accurate | e | eP | r | dP | PDF | " << thread_header(r)
     << " | fastest within 10% | e | frames/s | best truncated | eP | LBP e |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      const MethodPoint* b = point_at(r, r.best_point(c.name, level));
      if (!b) continue;
      const MethodPoint* f = fastest_within(r, c.name, level, 1.1);
      const MethodPoint* bt = point_at(r, r.best_point(c.name, level, nullptr, true));
      const MethodPoint* l = point_at(r, r.best_point(c.name, level, &lbp));
      md << "| " << c.name << " | " << percent(level) << " | " << b->setting.label() << " | "
         << fmt(b->relative_error, "%.3f") << " | " << fmt(b->truncated_error, "%.3f") << " | "
         << fmt(b->correlation, "%.3f") << " | " << fmt(b->mean_porosity_error, "%.4f") << " | "
         << fmt(b->pdf_l1, "%.2f") << " | " << fps_cells(*b) << " | " << (f ? f->setting.label() : "-") << " | "
         << (f ? fmt(f->relative_error, "%.3f") : "-") << " | " << (f ? fps_text(f->frames_per_second.front()) : "-")
         << " | " << (bt ? bt->setting.label() : "-") << " | " << (bt ? fmt(bt->truncated_error, "%.3f") : "-")
         << " | " << (l ? fmt(l->relative_error, "%.3f") : "-") << " |\n";
    }
  const auto families = r.families();
  md << "\nBest setting of every method family (`+prior`: product form): e / eP (1-thread frames/s), setting by e. "
        "For lbp, tikhonov and landweber, eP is the error after truncating their output to [0, 1]:\n\n| case | noise |";
  for (const auto& f : families) md << " " << f << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < families.size(); ++i) md << "---|";
  md << "\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels) {
      md << "| " << c.name << " | " << percent(level) << " |";
      for (const auto& f : families) {
        const MethodPoint* b = point_at(r, r.best_point_of_family(c.name, level, f));
        const MethodPoint* bt = point_at(r, r.best_point_of_family(c.name, level, f, true));
        md << " "
           << (b && bt ? fmt(b->relative_error, "%.3f") + " / " + fmt(bt->truncated_error, "%.3f") + " (" +
                             fps_text(b->frames_per_second.front()) + ")<br>" + b->setting.label()
                       : "-")
           << " |";
      }
      md << "\n";
    }

}

void per_flow_section(std::ostringstream& md, const StudyResult& r) {
  const auto& o = r.options;
  md << "\n### Per flow pattern\n\nBest setting for each phantom (lowest e over the whole sweep; e in brackets), "
        "and the e of the per-noise overall best setting on that phantom for comparison.\n\n";
  for (const auto& c : r.cases) {
    md << "**" << c.name << "**\n\n| phantom |";
    for (double level : o.noise_levels) md << " noise " << percent(level) << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < o.noise_levels.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& label : phantom_labels(o.phantoms)) {
      md << "| " << label << " |";
      for (double level : o.noise_levels) {
        const PhantomPoint* best = nullptr;
        const PhantomPoint* overall = nullptr;
        const long ob = r.best_point(c.name, level);
        for (const auto& q : r.phantom_points) {
          const auto& p = r.points[q.point];
          if (p.case_name != c.name || p.noise != level || q.phantom != label) continue;
          if (std::isfinite(q.relative_error) && (!best || q.relative_error < best->relative_error)) best = &q;
          if (static_cast<long>(q.point) == ob) overall = &q;
        }
        md << " " << (best ? r.points[best->point].setting.label() + " (" + fmt(best->relative_error, "%.3f") + ")" : "-")
           << (overall ? "; overall best " + fmt(overall->relative_error, "%.3f") : "") << " |";
      }
      md << "\n";
    }
    md << "\n";
  }

}

void costs_section(std::ostringstream& md, const StudyResult& r, const DocRef& doc) {
  const auto& o = r.options;
  md << "## What each method costs\n\n";
  md << "Frames/s (" << thread_list(r) << " threads) and set-up time (`Reconstructor` constructor: SVD and operator); "
     << doc.ref("what-each-method-costs", "what each method costs") << ".\n\n";
  for (const auto& c : r.cases) {
    md << "**" << c.name << "** (sensitivity matrix build " << fmt(c.sensitivity_seconds, "%.2f") << " s):\n\n";
    md << "| method | setting | " << thread_header(r) << " | set-up [ms] |\n|---|---|---|---|\n";
    std::set<std::string> seen;
    for (const auto& p : r.points) {
      if (p.case_name != c.name || p.noise != o.noise_levels.front()) continue;
      const bool it = p.setting.method == rc::Method::kIlbp || p.setting.method == rc::Method::kProjectedLandweber;
      const std::string key = p.setting.family() + (it ? std::to_string(p.setting.iterations) : "");
      if (!seen.insert(key).second) continue;
      if (it && p.setting.iterations != 1 && p.setting.iterations != 10 && p.setting.iterations != 30 &&
          p.setting.iterations != 100 && p.setting.iterations != 300 && p.setting.iterations != 1000)
        continue;
      md << "| " << p.setting.family() << " | "
         << (it ? "N = " + std::to_string(p.setting.iterations) : std::string("any")) << " | " << fps_cells(p) << " | "
         << fmt(p.setup_seconds * 1e3, "%.1f") << " |\n";
    }
    md << "\n";
  }

}

void pareto_section(std::ostringstream& md, const StudyResult& r, const std::string& prefix) {
  const auto& o = r.options;
  md << "## Accuracy against speed\n\nOne chart per case and noise level; each marker is one parameter value, the "
        "black line the Pareto front (no other setting is both faster and more accurate). CSV beside each PNG.\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels)
      md << image_link(prefix, pareto_figure(c.name, level, false) + ".png",
                       c.name + " noise " + percent(level));
  md << "\nThe same with the error of the image truncated to [0, 1] (`pareto-truncated-*`):\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels)
      md << image_link(prefix, pareto_figure(c.name, level, true) + ".png",
                       c.name + " noise " + percent(level) + " truncated");

}

void semiconvergence_section(std::ostringstream& md, const StudyResult& r, const std::string& prefix, const DocRef& doc) {
  const auto& o = r.options;
  md << "\n## Semiconvergence and the discrepancy principle\n\n";
  md << "Error against the iteration count at L = " << fmt(o.semiconvergence_relaxation, "%g")
     << " x 2/sigma_max^2 (ilbp: gain " << fmt(o.ilbp_gain, "%g")
     << " of its limit); discrepancy principle with tau = " << fmt(o.discrepancy_tau, "%g") << " ("
     << doc.ref("semiconvergence-and-the-discrepancy-principle", "semiconvergence") << ").\n\n";
  md << "| case | noise | method | best N | e min | e at N max | degradation | discrepancy N mean (min-max) | e "
        "| e / e min |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& d : r.discrepancy)
    md << "| " << d.case_name << " | " << percent(d.noise) << " | " << rc::to_string(d.method) << " | "
       << d.optimal_iterations << " | " << fmt(d.minimum_error, "%.3f") << " | " << fmt(d.final_error, "%.3f") << " | "
       << fmt(d.final_error / d.minimum_error, "%.2f") << "x | " << fmt(d.iterations_mean, "%.1f") << " ("
       << d.iterations_min << "-" << d.iterations_max << ") | " << fmt(d.error, "%.3f") << " | "
       << fmt(d.error / d.minimum_error, "%.3f") << " |\n";
  md << "\nDiscrepancy stops: textbook forms only.\n\n";
  for (const auto& c : r.cases)
    for (const auto& f : text::iterative_families(r))
      md << image_link(prefix, semiconvergence_figure(c.name, f) + ".png", c.name + " " + f);

}

void grid_section(std::ostringstream& md, const StudyResult& r, const std::string& prefix) {
  const auto& o = r.options;
  md << "\n## Images (thesis Figure 3.10)\n\nRows: truth and the most accurate setting of each method family "
        "(textbook and `+prior` product forms separately) for that case "
        "and noise level; columns: phantoms (first noise realisation). Under each image: e and r of that frame.\n\n";
  for (const auto& c : r.cases)
    for (double level : o.noise_levels)
      md << image_link(prefix, grid_figure(c.name, level) + ".png", c.name + " noise " + percent(level));

}

void concentration_section(std::ostringstream& md, const StudyResult& r, const DocRef& doc) {
  const auto& o = r.options;
  if (!r.concentration.empty()) {
    md << "\n## Concentration models\n\nNoise-free reconstructions with the most accurate "
       << rc::to_string(o.concentration_method) << " setting of each case, converted with each model ("
       << doc.ref("concentration-models", "concentration models")
       << "). Cells: signed error of the plane-mean porosity / RMS pixel porosity error.\n\n";
    for (const auto& c : r.cases) {
      md << "**" << c.name << "** (K = " << fmt(c.eps_high / c.eps_low, "%.3g") << ")\n\n| phantom | data rule |";
      for (const auto& [m, name] : concentration::kConcentrationModelNames) md << " " << name << " |";
      md << " lowest RMS |\n|---|---|";
      for (std::size_t i = 0; i <= concentration::kConcentrationModelNames.size(); ++i) md << "---|";
      md << "\n";
      std::vector<std::pair<std::string, std::string>> rows;
      for (const auto& p : r.concentration)
        if (p.case_name == c.name) {
          const auto key = std::make_pair(p.phantom, p.data_rule);
          if (std::find(rows.begin(), rows.end(), key) == rows.end()) rows.push_back(key);
        }
      for (const auto& [ph, rule] : rows) {
        md << "| " << ph << " | " << rule << " |";
        const ConcentrationPoint* best = nullptr;
        for (const auto& [m, name] : concentration::kConcentrationModelNames)
          for (const auto& p : r.concentration)
            if (p.case_name == c.name && p.phantom == ph && p.data_rule == rule && p.model == m) {
              md << " " << fmt(p.mean_porosity_error, "%+.4f") << " / " << fmt(p.rms_porosity_error, "%.4f") << " |";
              if (!best || p.rms_porosity_error < best->rms_porosity_error) best = &p;
            }
        md << " " << (best ? concentration::to_string(best->model) : "-") << " |\n";
      }
      md << "\n";
    }
  }

}

void linearity_section(std::ostringstream& md, const StudyResult& r, const std::string& prefix, const DocRef& doc) {
  const auto& o = r.options;
  if (!r.linearity.empty()) {
    md << "## Linear model against the full solver\n\nCn_lin = S_K X against FD data of the same phantoms on a "
       << fmt(o.linear_spacing_pixels, "%g") << " pixel mesh, in normalised units; image errors of "
       << o.linear_setting.label() << " (" << doc.ref("linear-model", "linear model") << ").\n\n";
    md << "| sensor | K | RMS S K error (mean) | max error (worst) | RMS, fixed S | image e FD | image e S K |\n"
          "|---|---|---|---|---|---|---|\n";
    for (const auto& sensor : text::linearity_sensors(r)) {
      const auto rms = text::linearity_curve(r, sensor, &LinearityPoint::rms_error, false);
      const auto mx = text::linearity_curve(r, sensor, &LinearityPoint::max_error, true);
      const auto fixed = text::linearity_curve(r, sensor, &LinearityPoint::rms_error_fixed, false);
      const auto efd = text::linearity_curve(r, sensor, &LinearityPoint::image_error_fd, false);
      const auto elin = text::linearity_curve(r, sensor, &LinearityPoint::image_error_linear, false);
      for (std::size_t i = 0; i < rms.size(); ++i)
        md << "| " << sensor << " | " << fmt(rms[i].first, "%g") << " | " << fmt(rms[i].second, "%.4f") << " | "
           << fmt(mx[i].second, "%.4f") << " | " << fmt(fixed[i].second, "%.4f") << " | " << fmt(efd[i].second, "%.3f")
           << " | " << fmt(elin[i].second, "%.3f") << " |\n";
    }
    md << "\n";
    for (const auto& sensor : text::linearity_sensors(r))
      for (double level : o.noise_levels)
        if (level > 0) {
          const double k = largest_contrast_below(r, sensor, level);
          md << "* " << sensor << ": the linearisation error stays below " << percent(level) << " noise up to K = "
             << (std::isfinite(k) ? fmt(k, "%g") : std::string("(none of the swept contrasts)")) << ".\n";
        }
    md << "\n" << image_link(prefix, "linearity.png", "S K error vs contrast")
       << image_link(prefix, "linearity-image.png", "image error vs contrast");
  }

}

}  // namespace

std::string study_report(const StudyResult& r, const std::string& command, const std::string& prefix,
                         const std::string& method_doc_link) {
  const DocRef doc{method_doc_link};
  std::ostringstream md;
  header_section(md, r, command, doc);
  cases_section(md, r, doc);
  conclusions_section(md, r);
  md << product_form_section(r);
  recommendations_section(md, r);
  per_flow_section(md, r);
  costs_section(md, r, doc);
  pareto_section(md, r, prefix);
  semiconvergence_section(md, r, prefix, doc);
  grid_section(md, r, prefix);
  concentration_section(md, r, doc);
  linearity_section(md, r, prefix, doc);
  md << "\n## Failure tests\n\nPass/fail tests of the failure modes (divergence, noise gain, semiconvergence, "
        "concentration edges, sensor mismatch) run as `test_study`: "
     << doc.ref("failure-tests", "failure tests") << ".\n";
  return md.str();
}

}  // namespace ect::studies
