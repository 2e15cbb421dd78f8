// TFM scenes (ect/sim/tfm/scene.hpp): presets, TOML round trip, unknown keys, builders.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ect/core/error.hpp"
#include "ect/sim/tfm/scene.hpp"

using namespace ect::sim::tfm;

TEST(UnitTfmScene, PresetsCarryTheThesisValues) {
  const TfmScene t = make_tfm_scene({});
  EXPECT_EQ(t.name, "table5.4-1bar");
  EXPECT_EQ(t.cells, (std::array<int, 3>{20, 1, 80}));
  EXPECT_DOUBLE_EQ(t.dt_s, 2e-5);
  EXPECT_DOUBLE_EQ(t.end_s, 12.0);
  EXPECT_NEAR(t.superficial_velocity_m_s(), 0.265, 1e-12);  // Table 5.2 at 1 bar
  TfmSceneOptions o;
  o.pressure_bar = 64.0;
  const TfmScene t64 = make_tfm_scene(o);
  EXPECT_NEAR(t64.superficial_velocity_m_s(), 0.210, 1e-12);  // Table 5.2 at 64 bar
  EXPECT_EQ(t64.cells[2], 160);                                // extended domain at >= 32 bar
  o.preset = TfmPreset::kRig30;
  o.pressure_bar = 16.0;
  const TfmScene rig = make_tfm_scene(o);
  EXPECT_NEAR(rig.superficial_velocity_m_s(), 0.41, 1e-12);  // Table 6.1: u_mf 0.11 + 0.30
  EXPECT_EQ(rig.shape, TfmShape::kCylinder);
  o.preset = TfmPreset::kFluidisedBed;
  o.pressure_bar = 1.0;
  const TfmScene fb = make_tfm_scene(o);
  EXPECT_FALSE(fb.excess_mode);
  EXPECT_DOUBLE_EQ(fb.superficial_velocity_m_s(), 0.25);
  EXPECT_NEAR(fb.gas_density_kg_m3(), 1e5 * 0.0289 / (8.314462618 * 300.0), 1e-9);
}

TEST(KnownAnswerTfmScene, ClosureMinimumFluidisationVelocity) {
  // Design note 2.8.6: Koch-Hill at eps_s 0.6, N2 (mu 1.747e-5 Pa s): 0.0745 m/s at 1 bar, 0.0357 at 64 bar.
  EXPECT_NEAR(tfm_closure_u_mf(TfmDrag::kKochHill, 0.6, 0.5e-3, 925.0, 1.149, 1.747e-5), 0.0745, 5e-4);
  EXPECT_NEAR(tfm_closure_u_mf(TfmDrag::kKochHill, 0.6, 0.5e-3, 925.0, 64 * 1.149, 1.747e-5), 0.0357, 5e-4);
}

TEST(InvariantTfmScene, TomlRoundTripIsIdentical) {
  for (TfmPreset p : {TfmPreset::kTable54, TfmPreset::kRig30, TfmPreset::kFluidisedBed, TfmPreset::kCi}) {
    TfmSceneOptions o;
    o.preset = p;
    o.pressure_bar = p == TfmPreset::kRig30 ? 8.0 : 2.0;
    const TfmScene s = make_tfm_scene(o);
    const std::string text = tfm_scene_to_toml(s);
    const TfmScene back = tfm_scene_from_toml(text, "<string>");
    EXPECT_EQ(tfm_scene_to_toml(back), text) << to_string(p);
    EXPECT_EQ(tfm_scene_hash(back), tfm_scene_hash(s));
  }
}

TEST(BadInputTfmScene, UnknownKeysAndBadValuesNameTheKey) {
  const std::string base = tfm_scene_to_toml(make_tfm_scene({}));
  auto fails_with = [&](const std::string& text, const std::string& what) {
    try {
      tfm_scene_from_toml(text, "s.toml");
      ADD_FAILURE() << "accepted: " << what;
    } catch (const ect::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  fails_with(base + "\n[extra]\nx = 1\n", "unknown key 'extra'");
  std::string t = base;
  t.replace(t.find("restitution = 0.8"), 17, "restitution = 1.8");
  fails_with(t, "particles.restitution = 1.8");
  t = base;
  t.replace(t.find("drag = \"koch-hill\""), 18, "drag = \"stokes\"");
  fails_with(t, "closures.drag");
  t = base;
  t.replace(t.find("[time]"), 6, "[time]\nspeed = 2");
  fails_with(t, "unknown key 'time.speed'");
  fails_with("name = \"x\"\n[domain]\ncells = [20, 1, 1]\n", "domain.cells.z = 1");
}

TEST(UnitTfmScene, BuildersMakeMaskTracersAndInitialBed) {
  TfmSceneOptions o;
  o.preset = TfmPreset::kTable54;
  const TfmScene s = make_tfm_scene(o);
  const auto tr = initial_tracers(s);
  // 5 x 5 per filled cell: 40 rows below H0 = 0.05 m minus the two half bubbles.
  EXPECT_GT(tr[0].size(), 0u);
  EXPECT_EQ(tr[0].size() % 25, 0u);
  EXPECT_LE(tr[0].size(), 20000u);
  TfmSceneOptions r;
  r.preset = TfmPreset::kRig30;
  const TfmOptions ro = tfm_options(make_tfm_scene(r), 1);
  long inside = 0;
  for (auto m : ro.mask) inside += m;
  // 30 x 30 cells of 10 mm: the circle of 15 cells radius holds about pi 15^2 = 707 columns.
  EXPECT_NEAR(static_cast<double>(inside) / 120.0, 3.14159 * 225.0, 20.0);
}
