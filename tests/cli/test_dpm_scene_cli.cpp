// `ect dpm scene` = library: the file it writes reads back equal to the library's preset, overrides
// reach the scene, and bad requests fail with one line on stderr, leaving the input untouched.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/sim/dpm/scene.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
using namespace ect::sim::dpm;

namespace {

ect::test::CommandResult run_scene(const std::string& args) { return ect::test::run_ect("dpm scene " + args); }

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(CliDpmScene, WritesThePresetOfTheLibrary) {
  const fs::path dir = ect::test::fresh_output_dir("cli-dpm-scene");
  for (const auto& [preset, name] : kScenePresetNames) {
    for (double bar : {1.0, 8.0, 64.0}) {
      const std::string out = (dir / (std::string(name) + ".toml")).string();
      const auto r = run_scene("--preset " + std::string(name) + " --pressure-bar " + std::to_string(bar) + " -o " + out);
      ASSERT_EQ(r.code, 0) << r.err;
      const DpmScene lib = preset_scene(preset, bar);
      EXPECT_TRUE(read_scene(out) == lib) << name << " " << bar;
      EXPECT_EQ(ect::test::read_text(out), scene_to_toml(lib));
      EXPECT_NE(r.out.find(scene_hash(lib)), std::string::npos) << r.out;
    }
  }
}

TEST(CliDpmScene, OverridesAndJson) {
  const fs::path dir = ect::test::fresh_output_dir("cli-dpm-scene-overrides");
  const std::string out = (dir / "s.toml").string();
  const auto r = run_scene("--preset ci --pressure-bar 10 --velocity 0.3 --seed 5 --end-time 0.5 --name trial -o " +
                           out + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  SceneOptions o;
  o.preset = ScenePreset::kCi;
  o.pressure_bar = 10;
  o.overrides.velocity_m_s = 0.3;
  o.overrides.seed = 5;
  o.overrides.end_time_s = 0.5;
  o.overrides.name = "trial";
  const DpmScene lib = make_scene(o);
  EXPECT_TRUE(read_scene(out) == lib);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scene_hash"].get<std::string>(), scene_hash(lib));
  EXPECT_EQ(j["superficial_velocity_m_s"].get<double>(), 0.3);
  EXPECT_EQ(j["inflow_mode"].get<std::string>(), "absolute");
  EXPECT_EQ(j["particles"].get<long>(), lib.particle_count);
  // From a file: the pressure changes, the rest of the file is kept.
  const std::string out2 = (dir / "s2.toml").string();
  const auto f = run_scene("--from " + out + " --pressure-bar 16 -o " + out2);
  ASSERT_EQ(f.code, 0) << f.err;
  DpmScene expected = lib;
  expected.pressure_bar = 16;
  EXPECT_TRUE(read_scene(out2) == expected);
}

TEST(CliDpmScene, BadRequestsFailWithOneLineAndKeepTheInput) {
  const fs::path dir = ect::test::fresh_output_dir("cli-dpm-scene-bad");
  const std::string out = (dir / "s.toml").string();
  // Excess mode at a pressure without a Table 4.2 u_mf.
  const auto p = run_scene("--preset slab --pressure-bar 10 -o " + out);
  EXPECT_EQ(p.code, 1);
  EXPECT_NE(p.err.find("u_mf_m_s"), std::string::npos) << p.err;
  EXPECT_EQ(lines(p.err), 1u) << p.err;
  EXPECT_FALSE(fs::exists(out));
  const auto u = run_scene("--preset bogus -o " + out);
  EXPECT_EQ(u.code, 2);  // a usage error: not one of the preset names
  EXPECT_NE(u.err.find("--preset 'bogus' is not one of thesis|slab|box3d|cyl|ci"), std::string::npos) << u.err;
  const auto seed = run_scene("--preset ci --seed abc -o " + out);
  EXPECT_EQ(seed.code, 1);
  EXPECT_NE(seed.err.find("seed = 'abc' is not an integer"), std::string::npos) << seed.err;
  EXPECT_FALSE(fs::exists(out));
  // The input is never the output.
  ASSERT_EQ(run_scene("--preset ci -o " + out).code, 0);
  const std::string before = ect::test::read_text(out);
  const auto same = run_scene("--from " + out + " --velocity 0.4 -o " + out);
  EXPECT_EQ(same.code, 1);
  EXPECT_NE(same.err.find("inputs are never overwritten"), std::string::npos) << same.err;
  EXPECT_EQ(ect::test::read_text(out), before);
  const auto both = run_scene("--from " + out + " --preset slab -o " + (dir / "t.toml").string());
  EXPECT_EQ(both.code, 1);
  EXPECT_NE(both.err.find("exclude each other"), std::string::npos) << both.err;
}
