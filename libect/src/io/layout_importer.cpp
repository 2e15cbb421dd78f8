#include "ect/io/layout_importer.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <toml++/toml.h>

#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "ect/io/csv_importer.hpp"
#include "hdf5.hpp"  // h5::escape_controls: a cell may not send terminal escape sequences

namespace ect::io {
namespace {

std::string trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

// One table of the layout: keys read are remembered, so that leftovers (typos,
// unsupported keys) are rejected with their dotted name, as in sensor files.
class Keys {
 public:
  Keys(const toml::table& t, std::string prefix, std::string source)
      : t_(t), prefix_(std::move(prefix)), source_(std::move(source)) {}
  std::string name(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
  [[noreturn]] void fail(const std::string& k, const std::string& what) const {
    throw OptionError(source_ + ": " + name(k) + " " + what);
  }
  const toml::node* get(const std::string& k) {
    used_.insert(k);
    return t_.get(k);
  }
  bool has(const std::string& k) const { return t_.contains(k); }
  std::string string(const std::string& k, const std::string& def) {
    const toml::node* n = get(k);
    if (!n) return def;
    if (auto v = n->value<std::string>()) return *v;
    fail(k, "must be a string");
  }
  long integer(const std::string& k, long def, long min, long max) {
    const toml::node* n = get(k);
    if (!n) return def;
    if (!n->is_integer()) fail(k, "must be an integer");
    const auto v = *n->value<int64_t>();
    if (v < min || v > max)
      fail(k, "= " + std::to_string(v) + " violates " + std::to_string(min) + " <= " + name(k) + " <= " +
                  std::to_string(max));
    return static_cast<long>(v);
  }
  double positive(const std::string& k, double def) {
    const toml::node* n = get(k);
    if (!n) return def;
    const auto v = n->value<double>();
    if (!v) fail(k, "must be a number");
    if (!(std::isfinite(*v) && *v > 0)) fail(k, "= " + detail::to_text(*v) + " violates finite and > 0");
    return *v;
  }
  bool boolean(const std::string& k, bool def) {
    const toml::node* n = get(k);
    if (!n) return def;
    if (auto v = n->value<bool>()) return *v;
    fail(k, "must be true or false");
  }
  std::vector<std::string> strings(const std::string& k) {
    const toml::node* n = get(k);
    std::vector<std::string> out;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(k, "must be an array of strings");
    for (const auto& e : *a) {
      auto v = e.value<std::string>();
      if (!v) fail(k, "must be an array of strings");
      out.push_back(*v);
    }
    return out;
  }
  void reject_unknown() const {
    for (const auto& [k, v] : t_)
      if (!used_.count(std::string(k.str())))
        throw OptionError(source_ + ": unknown key '" + name(std::string(k.str())) + "'");
  }

 private:
  const toml::table& t_;
  std::string prefix_, source_;
  std::set<std::string> used_;
};

char delimiter_of(const std::string& s, Keys& keys) {
  if (s == "auto") return '\0';
  if (s == "comma") return ',';
  if (s == "semicolon") return ';';
  if (s == "tab") return '\t';
  if (s == "space") return ' ';
  keys.fail("delimiter", "= '" + s + "' is not one of auto|comma|semicolon|tab|space");
}

// The name of pair (a, b) under `pattern` ("P1 {a}-{b}" -> "P1 1-2").
std::string pair_column_name(const std::string& pattern, int a, int b) {
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern.compare(i, 3, "{a}") == 0) {
      out += std::to_string(a);
      i += 2;
    } else if (pattern.compare(i, 3, "{b}") == 0) {
      out += std::to_string(b);
      i += 2;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

}  // namespace

ImportLayout load_import_layout(const std::string& path) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw OptionError(path + ": line " + std::to_string(where.line) + ", column " + std::to_string(where.column) +
                      ": " + std::string(e.description()));
  }
  ImportLayout l;
  l.source = path;
  Keys top(root, "", path);
  l.delimiter = delimiter_of(top.string("delimiter", "auto"), top);
  const std::string decimal = top.string("decimal", "point");
  if (decimal == "point")
    l.decimal = '.';
  else if (decimal == "comma")
    l.decimal = ',';
  else
    top.fail("decimal", "= '" + decimal + "' is not one of point|comma");
  if (l.decimal == ',' && l.delimiter == ',') top.fail("decimal", "= 'comma' needs a delimiter other than comma");
  l.skip_lines = static_cast<int>(top.integer("skip_lines", 0, 0, 100000));
  l.header = top.boolean("header", true);
  l.normalised = top.boolean("normalised", false);
  if (top.has("units")) {
    const std::string u = top.string("units", "");
    try {
      l.unit = capacitance_unit_from_string(u);
    } catch (const OptionError& e) {
      throw OptionError(path + ": " + e.what());
    }
    if (l.normalised) top.fail("units", "does not apply to normalised values (normalised = true)");
  } else if (!l.normalised) {
    throw OptionError(path + ": missing required key 'units' (F, pF or fF; or normalised = true)");
  }
  l.scale = top.positive("scale", 1.0);
  l.ignore = top.strings("ignore");
  if (!l.header && !l.ignore.empty()) top.fail("ignore", "names columns by the header, but header = false");

  if (const toml::node* t = top.get("time")) {
    if (!t->is_table()) top.fail("time", "must be a table [time]");
    Keys time(*t->as_table(), "time", path);
    l.time_column = time.string("column", "");
    l.time_index = static_cast<int>(time.integer("index", 0, 1, 100000));
    l.time_scale_s = time.positive("scale_s", 1.0);
    time.reject_unknown();
    if (l.time_column.empty() == (l.time_index == 0)) time.fail("column", "or time.index: give exactly one");
    if (!l.time_column.empty() && !l.header) time.fail("column", "names a header column, but header = false");
  }

  const toml::node* planes = top.get("plane");
  if (!planes) throw OptionError(path + ": missing required array [[plane]]");
  const toml::array* arr = planes->as_array();
  if (!arr || arr->empty() || !arr->is_array_of_tables()) top.fail("plane", "must be one or more [[plane]] tables");
  std::set<std::string> names;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    Keys p(*arr->get(i)->as_table(), "plane[" + std::to_string(i) + "]", path);
    LayoutPlane lp;
    lp.name = p.string("name", "");
    if (lp.name.empty()) p.fail("name", "is required (a plane of the sensor)");
    if (!names.insert(lp.name).second) p.fail("name", "= '" + lp.name + "' is given twice");
    lp.pattern = p.string("columns", "");
    lp.first_column = static_cast<int>(p.integer("first_column", 0, 1, 100000));
    p.reject_unknown();  // a misspelt key is named before what its absence implies
    if (lp.pattern.empty() == (lp.first_column == 0))
      p.fail("columns", "or first_column: give exactly one (a name pattern with {a} and {b}, or the 1-based column "
                        "of pair (1,2))");
    if (!lp.pattern.empty()) {
      if (lp.pattern.find("{a}") == std::string::npos || lp.pattern.find("{b}") == std::string::npos)
        p.fail("columns", "= '" + lp.pattern + "' violates a pattern with {a} and {b} (e.g. \"P1 {a}-{b}\")");
      if (!l.header) p.fail("columns", "names header columns, but header = false (use first_column)");
    }
    l.planes.push_back(lp);
  }
  top.reject_unknown();
  return l;
}

data::Recording import_with_layout(const std::string& file, const ImportLayout& layout,
                                   const geometry::Sensor& sensor, const ImportOptions& options,
                                   const data::Calibration* normalised_with) {
  options.validate();
  if (layout.normalised && !normalised_with)
    throw OptionError("import: layout " + layout.source +
                      " has normalised = true: libect's drift check and reconstruction need capacitances and "
                      "their calibration; give the calibration the values were normalised with "
                      "(--normalised-with CAL.h5) to restore C = C_L + lambda (C_H - C_L)");
  if (!layout.normalised && normalised_with)
    throw OptionError("import: a calibration for normalised values is given, but layout " + layout.source +
                      " does not say normalised = true");
  const int m = sensor.pair_count(), e = sensor.electrode_count;
  for (const auto& p : layout.planes) {
    if (!std::any_of(sensor.planes.begin(), sensor.planes.end(), [&](const auto& s) { return s.name == p.name; }))
      throw OptionError("import: layout " + layout.source + ": plane '" + p.name + "' is not a plane of sensor " +
                        sensor.name);
    if (normalised_with) normalised_with->plane(p.name);  // throws DataError if missing
  }
  if (normalised_with && normalised_with->sensor_name != sensor.name)
    throw DataError("import: the calibration for the normalised values is of sensor " + normalised_with->sensor_name +
                    ", not " + sensor.name);

  std::ifstream in(file, std::ios::binary);
  if (!in) throw DataError("file " + file + ": cannot open for reading");
  const std::string where = "file " + file;
  auto at = [&](long line) { return where + ": line " + std::to_string(line); };

  std::string line;
  long lineno = 0;
  std::vector<std::string> metadata;  // the skipped block, kept in the provenance
  while (lineno < layout.skip_lines && std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lineno == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    const std::string t = trimmed(line);
    if (!t.empty()) metadata.push_back(h5::escape_controls(t));
  }
  if (lineno < layout.skip_lines)
    throw DataError(where + ": has only " + std::to_string(lineno) + " line(s), fewer than skip_lines = " +
                    std::to_string(layout.skip_lines) + " of layout " + layout.source);

  // Column roles: -1 = unclaimed, -2 = time, -3 = ignored, else plane * m + pair.
  std::vector<long> role;
  std::vector<std::string> header;
  char delimiter = layout.delimiter;
  std::size_t columns = 0;
  long first_line = 0;
  const long kTime = -2, kIgnored = -3, kFree = -1;
  std::vector<std::vector<double>> values(layout.planes.size());
  std::vector<double> times;

  auto column_label = [&](std::size_t c) {
    return "column " + std::to_string(c + 1) +
           (c < header.size() ? " ('" + h5::escape_controls(header[c]) + "')" : std::string());
  };
  auto claim = [&](std::size_t c, long r, const std::string& by) {
    if (c >= columns)
      throw OptionError("import: layout " + layout.source + ": " + by + " is column " + std::to_string(c + 1) + " but " +
                        file + " has " + std::to_string(columns) + " columns");
    if (role[c] != kFree)
      throw OptionError("import: layout " + layout.source + ": " + by + " claims " + column_label(c) +
                        " of " + file + ", which is already claimed");
    role[c] = r;
  };
  auto set_up = [&](const std::vector<std::string>& first_fields, long line_of_first) {
    columns = first_fields.size();
    first_line = line_of_first;
    role.assign(columns, kFree);
    std::map<std::string, std::size_t> by_name;
    if (layout.header) {
      header = first_fields;
      for (std::size_t c = 0; c < columns; ++c)
        if (!by_name.emplace(header[c], c).second) by_name[header[c]] = columns;  // duplicate: ambiguous
    }
    auto find = [&](const std::string& name, const std::string& by) {
      const auto it = by_name.find(name);
      if (it == by_name.end())
        throw OptionError("import: layout " + layout.source + ": " + by + " names column '" + name +
                          "', which the header of " + file + " (line " + std::to_string(line_of_first) + ") lacks");
      if (it->second == columns)
        throw OptionError("import: layout " + layout.source + ": " + by + " names column '" + name + "', which " +
                          file + " has more than once");
      return it->second;
    };
    if (!layout.time_column.empty()) claim(find(layout.time_column, "time.column"), kTime, "time.column");
    if (layout.time_index > 0) claim(static_cast<std::size_t>(layout.time_index - 1), kTime, "time.index");
    for (const auto& name : layout.ignore) claim(find(name, "ignore"), kIgnored, "ignore '" + name + "'");
    for (std::size_t p = 0; p < layout.planes.size(); ++p) {
      const auto& lp = layout.planes[p];
      int k = 0;
      for (int a = 1; a <= e; ++a)
        for (int b = a + 1; b <= e; ++b, ++k) {
          const std::string by = "plane " + lp.name + " pair (" + std::to_string(a) + "," + std::to_string(b) + ")";
          const std::size_t c = lp.pattern.empty() ? static_cast<std::size_t>(lp.first_column - 1 + k)
                                                   : find(pair_column_name(lp.pattern, a, b), by);
          claim(c, static_cast<long>(p) * m + k, by);
        }
    }
    for (std::size_t c = 0; c < columns; ++c)
      if (role[c] == kFree)
        throw OptionError(at(line_of_first) + ", " + column_label(c) + ": not claimed by layout " + layout.source +
                          " (neither the time column, a pair of a plane, nor in ignore); a metadata column is "
                          "never read as a pair: list it in ignore");
  };

  bool started = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lineno == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    const std::string content = trimmed(line);
    if (content.empty() || content.front() == '#') continue;
    if (!started) {
      started = true;
      if (!delimiter) delimiter = detect_delimiter(line, 0, layout.decimal);
      const auto fields = split_delimited(line, delimiter);
      set_up(fields, lineno);
      if (layout.header) continue;
    }
    const auto fields = split_delimited(line, delimiter);
    if (fields.size() != columns)
      throw DataError(at(lineno) + " has " + std::to_string(fields.size()) + " columns, expected " +
                      std::to_string(columns) + " as on line " + std::to_string(first_line));
    for (std::size_t c = 0; c < columns; ++c) {
      if (role[c] == kIgnored) continue;  // metadata: not parsed (it may be text)
      double v = 0.0;
      const std::string problem = parse_field(fields[c], layout.decimal, v);
      if (!problem.empty()) throw DataError(at(lineno) + ", " + column_label(c) + ": " + problem);
      if (role[c] == kTime) {
        v *= layout.time_scale_s;
        if (!times.empty() && !(v > times.back()))
          throw DataError(at(lineno) + ", " + column_label(c) + ": time " + detail::to_text(v) +
                          " s violates strictly increasing (previous row " + detail::to_text(times.back()) + " s)");
        times.push_back(v);
      } else {
        values[static_cast<std::size_t>(role[c] / m)].push_back(v);  // row-major within the plane
      }
    }
  }
  if (in.bad()) throw DataError(where + ": read error after line " + std::to_string(lineno));
  if (!started) throw DataError(where + ": no content after the " + std::to_string(layout.skip_lines) + " skipped lines");
  const long frames = static_cast<long>(values.front().size()) / m;
  if (frames == 0) throw DataError(where + ": no data rows (" + std::to_string(lineno) + " lines read)");

  // Values were stored in column order within a row; a plane's columns are claimed in
  // pair order but may sit anywhere in the row, so reorder by role.
  std::vector<std::vector<long>> order(layout.planes.size());  // pair index of each stored value of a row
  for (std::size_t c = 0; c < columns; ++c)
    if (role[c] >= 0) order[static_cast<std::size_t>(role[c] / m)].push_back(role[c] % m);

  std::vector<std::pair<std::string, ImportedPlane>> planes;
  std::vector<std::string> labels;
  const double to_farads = layout.normalised ? 1.0 : layout.scale * farads_per(layout.unit);
  for (std::size_t p = 0; p < layout.planes.size(); ++p) {
    ImportedPlane ip;
    ip.capacitance.resize(m, frames);
    for (long f = 0; f < frames; ++f)
      for (int k = 0; k < m; ++k)
        ip.capacitance(order[p][static_cast<std::size_t>(k)], f) = values[p][static_cast<std::size_t>(f * m + k)];
    if (layout.normalised) {
      // C = C_L + lambda (C_H - C_L) with the calibration the values were normalised with.
      const auto& pc = normalised_with->plane(layout.planes[p].name);
      if (pc.c_low.size() != m)
        throw DataError("import: calibration plane " + pc.name + " has " + std::to_string(pc.c_low.size()) +
                        " pairs, sensor " + sensor.name + " has " + std::to_string(m));
      const Eigen::VectorXd span = pc.c_high - pc.c_low;
      const Eigen::MatrixXd lambda = ip.capacitance * layout.scale;
      ip.capacitance = ((lambda.array().colwise() * span.array()).colwise() + pc.c_low.array()).matrix();
    } else {
      ip.capacitance *= to_farads;
    }
    if (!times.empty()) ip.time_s = Eigen::Map<const Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size()));
    ip.delimiter = delimiter;
    ip.header = header;
    ip.lines = lineno;
    planes.emplace_back(layout.planes[p].name, std::move(ip));
    labels.push_back(file + " (plane " + layout.planes[p].name + ")");
  }
  std::string what = "layout " + layout.source + " (sha256 " + sha256_file_hex(layout.source) + ")";
  what += layout.normalised ? ", normalised values x " + detail::to_text(layout.scale) +
                                  " restored as C_L + lambda (C_H - C_L) with a calibration of sensor " +
                                  normalised_with->sensor_name + " measured " + normalised_with->measured_at
                            : ", units " + to_string(layout.unit) + " x " + detail::to_text(layout.scale);
  if (!layout.ignore.empty()) {
    what += ", ignored columns";
    for (const auto& c : layout.ignore) what += " '" + c + "'";
  }
  if (!metadata.empty()) {
    what += ", header block:";
    for (const auto& md : metadata) what += " [" + md + "]";
  }
  return assemble_recording(std::move(planes), labels, sensor, options, what,
                            file + " (sha256 " + sha256_file_hex(file) + ")");
}

}  // namespace ect::io
