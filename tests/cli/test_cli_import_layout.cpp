// `ect import --layout`: one export holding both planes in a row, read through a layout
// file into a recording that `ect check` accepts; the refusals of options the layout
// decides and of normalised values without their calibration.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "ect/io/recording_file.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kSensor = ect::test::sensor_path("pvc300-12e.toml");

void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// Time [ms] in column 1, then P1 and P2 pairs in pair order, then a status word; decimal commas.
std::string export_text(long frames) {
  std::ostringstream os;
  os << "# exported by the rig\nms;";
  for (int p = 1; p <= 2; ++p)
    for (int a = 1; a <= 12; ++a)
      for (int b = a + 1; b <= 12; ++b) os << "P" << p << "_" << a << "_" << b << ";";
  os << "state\n";
  for (long f = 0; f < frames; ++f) {
    os << 10 * f << ";";
    for (int k = 0; k < 132; ++k) os << 20 + k % 66 << "," << (f + k) % 10 << ";";
    os << "ok\n";
  }
  return os.str();
}
}  // namespace

TEST(CliImportLayout, BothPlanesInOneRowBecomeARecording) {
  const fs::path d = ect::test::fresh_output_dir("cli-import-layout");
  write(d / "x.csv", export_text(50));
  write(d / "x.toml",
        "delimiter = \"semicolon\"\ndecimal = \"comma\"\nunits = \"fF\"\nignore = [\"state\"]\n"
        "[time]\ncolumn = \"ms\"\nscale_s = 1e-3\n"
        "[[plane]]\nname = \"P1\"\ncolumns = \"P1_{a}_{b}\"\n[[plane]]\nname = \"P2\"\ncolumns = \"P2_{a}_{b}\"\n");
  const std::string out = (d / "r.h5").string();
  const auto r = ect::test::run_ect("import " + (d / "x.csv").string() + " --layout " + (d / "x.toml").string() +
                                    " --sensor " + kSensor + " -o " + out + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rec = ect::io::read_recording(out);
  ASSERT_EQ(rec.planes.size(), 2u);
  EXPECT_EQ(rec.frame_count(), 50);
  EXPECT_DOUBLE_EQ(rec.frame_rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(rec.planes[1].capacitance(3, 2), (20 + 3 + 0.1 * ((2 + 66 + 3) % 10)) * 1e-15);
  EXPECT_EQ(ect::test::run_ect("check " + out).code, 0);

  // Options the layout decides are refused, as are normalised values without their calibration.
  const auto units = ect::test::run_ect("import " + (d / "x.csv").string() + " --layout " + (d / "x.toml").string() +
                                        " --sensor " + kSensor + " --units pF -o " + (d / "u.h5").string());
  EXPECT_EQ(units.code, 1);
  EXPECT_NE(units.err.find("--units does not apply with --layout"), std::string::npos) << units.err;
  write(d / "n.toml", "delimiter = \"semicolon\"\ndecimal = \"comma\"\nnormalised = true\nignore = [\"state\"]\n"
                      "[time]\ncolumn = \"ms\"\nscale_s = 1e-3\n[[plane]]\nname = \"P1\"\ncolumns = \"P1_{a}_{b}\"\n"
                      "[[plane]]\nname = \"P2\"\ncolumns = \"P2_{a}_{b}\"\n");
  const auto norm = ect::test::run_ect("import " + (d / "x.csv").string() + " --layout " + (d / "n.toml").string() +
                                       " --sensor " + kSensor + " -o " + (d / "n.h5").string());
  EXPECT_EQ(norm.code, 1);
  EXPECT_NE(norm.err.find("--normalised-with"), std::string::npos) << norm.err;
  EXPECT_FALSE(fs::exists(d / "n.h5"));
  // Without --layout and --units: a parse error, as before.
  EXPECT_EQ(ect::test::run_ect("import " + (d / "x.csv").string() + " --sensor " + kSensor + " -o " +
                               (d / "v.h5").string())
                .code,
            2);
}
