// CSV/TSV import: layout detection, units, time column, and error reports that
// name file, line and column.
#include <gtest/gtest.h>

#include <functional>
#include <sstream>

#include "ect/io/csv_importer.hpp"
#include "ect/io/importer.hpp"
#include "ect/io/recording_file.hpp"
#include "io_test_util.hpp"
#include "support/expect_error.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;
using ect::test::expect_error;

namespace {

// Frame f, pair m has value (f + 1) * 100 + m + 0.25 (in file units).
double value(long f, int m) { return (f + 1) * 100.0 + m + 0.25; }

std::string make_csv(long frames, int pairs, char delim, bool header, bool time, const std::string& time_name = "time") {
  std::ostringstream os;
  os.precision(17);
  if (header) {
    if (time) os << time_name << delim;
    int k = 0;
    for (int a = 1; a <= 12 && k < pairs; ++a)
      for (int b = a + 1; b <= 12 && k < pairs; ++b, ++k) os << (k ? std::string(1, delim) : "") << "C" << a << "-" << b;
    os << "\n";
  }
  for (long f = 0; f < frames; ++f) {
    if (time) os << 0.5 + f * 0.01 << delim;
    for (int m = 0; m < pairs; ++m) os << (m ? std::string(1, delim) : "") << value(f, m);
    os << "\r\n";  // Windows line ends are accepted
  }
  return os.str();
}

ImportOptions opts(CapacitanceUnit unit = CapacitanceUnit::kFemtofarad) {
  ImportOptions o;
  o.unit = unit;
  o.pair_count = 66;
  return o;
}


}  // namespace

TEST(UnitCsvImport, UnitsAreConvertedToFarads) {
  ScratchDir dir;
  write_text(dir.path("a.csv"), make_csv(4, 66, ',', false, false));
  const CsvImporter csv;
  const std::pair<CapacitanceUnit, double> cases[] = {
      {CapacitanceUnit::kFarad, 1.0}, {CapacitanceUnit::kPicofarad, 1e-12}, {CapacitanceUnit::kFemtofarad, 1e-15}};
  for (const auto& [unit, factor] : cases) {
    const auto p = csv.read(dir.path("a.csv"), opts(unit));
    ASSERT_EQ(p.capacitance.rows(), 66);
    ASSERT_EQ(p.capacitance.cols(), 4);
    EXPECT_EQ(p.time_s.size(), 0);
    for (long f = 0; f < 4; ++f)
      for (int m = 0; m < 66; ++m) EXPECT_DOUBLE_EQ(p.capacitance(m, f), value(f, m) * factor);
  }
  for (const auto& [u, name] : kCapacitanceUnitNames) EXPECT_EQ(capacitance_unit_from_string(to_string(u)), u);
  EXPECT_THROW(capacitance_unit_from_string("nF"), OptionError);
  EXPECT_EQ(to_string(CapacitanceUnit::kFemtofarad), "fF");
}

TEST(UnitCsvImport, DelimiterIsDetected) {
  ScratchDir dir;
  const CsvImporter csv;
  for (char d : {',', '\t', ';'}) {
    write_text(dir.path("a.txt"), make_csv(3, 66, d, true, true));
    const auto p = csv.read(dir.path("a.txt"), opts());
    EXPECT_EQ(p.delimiter, d);
    EXPECT_EQ(p.capacitance.cols(), 3);
    EXPECT_EQ(p.capacitance(65, 2), value(2, 65) * 1e-15);
  }
  // Explicit delimiter overrides detection.
  write_text(dir.path("b.txt"), make_csv(2, 66, ';', false, false));
  auto o = opts();
  o.delimiter = ';';
  EXPECT_EQ(csv.read(dir.path("b.txt"), o).delimiter, ';');
  EXPECT_EQ(detect_delimiter("1;2;3", 0), ';');
  EXPECT_EQ(detect_delimiter("1\t2\t3", 0), '\t');
  EXPECT_EQ(split_delimited(" 1 , \"2,5\" ,3", ','), (std::vector<std::string>{"1", "2,5", "3"}));
  EXPECT_EQ(split_delimited("  1   2 3 ", ' '), (std::vector<std::string>{"1", "2", "3"}));
}

TEST(UnitCsvImport, TimeColumnFromHeaderNameOrColumnCount) {
  ScratchDir dir;
  const CsvImporter csv;
  for (const char* name : {"time", "t", "Time", "time_s"}) {
    write_text(dir.path("a.csv"), make_csv(5, 66, ',', true, true, name));
    const auto p = csv.read(dir.path("a.csv"), opts());
    ASSERT_EQ(p.time_s.size(), 5) << name;
    EXPECT_DOUBLE_EQ(p.time_s[3], 0.53);
    EXPECT_EQ(p.capacitance(0, 0), value(0, 0) * 1e-15);
    EXPECT_EQ(p.header.size(), 67u);
  }
  // No header: 67 columns means a time column.
  write_text(dir.path("b.csv"), make_csv(5, 66, ',', false, true));
  EXPECT_EQ(csv.read(dir.path("b.csv"), opts()).time_s.size(), 5);
  // Forced off: 67 columns are then one too many.
  auto o = opts();
  o.time_column = Detect::kNo;
  expect_error([&] { csv.read(dir.path("b.csv"), o); }, {"b.csv", "line 1 has 67 columns", "expected 66 pair columns"});
}

TEST(UnitCsvImport, CommentsAndBlankLinesAreSkipped) {
  ScratchDir dir;
  write_text(dir.path("a.csv"), "# exported by DAM\n\n" + make_csv(3, 66, ',', true, false) + "\n# end\n");
  const auto p = CsvImporter().read(dir.path("a.csv"), opts());
  EXPECT_EQ(p.capacitance.cols(), 3);
  EXPECT_EQ(p.lines, 8);
}

TEST(BadInputCsvImport, BadNumberReportsLineAndColumn) {
  ScratchDir dir;
  std::string text = make_csv(4, 66, ',', true, true);
  // Line 4 (header is line 1), column 3 (time is column 1): replace the value.
  std::istringstream is(text);
  std::string line, out;
  for (int n = 1; std::getline(is, line); ++n) {
    if (n == 4) {
      auto fields = split_delimited(line, ',');
      fields[2] = "12.5x";
      line.clear();
      for (std::size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + fields[i];
    }
    out += line + "\n";
  }
  write_text(dir.path("bad.csv"), out);
  expect_error([&] { CsvImporter().read(dir.path("bad.csv"), opts()); },
               {"bad.csv", "line 4, column 3", "'12.5x' is not a number"});
}

TEST(BadInputCsvImport, NanAndEmptyFieldsAreRejected) {
  ScratchDir dir;
  std::string row = "1";
  for (int m = 1; m < 66; ++m) row += ",1";
  write_text(dir.path("nan.csv"), row + "\n" + "1,nan" + row.substr(3) + "\n");
  expect_error([&] { CsvImporter().read(dir.path("nan.csv"), opts()); },
               {"nan.csv", "line 2, column 2", "'nan'", "finite"});
  write_text(dir.path("empty.csv"), row + "\n" + "1,," + row.substr(4) + "\n");
  expect_error([&] { CsvImporter().read(dir.path("empty.csv"), opts()); }, {"line 2, column 2: empty field"});
}

TEST(BadInputCsvImport, WrongColumnCountIsReported) {
  ScratchDir dir;
  write_text(dir.path("short.csv"), make_csv(3, 65, ',', false, false));
  expect_error([&] { CsvImporter().read(dir.path("short.csv"), opts()); },
               {"short.csv", "line 1 has 65 columns", "expected 66 pair columns"});
  // A later row with a missing field.
  std::string text = make_csv(3, 66, ',', false, false);
  text += "1,2,3\n";
  write_text(dir.path("ragged.csv"), text);
  expect_error([&] { CsvImporter().read(dir.path("ragged.csv"), opts()); },
               {"ragged.csv", "line 4 has 3 columns, expected 66 as on line 1"});
}

TEST(BadInputCsvImport, HeaderInWrongPairOrderIsRejected) {
  ScratchDir dir;
  std::string text = make_csv(2, 66, ',', true, false);
  const auto pos = text.find("C1-3");
  text.replace(pos, 4, "C2-3");
  const auto pos2 = text.find("C2-3", pos + 4);
  text.replace(pos2, 4, "C1-3");
  write_text(dir.path("a.csv"), text);
  expect_error([&] { CsvImporter().read(dir.path("a.csv"), opts()); },
               {"line 1, column 2", "'C2-3' names pair (2,3), expected (1,3)"});
  int a = 0, b = 0;
  EXPECT_TRUE(parse_pair_name("(3,12)", a, b));
  EXPECT_EQ(a, 3);
  EXPECT_EQ(b, 12);
  EXPECT_TRUE(parse_pair_name("c 1:2", a, b));
  EXPECT_FALSE(parse_pair_name("time", a, b));
  EXPECT_FALSE(parse_pair_name("12", a, b));
}

TEST(BadInputCsvImport, TimeMustIncreaseAndFileMustHaveRows) {
  ScratchDir dir;
  std::string row;
  for (int m = 0; m < 66; ++m) row += ",1";
  write_text(dir.path("t.csv"), "0.1" + row + "\n0.2" + row + "\n0.2" + row + "\n");
  expect_error([&] { CsvImporter().read(dir.path("t.csv"), opts()); }, {"line 3, column 1", "strictly increasing"});
  write_text(dir.path("h.csv"), make_csv(0, 66, ',', true, false));
  expect_error([&] { CsvImporter().read(dir.path("h.csv"), opts()); }, {"h.csv", "no data rows"});
  expect_error([&] { CsvImporter().read(dir.path("none.csv"), opts()); }, {"none.csv", "cannot open"});
}

TEST(UnitImportRecording, BuildsValidatedRecordingForSensor) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_text(dir.path("p1.csv"), make_csv(50, 66, ',', true, true));
  write_text(dir.path("p3.csv"), make_csv(50, 66, '\t', false, true));
  ImportOptions o;
  o.unit = CapacitanceUnit::kPicofarad;
  o.segments = {{"analysis", 10, 40}};
  o.conditions.pressure_pa = 2e5;
  o.description = "test import";
  const auto rec = import_recording({dir.path("p1.csv"), dir.path("p3.csv")}, {"P1", "P3"}, sensor, o);
  EXPECT_EQ(rec.sensor_name, sensor.name);
  EXPECT_EQ(rec.sensor_sha256, sensor.source_sha256);
  EXPECT_EQ(rec.electrode_count, 12);
  ASSERT_EQ(rec.planes.size(), 2u);
  EXPECT_EQ(rec.planes[1].name, "P3");
  EXPECT_EQ(rec.frame_count(), 50);
  EXPECT_NEAR(rec.frame_rate_hz, 100.0, 1e-9);  // from the time column
  EXPECT_DOUBLE_EQ(rec.time_s[0], 0.5);
  EXPECT_DOUBLE_EQ(rec.planes[0].capacitance(7, 9), value(9, 7) * 1e-12);
  EXPECT_EQ(rec.segment("analysis").size(), 30);
  EXPECT_EQ(rec.conditions.pressure_pa, 2e5);
  EXPECT_NE(rec.provenance.find("sha256"), std::string::npos);
  // It is writable and reads back.
  write_recording(dir.path("r.h5"), rec);
  EXPECT_EQ(read_recording(dir.path("r.h5")).frame_count(), 50);
}

TEST(UnitImportRecording, RateWithoutTimeColumnAndDefaultPlanes) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_text(dir.path("a.csv"), make_csv(20, 66, ',', false, false));
  ImportOptions o;
  o.rate_hz = 50.0;
  const auto rec = import_recording({dir.path("a.csv")}, {}, sensor, o);
  EXPECT_EQ(rec.planes[0].name, "P1");  // sensor's first plane
  EXPECT_EQ(rec.frame_rate_hz, 50.0);
  EXPECT_DOUBLE_EQ(rec.time_s[19], 19 / 50.0);
  o.rate_hz = 0.0;  // no time column: the default rate
  EXPECT_EQ(import_recording({dir.path("a.csv")}, {}, sensor, o).frame_rate_hz, kDefaultFrameRateHz);
}

TEST(BadInputImportRecording, InconsistentInputsAreRejected) {
  ScratchDir dir;
  const auto sensor = thesis_sensor();
  write_text(dir.path("a.csv"), make_csv(20, 66, ',', true, true));
  write_text(dir.path("b.csv"), make_csv(19, 66, ',', true, true));
  ImportOptions o;
  expect_error([&] { import_recording({dir.path("a.csv"), dir.path("b.csv")}, {"P1", "P2"}, sensor, o); },
               {"b.csv", "19 frames", "20"});
  expect_error([&] { import_recording({dir.path("a.csv")}, {"P9"}, sensor, o); }, {"'P9'", "pvc300-12e"});
  expect_error([&] { import_recording({dir.path("a.csv"), dir.path("a.csv")}, {"P1"}, sensor, o); },
               {"2 files but 1 plane names"});
  o.rate_hz = 120.0;  // the time column says 100 Hz
  expect_error([&] { import_recording({dir.path("a.csv")}, {"P1"}, sensor, o); }, {"rate_hz = 120", "1%"});
  o.rate_hz = 0.0;
  o.segments = {{"analysis", 5, 25}};
  expect_error([&] { import_recording({dir.path("a.csv")}, {"P1"}, sensor, o); }, {"segment 'analysis'", "[5, 25)"});
  o.segments.clear();
  o.importer = "vendor-x";
  expect_error([&] { import_recording({dir.path("a.csv")}, {"P1"}, sensor, o); }, {"'vendor-x'", "csv"});
}

// A vendor layout plugs in through the registry without touching the rest.
namespace {
class TransposedImporter final : public CapacitanceImporter {
 public:
  std::string name() const override { return "test-transposed"; }
  std::string description() const override { return "one pair per row (test)"; }
  ImportedPlane read(const std::string& path, const ImportOptions& options) const override {
    ImportOptions o = options;
    o.pair_count = 0;
    ImportedPlane p = CsvImporter().read(path, o);
    p.capacitance.transposeInPlace();
    return p;
  }
};
}  // namespace

TEST(UnitImporterRegistry, CustomImporterIsUsedByName) {
  ScratchDir dir;
  register_importer(std::make_shared<TransposedImporter>());
  const auto names = importer_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "csv"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "test-transposed"), names.end());
  // 66 rows (pairs) x 7 columns (frames).
  std::string text;
  for (int m = 0; m < 66; ++m) {
    for (int f = 0; f < 7; ++f) text += (f ? "," : "") + std::to_string(value(f, m));
    text += "\n";
  }
  write_text(dir.path("v.csv"), text);
  ImportOptions o;
  o.importer = "test-transposed";
  const auto rec = import_recording({dir.path("v.csv")}, {"P2"}, thesis_sensor(), o);
  EXPECT_EQ(rec.frame_count(), 7);
  EXPECT_DOUBLE_EQ(rec.planes[0].capacitance(65, 6), value(6, 65) * 1e-15);
}

TEST(BadInputImportOptions, ValidateNamesField) {
  ImportOptions o;
  o.rate_hz = -1.0;
  expect_error([&] { o.validate(); }, {"rate_hz = -1", ">= 0"});
  o.rate_hz = 0.0;
  o.delimiter = '|';
  expect_error([&] { o.validate(); }, {"delimiter = |"});
}
