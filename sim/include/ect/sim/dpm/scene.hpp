#pragma once
// DPM scenes: everything one coupled CFD-DEM run needs (domain, particles, contacts, gas, inflow,
// times), the presets of `ect dpm scene` (design note 1.9), their TOML files, and the builders that
// turn a scene into the solver inputs (DemOptions, GasOptions, MappingGrid, the initial particles).
//
// Gas (design note "decisions"): constant density at the operating pressure, ideal gas
//   rho_g = P M / (R T)   (analysis::Gas::density; nitrogen, M = 28.0134 g/mol),
//   mu_g from Sutherland's law at T (analysis::nitrogen(T)), pressure-independent.
//   Both are derived from [gas] pressure_bar and temperature_k, never stored.
// Inflow (thesis 4.3, Table 4.2): either the superficial velocity itself (InflowMode::kAbsolute) or
//   an excess over u_mf (kExcess; the thesis keeps u_sup - u_mf = 0.177 m/s at every pressure):
//   u_sup = u_mf + excess, with u_mf the file's [gas] u_mf_m_s if given, else Table 4.2 at the seven
//   thesis pressures 1, 2, 4, 8, 16, 32, 64 bar (analysis::kThesisTable42Dpm). Any other pressure in
//   excess mode needs u_mf_m_s (validate() says so). Table 4.2 prints u_sup = 0.253 m/s at 4 bar,
//   0.001 below u_mf + 0.177 = 0.254: excess mode gives 0.254.
// Initial state (thesis 2.2.4, design note 1.7): a simple cubic lattice of spacing at least
//   d (1 + packing_gap) ("very little space between the particles"), filled layer by layer from the
//   bottom up to particle_count, leaving out two half bubbles (spheres of bubble_radius_m centred on
//   the two x side walls, or on the cylinder wall at +-x, at z = bubble_height_m; defaults W/4 and
//   H0/2, our choice: the thesis's Fig. 2.4 is not in the transcript). A walled axis of length L holds
//   n = floor(L / (d (1 + gap))) columns at spacing L / n. A periodic axis that holds one column more
//   when touching (the 2.5 mm = 5 d slab depth) gets that column, at spacing L / n ~ d, and each
//   column j along it is raised by j s_z / n (a sheared lattice): neighbours across that axis are
//   then sqrt(d^2 + (s_z / n)^2) apart, so nothing overlaps. Optional jitter moves each particle by
//   up to jitter * (free space) / 2 per axis (uniform, mt19937_64 seeded with `seed`), which keeps
//   every pair apart. H0 (packed_height_m) is the nominal packed height at eps ~ 0.4 (aspect ratio
//   2, thesis 2.2.4): the thesis's 2.86e5 particles fill a cubic lattice (eps = 0.48) to ~1.2 H0.
// TOML (docs/dpm.md "Scenes and presets"): tables [domain], [particles], [contact], [time], [gas];
//   a missing key takes DpmScene{}'s value (the thesis scene at 1 bar); unknown keys and wrong types
//   are errors naming the file, the key and the allowed keys. scene_to_toml() is canonical (fixed
//   key order, shortest round-trip numbers), so write -> read -> write gives identical text.
// scene_hash(): io::scene_text_hash (FNV-1a 64, 16 hex digits) of scene_to_toml(), the text a
//   simulation file stores in /scene, so the scene's hash and the file's scene_hash are the same.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"
#include "ect/sim/dpm/dem.hpp"
#include "ect/sim/dpm/drag.hpp"
#include "ect/sim/dpm/gas.hpp"
#include "ect/sim/dpm/mapping.hpp"

namespace ect::sim::dpm {

// Presets (design note 1.9). thesis: Table 4.1 (25 x 25 x 100 mm, 286 000 particles); slab: the
// thesis width and per-area inventory in a 2.5 mm periodic depth; box3d: half width, H0 = 25 mm;
// cyl: a D = 12.5 mm cylinder, H0 = 25 mm; ci: small periodic slab for CI (no trends).
enum class ScenePreset { kThesis, kSlab, kBox3d, kCyl, kCi };
inline constexpr std::array<std::pair<ScenePreset, std::string_view>, 5> kScenePresetNames{{
    {ScenePreset::kThesis, "thesis"},
    {ScenePreset::kSlab, "slab"},
    {ScenePreset::kBox3d, "box3d"},
    {ScenePreset::kCyl, "cyl"},
    {ScenePreset::kCi, "ci"},
}};
inline std::string to_string(ScenePreset p) { return enum_to_string(kScenePresetNames, p); }
inline ScenePreset scene_preset_from_string(std::string_view s) {
  return enum_from_string(kScenePresetNames, s, "preset");
}

// kExcess: inflow_velocity_m_s is u_sup - u_mf; kAbsolute: it is u_sup itself.
enum class InflowMode { kExcess, kAbsolute };
inline constexpr std::array<std::pair<InflowMode, std::string_view>, 2> kInflowModeNames{{
    {InflowMode::kExcess, "excess"},
    {InflowMode::kAbsolute, "absolute"},
}};
inline std::string to_string(InflowMode m) { return enum_to_string(kInflowModeNames, m); }
inline InflowMode inflow_mode_from_string(std::string_view s) {
  return enum_from_string(kInflowModeNames, s, "inflow mode");
}

inline constexpr double kThesisExcessVelocity = 0.177;  // u_sup - u_mf of thesis Table 4.2 [m/s]
inline constexpr std::int64_t kDefaultSceneSeed = 1;
inline constexpr const char* kCustomScene = "custom";  // DpmScene::preset of a scene not made by a preset

// The defaults are the thesis scene (Tables 4.1/4.2) at 1 bar.
struct DpmScene {
  std::string name = "thesis-1bar";  // letters, digits, '.', '_', '-'
  std::string preset = "thesis";     // preset it was made from (kScenePresetNames) or "custom"

  // [domain]: box [lo, hi], gas and mapping cells per axis, periodic axes (walls otherwise; z never
  // periodic: inflow at the bottom, pressure at the top), optional z-axis cylinder wall for the
  // particles centred in the x-y box (gas and mapping grid stay the box).
  std::array<double, 3> lo_m{0.0, 0.0, 0.0};
  std::array<double, 3> hi_m{0.025, 0.025, 0.1};
  std::array<int, 3> cells{20, 20, 80};
  std::array<bool, 3> periodic{false, false, false};
  double cylinder_diameter_m = 0.0;      // 0 = no cylinder
  double window_semi_width_m = 1.25e-3;  // mapping window n of eq. 2.28 (thesis: 2.5 d_p)

  // [particles]
  std::int64_t particle_count = 286000;
  double particle_diameter_m = 0.5e-3;
  double particle_density_kg_m3 = 925.0;
  double packed_height_m = 0.05;     // H0, nominal packed height (aspect ratio 2: H0 = 2 W)
  double bubble_radius_m = 6.25e-3;  // initial half bubbles (W/4); 0 = none
  double bubble_height_m = 0.025;    // their centre height (H0/2) [m]
  double packing_gap = 1e-3;         // lattice spacing >= d (1 + gap), gap relative to d, in (0, 1]
  double jitter = 0.0;               // random displacement, fraction of half the free space, [0, 1]
  std::int64_t seed = kDefaultSceneSeed;

  // [contact] and [time]
  ContactOptions contact;  // thesis Table 4.1 defaults: kn 200 N/m, en 0.8, et 0.6, mu 0.1
  Integrator integrator = Integrator::kEuler;
  double collision_dt_s = 1e-6;  // thesis dt_coll; flow_dt_s must be a whole multiple of it
  double flow_dt_s = 1e-4;       // thesis Table 4.1
  double end_time_s = 10.0;
  double startup_time_s = 0.5;              // analysis starts after it (thesis 2.2.4)
  double porosity_frame_interval_s = 0.01;  // 100 Hz, the ECT frame rate
  double pressure_sample_interval_s = 0.004;
  double snapshot_interval_s = 0.1;         // particle snapshots

  // [gas]
  double pressure_bar = 1.0;  // operating (absolute) pressure [bar] (1 bar = 1e5 Pa)
  double temperature_k = 293.15;
  DragModel drag = DragModel::kKochHill;
  GasConvection convection = GasConvection::kVanLeer;  // docs/dpm.md section 6: central oscillates
  InflowMode inflow_mode = InflowMode::kExcess;
  double inflow_velocity_m_s = kThesisExcessVelocity;  // excess over u_mf, or u_sup (inflow_mode)
  std::optional<double> u_mf_m_s;  // unset: thesis Table 4.2 at pressure_pa (excess mode)

  // Derived values.
  double pressure_pa() const { return pressure_bar * 1e5; }
  double gas_density_kg_m3() const;   // ideal-gas nitrogen at pressure_pa, temperature_k
  double gas_viscosity_pa_s() const;  // Sutherland nitrogen at temperature_k
  // u_mf used in excess mode (and reported in absolute mode if known); throws OptionError if
  // neither u_mf_m_s nor a Table 4.2 pressure gives one.
  double minimum_fluidization_velocity_m_s() const;
  bool has_minimum_fluidization_velocity() const;
  std::string u_mf_source() const;  // "[gas] u_mf_m_s", "thesis Table 4.2 at 8 bar" or "none"
  double superficial_velocity_m_s() const;  // u_sup at the inflow (eps u)
  double particle_mass_kg() const;
  // Steps of the Table 2.2 loop: collision steps per flow step (a whole number after validate()).
  long collision_steps_per_flow_step() const;

  // Every value: the message names the key as in the file (e.g. particles.diameter_m), its value
  // and the constraint; `where` (default "dpm scene '<name>'") prefixes it.
  void validate(const std::string& where = "") const;
};
bool operator==(const DpmScene& a, const DpmScene& b);
inline bool operator!=(const DpmScene& a, const DpmScene& b) { return !(a == b); }

// Thesis Table 4.2 u_mf at this pressure (one of the seven thesis pressures, 1e-9 relative), if any.
std::optional<double> thesis_table42_u_mf(double pressure_bar);

// The preset at an absolute pressure [bar], excess velocity 0.177 m/s over Table 4.2's u_mf
// (validated: other pressures need u_mf_m_s, so use SceneOptions / make_scene for them).
// Domain height 2 H0 below 32 bar and 4 H0 at >= 32 bar (design note 1.7, our choice).
DpmScene preset_scene(ScenePreset preset, double pressure_bar);

// Changes on top of a preset or a scene file (unset = keep). excess_velocity_m_s and velocity_m_s
// exclude each other.
struct SceneOverrides {
  std::optional<double> excess_velocity_m_s;  // switches to InflowMode::kExcess
  std::optional<double> velocity_m_s;         // switches to InflowMode::kAbsolute (u_sup)
  std::optional<double> u_mf_m_s;
  std::optional<double> temperature_k;
  std::optional<double> end_time_s;
  std::optional<double> collision_dt_s;
  std::optional<std::int64_t> seed;
  std::optional<std::string> name;
};
// Applies the overrides (DpmScene::preset keeps naming the preset the scene was made from).
// Does not validate.
void apply_overrides(DpmScene& scene, const SceneOverrides& overrides);

// What `ect dpm scene` makes: a preset at a pressure, plus overrides; validated.
struct SceneOptions {
  ScenePreset preset = ScenePreset::kSlab;
  double pressure_bar = 1.0;
  SceneOverrides overrides;
};
DpmScene make_scene(const SceneOptions& options);

// TOML. scene_from_toml validates; `source` names the text in messages (a path or "<string>").
DpmScene scene_from_toml(const std::string& text, const std::string& source);
DpmScene read_scene(const std::string& path);
std::string scene_to_toml(const DpmScene& scene);  // validates first
// Writes `path` through "<path>.tmp-<pid>" and a rename.
void write_scene(const DpmScene& scene, const std::string& path);
std::string scene_hash(const DpmScene& scene);

// Builders (the scene is validated first).
// DEM: contact, integrator, collision dt, box = domain, periodic axes; plane walls on the faces of
// the non-periodic axes (add_box_walls), except on x and y when a cylinder is set (the cylinder
// is the side wall then; top and bottom stay planes).
DemOptions dem_options(const DpmScene& scene);
// Gas: cells and box of the domain; bottom inflow (u_sup), top pressure (gauge 0), x/y walls or
// periodic; derived density and viscosity, flow dt, convection. A cylinder is not masked in the
// gas grid (not built in the solver; docs/dpm.md).
GasOptions gas_options(const DpmScene& scene);
// Mapping grid = gas grid, walls (mirrored window) or periodic per axis; z walls.
MappingGrid mapping_grid(const DpmScene& scene);
// The initial packing described above; particles at rest, id = index. Throws OptionError naming
// particles.count when the lattice does not hold them below the top of the domain.
ParticleStore initial_particles(const DpmScene& scene);

}  // namespace ect::sim::dpm
