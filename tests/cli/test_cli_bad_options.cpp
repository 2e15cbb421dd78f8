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
