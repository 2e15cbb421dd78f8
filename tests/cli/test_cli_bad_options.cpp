// Bad option values are refused before anything is computed or written.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/support.hpp"

namespace fs = std::filesystem;

TEST(CliBadOptions, SensitivityCheckPixelIsParsedBeforeWriting) {
  const fs::path dir = fs::temp_directory_path() / ("ect-cli-bad-options-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "S.h5").string();
  const auto r = ect::test::run_ect("sensitivity " + std::string(ECT_SOURCE_DIR) +
                                    "/sensors/pvc300-12e.toml --spacing-mm 6 --check a:b -o " + out);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("--check = 'a:b' violates ROW:COL with two integers"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("stoi"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "written before the option was checked";
  std::error_code ec;
  fs::remove_all(dir, ec);
}

// A spacing that would need terabytes is refused at once (before the mesh is allocated),
// naming the field, the estimated memory and the bound.
TEST(CliBadOptions, SensitivityMeshTooFineIsRefusedWithTheMemoryItWouldNeed) {
  const fs::path dir = fs::temp_directory_path() / ("ect-cli-bad-options-mesh-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "S.h5").string();
  const auto r = ect::test::run_ect("sensitivity " + std::string(ECT_SOURCE_DIR) +
                                    "/sensors/pvc300-12e.toml --spacing-mm 0.001 -o " + out);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("spacing_m = 1e-06 m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("max_cells = 5000000"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("estimated memory"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bound"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  std::error_code ec;
  fs::remove_all(dir, ec);
}

// The bundled 8-electrode sensor (50 mm pipe radius) cannot hold the default 55 mm bubbles:
// the refusal names the field; --max-bubble-radius-mm makes the run.
TEST(CliBadOptions, SynthOnTheEightElectrodeSensorTakesABubbleRadius) {
  const fs::path dir = fs::temp_directory_path() / ("ect-cli-bad-options-synth-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string common = "synth --sensor " + std::string(ECT_SOURCE_DIR) +
                             "/sensors/lab100-8e-guarded.toml --spacing-mm 6 --shapes 2 --packed-start 0.5 "
                             "--ramp 0.2 --bubbling 1 --packed-end 0.5 --jump-time 1 ";
  const auto bad = ect::test::run_ect(common + "-o " + (dir / "bad").string());
  EXPECT_EQ(bad.code, 1) << bad.err;
  EXPECT_NE(bad.err.find("max_bubble_radius_m"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "run.h5"));
  const auto ok = ect::test::run_ect(common + "--min-bubble-radius-mm 15 --max-bubble-radius-mm 30 -o " +
                                     (dir / "ok").string());
  EXPECT_EQ(ok.code, 0) << ok.err;
  for (const char* f : {"run.h5", "empty.h5", "full.h5", "truth.json"}) EXPECT_TRUE(fs::exists(dir / "ok" / f)) << f;
  std::error_code ec;
  fs::remove_all(dir, ec);
}
