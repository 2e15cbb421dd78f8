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

NumberStatus parse_number(std::string_view text, double& value) {
  text = trim(text);
  if (text.empty()) return NumberStatus::kEmpty;
  if (text.front() == '+') text.remove_prefix(1);  // from_chars rejects a leading '+'
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    // Out-of-range numbers (e.g. 1e999) are non-finite, not malformed.
    if (ec == std::errc::result_out_of_range && ptr == end) return NumberStatus::kNotFinite;
    return NumberStatus::kNotNumber;
  }
  return std::isfinite(value) ? NumberStatus::kOk : NumberStatus::kNotFinite;
}

bool is_number(std::string_view text) {
  double v;
  const auto s = parse_number(text, v);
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

char detect_delimiter(std::string_view line, int pair_count) {
  const char candidates[] = {'\t', ';', ','};
  if (pair_count > 0)
    for (char d : candidates) {
      const auto n = static_cast<int>(split_delimited(line, d).size());
      if (n == pair_count || n == pair_count + 1) return d;
    }
  char best = ',';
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

  ImportedPlane out;
  std::vector<double> values;  // row-major frames x pairs == column-major pairs x frames
  std::vector<double> times;
  std::size_t columns = 0;     // fields per row, fixed by the first content line
  long first_line = 0;         // line that fixed `columns`
  bool has_time = false;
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
      out.delimiter = options.delimiter ? options.delimiter : detect_delimiter(view, options.pair_count);
      auto fields = split_delimited(view, out.delimiter);
      columns = fields.size();
      first_line = lineno;
      bool header = options.header == Detect::kYes;
      if (options.header == Detect::kAuto)
        header = std::any_of(fields.begin(), fields.end(), [](const auto& f) { return !is_number(f); });
      if (options.time_column == Detect::kAuto) {
        if (header)
          has_time = !fields.empty() && is_time_name(fields.front());
        else
          has_time = options.pair_count > 0 && static_cast<int>(columns) == options.pair_count + 1;
      } else {
        has_time = options.time_column == Detect::kYes;
      }
      const std::size_t tcols = has_time ? 1 : 0;
      if (columns <= tcols)
        throw DataError(where + ": line " + std::to_string(lineno) + " has " + std::to_string(columns) +
                        " column(s) with " + delimiter_name(out.delimiter) +
                        " as delimiter, too few for pair data (set the delimiter explicitly?)");
      pairs = static_cast<int>(columns - tcols);
      if (options.pair_count > 0 && pairs != options.pair_count)
        throw DataError(where + ": line " + std::to_string(lineno) + " has " + std::to_string(columns) +
                        " columns (" + delimiter_name(out.delimiter) + "-delimited), expected " +
                        std::to_string(options.pair_count) + " pair columns" +
                        (has_time ? " + 1 time column" : "") +
                        (header ? "" : " (" + std::to_string(options.pair_count + 1) + " with a time column)") +
                        "; check the sensor, the delimiter and the time column option");
      if (header) {
        out.header = fields;
        // Pair names in the header must follow the sensor pair order.
        const int e = electrodes_for_pairs(pairs);
        std::vector<std::pair<int, int>> named;
        for (std::size_t c = tcols; c < fields.size(); ++c) {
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
                                std::to_string(k + tcols + 1) + ": header '" + h5::escape_controls(std::string(fields[k + tcols])) +
                                "' names pair (" + std::to_string(named[k].first) + "," +
                                std::to_string(named[k].second) + "), expected (" + std::to_string(a) + "," +
                                std::to_string(b) + ") (columns must be in the order (1,2),(1,3)..(E-1,E))");
        }
        continue;
      }
    }

    const auto fields = split_delimited(view, out.delimiter);
    if (fields.size() != columns)
      throw DataError(where + ": line " + std::to_string(lineno) + " has " + std::to_string(fields.size()) +
                      " columns, expected " + std::to_string(columns) + " as on line " + std::to_string(first_line));
    for (std::size_t c = 0; c < fields.size(); ++c) {
      double v = 0.0;
      switch (parse_number(fields[c], v)) {
        case NumberStatus::kOk: break;
        case NumberStatus::kEmpty:
          throw DataError(where + ": line " + std::to_string(lineno) + ", column " + std::to_string(c + 1) +
                          ": empty field");
        case NumberStatus::kNotNumber:
          throw DataError(where + ": line " + std::to_string(lineno) + ", column " + std::to_string(c + 1) + ": '" +
                          h5::escape_controls(std::string(fields[c])) + "' is not a number");
        case NumberStatus::kNotFinite:
          throw DataError(where + ": line " + std::to_string(lineno) + ", column " + std::to_string(c + 1) +
                          ": value '" + h5::escape_controls(std::string(fields[c])) + "' violates finite (NaN/inf are not allowed)");
      }
      if (has_time && c == 0) {
        if (!times.empty() && !(v > times.back()))
          throw DataError(where + ": line " + std::to_string(lineno) + ", column 1: time " + fields[c] +
                          " s violates strictly increasing (previous row " + ect::detail::to_text(times.back()) +
                          " s)");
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
