#pragma once
// Whole-token number parsing shared by the importers (private to sim/src/import).
#include <cmath>
#include <cstdlib>
#include <string>

namespace ect::sim::import::detail {

// True if all of `t` is a finite number.
inline bool parse_double(const std::string& t, double& v) {
  if (t.empty()) return false;
  char* end = nullptr;
  v = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && std::isfinite(v);
}

// True if all of `t` is a base-10 integer.
inline bool parse_long(const std::string& t, long& v) {
  if (t.empty()) return false;
  char* end = nullptr;
  v = std::strtol(t.c_str(), &end, 10);
  return end == t.c_str() + t.size();
}

}  // namespace ect::sim::import::detail
