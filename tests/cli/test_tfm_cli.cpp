// `ect tfm scene|run|verify` = library: the scene file equals the library's preset, a run writes the
// file the library writes (the same porosity frames), and bad scenes fail with one line on stderr.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/tfm/run.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
using namespace ect::sim::tfm;

namespace {
std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }
}  // namespace

TEST(CliTfm, SceneAndRunEqualTheLibrary) {
  const fs::path dir = ect::test::fresh_output_dir("cli-tfm-run");
  const std::string scene = (dir / "ci.toml").string(), out = (dir / "ci.h5").string();
  auto r = ect::test::run_ect("tfm scene --preset ci --pressure-bar 8 --end-time 0.03 -o " + scene + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  TfmSceneOptions so;
  so.preset = TfmPreset::kCi;
  so.pressure_bar = 8;
  so.end_s = 0.03;
  const TfmScene lib = make_tfm_scene(so);
  EXPECT_EQ(ect::test::read_text(scene), tfm_scene_to_toml(lib));
  EXPECT_EQ(nlohmann::json::parse(r.out)["scene_hash"].get<std::string>(), tfm_scene_hash(lib));
  r = ect::test::run_ect("tfm run " + scene + " -o " + out + " --threads 1 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["model"], "tfm");
  EXPECT_LT(j["accuracy"]["solids_volume_relative_error"].get<double>(), 1e-12);
  TfmRunOptions o;
  o.output_path = (dir / "lib.h5").string();
  o.threads = 1;
  run_tfm(lib, o);
  const auto a = ect::io::read_simulation_file(out), b = ect::io::read_simulation_file(o.output_path);
  EXPECT_EQ(a.porosity, b.porosity);
  EXPECT_EQ(a.p_bottom_pa, b.p_bottom_pa);
  EXPECT_EQ(a.header.scene_hash, b.header.scene_hash);
}

TEST(CliTfm, BadSceneFailsWithOneLineAndNoOutput) {
  const fs::path dir = ect::test::fresh_output_dir("cli-tfm-bad");
  const std::string scene = (dir / "bad.toml").string(), out = (dir / "out.h5").string();
  {
    std::ofstream f(scene);
    f << "name = \"bad\"\n[particles]\nrestitution = 1.5\n";
  }
  const auto r = ect::test::run_ect("tfm run " + scene + " -o " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("particles.restitution = 1.5"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  const auto u = ect::test::run_ect("tfm scene --preset nope -o " + (dir / "x.toml").string());
  EXPECT_NE(u.code, 0);
}
