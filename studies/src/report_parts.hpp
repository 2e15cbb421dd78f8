#pragma once
// Parts of the method-study report (study_report.hpp) shared by its files: the
// conclusions computed from the numbers (report_conclusions.cpp) and the measured
// sections (study_report.cpp).
#include <sstream>
#include <string>
#include <vector>

#include "ect/studies/method_study.hpp"

namespace ect::studies::report {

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

// Point i of the result (nullptr for i < 0, as the best_point queries return when none).
const MethodPoint* point_at(const StudyResult& r, long i);

// Fastest point (1 thread) whose error is within `factor` of the best of its case/noise.
const MethodPoint* fastest_within(const StudyResult& r, const std::string& c, double level, double factor);

// Frames/s as text: "612", "4.1 k", "393 k", "n/a".
std::string fps_text(double fps);
// The frames/s of every timed thread count: "612 / 1.1 k".
std::string fps_cells(const MethodPoint& p);

// "1 / 2": the thread counts of the timing.
std::string thread_list(const StudyResult& r);
// Table header of the frames/s column: "frames/s (1 / 2 thr.)".
std::string thread_header(const StudyResult& r);
// Markdown image line for <prefix>/<file>.
std::string image_link(const std::string& prefix, const std::string& file, const std::string& alt);

// Largest contrast whose mean RMS S*K error is below `level` (NaN if none).
double largest_contrast_below(const StudyResult& r, const std::string& sensor, double level);

// Signed relative change of `to` against `from`, "-45%".
std::string change_text(double from, double to);

// Range "a to b" of signed percentages (already in %), or "-" if empty.
std::string range_text(const std::vector<double>& v);

// The product form (prior = lbp, secant rows) against the textbook form, and the
// `ect reconstruct` default against the best projected Landweber. Empty without product forms.
std::string product_form_section(const StudyResult& r);
// Per case and noise level: the most accurate and the fastest-within-10% settings, the
// compiled methods against LBP, semiconvergence, concentration models and the linear
// model, all computed from the numbers.
void conclusions_section(std::ostringstream& md, const StudyResult& r);
// "Which method to choose": best settings per case and noise level and per family.
void recommendations_section(std::ostringstream& md, const StudyResult& r);

}  // namespace ect::studies::report
