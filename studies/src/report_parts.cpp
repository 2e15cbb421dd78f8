// Formatting and selection helpers of the method-study report (report_parts.hpp).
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
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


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

}  // namespace ect::studies::report
