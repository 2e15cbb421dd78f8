#pragma once
// Number formatting shared by the analysis tables, chart titles and summaries.
#include <string>

namespace ect::analysis {

// 9 significant digits (std::ostream default notation), "nan" for any
// non-finite value: the form of every number in the analysis CSV tables.
std::string csv_number(double v);

}  // namespace ect::analysis
