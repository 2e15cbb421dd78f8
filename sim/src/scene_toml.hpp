#pragma once
// Scene files (private to the sim library): the TOML reading and canonical writing that the DPM and
// TFM scenes share. Reading goes one table at a time and remembers the keys it asked for, so that a
// leftover key is reported with the allowed ones; numbers are written in their shortest round-trip
// form, so write -> read -> write gives identical text (the scene hash covers that text).
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <toml++/toml.h>
#include <type_traits>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/core/error.hpp"

namespace ect::sim::scene_toml {

// Shortest text that reads back to the same double, always with a '.' or an exponent so that
// TOML reads it as a float.
inline std::string num(double v) {
  char buf[400];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest, fixed or scientific
  std::string s(buf, r.ptr);
  if (s.find('e') != std::string::npos) {  // 0.0005 reads better than 5e-04 while it is short
    r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
    if (r.ec == std::errc() && r.ptr - buf <= 12) s.assign(buf, r.ptr);
  }
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // 'n': inf/nan never get here
  return s;
}

inline std::string short_num(double v) {  // for names and messages: 8, 2.5
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

inline std::string fmt(double v, int sig) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", sig, v);
  return buf;
}

// Reading: one table at a time, remembering the keys it knows (in order) so that a leftover key is
// reported with the list of allowed ones.
class TableReader {
 public:
  TableReader(const toml::table& t, std::string prefix, std::string source)
      : t_(t), prefix_(std::move(prefix)), source_(std::move(source)) {}

  std::string key_name(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }

  const toml::node* get(const std::string& k) {
    if (std::find(known_.begin(), known_.end(), k) == known_.end()) known_.push_back(k);
    return t_.get(k);
  }
  [[noreturn]] void type_error(const std::string& k, const char* what, const toml::node& n) const {
    std::ostringstream os;
    os << source_ << ": " << key_name(k) << " must be " << what << " (got " << n.type() << ")";
    throw OptionError(os.str());
  }
  void number(const std::string& k, double& out) {
    if (const toml::node* n = get(k)) {
      if (!n->is_number()) type_error(k, "a number", *n);
      out = *n->value<double>();
    }
  }
  void optional_number(const std::string& k, std::optional<double>& out) {
    if (const toml::node* n = get(k)) {
      if (!n->is_number()) type_error(k, "a number", *n);
      out = *n->value<double>();
    }
  }
  void integer(const std::string& k, std::int64_t& out) {
    if (const toml::node* n = get(k)) {
      if (!n->is_integer()) type_error(k, "an integer", *n);
      out = *n->value<std::int64_t>();
    }
  }
  void boolean(const std::string& k, bool& out) {
    if (const toml::node* n = get(k)) {
      if (!n->is_boolean()) type_error(k, "true or false", *n);
      out = *n->value<bool>();
    }
  }
  void string(const std::string& k, std::string& out) {
    if (const toml::node* n = get(k)) {
      if (!n->is_string()) type_error(k, "a string", *n);
      out = *n->value<std::string>();
    }
  }
  template <class E, std::size_t N>
  void choice(const std::array<std::pair<E, std::string_view>, N>& table, const std::string& k, E& out) {
    if (const toml::node* n = get(k)) {
      if (!n->is_string()) type_error(k, "a string", *n);
      try {
        out = enum_from_string(table, *n->value<std::string>(), key_name(k));
      } catch (const OptionError& e) {
        throw OptionError(source_ + ": " + e.what());
      }
    }
  }
  // An array of three numbers / integers / booleans.
  template <class T>
  void triple(const std::string& k, std::array<T, 3>& out) {
    const toml::node* n = get(k);
    if (!n) return;
    const char* what = std::is_same_v<T, bool>  ? "an array of 3 booleans [x, y, z]"
                       : std::is_same_v<T, int> ? "an array of 3 integers [x, y, z]"
                                                : "an array of 3 numbers [x, y, z]";
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) type_error(k, what, *n);
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if constexpr (std::is_same_v<T, bool>) {
        if (!e.is_boolean()) type_error(k, what, *n);
        out[i] = *e.value<bool>();
      } else if constexpr (std::is_same_v<T, int>) {
        if (!e.is_integer()) type_error(k, what, *n);
        const std::int64_t v = *e.value<std::int64_t>();
        if (v < -1000000000 || v > 1000000000) type_error(k, what, *n);
        out[i] = static_cast<int>(v);
      } else {
        if (!e.is_number()) type_error(k, what, *n);
        out[i] = *e.value<double>();
      }
    }
  }
  const toml::table* table(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return nullptr;
    if (!n->is_table()) type_error(k, "a table", *n);
    return n->as_table();
  }
  void reject_unknown() const {
    for (const auto& [k, v] : t_) {
      const std::string key(k.str());
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      std::string allowed;
      for (const auto& a : known_) allowed += (allowed.empty() ? "" : ", ") + a;
      throw OptionError(source_ + ": unknown key '" + key_name(key) + "' (allowed " +
                        (prefix_.empty() ? std::string("at the top level") : "in [" + prefix_ + "]") + ": " +
                        allowed + ")");
    }
  }

 private:
  const toml::table& t_;
  std::string prefix_;
  std::string source_;
  std::vector<std::string> known_;
};



// ---------------------------------------------------------------------------------------------
// Writing.
template <class T>
std::string triple_text(const std::array<T, 3>& v) {
  std::string s = "[";
  for (int i = 0; i < 3; ++i) {
    if (i) s += ", ";
    if constexpr (std::is_same_v<T, bool>)
      s += v[i] ? "true" : "false";
    else if constexpr (std::is_same_v<T, int>)
      s += std::to_string(v[i]);
    else
      s += num(v[i]);
  }
  return s + "]";
}

inline std::string quoted(const std::string& s) { return "\"" + s + "\""; }  // validated: no quotes or escapes

// Parses TOML; a syntax error becomes OptionError "<source>:<line>: TOML syntax error: ...".
inline toml::table parse(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw OptionError(os.str());
  }
}

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `path` through "<path>.tmp-<pid>" and a rename (never a half-written scene).
inline void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path + ": cannot open " + tmp + " for writing");
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw Error(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(path + ": cannot rename temporary " + tmp + " into place: " + ec.message());
  }
}

}  // namespace ect::sim::scene_toml
