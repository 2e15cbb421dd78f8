#include "ect/analysis/format.hpp"

#include <cmath>
#include <sstream>

namespace ect::analysis {

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "nan";
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

}  // namespace ect::analysis
