#include "ect/io/csv_importer.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>

#include "ect/core/error.hpp"
#include "hdf5.hpp"  // h5::escape_controls: a cell may not send terminal escape sequences

namespace ect::io {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

enum class NumberStatus { kOk, kEmpty, kNotNumber, kNotFinite };

NumberStatus parse_number(std::string_view text, double& value, char decimal = '.') {
  text = trim(text);
  if (text.empty()) return NumberStatus::kEmpty;
  if (text.front() == '+') text.remove_prefix(1);  // from_chars rejects a leading '+'
  std::string buf;
  if (decimal == ',') {
    // "1,234e-12" -> "1.234e-12"; a '.' as well (a thousands separator?) is not a number.
    if (text.find('.') != std::string_view::npos) return NumberStatus::kNotNumber;
    buf.assign(text);
    std::replace(buf.begin(), buf.end(), ',', '.');
    text = buf;
  }
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    // Out-of-range numbers (e.g. 1e999) are non-finite, not malformed.
    if (ec == std::errc::result_out_of_range && ptr == end) return NumberStatus::kNotFinite;
    return NumberStatus::kNotNumber;
  }
  return std::isfinite(value) ? NumberStatus::kOk : NumberStatus::kNotFinite;
}

bool is_number(std::string_view text, char decimal = '.') {
  double v;
  const auto s = parse_number(text, v, decimal);
  return s == NumberStatus::kOk || s == NumberStatus::kNotFinite;
}

bool is_time_name(std::string_view field) {
  const std::string f = lower(trim(field));
  for (const char* n : {"time", "t", "time_s", "t_s", "time [s]", "time(s)", "time (s)", "t [s]"})
    if (f == n) return true;
  return false;
}

const char* delimiter_name(char d) {
  switch (d) {
    case '\t': return "tab";
    case ';': return "semicolon";
    case ',': return "comma";
    case ' ': return "blank";
    default: return "?";
  }
}

// Electrode count E with E(E-1)/2 = m, or 0 if none.
int electrodes_for_pairs(int m) {
  for (int e = 3; e <= 64; ++e)
    if (e * (e - 1) / 2 == m) return e;
  return 0;
}

}  // namespace

std::vector<std::string> split_delimited(std::string_view line, char delimiter) {
  std::vector<std::string> fields;
  std::string cur;
  bool quoted = false;
  bool in_field = false;  // for blank delimiters: runs of blanks separate fields
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
      continue;
    }
    if (c == '"') {
      quoted = true;
      in_field = true;
    } else if (delimiter == ' ' ? (c == ' ' || c == '\t') : c == delimiter) {
      if (delimiter != ' ' || in_field) fields.emplace_back(trim(cur));
      cur.clear();
      in_field = false;
    } else {
      cur += c;
      in_field = true;
    }
  }
  if (delimiter != ' ' || in_field) fields.emplace_back(trim(cur));
  return fields;
}

std::string parse_field(std::string_view text, char decimal, double& value) {
  switch (parse_number(text, value, decimal)) {
    case NumberStatus::kOk: return "";
    case NumberStatus::kEmpty: return "empty field";
    case NumberStatus::kNotNumber: {
      std::string why = "'" + h5::escape_controls(std::string(trim(text))) + "' is not a number";
      if (decimal == '.' && is_number(text, ',')) why += " (a decimal comma? set the decimal separator to comma)";
      return why;
    }
    case NumberStatus::kNotFinite: break;
  }
  return "value '" + h5::escape_controls(std::string(trim(text))) + "' violates finite (NaN/inf are not allowed)";
}

char detect_delimiter(std::string_view line, int pair_count, char decimal) {
  const std::vector<char> candidates = decimal == ',' ? std::vector<char>{'\t', ';'} : std::vector<char>{'\t', ';', ','};
  if (pair_count > 0)
    for (char d : candidates) {
      const auto n = static_cast<int>(split_delimited(line, d).size());
      if (n == pair_count || n == pair_count + 1) return d;
    }
  char best = candidates.back();
  std::size_t most = 1;
  for (char d : candidates) {
    const std::size_t n = split_delimited(line, d).size();
    if (n > most) {
      most = n;
      best = d;
    }
  }
  return best;
}

bool parse_pair_name(std::string_view text, int& a, int& b) {
  text = trim(text);
  std::size_t i = 0;
  while (i < text.size() && (std::isalpha(static_cast<unsigned char>(text[i])) || text[i] == '(' || text[i] == ' '))
    ++i;
  auto read_int = [&](int& out) {
    const std::size_t start = i;
    out = 0;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])) && i - start < 4)
      out = out * 10 + (text[i++] - '0');
    return i > start;
  };
  if (!read_int(a)) return false;
  const std::size_t sep_start = i;
  while (i < text.size() && (text[i] == '-' || text[i] == '_' || text[i] == ',' || text[i] == ':' || text[i] == ' ' ||
                             text[i] == '/'))
    ++i;
  if (i == sep_start) return false;
  if (!read_int(b)) return false;
  while (i < text.size() && (text[i] == ')' || text[i] == ' ')) ++i;
  return i == text.size() && a > 0 && b > 0 && a != b;
}

ImportedPlane CsvImporter::read(const std::string& path, const ImportOptions& options) const {
  options.validate();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError("file " + path + ": cannot open for reading");
  const std::string where = "file " + path;
  const char decimal = options.decimal;

  ImportedPlane out;
  std::vector<double> values;  // row-major frames x pairs == column-major pairs x frames
  std::vector<double> times;
  std::size_t columns = 0;     // fields per row, fixed by the first content line
  long first_line = 0;         // line that fixed `columns`
  bool has_time = false;
  std::size_t time_col = 0;    // index of the time column (the first column not ignored)
  std::vector<char> dropped;   // per column: 1 = in ignore_columns
  int pairs = 0;
  bool started = false;
  const double scale = farads_per(options.unit);

  std::string line;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string_view view(line);
    if (lineno == 1 && view.substr(0, 3) == "\xEF\xBB\xBF") view.remove_prefix(3);  // UTF-8 BOM
    const std::string_view content = trim(view);
    if (content.empty() || content.front() == '#') continue;

    if (!started) {
      started = true;
      // The pair count with ignored columns is unknown here: detect on the count alone
      // only without them.
      out.delimiter = options.delimiter ? options.delimiter
                                        : detect_delimiter(view, options.ignore_columns.empty() ? options.pair_count : 0,
                                                           decimal);
      auto fields = split_delimited(view, out.delimiter);
      columns = fields.size();
      first_line = lineno;
      bool header = options.header == Detect::kYes;
      if (options.header == Detect::kAuto)
        header = std::any_of(fields.begin(), fields.end(), [&](const auto& f) { return !is_number(f, decimal); });
      dropped.assign(columns, 0);
      if (!options.ignore_columns.empty()) {
        if (!header)
          throw DataError(where + ": line " + std::to_string(lineno) +
                          ": columns to ignore are named by the header, but the file has none");
        for (const auto& name : options.ignore_columns) {
          const auto it = std::find(fields.begin(), fields.end(), name);
          if (it == fields.end())
            throw DataError(where + ": line " + std::to_string(lineno) + ": no column named '" +
                            h5::escape_controls(name) + "' to ignore (the header has " + std::to_string(columns) +
                            " columns)");
          dropped[static_cast<std::size_t>(it - fields.begin())] = 1;
          out.ignored.push_back(name);
        }
      }
      const auto kept = static_cast<std::size_t>(std::count(dropped.begin(), dropped.end(), 0));
      time_col = static_cast<std::size_t>(std::find(dropped.begin(), dropped.end(), 0) - dropped.begin());
      if (options.time_column == Detect::kAuto) {
        if (header)
          has_time = time_col < columns && is_time_name(fields[time_col]);
        else
          has_time = options.pair_count > 0 && static_cast<int>(kept) == options.pair_count + 1;
      } else {
        has_time = options.time_column == Detect::kYes;
      }
      const std::size_t tcols = has_time ? 1 : 0;
      if (kept <= tcols)
        throw DataError(where + ": line " + std::to_string(lineno) + " has " + std::to_string(columns) +
                        " column(s) with " + delimiter_name(out.delimiter) +
                        " as delimiter, too few for pair data (set the delimiter explicitly?)");
      pairs = static_cast<int>(kept - tcols);
      // The pair columns: every kept column but the time column.
      std::vector<std::size_t> pair_cols;
      for (std::size_t c = 0; c < columns; ++c)
        if (!dropped[c] && !(has_time && c == time_col)) pair_cols.push_back(c);
      if (header) {
        // A header that names pairs in some columns and something else in others has a
        // metadata column among the pairs: refused, never read as a pair.
        std::size_t named_count = 0, first_other = columns;
        for (std::size_t c : pair_cols) {
          int a = 0, b = 0;
          if (parse_pair_name(fields[c], a, b))
            ++named_count;
          else if (first_other == columns)
            first_other = c;
        }
        if (named_count > 0 && first_other < columns)
          throw DataError(where + ": line " + std::to_string(lineno) + ", column " + std::to_string(first_other + 1) +
                          ": header '" + h5::escape_controls(fields[first_other]) +
                          "' is neither the time column nor a pair name like its neighbours; if it is not "
                          "capacitance data, ignore it by name (--ignore-column), or describe the file with a "
                          "layout (--layout)");
      }
      if (options.pair_count > 0 && pairs != options.pair_count)
        throw DataError(where + ": line " + std::to_string(lineno) + " has " + std::to_string(columns) +
                        " columns (" + delimiter_name(out.delimiter) + "-delimited" +
                        (out.ignored.empty() ? "" : ", " + std::to_string(out.ignored.size()) + " ignored") +
                        "), expected " + std::to_string(options.pair_count) + " pair columns" +
                        (has_time ? " + 1 time column" : "") +
                        (header ? "" : " (" + std::to_string(options.pair_count + 1) + " with a time column)") +
                        "; check the sensor, the delimiter and the time column option");
      if (header) {
        out.header = fields;
        // Pair names in the header must follow the sensor pair order.
        const int e = electrodes_for_pairs(pairs);
        std::vector<std::pair<int, int>> named;
        for (std::size_t c : pair_cols) {
          int a = 0, b = 0;
          if (!parse_pair_name(fields[c], a, b)) break;
          named.emplace_back(std::min(a, b), std::max(a, b));
        }
        if (e > 0 && static_cast<int>(named.size()) == pairs) {
          std::size_t k = 0;
          for (int a = 1; a <= e; ++a)
            for (int b = a + 1; b <= e; ++b, ++k)
              if (named[k] != std::make_pair(a, b))
                throw DataError(where + ": line " + std::to_string(lineno) + ", column " +
                                std::to_string(pair_cols[k] + 1) + ": header '" +
                                h5::escape_controls(std::string(fields[pair_cols[k]])) + "' names pair (" +
                                std::to_string(named[k].first) + "," + std::to_string(named[k].second) +
                                "), expected (" + std::to_string(a) + "," + std::to_string(b) +
                                ") (columns must be in the order (1,2),(1,3)..(E-1,E))");
        }
        continue;
      }
    }

    const auto fields = split_delimited(view, out.delimiter);
    if (fields.size() != columns)
      throw DataError(where + ": line " + std::to_string(lineno) + " has " + std::to_string(fields.size()) +
                      " columns, expected " + std::to_string(columns) + " as on line " + std::to_string(first_line));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      if (dropped[c]) continue;  // metadata: not parsed (it may be text)
      double v = 0.0;
      const std::string problem = parse_field(fields[c], decimal, v);
      if (!problem.empty())
        throw DataError(where + ": line " + std::to_string(lineno) + ", column " + std::to_string(c + 1) + ": " +
                        problem);
      if (has_time && c == time_col) {
        if (!times.empty() && !(v > times.back()))
          throw DataError(where + ": line " + std::to_string(lineno) + ", column " + std::to_string(c + 1) +
                          ": time " + h5::escape_controls(fields[c]) + " s violates strictly increasing (previous row " +
                          ect::detail::to_text(times.back()) + " s)");
        times.push_back(v);
      } else {
        values.push_back(v * scale);
      }
    }
  }
  if (in.bad()) throw DataError(where + ": read error after line " + std::to_string(lineno));
  out.lines = lineno;
  const long frames = pairs > 0 ? static_cast<long>(values.size()) / pairs : 0;
  if (frames == 0) throw DataError(where + ": no data rows (" + std::to_string(lineno) + " lines read)");
  out.capacitance = Eigen::Map<const Eigen::MatrixXd>(values.data(), pairs, frames);
  if (has_time) out.time_s = Eigen::Map<const Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size()));
  return out;
}

}  // namespace ect::io
