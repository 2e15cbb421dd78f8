#pragma once
// Formatting and file helpers shared by the study's tables, charts and report, and
// the result summaries that more than one of them shows.
#include <string>
#include <utility>
#include <vector>

#include "ect/studies/method_study.hpp"

namespace ect::studies::text {

// printf-style number; "nan", "inf", "-inf" for non-finite values.
std::string fmt(double v, const char* format = "%.3g");
// Noise level as text: "0%", "1%", "0.5%".
std::string percent(double level);
// File-name form of a noise level: "noise-1pct", "noise-0p5pct".
std::string noise_tag(double level);
// File-name form of a family: "landweber+prior" -> "landweber-prior".
std::string family_tag(std::string family);
// A CSV field, quoted if it holds a comma, quote or newline.
std::string csv_field(const std::string& s);
// Writes `text` to `path` through a temporary file renamed into place (Error on failure).
void write_file(const std::string& path, const std::string& text);

// Families with an iteration count (semiconvergence charts), in chart order: each
// textbook family followed by its product form when swept.
std::vector<std::string> iterative_families(const StudyResult& r);
// Sensors of the linear-model sweep, in order.
std::vector<std::string> linearity_sensors(const StudyResult& r);
// Mean (or max) over phantoms of a linearity measure, per contrast (ascending), for one sensor.
std::vector<std::pair<double, double>> linearity_curve(const StudyResult& r, const std::string& sensor,
                                                       double LinearityPoint::*field, bool max);

}  // namespace ect::studies::text
