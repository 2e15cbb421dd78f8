#pragma once
// Errors thrown at the library boundary. Every message is meant to be acted on
// by a user: it names the file/dataset/key (the "where"), the offending value
// and the violated constraint. The CLI prints what() on one line of stderr.
#include <sstream>
#include <stdexcept>
#include <string>

namespace ect {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Invalid option or configuration value (names field, value, constraint).
class OptionError : public Error {
 public:
  using Error::Error;
};

// Bad or inconsistent input data (file, dataset, value).
class DataError : public Error {
 public:
  using Error::Error;
};

namespace detail {
template <class T>
std::string to_text(const T& v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}
}  // namespace detail

// Throws OptionError("<where>: <field> = <value> violates <constraint>") unless ok.
template <class T>
void require(bool ok, const std::string& where, const std::string& field, const T& value,
             const std::string& constraint) {
  if (!ok) {
    std::string msg = where.empty() ? "" : where + ": ";
    msg += field + " = " + detail::to_text(value) + " violates " + constraint;
    throw OptionError(msg);
  }
}

}  // namespace ect
