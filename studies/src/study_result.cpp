// Queries on a study result and the Pareto front (method_study.hpp).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "ect/core/error.hpp"
#include "ect/studies/method_study.hpp"
#include "study_internal.hpp"

namespace ect::studies {
namespace rc = reconstruct;

namespace {

long best_matching(const StudyResult& r, const std::string& case_name, double noise, bool truncated,
                   const std::function<bool(const MethodSetting&)>& keep) {
  long best = -1;
  auto error = [&](const MethodPoint& p) { return truncated ? p.truncated_error : p.relative_error; };
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const auto& p = r.points[i];
    if (p.case_name != case_name || p.noise != noise || !keep(p.setting)) continue;
    if (!std::isfinite(error(p))) continue;
    if (best < 0 || error(p) < error(r.points[static_cast<std::size_t>(best)])) best = static_cast<long>(i);
  }
  return best;
}

}  // namespace

long StudyResult::best_point(const std::string& case_name, double noise, const rc::Method* method,
                             bool truncated) const {
  return best_matching(*this, case_name, noise, truncated,
                       [&](const MethodSetting& s) { return !method || s.method == *method; });
}

long StudyResult::best_point_of_family(const std::string& case_name, double noise, const std::string& family,
                                       bool truncated) const {
  return best_matching(*this, case_name, noise, truncated, [&](const MethodSetting& s) { return s.family() == family; });
}

long StudyResult::find_point(const std::string& case_name, double noise, const MethodSetting& setting) const {
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i].case_name == case_name && points[i].noise == noise && internal::same_setting(points[i].setting, setting))
      return static_cast<long>(i);
  return -1;
}

std::vector<std::string> StudyResult::families() const {
  std::vector<std::string> out;
  for (const auto& p : points)
    if (std::find(out.begin(), out.end(), p.setting.family()) == out.end()) out.push_back(p.setting.family());
  return out;
}

std::vector<std::size_t> pareto_front(const std::vector<double>& speed, const std::vector<double>& error) {
  require(speed.size() == error.size(), "pareto_front", "speed size", speed.size(),
          "== error size = " + std::to_string(error.size()));
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < speed.size(); ++i)
    if (std::isfinite(speed[i]) && std::isfinite(error[i])) idx.push_back(i);
  // Fastest first (ties: most accurate first); a point is on the front if it is more
  // accurate than every faster-or-equal point before it.
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return speed[a] != speed[b] ? speed[a] > speed[b] : error[a] < error[b];
  });
  std::vector<std::size_t> front;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i : idx)
    if (error[i] < best) {
      front.push_back(i);
      best = error[i];
    }
  return front;
}

}  // namespace ect::studies
