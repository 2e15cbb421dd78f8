// Rig data in: decimal commas and ignored metadata columns in the csv importer, and the
// layout-file importer (layout_importer.hpp) on files written here in two plausible
// vendor shapes: a semicolon/decimal-comma export with a block of metadata lines and both
// planes in one row, and a tab-separated export with time in ms and pair columns named
// "1-2" in an order of their own. Bad layouts and malformed rows name file, line, column.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <sstream>

#include "ect/io/csv_importer.hpp"
#include "ect/io/importer.hpp"
#include "ect/io/layout_importer.hpp"
#include "io_test_util.hpp"
#include "support/expect_error.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;
using ect::test::expect_error;

namespace {

constexpr int kE = 12, kM = 66;

// Plane p (0, 1), frame f, pair m: a value with 17 significant digits (in file units).
double value(int p, long f, int m) { return 1.0e-12 * (1.0 + 0.37 * p + 0.013 * m + 0.0071 * f + 1.1e-9 * m * f); }

std::string with_comma(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  std::string s = os.str();
  std::replace(s.begin(), s.end(), '.', ',');
  return s;
}


// Shape A: a vendor block of metadata lines, then "Frame;Time [s];P1 1-2;..;P1 11-12;P2 1-2;..;Status",
// values in farads with decimal commas, both planes in one row.
std::string shape_a(long frames, const std::string& bad_cell = "") {
  std::ostringstream os;
  os << "Instrument;ECT-12 twin plane\nSerial;A-1042\nDate;01.03.2024\n\n";  // 4 lines of metadata
  os << "Frame;Time [s]";
  for (const char* p : {"P1", "P2"})
    for (int a = 1; a <= kE; ++a)
      for (int b = a + 1; b <= kE; ++b) os << ";" << p << " " << a << "-" << b;
  os << ";Status\n";
  for (long f = 0; f < frames; ++f) {
    os << f << ";" << with_comma(0.01 * f);
    for (int p = 0; p < 2; ++p)
      for (int m = 0; m < kM; ++m)
        os << ";" << (f == 2 && p == 0 && m == 1 && !bad_cell.empty() ? bad_cell : with_comma(value(p, f, m)));
    os << ";" << (f % 2 ? "OK" : "OVR") << "\n";
  }
  return os.str();
}

const char* kLayoutA = R"(# vendor export, semicolon separated, decimal comma
delimiter = "semicolon"
decimal = "comma"
skip_lines = 4
units = "F"
ignore = ["Frame", "Status"]

[time]
column = "Time [s]"

[[plane]]
name = "P1"
columns = "P1 {a}-{b}"

[[plane]]
name = "P2"
columns = "P2 {a}-{b}"
)";

// Shape B: tab separated, "t_ms" then the pairs named "1-2" in reverse pair order, values in pF.
std::string shape_b(long frames) {
  std::vector<std::pair<int, int>> pairs;
  for (int a = 1; a <= kE; ++a)
    for (int b = a + 1; b <= kE; ++b) pairs.emplace_back(a, b);
  std::reverse(pairs.begin(), pairs.end());
  std::ostringstream os;
  os.precision(17);
  os << "t_ms";
  for (const auto& [a, b] : pairs) os << "\t" << a << "-" << b;
  os << "\r\n";
  for (long f = 0; f < frames; ++f) {
    os << 20.0 * f;  // 50 Hz
    for (const auto& [a, b] : pairs) {
      const int m = (a - 1) * kE - a * (a - 1) / 2 + (b - a - 1);  // sensor pair index of (a, b)
      os << "\t" << value(0, f, m) * 1e12;
    }
    os << "\r\n";
  }
  return os.str();
}

const char* kLayoutB = R"(delimiter = "tab"
units = "pF"
[time]
column = "t_ms"
scale_s = 1e-3
[[plane]]
name = "P2"
columns = "{a}-{b}"
)";

ImportOptions options() { return ImportOptions{}; }

}  // namespace

TEST(UnitLayoutImport, SemicolonDecimalCommaExportWithBothPlanesPerRow) {
  ScratchDir dir;
  write_text(dir.path("a.csv"), shape_a(5));
  write_text(dir.path("a.toml"), kLayoutA);
  const auto layout = load_import_layout(dir.path("a.toml"));
  const auto rec = import_with_layout(dir.path("a.csv"), layout, thesis_sensor(), options());
  ASSERT_EQ(rec.planes.size(), 2u);
  EXPECT_EQ(rec.planes[0].name, "P1");
  EXPECT_EQ(rec.planes[1].name, "P2");
  ASSERT_EQ(rec.frame_count(), 5);
  for (int p = 0; p < 2; ++p)
    for (long f = 0; f < 5; ++f)
      for (int m = 0; m < kM; ++m) EXPECT_EQ(rec.planes[p].capacitance(m, f), value(p, f, m)) << p << " " << f << " " << m;
  EXPECT_DOUBLE_EQ(rec.time_s[4], 0.04);
  EXPECT_DOUBLE_EQ(rec.frame_rate_hz, 100.0);
  // The metadata block and the ignored columns are named in the provenance.
  EXPECT_NE(rec.provenance.find("[Serial;A-1042]"), std::string::npos) << rec.provenance;
  EXPECT_NE(rec.provenance.find("ignored columns 'Frame' 'Status'"), std::string::npos) << rec.provenance;
}

TEST(UnitLayoutImport, TabExportWithTimeInMillisecondsAndNamedPairsInAnyOrder) {
  ScratchDir dir;
  write_text(dir.path("b.txt"), shape_b(4));
  write_text(dir.path("b.toml"), kLayoutB);
  const auto rec = import_with_layout(dir.path("b.txt"), load_import_layout(dir.path("b.toml")), thesis_sensor(),
                                      options());
  ASSERT_EQ(rec.planes.size(), 1u);
  EXPECT_EQ(rec.planes[0].name, "P2");
  for (long f = 0; f < 4; ++f)
    for (int m = 0; m < kM; ++m)
      EXPECT_NEAR(rec.planes[0].capacitance(m, f), value(0, f, m), 1e-12 * value(0, f, m));
  EXPECT_DOUBLE_EQ(rec.time_s[3], 0.06);
  EXPECT_DOUBLE_EQ(rec.frame_rate_hz, 50.0);
}

TEST(UnitLayoutImport, NormalisedValuesNeedTheirCalibrationAndAreRestored) {
  ScratchDir dir;
  const auto& sensor = thesis_sensor();
  const auto cal = make_calibration(sensor, 1);
  std::ostringstream os;
  os.precision(17);
  for (long f = 0; f < 3; ++f) {
    for (int m = 0; m < kM; ++m) os << (m ? "," : "") << (0.1 * f + 0.01 * m - 0.05);  // lambda, some < 0
    os << "\n";
  }
  write_text(dir.path("n.csv"), os.str());
  write_text(dir.path("n.toml"), "header = false\nnormalised = true\n[[plane]]\nname = \"P1\"\nfirst_column = 1\n");
  const auto layout = load_import_layout(dir.path("n.toml"));
  expect_error([&] { import_with_layout(dir.path("n.csv"), layout, sensor, options()); },
               {"normalised = true", "--normalised-with", "calibration"});
  const auto rec = import_with_layout(dir.path("n.csv"), layout, sensor, options(), &cal);
  const auto& pc = cal.planes[0];
  for (long f = 0; f < 3; ++f)
    for (int m = 0; m < kM; ++m) {
      const double lambda = 0.1 * f + 0.01 * m - 0.05;
      EXPECT_NEAR(rec.planes[0].capacitance(m, f), pc.c_low[m] + lambda * (pc.c_high[m] - pc.c_low[m]), 1e-28);
      // And back: the normalisation of the restored capacitance is the exported lambda.
      EXPECT_NEAR((rec.planes[0].capacitance(m, f) - pc.c_low[m]) / (pc.c_high[m] - pc.c_low[m]), lambda, 1e-12);
    }
  // A calibration given for values the layout does not call normalised is refused.
  write_text(dir.path("raw.toml"), "header = false\nunits = \"fF\"\n[[plane]]\nname = \"P1\"\nfirst_column = 1\n");
  expect_error([&] { import_with_layout(dir.path("n.csv"), load_import_layout(dir.path("raw.toml")), sensor, options(), &cal); },
               {"does not say normalised = true"});
}

TEST(BadInputLayoutImport, BadLayoutsAreRefusedNamingFileAndKey) {
  ScratchDir dir;
  const std::string f = dir.path("l.toml");
  auto bad = [&](const std::string& text, std::initializer_list<std::string> needles) {
    write_text(f, text);
    expect_error([&] { load_import_layout(f); }, needles);
  };
  const std::string plane = "[[plane]]\nname = \"P1\"\ncolumns = \"{a}-{b}\"\n";
  bad("units = \"fF\"\n[[plane]]\nname = \"P1\"\ncolums = \"{a}-{b}\"\n", {f, "unknown key 'plane[0].colums'"});
  bad("units = \"fF\"\nseparator = \";\"\n" + plane, {f, "unknown key 'separator'"});
  bad(plane, {f, "missing required key 'units'"});
  bad("units = \"nF\"\n" + plane, {f, "units = 'nF' is not one of F|pF|fF"});
  bad("units = \"fF\"\ndecimal = \"comma\"\ndelimiter = \"comma\"\n" + plane, {f, "decimal"});
  bad("units = \"fF\"\n[[plane]]\nname = \"P1\"\ncolumns = \"C{a}\"\n", {f, "plane[0].columns", "{a} and {b}"});
  bad("units = \"fF\"\n[[plane]]\nname = \"P1\"\n", {f, "plane[0].columns or first_column"});
  bad("units = \"fF\"\nscale = -1\n" + plane, {f, "scale = -1 violates finite and > 0"});
  bad("units = \"fF\"\n[time]\ncolumn = \"t\"\nunit = \"ms\"\n" + plane, {f, "unknown key 'time.unit'"});
  bad("units = \"fF\"\nskip_lines = 3\n", {f, "[[plane]]"});
  bad("units = \"fF\"\n[[plane\n", {f, "line 2"});
}

TEST(BadInputLayoutImport, FilesThatDoNotFitOrMalformedRowsNameFileLineColumn) {
  ScratchDir dir;
  const auto& sensor = thesis_sensor();
  write_text(dir.path("a.toml"), kLayoutA);
  const auto layout = load_import_layout(dir.path("a.toml"));
  // A malformed cell: line 5 is the header (after 4 skipped lines), frame 2 is line 8.
  write_text(dir.path("bad.csv"), shape_a(4, "1.5e-12"));
  expect_error([&] { import_with_layout(dir.path("bad.csv"), layout, sensor, options()); },
               {dir.path("bad.csv"), "line 8", "column 4 ('P1 1-3')", "'1.5e-12' is not a number"});
  // A short row.
  std::string text = shape_a(3);
  text.erase(text.rfind(';'));  // the last row loses its Status column
  text += "\n";
  write_text(dir.path("short.csv"), text);
  expect_error([&] { import_with_layout(dir.path("short.csv"), layout, sensor, options()); },
               {dir.path("short.csv"), "line 8 has 134 columns, expected 135 as on line 5"});
  // A metadata column the layout does not name is refused, never read as a pair.
  std::string relabelled = shape_a(3);
  relabelled.replace(relabelled.find(";Status"), 7, ";Temp");
  write_text(dir.path("temp.csv"), relabelled);
  expect_error([&] { import_with_layout(dir.path("temp.csv"), layout, sensor, options()); },
               {dir.path("a.toml"), "ignore names column 'Status'", "lacks"});
  write_text(dir.path("nostatus.toml"), std::string(kLayoutA).replace(std::string(kLayoutA).find(", \"Status\""), 10, ""));
  write_text(dir.path("a.csv"), shape_a(3));
  expect_error(
      [&] { import_with_layout(dir.path("a.csv"), load_import_layout(dir.path("nostatus.toml")), sensor, options()); },
      {dir.path("a.csv"), "line 5, column 135 ('Status'): not claimed by layout", "ignore"});
  // A plane the sensor lacks.
  std::string p9 = kLayoutA;
  p9.replace(p9.find("name = \"P2\""), 11, "name = \"P9\"");
  write_text(dir.path("p9.toml"), p9);
  expect_error([&] { import_with_layout(dir.path("a.csv"), load_import_layout(dir.path("p9.toml")), sensor, options()); },
               {"plane 'P9' is not a plane of sensor"});
}

TEST(UnitCsvImport, DecimalCommaAndIgnoredMetadataColumns) {
  ScratchDir dir;
  std::ostringstream os;
  os << "time;frame";
  for (int a = 1; a <= kE; ++a)
    for (int b = a + 1; b <= kE; ++b) os << ";" << a << "-" << b;
  os << ";status\n";
  for (long f = 0; f < 3; ++f) {
    os << with_comma(0.01 * f) << ";" << f;
    for (int m = 0; m < kM; ++m) os << ";" << with_comma(value(0, f, m) * 1e12);
    os << ";ok\n";
  }
  write_text(dir.path("c.csv"), os.str());
  ImportOptions o;
  o.unit = CapacitanceUnit::kPicofarad;
  o.pair_count = kM;
  o.decimal = ',';
  o.ignore_columns = {"frame", "status"};
  const auto p = CsvImporter().read(dir.path("c.csv"), o);
  EXPECT_EQ(p.delimiter, ';');
  ASSERT_EQ(p.capacitance.cols(), 3);
  EXPECT_DOUBLE_EQ(p.time_s[2], 0.02);
  for (int m = 0; m < kM; ++m) EXPECT_NEAR(p.capacitance(m, 2), value(0, 2, m), 1e-12 * value(0, 2, m));
  EXPECT_EQ(p.ignored, (std::vector<std::string>{"frame", "status"}));
  // Without the ignore list the metadata column among named pairs is refused, naming it.
  o.ignore_columns = {"frame"};
  expect_error([&] { CsvImporter().read(dir.path("c.csv"), o); },
               {dir.path("c.csv"), "line 1, column 69", "'status'", "--ignore-column"});
  // A decimal comma read with a decimal point is a clear error.
  o.ignore_columns = {"frame", "status"};
  o.decimal = '.';
  expect_error([&] { CsvImporter().read(dir.path("c.csv"), o); }, {"line 2, column", "decimal comma"});
  // A column to ignore that the header lacks.
  o.decimal = ',';
  o.ignore_columns = {"frame", "status", "temperature"};
  expect_error([&] { CsvImporter().read(dir.path("c.csv"), o); }, {"no column named 'temperature'"});
  o.delimiter = ',';
  EXPECT_THROW(o.validate(), OptionError);  // a decimal comma needs another delimiter
}

TEST(UnitLayoutImport, TheDocumentedExampleLayoutReadsItsExport) {
  // docs/examples/import-layout.toml describes shape A above.
  ScratchDir dir;
  write_text(dir.path("a.csv"), shape_a(3));
  const auto layout = load_import_layout(source_path("docs/examples/import-layout.toml"));
  EXPECT_EQ(layout.decimal, ',');
  EXPECT_EQ(layout.skip_lines, 4);
  ASSERT_EQ(layout.planes.size(), 2u);
  const auto rec = import_with_layout(dir.path("a.csv"), layout, thesis_sensor(), options());
  EXPECT_EQ(rec.planes[1].capacitance(65, 2), value(1, 2, 65));
}
