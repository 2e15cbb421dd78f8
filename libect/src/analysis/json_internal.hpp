#pragma once
// JSON and CSV number helpers shared by the analysis sources (not public API).
#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace ect::analysis::detail_analysis {

// Non-finite numbers become null (JSON has no NaN).
inline nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

inline nlohmann::json json_vector(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(json_number(v[i]));
  return j;
}

}  // namespace ect::analysis::detail_analysis
