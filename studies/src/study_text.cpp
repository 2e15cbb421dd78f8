#include "study_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "ect/core/error.hpp"

namespace ect::studies::text {
namespace rc = reconstruct;

std::string fmt(double v, const char* f) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string percent(double level) { return fmt(100.0 * level, "%g") + "%"; }

std::string noise_tag(double level) {
  std::string s = fmt(100.0 * level, "%g");
  std::replace(s.begin(), s.end(), '.', 'p');
  return "noise-" + s + "pct";
}

std::string family_tag(std::string f) {
  std::replace(f.begin(), f.end(), '+', '-');
  return f;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void write_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path + ": cannot open " + tmp + " for writing");
    out << text;
    out.close();
    if (!out) throw Error(path + ": write to " + tmp + " failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error(path + ": cannot rename " + tmp + " into place (" + ec.message() + ")");
}

std::vector<std::string> iterative_families(const StudyResult& r) {
  std::vector<std::string> out;
  const auto swept = r.families();
  for (auto m : {rc::Method::kLandweber, rc::Method::kProjectedLandweber, rc::Method::kIlbp})
    for (const std::string& f : {rc::to_string(m), rc::to_string(m) + "+prior"})
      if (std::find(swept.begin(), swept.end(), f) != swept.end()) out.push_back(f);
  return out;
}

std::vector<std::string> linearity_sensors(const StudyResult& r) {
  std::vector<std::string> out;
  for (const auto& l : r.linearity)
    if (std::find(out.begin(), out.end(), l.sensor_name) == out.end()) out.push_back(l.sensor_name);
  return out;
}

std::vector<std::pair<double, double>> linearity_curve(const StudyResult& r, const std::string& sensor,
                                                       double LinearityPoint::*field, bool max) {
  std::map<double, std::pair<double, int>> acc;
  for (const auto& l : r.linearity)
    if (l.sensor_name == sensor) {
      auto& a = acc[l.contrast];
      a.first = max ? std::max(a.first, l.*field) : a.first + l.*field;
      a.second++;
    }
  std::vector<std::pair<double, double>> out;
  for (const auto& [k, a] : acc) out.emplace_back(k, max ? a.first : a.first / a.second);
  return out;
}

}  // namespace ect::studies::text
