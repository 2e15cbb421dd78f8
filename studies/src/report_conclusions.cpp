// The conclusions of the method-study report, computed from the measured numbers:
// per-case conclusions, the product form against the textbook form, and which method
// to choose (report_parts.hpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "ect/studies/study_charts.hpp"
#include "report_parts.hpp"
#include "study_text.hpp"

namespace ect::studies::report {
namespace rc = reconstruct;
using text::fmt;
using text::percent;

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

}  // namespace ect::studies::report
