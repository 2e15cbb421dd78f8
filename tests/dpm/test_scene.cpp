// DPM scenes (ect/sim/dpm/scene.hpp): preset numbers (design note 1.9, thesis Tables 4.1/4.2), the
// TOML round trip and hash, bad scene files, the builders and the initial packing.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ect/analysis/fluidization.hpp"
#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/sim/dpm/scene.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
using namespace ect::sim::dpm;
namespace ea = ect::analysis;

namespace {

constexpr std::array<ScenePreset, 5> kPresets{ScenePreset::kThesis, ScenePreset::kSlab, ScenePreset::kBox3d,
                                              ScenePreset::kCyl, ScenePreset::kCi};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ect::Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// The ci preset's file with one line replaced (or a line added to a table).
std::string ci_text() { return scene_to_toml(preset_scene(ScenePreset::kCi, 8)); }
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The cross-section of the bed [m^2].
double bed_area(const DpmScene& s) {
  if (s.cylinder_diameter_m > 0) return std::numbers::pi / 4 * s.cylinder_diameter_m * s.cylinder_diameter_m;
  return (s.hi_m[0] - s.lo_m[0]) * (s.hi_m[1] - s.lo_m[1]);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
TEST(UnitScene, PresetInventoryHeightsAndCells) {
  // Design note 1.9: N from the thesis's per-area inventory (2.86e5 on 25 x 25 mm at H0 = 50 mm).
  const DpmScene thesis = preset_scene(ScenePreset::kThesis, 1);
  EXPECT_EQ(thesis.particle_count, 286000);
  EXPECT_DOUBLE_EQ(thesis.packed_height_m, 0.05);
  const double per_volume = 286000.0 / (0.025 * 0.025 * 0.05);
  struct Row {
    ScenePreset preset;
    double note_count;  // design note 1.9 (cyl: rounded to 3 digits there)
    double h0_m;
    std::array<double, 3> extent_m;  // domain at 1 bar
  };
  const std::vector<Row> rows{{ScenePreset::kThesis, 286000, 0.05, {0.025, 0.025, 0.1}},
                              {ScenePreset::kSlab, 28600, 0.05, {0.025, 0.0025, 0.1}},
                              {ScenePreset::kBox3d, 35750, 0.025, {0.0125, 0.0125, 0.05}},
                              {ScenePreset::kCyl, 28100, 0.025, {0.0125, 0.0125, 0.05}},
                              {ScenePreset::kCi, 7150, 0.025, {0.0125, 0.0025, 0.05}}};
  for (const auto& row : rows) {
    const DpmScene s = preset_scene(row.preset, 1);
    SCOPED_TRACE(s.name);
    EXPECT_EQ(s.particle_count, std::llround(per_volume * bed_area(s) * s.packed_height_m));
    EXPECT_NEAR(s.particle_count, row.note_count, 1e-3 * row.note_count);
    EXPECT_DOUBLE_EQ(s.packed_height_m, row.h0_m);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(s.hi_m[a] - s.lo_m[a], row.extent_m[a], 1e-15);
      EXPECT_NEAR((s.hi_m[a] - s.lo_m[a]) / s.cells[a], 1.25e-3, 1e-15) << "axis " << a;  // 1.25 mm cells
    }
    // Aspect ratio 2 (H0 = 2 W), bubbles W/4 at H0/2, window 2.5 d.
    const double width = s.hi_m[0] - s.lo_m[0];
    EXPECT_DOUBLE_EQ(s.packed_height_m, 2 * width);
    EXPECT_DOUBLE_EQ(s.bubble_radius_m, width / 4);
    EXPECT_DOUBLE_EQ(s.bubble_height_m, s.packed_height_m / 2);
    EXPECT_DOUBLE_EQ(s.window_semi_width_m, 2.5 * s.particle_diameter_m);
    // Table 4.1 particles and contacts in every preset.
    EXPECT_EQ(s.particle_diameter_m, 0.5e-3);
    EXPECT_EQ(s.particle_density_kg_m3, 925.0);
    EXPECT_EQ(s.contact.kn_n_m, 200.0);
    EXPECT_EQ(s.contact.en, 0.8);
    EXPECT_EQ(s.contact.et, 0.6);
    EXPECT_EQ(s.contact.mu, 0.1);
    EXPECT_EQ(s.flow_dt_s, 1e-4);
    EXPECT_EQ(s.startup_time_s, row.preset == ScenePreset::kCi ? 0.05 : 0.5);
    EXPECT_EQ(s.porosity_frame_interval_s, 0.01);
    EXPECT_EQ(s.pressure_sample_interval_s, 0.004);
    // Domain 2 H0 below 32 bar, 4 H0 at 32 and 64 bar.
    EXPECT_DOUBLE_EQ(preset_scene(row.preset, 16).hi_m[2], 2 * s.packed_height_m);
    const DpmScene high = preset_scene(row.preset, 32);
    EXPECT_DOUBLE_EQ(high.hi_m[2], 4 * s.packed_height_m);
    EXPECT_NEAR(high.hi_m[2] / high.cells[2], 1.25e-3, 1e-15);
  }
  EXPECT_EQ(preset_scene(ScenePreset::kCyl, 1).particle_count, 28078);  // 28 100 in the note (3 digits)
  EXPECT_TRUE(preset_scene(ScenePreset::kSlab, 1).periodic[1]);
  EXPECT_TRUE(preset_scene(ScenePreset::kCi, 1).periodic[1]);
  EXPECT_FALSE(preset_scene(ScenePreset::kBox3d, 1).periodic[1]);
  EXPECT_EQ(preset_scene(ScenePreset::kThesis, 1).collision_dt_s, 1e-6);
  EXPECT_EQ(preset_scene(ScenePreset::kSlab, 1).collision_steps_per_flow_step(), 50);
  EXPECT_EQ(preset_scene(ScenePreset::kThesis, 1).collision_steps_per_flow_step(), 100);
}

TEST(UnitScene, GasDensityAndTable42Velocities) {
  const DpmScene s8 = preset_scene(ScenePreset::kSlab, 8);
  EXPECT_NEAR(s8.gas_density_kg_m3(), 9.195, 9.195e-3);  // ideal-gas N2, 8 bar, 293.15 K (+-0.1 %)
  EXPECT_EQ(s8.gas_density_kg_m3(), ea::nitrogen(293.15).density(8e5));
  EXPECT_EQ(s8.gas_viscosity_pa_s(), ea::nitrogen(293.15).viscosity_pa_s);
  for (const auto& row : ea::kThesisTable42Dpm) {
    const DpmScene s = preset_scene(ScenePreset::kSlab, row.pressure_bar);
    SCOPED_TRACE(s.name);
    EXPECT_EQ(s.inflow_mode, InflowMode::kExcess);
    EXPECT_EQ(s.minimum_fluidization_velocity_m_s(), row.u_mf_m_s);
    EXPECT_DOUBLE_EQ(s.superficial_velocity_m_s(), row.u_mf_m_s + 0.177);
    // Table 4.2 itself: within 0.001 m/s (4 bar prints 0.253 = 0.077 + 0.176).
    EXPECT_NEAR(s.superficial_velocity_m_s(), row.u_superficial_m_s, 1.0001e-3);
    EXPECT_EQ(gas_options(s).inflow_superficial_m_s, s.superficial_velocity_m_s());
    EXPECT_NE(s.u_mf_source().find("Table 4.2"), std::string::npos);
  }
  // Other pressures: absolute velocity, or excess with a given u_mf.
  SceneOptions o;
  o.pressure_bar = 10;
  o.overrides.velocity_m_s = 0.3;
  const DpmScene abs = make_scene(o);
  EXPECT_EQ(abs.superficial_velocity_m_s(), 0.3);
  EXPECT_FALSE(abs.has_minimum_fluidization_velocity());
  o.overrides.velocity_m_s.reset();
  o.overrides.u_mf_m_s = 0.06;
  const DpmScene exc = make_scene(o);
  EXPECT_DOUBLE_EQ(exc.superficial_velocity_m_s(), 0.06 + 0.177);
  EXPECT_EQ(exc.u_mf_source(), "[gas] u_mf_m_s");
}

TEST(UnitScene, BuildersMapTheSceneOntoTheSolverInputs) {
  const DpmScene slab = preset_scene(ScenePreset::kSlab, 8);
  const DemOptions d = dem_options(slab);
  EXPECT_EQ(d.dt_s, slab.collision_dt_s);
  EXPECT_EQ(d.periodic, (std::array<bool, 3>{false, true, false}));
  EXPECT_EQ(d.planes.size(), 4u);  // x and z faces
  EXPECT_FALSE(d.cylinder.has_value());
  EXPECT_NO_THROW(d.validate());
  const GasOptions g = gas_options(slab);
  EXPECT_EQ(g.cells, slab.cells);
  EXPECT_EQ(g.lower[0], GasBoundary::kWall);
  EXPECT_EQ(g.lower[1], GasBoundary::kPeriodic);
  EXPECT_EQ(g.upper[1], GasBoundary::kPeriodic);
  EXPECT_EQ(g.lower[2], GasBoundary::kInflow);
  EXPECT_EQ(g.upper[2], GasBoundary::kPressure);
  EXPECT_EQ(g.density_kg_m3, slab.gas_density_kg_m3());
  EXPECT_EQ(g.viscosity_pa_s, slab.gas_viscosity_pa_s());
  EXPECT_EQ(g.dt_s, 1e-4);
  EXPECT_EQ(g.convection, GasConvection::kVanLeer);
  EXPECT_NO_THROW(g.validate());
  const MappingGrid m = mapping_grid(slab);
  EXPECT_EQ(m.boundary[1], GridBoundary::kPeriodic);
  EXPECT_EQ(m.boundary[0], GridBoundary::kWall);
  EXPECT_NO_THROW(MappingWindow(m, slab.window_semi_width_m));

  const DemOptions t = dem_options(preset_scene(ScenePreset::kThesis, 1));
  EXPECT_EQ(t.planes.size(), 6u);
  const DemOptions c = dem_options(preset_scene(ScenePreset::kCyl, 1));
  ASSERT_TRUE(c.cylinder.has_value());
  EXPECT_EQ(c.planes.size(), 2u);  // bottom and top; the cylinder is the side wall
  EXPECT_DOUBLE_EQ(c.cylinder->radius_m, 6.25e-3);
  EXPECT_DOUBLE_EQ(c.cylinder->cx_m, 6.25e-3);
  EXPECT_DOUBLE_EQ(c.cylinder->cy_m, 6.25e-3);
  for (ScenePreset p : kPresets) {
    const DpmScene s = preset_scene(p, 64);
    EXPECT_NO_THROW(gas_options(s).validate()) << s.name;
    EXPECT_NO_THROW(MappingWindow(mapping_grid(s), s.window_semi_width_m)) << s.name;
  }
}

// ---------------------------------------------------------------------------------------------
TEST(InvariantScene, TomlRoundTripIsExactForEveryPresetAndPressure) {
  const fs::path dir = ect::test::fresh_output_dir("scene-round-trip");
  for (ScenePreset p : kPresets)
    for (double bar : {1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0}) {
      const DpmScene s = preset_scene(p, bar);
      SCOPED_TRACE(s.name);
      const std::string text = scene_to_toml(s);
      const DpmScene back = scene_from_toml(text, "<round trip>");
      EXPECT_TRUE(back == s);
      EXPECT_EQ(scene_to_toml(back), text);
      EXPECT_EQ(scene_hash(back), scene_hash(s));
    }
  // A scene with every optional part set, through a file.
  SceneOptions o;
  o.preset = ScenePreset::kBox3d;
  o.pressure_bar = 12.5;
  o.overrides.u_mf_m_s = 0.0612345678901;
  o.overrides.excess_velocity_m_s = 0.1234567;
  o.overrides.temperature_k = 300.1;
  o.overrides.seed = 987654321;
  o.overrides.name = "box3d_custom.v2";
  DpmScene s = make_scene(o);
  s.jitter = 0.3;
  s.contact.model = ContactModel::kLammpsHookeHistory;
  s.contact.gamma_n_1_s = 1234.5;
  s.contact.limit_normal_force = true;
  s.integrator = Integrator::kVelocityVerlet;
  s.drag = DragModel::kHklBenyahia;
  s.lo_m = {-0.001, 0.0, 0.0};
  const std::string path = (dir / "scene.toml").string();
  write_scene(s, path);
  EXPECT_FALSE(fs::exists(path + ".tmp-" + std::to_string(::getpid())));
  const DpmScene back = read_scene(path);
  EXPECT_TRUE(back == s);
  EXPECT_EQ(ect::test::read_text(path), scene_to_toml(s));
  // Absolute mode too.
  s.inflow_mode = InflowMode::kAbsolute;
  s.inflow_velocity_m_s = 0.31;
  s.u_mf_m_s.reset();
  EXPECT_TRUE(scene_from_toml(scene_to_toml(s), "<absolute>") == s);
  // Keys left out take DpmScene{}'s value (the thesis scene at 1 bar).
  EXPECT_TRUE(scene_from_toml("", "<empty>") == DpmScene{});
  EXPECT_TRUE(DpmScene{} == preset_scene(ScenePreset::kThesis, 1));
}

TEST(InvariantScene, HashIsStableAndFollowsEveryValue) {
  const DpmScene s = preset_scene(ScenePreset::kSlab, 8);
  const std::string h = scene_hash(s);
  EXPECT_EQ(h.size(), 16u);
  EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(scene_hash(preset_scene(ScenePreset::kSlab, 8)), h);
  EXPECT_EQ(scene_hash(scene_from_toml(scene_to_toml(s), "x")), h);
  // The hash a simulation file stores for its /scene text.
  EXPECT_EQ(ect::io::scene_text_hash(scene_to_toml(s)), h);
  std::vector<DpmScene> changed(8, s);
  changed[0].contact.kn_n_m = 201;
  changed[1].seed = 2;
  changed[2].pressure_bar = 16;
  changed[3].name = "other";
  changed[4].periodic[0] = true;
  changed[5].u_mf_m_s = 0.067;  // same u_sup, but now given explicitly
  changed[6].inflow_mode = InflowMode::kAbsolute;
  changed[7].particle_count += 1;
  for (std::size_t i = 0; i < changed.size(); ++i) {
    EXPECT_FALSE(changed[i] == s) << i;
    EXPECT_NE(scene_hash(changed[i]), h) << i;
  }
  EXPECT_NE(scene_hash(preset_scene(ScenePreset::kCi, 8)), h);
}

TEST(InvariantScene, InitialPackingHasNoOverlapsLeavesTheBubblesEmptyAndFollowsTheSeed) {
  for (ScenePreset p : kPresets) {
    const DpmScene s = preset_scene(p, p == ScenePreset::kSlab ? 64 : 1);
    SCOPED_TRACE(s.name);
    const ParticleStore q = initial_particles(s);
    ASSERT_EQ(q.size(), static_cast<std::size_t>(s.particle_count));
    // Inside the walls or cylinder, no overlaps, dt fine: the DEM accepts it.
    const DemOptions d = dem_options(s);
    EXPECT_NO_THROW(d.validate(q));
    // The two half bubbles hold no part of any particle.
    const double r = 0.5 * s.particle_diameter_m;
    const bool cyl = s.cylinder_diameter_m > 0;
    const double xc = 0.5 * (s.lo_m[0] + s.hi_m[0]), yc = 0.5 * (s.lo_m[1] + s.hi_m[1]);
    const double half = cyl ? 0.5 * s.cylinder_diameter_m : 0.5 * (s.hi_m[0] - s.lo_m[0]);
    const double depth = s.hi_m[1] - s.lo_m[1];
    double top = 0, solids = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      for (double bx : {xc - half, xc + half}) {
        double dy = q.y[i] - yc;
        if (s.periodic[1]) dy -= depth * std::round(dy / depth);
        const double dist = std::sqrt(std::pow(q.x[i] - bx, 2) + dy * dy + std::pow(q.z[i] - s.bubble_height_m, 2));
        ASSERT_GE(dist, s.bubble_radius_m + r) << "particle " << i << " in the bubble at x = " << bx;
      }
      top = std::max(top, q.z[i] + r);
      solids += std::numbers::pi / 6 * std::pow(2 * q.radius[i], 3);
      EXPECT_EQ(q.vx[i], 0.0);
      EXPECT_EQ(q.mass[i], s.particle_mass_kg());
    }
    // The bubbles lie inside the packing, and it is dense: "very little space between the particles"
    // (simple cubic touching: pi/6 = 0.524; the bubbles and the wall gaps take some).
    EXPECT_GT(top, s.bubble_height_m + s.bubble_radius_m + 5 * s.particle_diameter_m);
    EXPECT_GT(solids / (bed_area(s) * top), 0.45);
    EXPECT_LT(top, 1.35 * s.packed_height_m);
  }
}

TEST(UnitScene, LatticeColumnsFillTheWidthAndThePeriodicDepth) {
  auto distinct = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return static_cast<int>(std::unique(v.begin(), v.end()) - v.begin());
  };
  // 25 mm between walls: floor(25 / (0.5 * 1.001)) = 49 columns; the 2.5 mm periodic depth holds
  // 5 touching columns (sheared in z) where a gap would leave 4.
  const ParticleStore slab = initial_particles(preset_scene(ScenePreset::kSlab, 8));
  EXPECT_EQ(distinct(slab.x), 49);
  EXPECT_EQ(distinct(slab.y), 5);
  const ParticleStore box = initial_particles(preset_scene(ScenePreset::kBox3d, 8));
  EXPECT_EQ(distinct(box.x), 24);
  EXPECT_EQ(distinct(box.y), 24);
  // Layers d (1 + gap) apart from the floor: the lowest centres sit at s_z / 2.
  const double lowest = *std::min_element(box.z.begin(), box.z.end());
  EXPECT_DOUBLE_EQ(lowest, 0.5 * 0.5e-3 * 1.001);
}

TEST(InvariantScene, InitialPackingIsDeterministicAndJitterKeepsPairsApart) {
  DpmScene s = preset_scene(ScenePreset::kCi, 8);
  const ParticleStore a = initial_particles(s), b = initial_particles(s);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.z, b.z);
  s.seed = 7;
  EXPECT_EQ(initial_particles(s).x, a.x);  // no jitter: the seed does not matter
  s.jitter = 0.9;
  s.packing_gap = 0.05;
  const ParticleStore j1 = initial_particles(s), j2 = initial_particles(s);
  EXPECT_EQ(j1.x, j2.x);
  EXPECT_EQ(j1.y, j2.y);
  EXPECT_EQ(j1.z, j2.z);
  s.seed = 8;
  EXPECT_NE(initial_particles(s).x, j1.x);
  // Every pair (brute force, minimum image across the periodic y), with and without jitter.
  for (const ParticleStore* q : {&a, &j1}) {
    const double depth = s.hi_m[1] - s.lo_m[1];
    double closest = 1e9;
    for (std::size_t i = 0; i < q->size(); ++i)
      for (std::size_t k = i + 1; k < q->size(); ++k) {
        const double dx = q->x[k] - q->x[i], dz = q->z[k] - q->z[i];
        double dy = q->y[k] - q->y[i];
        dy -= depth * std::round(dy / depth);
        closest = std::min(closest, dx * dx + dy * dy + dz * dz);
      }
    EXPECT_GT(std::sqrt(closest), s.particle_diameter_m);
  }
  EXPECT_NO_THROW(dem_options(s).validate(j1));
}

// ---------------------------------------------------------------------------------------------
TEST(BadInputScene, UnknownKeysNameTheFileTheKeyAndTheAllowedKeys) {
  const std::string top = error_of([] { scene_from_toml("colour = 1\n" + ci_text(), "my.toml"); });
  EXPECT_TRUE(contains(top, "my.toml: unknown key 'colour'")) << top;
  EXPECT_TRUE(contains(top, "allowed at the top level: name, preset, domain, particles, contact, time, gas")) << top;
  const std::string table =
      error_of([] { scene_from_toml(replaced(ci_text(), "\ndiameter_m =", "\ndiameter ="), "my.toml"); });
  EXPECT_TRUE(contains(table, "my.toml: unknown key 'particles.diameter'")) << table;
  EXPECT_TRUE(contains(table, "allowed in [particles]: count, diameter_m, density_kg_m3")) << table;
  const std::string both = error_of(
      [] { scene_from_toml(replaced(ci_text(), "[gas]\n", "[gas]\nsuperficial_velocity_m_s = 0.3\n"), "my.toml"); });
  EXPECT_TRUE(contains(both, "exclude each other")) << both;
}

TEST(BadInputScene, WrongTypesAndSyntaxAreNamed) {
  const std::string s = error_of([] { scene_from_toml(replaced(ci_text(), "count = 7150", "count = \"many\""), "f"); });
  EXPECT_TRUE(contains(s, "f: particles.count must be an integer (got string)")) << s;
  const std::string f = error_of([] { scene_from_toml(replaced(ci_text(), "count = 7150", "count = 7150.0"), "f"); });
  EXPECT_TRUE(contains(f, "particles.count must be an integer")) << f;
  const std::string b = error_of(
      [] { scene_from_toml(replaced(ci_text(), "periodic = [false, true, false]", "periodic = [0, 1, 0]"), "f"); });
  EXPECT_TRUE(contains(b, "domain.periodic must be an array of 3 booleans")) << b;
  const std::string n =
      error_of([] { scene_from_toml(replaced(ci_text(), "cells = [10, 2, 40]", "cells = [10, 2]"), "f"); });
  EXPECT_TRUE(contains(n, "domain.cells must be an array of 3 integers")) << n;
  const std::string e = error_of([] { scene_from_toml(replaced(ci_text(), "drag = \"koch-hill\"", "drag = \"stokes\""), "f"); });
  EXPECT_TRUE(contains(e, "gas.drag = 'stokes' is not one of koch-hill|hkl-benyahia|ergun-wen-yu")) << e;
  const std::string t = error_of([] { scene_from_toml(replaced(ci_text(), "[time]", "time = 3\n[time]"), "f"); });
  EXPECT_FALSE(t.empty());
  const std::string syntax = error_of([] { scene_from_toml("name = \n", "broken.toml"); });
  EXPECT_TRUE(contains(syntax, "broken.toml:1: TOML syntax error")) << syntax;
  const std::string missing = error_of([] { read_scene("/nonexistent/scene.toml"); });
  EXPECT_TRUE(contains(missing, "/nonexistent/scene.toml: cannot open scene file")) << missing;
}

TEST(BadInputScene, ValuesOutsideTheirRangeAreRefusedWithKeyValueAndConstraint) {
  const std::string neg =
      error_of([] { scene_from_toml(replaced(ci_text(), "diameter_m = 0.0005", "diameter_m = -0.0005"), "f"); });
  EXPECT_TRUE(contains(neg, "f: particles.diameter_m = -0.0005 violates finite and > 0")) << neg;
  const std::string nan = error_of([] { scene_from_toml(replaced(ci_text(), "kn_n_m = 200.0", "kn_n_m = nan"), "f"); });
  EXPECT_TRUE(contains(nan, "contact.kn_n_m = nan violates finite and > 0")) << nan;
  const std::string inf =
      error_of([] { scene_from_toml(replaced(ci_text(), "end_s = 0.25", "end_s = inf"), "f"); });
  EXPECT_TRUE(contains(inf, "time.end_s = inf violates finite and > 0")) << inf;
  const std::string ratio = error_of(
      [] { scene_from_toml(replaced(ci_text(), "collision_dt_s = 0.000002", "collision_dt_s = 0.000003"), "f"); });
  EXPECT_TRUE(contains(ratio, "time.flow_dt_s = 0.0001 violates a whole multiple")) << ratio;
  const std::string zper = error_of(
      [] { scene_from_toml(replaced(ci_text(), "periodic = [false, true, false]", "periodic = [false, true, true]"), "f"); });
  EXPECT_TRUE(contains(zper, "domain.periodic[z]")) << zper;
  const std::string en = error_of([] { scene_from_toml(replaced(ci_text(), "en = 0.8", "en = 1.2"), "f"); });
  EXPECT_TRUE(contains(en, "contact.en = 1.2 violates 0 < en <= 1")) << en;
  // Excess mode at a pressure without a Table 4.2 u_mf.
  const std::string p10 = error_of([] { preset_scene(ScenePreset::kSlab, 10); });
  EXPECT_TRUE(contains(p10, "gas.pressure_bar = 10 violates one of the thesis Table 4.2 pressures")) << p10;
  EXPECT_TRUE(contains(p10, "u_mf_m_s")) << p10;
  SceneOptions both;
  both.overrides.excess_velocity_m_s = 0.1;
  both.overrides.velocity_m_s = 0.3;
  EXPECT_TRUE(contains(error_of([&] { make_scene(both); }), "exclude each other"));
  EXPECT_TRUE(contains(error_of([] { preset_scene(ScenePreset::kCi, -1); }), "pressure_bar = -1"));
  // The name goes into files unquoted-safe.
  DpmScene s = preset_scene(ScenePreset::kCi, 1);
  s.name = "a \"b\"";
  EXPECT_TRUE(contains(error_of([&] { scene_to_toml(s); }), "name = 'a \"b\"' violates")) ;
}

TEST(BadInputScene, CollisionStepTooLongIsRefusedByTheDem) {
  // The scene itself accepts 1e-5 s (a whole tenth of the flow step); the DEM's contact-time
  // check (dt <= 0.1 t_c, t_c = 3.9e-5 s) refuses it.
  DpmScene s = preset_scene(ScenePreset::kCi, 8);
  s.collision_dt_s = 1e-5;
  ASSERT_NO_THROW(s.validate());
  const ParticleStore q = initial_particles(s);
  const std::string e = error_of([&] { dem_options(s).validate(q); });
  EXPECT_TRUE(contains(e, "dt_s = 1e-05 violates dt_s <= max_dt_over_contact_time * t_c")) << e;
}

TEST(BadInputScene, ParticlesThatDoNotFitTheDomainAreRefused) {
  DpmScene s = preset_scene(ScenePreset::kCi, 8);
  s.particle_count = 20000;  // the 12.5 x 2.5 x 50 mm box holds about 12 000 in the lattice
  ASSERT_NO_THROW(s.validate());
  const std::string e = error_of([&] { initial_particles(s); });
  EXPECT_TRUE(contains(e, "particles.count = 20000 violates fits in the domain")) << e;
  EXPECT_TRUE(contains(e, "below domain.hi_m[z] = 0.05 m")) << e;
  DpmScene wide = preset_scene(ScenePreset::kBox3d, 8);
  wide.particle_diameter_m = 0.02;  // wider than the box
  wide.window_semi_width_m = 0.05;
  const std::string w = error_of([&] { initial_particles(wide); });
  EXPECT_FALSE(w.empty());
}

TEST(InvariantScene, BuildersWorkTogetherOnTheCiScene) {
  // The pieces the coupled loop will join: the DEM takes the packing and moves it gently under
  // gravity (gaps close, no overlap blows up), the window maps it onto the gas grid conserving the
  // solids volume, and the gas solver takes the porosity and the inflow and stays divergence-free.
  const DpmScene s = preset_scene(ScenePreset::kCi, 8);
  const ParticleStore q = initial_particles(s);
  DemSystem dem(dem_options(s), q);
  const long steps = 100;
  const DemSummary run = dem.run(steps);
  EXPECT_LT(run.max_overlap_fraction, 0.01);
  // At most free fall for the whole time (the floor and the contacts only take energy away).
  const double v_free = 9.81 * steps * s.collision_dt_s;
  EXPECT_LT(dem.kinetic_energy(), 0.5 * q.size() * s.particle_mass_kg() * v_free * v_free * 1.01);
  EXPECT_GT(dem.kinetic_energy(), 0.0);

  const MappingWindow window(mapping_grid(s), s.window_semi_width_m);
  std::vector<double> volume(q.size(), std::numbers::pi / 6 * std::pow(s.particle_diameter_m, 3));
  const std::vector<double> phi = window.solids_fraction(q.x, q.y, q.z, volume);
  double mapped = 0, max_phi = 0;
  for (double f : phi) {
    mapped += f * window.grid().cell_volume();
    max_phi = std::max(max_phi, f);
  }
  EXPECT_NEAR(mapped, volume[0] * q.size(), 1e-12 * volume[0] * q.size());
  EXPECT_LT(max_phi, 0.65);

  GasSolver gas(gas_options(s));
  std::vector<double> eps(phi.size());
  for (std::size_t c = 0; c < phi.size(); ++c) eps[c] = 1.0 - phi[c];
  gas.set_porosity(eps);
  gas.advance(1);
  EXPECT_LT(gas.summary().max_divergence_per_s * 1.25e-3 / s.superficial_velocity_m_s(), 1e-9);
}
