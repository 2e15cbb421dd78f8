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

// Throws OptionError("<where>: <field> = <value> violates <constraint>") unless ok. The strings are
// only built on failure (the checks sit in per-cell loops of the solvers); where, field and constraint
// may be anything a std::string can be made from.
namespace detail {
[[noreturn]] inline void fail_require(const std::string& where, const std::string& field, const std::string& value,
                                      const std::string& constraint) {
  std::string msg = where.empty() ? "" : where + ": ";
  msg += field + " = " + value + " violates " + constraint;
  throw OptionError(msg);
}
}  // namespace detail

template <class W, class F, class T, class C>
inline void require(bool ok, const W& where, const F& field, const T& value, const C& constraint) {
  if (!ok) [[unlikely]]
    detail::fail_require(std::string(where), std::string(field), detail::to_text(value), std::string(constraint));
}

}  // namespace ect
