#include "ect/sim/dpm/scene.hpp"

#include "ect/io/simulation_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <toml++/toml.h>
#include <vector>

#include "ect/analysis/fluidization.hpp"
#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "../scene_toml.hpp"

namespace ect::sim::dpm {
namespace {

using scene_toml::num;
using scene_toml::short_num;
using scene_toml::fmt;
using scene_toml::TableReader;
using scene_toml::triple_text;
using scene_toml::quoted;

constexpr double kCell = 1.25e-3;             // cell size of every preset (thesis Table 4.1: 25 mm / 20)
constexpr double kThesisWidth = 0.025;        // W of Table 4.1 [m]
constexpr double kThesisPacked = 0.05;        // H0 = 2 W [m]
constexpr double kThesisCount = 286000.0;     // Table 4.1
constexpr double kScaledCollisionDt = 2e-6;   // t_c / 19.4: 50 collision steps per flow step
constexpr const char* kAxes = "xyz";

bool whole_multiple(double big, double small) {
  const double r = big / small;
  return std::abs(r - std::round(r)) <= 1e-9 * r && std::round(r) >= 1.0;
}

// The keys, in canonical order (the hash covers exactly this text).
std::string body_text(const DpmScene& s) {
  std::ostringstream o;
  o << "name = " << quoted(s.name) << "\n";
  o << "preset = " << quoted(s.preset) << "\n";
  o << "\n[domain]\n";
  o << "lo_m = " << triple_text(s.lo_m) << "\n";
  o << "hi_m = " << triple_text(s.hi_m) << "\n";
  o << "cells = " << triple_text(s.cells) << "\n";
  o << "periodic = " << triple_text(s.periodic) << "\n";
  o << "cylinder_diameter_m = " << num(s.cylinder_diameter_m) << "\n";
  o << "window_semi_width_m = " << num(s.window_semi_width_m) << "\n";
  o << "\n[particles]\n";
  o << "count = " << s.particle_count << "\n";
  o << "diameter_m = " << num(s.particle_diameter_m) << "\n";
  o << "density_kg_m3 = " << num(s.particle_density_kg_m3) << "\n";
  o << "packed_height_m = " << num(s.packed_height_m) << "\n";
  o << "bubble_radius_m = " << num(s.bubble_radius_m) << "\n";
  o << "bubble_height_m = " << num(s.bubble_height_m) << "\n";
  o << "packing_gap = " << num(s.packing_gap) << "\n";
  o << "jitter = " << num(s.jitter) << "\n";
  o << "seed = " << s.seed << "\n";
  const ContactOptions& c = s.contact;
  o << "\n[contact]\n";
  o << "model = " << quoted(to_string(c.model)) << "\n";
  o << "kn_n_m = " << num(c.kn_n_m) << "\n";
  o << "en = " << num(c.en) << "\n";
  o << "et = " << num(c.et) << "\n";
  o << "mu = " << num(c.mu) << "\n";
  o << "kt_n_m = " << num(c.kt_n_m) << "\n";
  o << "gamma_n_1_s = " << num(c.gamma_n_1_s) << "\n";
  o << "gamma_t_1_s = " << num(c.gamma_t_1_s) << "\n";
  o << "limit_normal_force = " << (c.limit_normal_force ? "true" : "false") << "\n";
  o << "\n[time]\n";
  o << "integrator = " << quoted(to_string(s.integrator)) << "\n";
  o << "collision_dt_s = " << num(s.collision_dt_s) << "\n";
  o << "flow_dt_s = " << num(s.flow_dt_s) << "\n";
  o << "end_s = " << num(s.end_time_s) << "\n";
  o << "startup_s = " << num(s.startup_time_s) << "\n";
  o << "porosity_frame_interval_s = " << num(s.porosity_frame_interval_s) << "\n";
  o << "pressure_sample_interval_s = " << num(s.pressure_sample_interval_s) << "\n";
  o << "snapshot_interval_s = " << num(s.snapshot_interval_s) << "\n";
  o << "\n[gas]\n";
  o << "pressure_bar = " << num(s.pressure_bar) << "\n";
  o << "temperature_k = " << num(s.temperature_k) << "\n";
  o << "drag = " << quoted(to_string(s.drag)) << "\n";
  o << "convection = " << quoted(to_string(s.convection)) << "\n";
  o << (s.inflow_mode == InflowMode::kExcess ? "excess_velocity_m_s = " : "superficial_velocity_m_s = ")
    << num(s.inflow_velocity_m_s) << "\n";
  if (s.u_mf_m_s) o << "u_mf_m_s = " << num(*s.u_mf_m_s) << "\n";
  return o.str();
}

std::string header_text(const DpmScene& s) {
  std::ostringstream o;
  o << "# DPM scene (libect, docs/dpm.md \"Scenes and presets\"). SI units; key names carry them.\n";
  o << "# Derived, not read back: nitrogen at " << short_num(s.pressure_bar) << " bar, " << short_num(s.temperature_k)
    << " K: density " << fmt(s.gas_density_kg_m3(), 6) << " kg/m^3, viscosity " << fmt(s.gas_viscosity_pa_s(), 6)
    << " Pa s;\n";
  o << "# u_mf " << (s.has_minimum_fluidization_velocity() ? fmt(s.minimum_fluidization_velocity_m_s(), 6) + " m/s"
                                                            : std::string("unknown"))
    << " (" << s.u_mf_source() << "); superficial inflow " << fmt(s.superficial_velocity_m_s(), 6) << " m/s;\n";
  o << "# " << s.collision_steps_per_flow_step() << " collision steps per flow step.\n";
  return o.str();
}

// ---------------------------------------------------------------------------------------------
// Presets.
DpmScene preset_unchecked(ScenePreset p, double pressure_bar) {
  DpmScene s;  // thesis values (Tables 4.1, 4.2)
  s.preset = to_string(p);
  s.pressure_bar = pressure_bar;
  double width = kThesisWidth, depth = kThesisWidth, packed = kThesisPacked;
  switch (p) {
    case ScenePreset::kThesis:
      s.end_time_s = 10.0;
      break;
    case ScenePreset::kSlab:
      depth = 2.5e-3;
      s.periodic[1] = true;
      s.end_time_s = 3.0;
      break;
    case ScenePreset::kBox3d:
      width = depth = 0.0125;
      packed = 0.025;
      s.end_time_s = 3.0;
      break;
    case ScenePreset::kCyl:
      width = depth = 0.0125;
      packed = 0.025;
      s.cylinder_diameter_m = 0.0125;
      s.end_time_s = 3.0;
      break;
    case ScenePreset::kCi:
      width = 0.0125;
      depth = 2.5e-3;
      packed = 0.025;
      s.periodic[1] = true;
      s.end_time_s = 0.25;
      s.startup_time_s = 0.05;
      s.snapshot_interval_s = 0.05;
      break;
  }
  if (p != ScenePreset::kThesis) s.collision_dt_s = kScaledCollisionDt;
  // The thesis's per-area inventory (286 000 particles on 25 x 25 mm at H0 = 50 mm), scaled by the
  // bed cross-section and H0.
  const double area = s.cylinder_diameter_m > 0 ? std::numbers::pi / 4 * s.cylinder_diameter_m * s.cylinder_diameter_m
                                                : width * depth;
  s.particle_count =
      std::llround(kThesisCount * area / (kThesisWidth * kThesisWidth) * (packed / kThesisPacked));
  // Domain: 2 H0 at low pressure, 4 H0 at >= 32 bar (design note 1.7; the thesis: "higher columns").
  const double height = (pressure_bar >= 32.0 ? 4.0 : 2.0) * packed;
  s.hi_m = {width, depth, height};
  s.cells = {static_cast<int>(std::lround(width / kCell)), static_cast<int>(std::lround(depth / kCell)),
             static_cast<int>(std::lround(height / kCell))};
  s.packed_height_m = packed;
  s.bubble_radius_m = width / 4.0;
  s.bubble_height_m = packed / 2.0;
  s.name = s.preset + "-" + short_num(pressure_bar) + "bar";
  return s;
}

}  // namespace

// -------------------------------------------------------------------------------------------------
double DpmScene::gas_density_kg_m3() const { return analysis::nitrogen(temperature_k).density(pressure_pa()); }
double DpmScene::gas_viscosity_pa_s() const { return analysis::nitrogen(temperature_k).viscosity_pa_s; }

std::optional<double> thesis_table42_u_mf(double pressure_bar) {
  for (const auto& row : analysis::kThesisTable42Dpm)
    if (std::abs(row.pressure_bar - pressure_bar) <= 1e-9 * row.pressure_bar) return row.u_mf_m_s;
  return std::nullopt;
}

bool DpmScene::has_minimum_fluidization_velocity() const {
  return u_mf_m_s.has_value() || thesis_table42_u_mf(pressure_bar).has_value();
}

double DpmScene::minimum_fluidization_velocity_m_s() const {
  if (u_mf_m_s) return *u_mf_m_s;
  if (auto t = thesis_table42_u_mf(pressure_bar)) return *t;
  throw OptionError("dpm scene '" + name + "': gas.u_mf_m_s is not given and gas.pressure_bar = " +
                    short_num(pressure_bar) +
                    " is not a thesis Table 4.2 pressure (1, 2, 4, 8, 16, 32, 64 bar): give u_mf_m_s or an "
                    "absolute superficial_velocity_m_s");
}

std::string DpmScene::u_mf_source() const {
  if (u_mf_m_s) return "[gas] u_mf_m_s";
  if (thesis_table42_u_mf(pressure_bar)) return "thesis Table 4.2 at " + short_num(pressure_bar) + " bar";
  return "none";
}

double DpmScene::superficial_velocity_m_s() const {
  return inflow_mode == InflowMode::kAbsolute ? inflow_velocity_m_s
                                              : minimum_fluidization_velocity_m_s() + inflow_velocity_m_s;
}

double DpmScene::particle_mass_kg() const {
  return particle_density_kg_m3 * std::numbers::pi / 6.0 * particle_diameter_m * particle_diameter_m *
         particle_diameter_m;
}

long DpmScene::collision_steps_per_flow_step() const { return std::lround(flow_dt_s / collision_dt_s); }

void DpmScene::validate(const std::string& where_in) const {
  const std::string w = where_in.empty() ? "dpm scene '" + name + "'" : where_in;
  auto finite_pos = [&](double v, const std::string& key) { require(std::isfinite(v) && v > 0.0, w, key, v, "finite and > 0"); };
  require(!name.empty() && std::all_of(name.begin(), name.end(),
                                       [](char c) {
                                         return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' ||
                                                c == '-';
                                       }),
          w, "name", "'" + name + "'", "non-empty, letters, digits, '.', '_' and '-' only");
  bool known_preset = preset == kCustomScene;
  std::string presets = kCustomScene;
  for (const auto& [p, n] : kScenePresetNames) {
    known_preset = known_preset || preset == n;
    presets += '|';
    presets += n;
  }
  require(known_preset, w, "preset", "'" + preset + "'", "one of " + presets);
  // [domain]
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::string(1, kAxes[a]);
    require(std::isfinite(lo_m[a]), w, "domain.lo_m[" + ax + "]", lo_m[a], "finite");
    require(std::isfinite(hi_m[a]) && hi_m[a] > lo_m[a], w, "domain.hi_m[" + ax + "]", hi_m[a],
            "finite and > domain.lo_m[" + ax + "] = " + detail::to_text(lo_m[a]));
    require(cells[a] >= 1 && cells[a] <= 4096, w, "domain.cells[" + ax + "]", cells[a], "1 <= cells <= 4096");
    require(cells[a] > 1 || periodic[a], w, "domain.cells[" + ax + "]", cells[a],
            "> 1 unless axis " + ax + " is periodic (the gas solver needs two cells across a wall-bounded axis)");
  }
  require(!periodic[2], w, "domain.periodic[z]", "true", "false (inflow at the bottom, pressure at the top)");
  require(std::isfinite(cylinder_diameter_m) && cylinder_diameter_m >= 0.0, w, "domain.cylinder_diameter_m",
          cylinder_diameter_m, "finite and >= 0 (0 = no cylinder)");
  if (cylinder_diameter_m > 0.0) {
    require(!periodic[0] && !periodic[1], w, "domain.cylinder_diameter_m", cylinder_diameter_m,
            "0 when x or y is periodic (the cylinder would cross the periodic boundary)");
    const double fit = std::min(hi_m[0] - lo_m[0], hi_m[1] - lo_m[1]);
    require(cylinder_diameter_m <= fit * (1.0 + 1e-12), w, "domain.cylinder_diameter_m", cylinder_diameter_m,
            "<= the smaller of the x and y extents = " + detail::to_text(fit) + " m");
  }
  finite_pos(window_semi_width_m, "domain.window_semi_width_m");
  // [particles]
  require(particle_count >= 1 && particle_count <= 2000000000, w, "particles.count", particle_count,
          "1 <= count <= 2e9");
  finite_pos(particle_diameter_m, "particles.diameter_m");
  finite_pos(particle_density_kg_m3, "particles.density_kg_m3");
  finite_pos(packed_height_m, "particles.packed_height_m");
  require(packed_height_m <= hi_m[2] - lo_m[2], w, "particles.packed_height_m", packed_height_m,
          "<= the domain height " + detail::to_text(hi_m[2] - lo_m[2]) + " m");
  require(std::isfinite(bubble_radius_m) && bubble_radius_m >= 0.0, w, "particles.bubble_radius_m", bubble_radius_m,
          "finite and >= 0 (0 = no initial bubbles)");
  require(std::isfinite(bubble_height_m) && bubble_height_m >= lo_m[2] && bubble_height_m <= hi_m[2], w,
          "particles.bubble_height_m", bubble_height_m,
          "finite and inside the domain [" + detail::to_text(lo_m[2]) + ", " + detail::to_text(hi_m[2]) + "] m");
  require(std::isfinite(packing_gap) && packing_gap > 0.0 && packing_gap <= 1.0, w, "particles.packing_gap",
          packing_gap, "0 < packing_gap <= 1 (relative to the diameter)");
  require(std::isfinite(jitter) && jitter >= 0.0 && jitter < 1.0, w, "particles.jitter", jitter, "0 <= jitter < 1");
  require(seed >= 0, w, "particles.seed", seed, ">= 0");
  // [contact]: the same constraints DemOptions::validate() applies, under the file's names.
  const ContactOptions& c = contact;
  finite_pos(c.kn_n_m, "contact.kn_n_m");
  require(std::isfinite(c.mu) && c.mu >= 0.0, w, "contact.mu", c.mu, "finite and >= 0");
  require(std::isfinite(c.en) && c.en > 0.0 && c.en <= 1.0, w, "contact.en", c.en, "0 < en <= 1");
  require(std::isfinite(c.et) && c.et > 0.0 && c.et <= 1.0, w, "contact.et", c.et, "0 < et <= 1");
  require(std::isfinite(c.kt_n_m), w, "contact.kt_n_m", c.kt_n_m, "finite (<= 0 selects 2/7 kn)");
  require(std::isfinite(c.gamma_n_1_s) && c.gamma_n_1_s >= 0.0, w, "contact.gamma_n_1_s", c.gamma_n_1_s,
          "finite and >= 0");
  require(std::isfinite(c.gamma_t_1_s), w, "contact.gamma_t_1_s", c.gamma_t_1_s, "finite (< 0 selects gamma_n / 2)");
  // [time]
  finite_pos(collision_dt_s, "time.collision_dt_s");
  finite_pos(flow_dt_s, "time.flow_dt_s");
  require(whole_multiple(flow_dt_s, collision_dt_s), w, "time.flow_dt_s", flow_dt_s,
          "a whole multiple (>= 1) of time.collision_dt_s = " + detail::to_text(collision_dt_s) +
              " s (Table 2.2: collision steps nest in a flow step)");
  finite_pos(end_time_s, "time.end_s");
  require(std::isfinite(startup_time_s) && startup_time_s >= 0.0 && startup_time_s < end_time_s, w, "time.startup_s",
          startup_time_s, "0 <= startup_s < time.end_s = " + detail::to_text(end_time_s));
  for (const auto& [v, key] : {std::pair{porosity_frame_interval_s, "time.porosity_frame_interval_s"},
                               {pressure_sample_interval_s, "time.pressure_sample_interval_s"},
                               {snapshot_interval_s, "time.snapshot_interval_s"}}) {
    finite_pos(v, key);
    require(whole_multiple(v, flow_dt_s), w, key, v,
            "a whole multiple (>= 1) of time.flow_dt_s = " + detail::to_text(flow_dt_s) + " s (sampled at flow steps)");
  }
  // [gas]
  finite_pos(pressure_bar, "gas.pressure_bar");
  require(std::isfinite(temperature_k) && temperature_k > 0.0 && temperature_k < 5000.0, w, "gas.temperature_k",
          temperature_k, "0 < temperature_k < 5000");
  const double rho_g = gas_density_kg_m3();
  require(particle_density_kg_m3 > rho_g, w, "particles.density_kg_m3", particle_density_kg_m3,
          "> the gas density " + detail::to_text(rho_g) + " kg/m^3 (particles must sink)");
  require(std::isfinite(inflow_velocity_m_s) && inflow_velocity_m_s >= 0.0, w,
          inflow_mode == InflowMode::kExcess ? "gas.excess_velocity_m_s" : "gas.superficial_velocity_m_s",
          inflow_velocity_m_s, "finite and >= 0");
  if (u_mf_m_s) finite_pos(*u_mf_m_s, "gas.u_mf_m_s");
  if (inflow_mode == InflowMode::kExcess)
    require(has_minimum_fluidization_velocity(), w, "gas.pressure_bar", pressure_bar,
            "one of the thesis Table 4.2 pressures 1, 2, 4, 8, 16, 32, 64 bar, unless gas.u_mf_m_s is given "
            "(excess_velocity_m_s is an excess over u_mf); or give superficial_velocity_m_s instead");
}

bool operator==(const DpmScene& a, const DpmScene& b) {
  const ContactOptions &c = a.contact, &d = b.contact;
  const bool contact_equal = c.model == d.model && c.kn_n_m == d.kn_n_m && c.mu == d.mu && c.en == d.en &&
                             c.et == d.et && c.kt_n_m == d.kt_n_m && c.gamma_n_1_s == d.gamma_n_1_s &&
                             c.gamma_t_1_s == d.gamma_t_1_s && c.limit_normal_force == d.limit_normal_force;
  return contact_equal && a.name == b.name && a.preset == b.preset && a.lo_m == b.lo_m && a.hi_m == b.hi_m &&
         a.cells == b.cells && a.periodic == b.periodic && a.cylinder_diameter_m == b.cylinder_diameter_m &&
         a.window_semi_width_m == b.window_semi_width_m && a.particle_count == b.particle_count &&
         a.particle_diameter_m == b.particle_diameter_m && a.particle_density_kg_m3 == b.particle_density_kg_m3 &&
         a.packed_height_m == b.packed_height_m && a.bubble_radius_m == b.bubble_radius_m &&
         a.bubble_height_m == b.bubble_height_m && a.packing_gap == b.packing_gap && a.jitter == b.jitter &&
         a.seed == b.seed && a.integrator == b.integrator && a.collision_dt_s == b.collision_dt_s &&
         a.flow_dt_s == b.flow_dt_s && a.end_time_s == b.end_time_s && a.startup_time_s == b.startup_time_s &&
         a.porosity_frame_interval_s == b.porosity_frame_interval_s &&
         a.pressure_sample_interval_s == b.pressure_sample_interval_s &&
         a.snapshot_interval_s == b.snapshot_interval_s && a.pressure_bar == b.pressure_bar &&
         a.temperature_k == b.temperature_k && a.drag == b.drag && a.convection == b.convection &&
         a.inflow_mode == b.inflow_mode && a.inflow_velocity_m_s == b.inflow_velocity_m_s && a.u_mf_m_s == b.u_mf_m_s;
}

// -------------------------------------------------------------------------------------------------
DpmScene preset_scene(ScenePreset preset, double pressure_bar) {
  require(std::isfinite(pressure_bar) && pressure_bar > 0.0, "dpm scene preset " + to_string(preset), "pressure_bar",
          pressure_bar, "finite and > 0");
  DpmScene s = preset_unchecked(preset, pressure_bar);
  s.validate();
  return s;
}

void apply_overrides(DpmScene& s, const SceneOverrides& o) {
  if (o.excess_velocity_m_s && o.velocity_m_s)
    throw OptionError("dpm scene: an excess velocity (" + short_num(*o.excess_velocity_m_s) +
                      " m/s) and an absolute superficial velocity (" + short_num(*o.velocity_m_s) +
                      " m/s) exclude each other: give one");
  if (o.excess_velocity_m_s) {
    s.inflow_mode = InflowMode::kExcess;
    s.inflow_velocity_m_s = *o.excess_velocity_m_s;
  }
  if (o.velocity_m_s) {
    s.inflow_mode = InflowMode::kAbsolute;
    s.inflow_velocity_m_s = *o.velocity_m_s;
  }
  if (o.u_mf_m_s) s.u_mf_m_s = *o.u_mf_m_s;
  if (o.temperature_k) s.temperature_k = *o.temperature_k;
  if (o.end_time_s) s.end_time_s = *o.end_time_s;
  if (o.collision_dt_s) s.collision_dt_s = *o.collision_dt_s;
  if (o.seed) s.seed = *o.seed;
  if (o.name) s.name = *o.name;
}

DpmScene make_scene(const SceneOptions& options) {
  require(std::isfinite(options.pressure_bar) && options.pressure_bar > 0.0, "dpm scene", "pressure_bar",
          options.pressure_bar, "finite and > 0");
  DpmScene s = preset_unchecked(options.preset, options.pressure_bar);
  apply_overrides(s, options.overrides);
  s.validate();
  return s;
}

// -------------------------------------------------------------------------------------------------
std::string scene_to_toml(const DpmScene& scene) {
  scene.validate();
  return header_text(scene) + body_text(scene);
}

std::string scene_hash(const DpmScene& scene) { return io::scene_text_hash(scene_to_toml(scene)); }

DpmScene scene_from_toml(const std::string& text, const std::string& source) {
  const toml::table root = scene_toml::parse(text, source);
  DpmScene s;
  TableReader top(root, "", source);
  top.string("name", s.name);
  top.string("preset", s.preset);
  if (const toml::table* t = top.table("domain")) {
    TableReader r(*t, "domain", source);
    r.triple("lo_m", s.lo_m);
    r.triple("hi_m", s.hi_m);
    r.triple("cells", s.cells);
    r.triple("periodic", s.periodic);
    r.number("cylinder_diameter_m", s.cylinder_diameter_m);
    r.number("window_semi_width_m", s.window_semi_width_m);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("particles")) {
    TableReader r(*t, "particles", source);
    r.integer("count", s.particle_count);
    r.number("diameter_m", s.particle_diameter_m);
    r.number("density_kg_m3", s.particle_density_kg_m3);
    r.number("packed_height_m", s.packed_height_m);
    r.number("bubble_radius_m", s.bubble_radius_m);
    r.number("bubble_height_m", s.bubble_height_m);
    r.number("packing_gap", s.packing_gap);
    r.number("jitter", s.jitter);
    r.integer("seed", s.seed);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("contact")) {
    TableReader r(*t, "contact", source);
    ContactOptions& c = s.contact;
    r.choice(kContactModelNames, "model", c.model);
    r.number("kn_n_m", c.kn_n_m);
    r.number("en", c.en);
    r.number("et", c.et);
    r.number("mu", c.mu);
    r.number("kt_n_m", c.kt_n_m);
    r.number("gamma_n_1_s", c.gamma_n_1_s);
    r.number("gamma_t_1_s", c.gamma_t_1_s);
    r.boolean("limit_normal_force", c.limit_normal_force);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("time")) {
    TableReader r(*t, "time", source);
    r.choice(kIntegratorNames, "integrator", s.integrator);
    r.number("collision_dt_s", s.collision_dt_s);
    r.number("flow_dt_s", s.flow_dt_s);
    r.number("end_s", s.end_time_s);
    r.number("startup_s", s.startup_time_s);
    r.number("porosity_frame_interval_s", s.porosity_frame_interval_s);
    r.number("pressure_sample_interval_s", s.pressure_sample_interval_s);
    r.number("snapshot_interval_s", s.snapshot_interval_s);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("gas")) {
    TableReader r(*t, "gas", source);
    r.number("pressure_bar", s.pressure_bar);
    r.number("temperature_k", s.temperature_k);
    r.choice(kDragModelNames, "drag", s.drag);
    r.choice(kGasConvectionNames, "convection", s.convection);
    std::optional<double> excess, absolute;
    r.optional_number("excess_velocity_m_s", excess);
    r.optional_number("superficial_velocity_m_s", absolute);
    r.optional_number("u_mf_m_s", s.u_mf_m_s);
    r.reject_unknown();
    if (excess && absolute)
      throw OptionError(source + ": gas.excess_velocity_m_s and gas.superficial_velocity_m_s exclude each other "
                        "(an excess over u_mf, or the superficial velocity itself): give one");
    if (excess) {
      s.inflow_mode = InflowMode::kExcess;
      s.inflow_velocity_m_s = *excess;
    }
    if (absolute) {
      s.inflow_mode = InflowMode::kAbsolute;
      s.inflow_velocity_m_s = *absolute;
    }
  }
  top.reject_unknown();
  s.validate(source);
  return s;
}

DpmScene read_scene(const std::string& path) { return scene_from_toml(scene_toml::read_text_file(path), path); }

void write_scene(const DpmScene& scene, const std::string& path) {
  scene_toml::write_text_atomic(path, scene_to_toml(scene));
}

// -------------------------------------------------------------------------------------------------
DemOptions dem_options(const DpmScene& s) {
  s.validate();
  DemOptions o;
  o.contact = s.contact;
  o.integrator = s.integrator;
  o.dt_s = s.collision_dt_s;
  o.box_lo_m = s.lo_m;
  o.box_hi_m = s.hi_m;
  o.periodic = s.periodic;
  o.add_box_walls();
  if (s.cylinder_diameter_m > 0.0) {
    // The cylinder is the side wall: keep only the bottom and top planes.
    std::erase_if(o.planes, [](const PlaneWall& p) { return p.normal[2] == 0.0; });
    o.cylinder = CylinderWall{0.5 * (s.lo_m[0] + s.hi_m[0]), 0.5 * (s.lo_m[1] + s.hi_m[1]),
                              0.5 * s.cylinder_diameter_m};
  }
  return o;
}

GasOptions gas_options(const DpmScene& s) {
  s.validate();
  GasOptions g;
  g.cells = s.cells;
  g.lo_m = s.lo_m;
  g.hi_m = s.hi_m;
  for (int a = 0; a < 2; ++a) {
    g.lower[a] = g.upper[a] = s.periodic[a] ? GasBoundary::kPeriodic : GasBoundary::kWall;
  }
  g.lower[2] = GasBoundary::kInflow;
  g.upper[2] = GasBoundary::kPressure;
  g.density_kg_m3 = s.gas_density_kg_m3();
  g.viscosity_pa_s = s.gas_viscosity_pa_s();
  g.dt_s = s.flow_dt_s;
  g.inflow_superficial_m_s = s.superficial_velocity_m_s();
  g.outlet_pressure_pa = 0.0;  // gauge: the operating pressure only sets the density
  g.convection = s.convection;
  return g;
}

MappingGrid mapping_grid(const DpmScene& s) {
  s.validate();
  MappingGrid m;
  m.cells = s.cells;
  m.lo_m = s.lo_m;
  m.hi_m = s.hi_m;
  for (int a = 0; a < 3; ++a) m.boundary[a] = s.periodic[a] ? GridBoundary::kPeriodic : GridBoundary::kWall;
  return m;
}

ParticleStore initial_particles(const DpmScene& s) {
  s.validate();
  const double d = s.particle_diameter_m, r = 0.5 * d;
  const double pitch = d * (1.0 + s.packing_gap);  // the smallest spacing with a gap
  const bool cyl = s.cylinder_diameter_m > 0.0;
  std::array<double, 3> len{};
  for (int a = 0; a < 3; ++a) len[a] = s.hi_m[a] - s.lo_m[a];

  // Column positions along x and y, their shear (fraction of s_z) and jitter amplitude.
  std::array<std::vector<double>, 2> pos;
  std::array<double, 2> shear{0.0, 0.0}, amp{0.0, 0.0};
  for (int a = 0; a < 2; ++a) {
    if (cyl) {  // centred on the axis at the pitch; the cylinder test below keeps the inside ones
      const int n = static_cast<int>(std::floor(s.cylinder_diameter_m / pitch));
      const double c = 0.5 * (s.lo_m[a] + s.hi_m[a]);
      for (int i = 0; i < n; ++i) pos[a].push_back(c + (i + 0.5 - 0.5 * n) * pitch);
      amp[a] = s.jitter * 0.5 * (pitch - d);
      continue;
    }
    int n = static_cast<int>(std::floor(len[a] / pitch));
    if (s.periodic[a]) {
      const int touching = static_cast<int>(std::floor(len[a] / d * (1.0 + 1e-12)));
      if (touching > n) {
        n = touching;  // one more column, sheared in z so that no neighbours touch
        shear[a] = 1.0 / n;
      }
    }
    if (n < 1)
      throw OptionError("dpm scene '" + s.name + "': particles.diameter_m = " + detail::to_text(d) +
                        " violates fits across the domain: axis " + kAxes[a] + " is " + detail::to_text(len[a]) +
                        " m wide");
    const double sp = len[a] / n;
    for (int i = 0; i < n; ++i) pos[a].push_back(s.lo_m[a] + (i + 0.5) * sp);
    amp[a] = shear[a] > 0.0 ? 0.0 : s.jitter * 0.5 * (sp - d);
  }
  const double sz = pitch, amp_z = s.jitter * 0.5 * (sz - d);
  const double z_top = s.hi_m[2] - 0.5 * sz;  // highest centre (gap to the top wall as to the bottom)

  // The two half bubbles: on the x side walls at mid-depth, or on the cylinder wall at +-x.
  const double yc = 0.5 * (s.lo_m[1] + s.hi_m[1]);
  std::array<std::array<double, 3>, 2> bubble{};
  if (cyl) {
    const double xc = 0.5 * (s.lo_m[0] + s.hi_m[0]), rc = 0.5 * s.cylinder_diameter_m;
    bubble = {{{xc - rc, yc, s.bubble_height_m}, {xc + rc, yc, s.bubble_height_m}}};
  } else {
    bubble = {{{s.lo_m[0], yc, s.bubble_height_m}, {s.hi_m[0], yc, s.bubble_height_m}}};
  }
  auto image = [&](double v, int a) {
    if (!s.periodic[a]) return v;
    if (v > 0.5 * len[a]) return v - len[a];
    if (v < -0.5 * len[a]) return v + len[a];
    return v;
  };
  const double keep_out = s.bubble_radius_m + r;
  const double cyl_r = 0.5 * s.cylinder_diameter_m;
  const double cx = 0.5 * (s.lo_m[0] + s.hi_m[0]), cy = yc;

  std::mt19937_64 rng(static_cast<std::uint64_t>(s.seed));
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2.0 - 1.0; };  // [-1, 1)

  ParticleStore p;
  const std::size_t target = static_cast<std::size_t>(s.particle_count);
  p.x.reserve(target);
  std::vector<std::array<double, 3>> layer;
  for (long k = 0; p.size() < target; ++k) {
    layer.clear();
    bool any_below_top = false;
    for (std::size_t j = 0; j < pos[1].size(); ++j)
      for (std::size_t i = 0; i < pos[0].size(); ++i) {
        // Draws first, so that the jitter of a site does not depend on which sites are kept.
        const double jx = uniform() * amp[0], jy = uniform() * amp[1], jz = uniform() * amp_z;
        const double frac = std::fmod(shear[0] * static_cast<double>(i) + shear[1] * static_cast<double>(j), 1.0);
        const double z0 = s.lo_m[2] + 0.5 * sz + (static_cast<double>(k) + frac) * sz;
        if (z0 > z_top) continue;
        any_below_top = true;
        const double x = pos[0][i] + jx, y = pos[1][j] + jy, z = z0 + jz;
        if (cyl && cyl_r - std::hypot(x - cx, y - cy) < r * (1.0 + 1e-9)) continue;
        bool in_bubble = false;
        for (const auto& b : bubble) {
          const double dx = image(x - b[0], 0), dy = image(y - b[1], 1), dz = z - b[2];
          in_bubble = in_bubble || dx * dx + dy * dy + dz * dz < keep_out * keep_out;
        }
        if (!in_bubble) layer.push_back({x, y, z});
      }
    if (!any_below_top) {
      throw OptionError("dpm scene '" + s.name + "': particles.count = " + std::to_string(s.particle_count) +
                        " violates fits in the domain: the cubic lattice (spacing " + detail::to_text(sz) +
                        " m, " + std::to_string(pos[0].size()) + " x " + std::to_string(pos[1].size()) +
                        " columns, outside the two bubbles" + (cyl ? " and inside the cylinder" : "") + ") holds " +
                        std::to_string(p.size()) + " particles below domain.hi_m[z] = " +
                        detail::to_text(s.hi_m[2]) + " m");
    }
    const std::size_t need = target - p.size();
    if (layer.size() <= need) {
      for (const auto& q : layer) p.add_sphere(q[0], q[1], q[2], d, s.particle_density_kg_m3);
    } else {
      // The last, partial layer: sites spread evenly over it.
      for (std::size_t m = 0; m < need; ++m) {
        const auto& q = layer[(2 * m + 1) * layer.size() / (2 * need)];
        p.add_sphere(q[0], q[1], q[2], d, s.particle_density_kg_m3);
      }
    }
  }
  p.id.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = static_cast<std::int64_t>(i);
  return p;
}

}  // namespace ect::sim::dpm
