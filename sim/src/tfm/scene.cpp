#include "ect/sim/tfm/scene.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "../scene_toml.hpp"
#include "ect/analysis/fluidization.hpp"
#include "ect/io/simulation_file.hpp"

namespace ect::sim::tfm {
namespace {

using scene_toml::fmt;
using scene_toml::num;
using scene_toml::quoted;
using scene_toml::short_num;
using scene_toml::TableReader;
using scene_toml::triple_text;

// Thesis Table 5.2 (TFM, 0.5 mm LLDPE) and Table 6.1 (rig, 1.1 mm LLDPE): u_mf [m/s] at P [bar].
constexpr std::array<std::pair<double, double>, 7> kTable52{
    {{1, 0.088}, {2, 0.084}, {4, 0.077}, {8, 0.067}, {16, 0.056}, {32, 0.044}, {64, 0.033}}};
constexpr std::array<std::pair<double, double>, 6> kTable61{
    {{1, 0.30}, {2, 0.25}, {4, 0.20}, {8, 0.15}, {16, 0.11}, {20, 0.10}}};

bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 200) return false;
  return std::all_of(n.begin(), n.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '-';
  });
}

analysis::Gas gas_of(const TfmScene& s) {
  analysis::Gas g = analysis::nitrogen(s.temperature_k);
  if (s.molar_mass_kg_mol > 0.0) {
    g.name = "custom";
    g.molar_mass_kg_mol = s.molar_mass_kg_mol;
  }
  if (s.viscosity_pa_s > 0.0) g.viscosity_pa_s = s.viscosity_pa_s;
  return g;
}

std::string body_text(const TfmScene& s) {
  std::ostringstream o;
  o << "name = " << quoted(s.name) << "\n";
  o << "preset = " << quoted(s.preset) << "\n";
  o << "\n[domain]\n";
  o << "cells = " << triple_text(s.cells) << "\n";
  o << "size_m = " << triple_text(s.size_m) << "\n";
  o << "shape = " << quoted(to_string(s.shape)) << "\n";
  o << "wall = " << quoted(to_string(s.wall)) << "\n";
  o << "specularity = " << num(s.specularity) << "\n";
  o << "\n[particles]\n";
  o << "diameter_m = " << num(s.diameter_m) << "\n";
  o << "density_kg_m3 = " << num(s.density_kg_m3) << "\n";
  o << "restitution = " << num(s.restitution) << "\n";
  o << "packed_height_m = " << num(s.packed_height_m) << "\n";
  o << "packed_solids_fraction = " << num(s.packed_solids_fraction) << "\n";
  o << "bubble_radius_m = " << num(s.bubble_radius_m) << "\n";
  o << "bubble_height_m = " << num(s.bubble_height_m) << "\n";
  o << "tracers_per_axis = " << s.tracers_per_axis << "\n";
  o << "\n[closures]\n";
  o << "radial = " << quoted(to_string(s.radial)) << "\n";
  o << "eps_s_max = " << num(s.eps_s_max) << "\n";
  o << "drag = " << quoted(to_string(s.drag)) << "\n";
  o << "friction = " << quoted(to_string(s.friction)) << "\n";
  o << "plastic_eps_s_star = " << num(s.plastic_eps_s_star) << "\n";
  o << "\n[gas]\n";
  o << "pressure_bar = " << num(s.pressure_bar) << "\n";
  o << "temperature_k = " << num(s.temperature_k) << "\n";
  o << "molar_mass_kg_mol = " << num(s.molar_mass_kg_mol) << "\n";
  o << "viscosity_pa_s = " << num(s.viscosity_pa_s) << "\n";
  o << (s.excess_mode ? "excess_velocity_m_s = " : "superficial_velocity_m_s = ") << num(s.velocity_m_s) << "\n";
  if (s.u_mf_m_s) o << "u_mf_m_s = " << num(*s.u_mf_m_s) << "\n";
  o << "\n[time]\n";
  o << "dt_s = " << num(s.dt_s) << "\n";
  o << "dt_max_s = " << num(s.dt_max_s) << "\n";
  o << "adaptive_dt = " << (s.adaptive_dt ? "true" : "false") << "\n";
  o << "end_s = " << num(s.end_s) << "\n";
  o << "startup_s = " << num(s.startup_s) << "\n";
  o << "porosity_frame_interval_s = " << num(s.porosity_frame_interval_s) << "\n";
  o << "pressure_sample_interval_s = " << num(s.pressure_sample_interval_s) << "\n";
  o << "tracer_interval_s = " << num(s.tracer_interval_s) << "\n";
  o << "\n[numerics]\n";
  o << "convection = " << quoted(to_string(s.convection)) << "\n";
  o << "linear_solver = " << quoted(to_string(s.linear_solver)) << "\n";
  o << "max_courant = " << num(s.max_courant) << "\n";
  o << "theta_initial_m2_s2 = " << num(s.theta_initial_m2_s2) << "\n";
  return o.str();
}

std::string header_text(const TfmScene& s) {
  std::ostringstream o;
  o << "# TFM scene (libect, docs/tfm.md \"Scenes\"). SI units; key names carry them.\n";
  o << "# Derived, not read back: gas density " << fmt(s.gas_density_kg_m3(), 6) << " kg/m^3, viscosity "
    << fmt(s.gas_viscosity_pa_s(), 6) << " Pa s; superficial inflow " << fmt(s.superficial_velocity_m_s(), 6)
    << " m/s; closure u_mf at eps_s " << short_num(s.packed_solids_fraction) << ": "
    << fmt(tfm_closure_u_mf(s.drag, s.packed_solids_fraction, s.diameter_m, s.density_kg_m3, s.gas_density_kg_m3(),
                            s.gas_viscosity_pa_s()),
           4)
    << " m/s.\n";
  return o.str();
}

TfmScene preset_unchecked(TfmPreset p, double pressure_bar) {
  TfmScene s;  // table5.4
  s.preset = to_string(p);
  s.pressure_bar = pressure_bar;
  switch (p) {
    case TfmPreset::kTable54:
      break;
    case TfmPreset::kCi:
      s.cells = {10, 1, 40};
      s.end_s = 0.5;
      s.startup_s = 0.1;
      s.tracers_per_axis = 2;
      break;
    case TfmPreset::kRig30:
      // 30 cm rig (ch. 6), LLDPE 1.1 mm, 750 kg/m^3 (ch. 7), H0 = 2 D, 10 mm cells, excess 0.30 m/s.
      s.cells = {30, 30, 120};
      s.size_m = {0.30, 0.30, 1.2};
      s.shape = TfmShape::kCylinder;
      s.diameter_m = 1.1e-3;
      s.density_kg_m3 = 750.0;
      s.packed_height_m = 0.6;
      s.bubble_radius_m = 0.0;
      s.bubble_height_m = 0.3;
      s.tracers_per_axis = 1;
      s.velocity_m_s = 0.30;
      s.dt_s = s.dt_max_s = 1e-4;
      s.end_s = 30.0;
      s.porosity_frame_interval_s = 0.01;
      break;
    case TfmPreset::kFluidisedBed:
      // OpenFOAM v1912 tutorials/multiphase/twoPhaseEulerFoam/laminar/fluidisedBed: 0.15 x 0.02 x 1 m,
      // 30 x 200 cells, d 0.3 mm, rho 2500, alpha 0.55 below 0.5 m, inlet 0.25 m/s superficial, air
      // (M 28.9 g/mol, mu 1.84e-5, 300 K at the inlet), dt 2e-4 s, end 2 s; its closures as far as ours
      // have them: Sinclair-Jackson g0 with alphaMax 0.62, Ergun/Wen-Yu drag, Johnson-Jackson friction,
      // e 0.8, particles no-slip at the walls.
      s.cells = {30, 1, 200};
      s.size_m = {0.15, 0.02, 1.0};
      s.diameter_m = 3e-4;
      s.density_kg_m3 = 2500.0;
      s.packed_height_m = 0.5;
      s.packed_solids_fraction = 0.55;
      s.bubble_radius_m = 0.0;
      s.bubble_height_m = 0.25;
      s.tracers_per_axis = 0;
      s.radial = RadialModel::kSinclairJackson;
      s.eps_s_max = 0.62;
      s.drag = TfmDrag::kErgunWenYu;
      s.friction = FrictionModel::kJohnsonJackson;
      s.specularity = 1.0;
      s.temperature_k = 300.0;
      s.molar_mass_kg_mol = 0.0289;
      s.viscosity_pa_s = 1.84e-5;
      s.excess_mode = false;
      s.velocity_m_s = 0.25;
      s.u_mf_m_s.reset();
      s.dt_s = s.dt_max_s = 2e-4;
      s.adaptive_dt = true;
      s.end_s = 2.0;
      s.startup_s = 0.5;
      break;
  }
  if ((p == TfmPreset::kTable54 || p == TfmPreset::kCi) && pressure_bar >= 32.0) {
    s.cells[2] *= 2;
    s.size_m[2] *= 2.0;
  }
  if (s.excess_mode) {
    if (auto u = thesis_tfm_u_mf(p, pressure_bar)) {
      s.u_mf_m_s = *u;
    } else {
      s.u_mf_m_s = tfm_closure_u_mf(s.drag, s.packed_solids_fraction, s.diameter_m, s.density_kg_m3,
                                    s.gas_density_kg_m3(), s.gas_viscosity_pa_s());
    }
  }
  s.name = s.preset + "-" + short_num(pressure_bar) + "bar";
  return s;
}

}  // namespace

double TfmScene::gas_density_kg_m3() const { return gas_of(*this).density(pressure_pa()); }
double TfmScene::gas_viscosity_pa_s() const { return gas_of(*this).viscosity_pa_s; }
double TfmScene::superficial_velocity_m_s() const {
  return excess_mode ? velocity_m_s + u_mf_m_s.value_or(0.0) : velocity_m_s;
}

void TfmScene::validate(const std::string& where_in) const {
  const std::string w = where_in.empty() ? "tfm scene '" + name + "'" : where_in;
  require(valid_name(name), w, "name", "'" + name + "'", "non-empty, letters, digits, '.', '_' and '-' only");
  require(preset == "custom" || std::any_of(kTfmPresetNames.begin(), kTfmPresetNames.end(),
                                            [&](const auto& q) { return q.second == preset; }),
          w, "preset", "'" + preset + "'", "a preset name or 'custom'");
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::string("xyz").substr(static_cast<std::size_t>(a), 1);
    require(cells[a] >= 1 && cells[a] <= 4096, w, "domain.cells." + ax, cells[a], "in [1, 4096]");
    require(std::isfinite(size_m[a]) && size_m[a] > 0.0 && size_m[a] <= 100.0, w, "domain.size_m." + ax, size_m[a],
            "in (0, 100] m");
  }
  require(cells[2] >= 2, w, "domain.cells.z", cells[2], ">= 2");
  const long total = static_cast<long>(cells[0]) * cells[1] * cells[2];
  require(total <= 20'000'000L, w, "domain.cells (product)", total, "<= 2e7");
  if (shape == TfmShape::kCylinder) {
    require(cells[0] >= 3 && cells[1] >= 3, w, "domain.cells", std::to_string(cells[0]) + " x " + std::to_string(cells[1]),
            ">= 3 x 3 for a cylinder");
    require(std::fabs(size_m[0] - size_m[1]) <= 1e-9 * size_m[0], w, "domain.size_m.y", size_m[1],
            "= size_m.x for a cylinder (the diameter)");
  }
  require(std::isfinite(specularity) && specularity >= 0.0 && specularity <= 1.0, w, "domain.specularity",
          specularity, "in [0, 1]");
  require(std::isfinite(diameter_m) && diameter_m > 0.0 && diameter_m < 0.1, w, "particles.diameter_m", diameter_m,
          "in (0, 0.1) m");
  require(std::isfinite(density_kg_m3) && density_kg_m3 > 0.0, w, "particles.density_kg_m3", density_kg_m3,
          "finite and > 0");
  require(std::isfinite(restitution) && restitution > 0.0 && restitution <= 1.0, w, "particles.restitution",
          restitution, "in (0, 1]");
  require(std::isfinite(packed_height_m) && packed_height_m > 0.0 && packed_height_m < size_m[2], w,
          "particles.packed_height_m", packed_height_m, "in (0, domain height)");
  const double lim = radial_limit(radial, eps_s_max);
  require(std::isfinite(packed_solids_fraction) && packed_solids_fraction > 0.0 && packed_solids_fraction < lim - 1e-6,
          w, "particles.packed_solids_fraction", packed_solids_fraction,
          "in (0, " + detail::to_text(lim) + ") (the radial model's limit)");
  require(std::isfinite(bubble_radius_m) && bubble_radius_m >= 0.0, w, "particles.bubble_radius_m", bubble_radius_m,
          "finite and >= 0");
  require(std::isfinite(bubble_height_m) && bubble_height_m >= 0.0, w, "particles.bubble_height_m", bubble_height_m,
          "finite and >= 0");
  require(tracers_per_axis >= 0 && tracers_per_axis <= 10, w, "particles.tracers_per_axis", tracers_per_axis,
          "in [0, 10]");
  require(std::isfinite(eps_s_max) && eps_s_max > 0.3 && eps_s_max < 1.0, w, "closures.eps_s_max", eps_s_max,
          "in (0.3, 1)");
  if (friction == FrictionModel::kPlastic)
    require(std::isfinite(plastic_eps_s_star) && plastic_eps_s_star > 0.0 && plastic_eps_s_star < lim, w,
            "closures.plastic_eps_s_star", plastic_eps_s_star, "in (0, " + detail::to_text(lim) + ")");
  require(std::isfinite(pressure_bar) && pressure_bar > 0.0 && pressure_bar <= 1000.0, w, "gas.pressure_bar",
          pressure_bar, "in (0, 1000]");
  require(std::isfinite(temperature_k) && temperature_k > 0.0 && temperature_k <= 2000.0, w, "gas.temperature_k",
          temperature_k, "in (0, 2000]");
  require(std::isfinite(molar_mass_kg_mol) && molar_mass_kg_mol >= 0.0 && molar_mass_kg_mol < 1.0, w,
          "gas.molar_mass_kg_mol", molar_mass_kg_mol, "0 (nitrogen) or in (0, 1)");
  require(std::isfinite(viscosity_pa_s) && viscosity_pa_s >= 0.0 && viscosity_pa_s < 1.0, w, "gas.viscosity_pa_s",
          viscosity_pa_s, "0 (Sutherland nitrogen) or in (0, 1)");
  require(std::isfinite(velocity_m_s) && velocity_m_s >= 0.0 && velocity_m_s <= 100.0, w,
          excess_mode ? "gas.excess_velocity_m_s" : "gas.superficial_velocity_m_s", velocity_m_s, "in [0, 100]");
  if (excess_mode)
    require(u_mf_m_s.has_value(), w, "gas.u_mf_m_s", "unset", "given in excess mode (u_sup = u_mf + excess)");
  if (u_mf_m_s)
    require(std::isfinite(*u_mf_m_s) && *u_mf_m_s > 0.0 && *u_mf_m_s <= 100.0, w, "gas.u_mf_m_s", *u_mf_m_s,
            "in (0, 100]");
  require(std::isfinite(dt_s) && dt_s > 0.0 && dt_s <= 0.01, w, "time.dt_s", dt_s, "in (0, 0.01] s");
  require(std::isfinite(dt_max_s) && dt_max_s >= dt_s && dt_max_s <= 0.01, w, "time.dt_max_s", dt_max_s,
          "in [dt_s, 0.01] s");
  require(std::isfinite(end_s) && end_s > 0.0 && end_s <= 1e5, w, "time.end_s", end_s, "in (0, 1e5] s");
  require(std::isfinite(startup_s) && startup_s >= 0.0 && startup_s < end_s, w, "time.startup_s", startup_s,
          "in [0, end_s)");
  for (auto [key, v] : {std::pair<const char*, double>{"time.porosity_frame_interval_s", porosity_frame_interval_s},
                        {"time.pressure_sample_interval_s", pressure_sample_interval_s},
                        {"time.tracer_interval_s", tracer_interval_s}})
    require(std::isfinite(v) && v >= dt_max_s && v <= end_s, w, key, v, "in [dt_max_s, end_s]");
  require(std::isfinite(max_courant) && max_courant > 0.0 && max_courant <= 0.9, w, "numerics.max_courant",
          max_courant, "in (0, 0.9]");
  require(std::isfinite(theta_initial_m2_s2) && theta_initial_m2_s2 >= kThetaMin && theta_initial_m2_s2 <= 100.0, w,
          "numerics.theta_initial_m2_s2", theta_initial_m2_s2, "in [1e-12, 100]");
}

bool operator==(const TfmScene& a, const TfmScene& b) {
  return tfm_scene_to_toml(a) == tfm_scene_to_toml(b);
}

double tfm_closure_u_mf(TfmDrag drag, double eps_s, double d_m, double rho_s, double rho_g, double mu, double g) {
  const double ef = 1.0 - eps_s;
  const double weight = eps_s * ef * ef * (rho_s - rho_g) * g;
  auto excess = [&](double u) {
    const double re = rho_g * u * d_m / mu;  // eps_f rho |u_g - u_s| d / mu with u_g = U / eps_f
    return tfm_drag_beta(drag, eps_s, re, mu, d_m) * u - weight;
  };
  double lo = 0.0, hi = 1.0;
  while (excess(hi) < 0.0 && hi < 1e3) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::optional<double> thesis_tfm_u_mf(TfmPreset preset, double pressure_bar) {
  auto find = [&](const auto& table) -> std::optional<double> {
    for (const auto& [p, u] : table)
      if (std::fabs(p - pressure_bar) <= 1e-9 * p) return u;
    return std::nullopt;
  };
  if (preset == TfmPreset::kTable54 || preset == TfmPreset::kCi) return find(kTable52);
  if (preset == TfmPreset::kRig30) return find(kTable61);
  return std::nullopt;
}

TfmScene make_tfm_scene(const TfmSceneOptions& o) {
  require(std::isfinite(o.pressure_bar) && o.pressure_bar > 0.0, "tfm scene", "pressure_bar", o.pressure_bar,
          "finite and > 0");
  if (o.excess_velocity_m_s && o.velocity_m_s)
    throw OptionError("tfm scene: excess_velocity_m_s and velocity_m_s exclude each other: give one");
  TfmScene s = preset_unchecked(o.preset, o.pressure_bar);
  if (o.excess_velocity_m_s) {
    if (!s.excess_mode) {
      s.u_mf_m_s = tfm_closure_u_mf(s.drag, s.packed_solids_fraction, s.diameter_m, s.density_kg_m3,
                                    s.gas_density_kg_m3(), s.gas_viscosity_pa_s());
    }
    s.excess_mode = true;
    s.velocity_m_s = *o.excess_velocity_m_s;
  }
  if (o.velocity_m_s) {
    s.excess_mode = false;
    s.velocity_m_s = *o.velocity_m_s;
  }
  if (o.end_s) {
    s.end_s = *o.end_s;
    // A run shorter than the preset's start-up keeps a fifth of it for the statistics' start-up.
    if (s.startup_s >= s.end_s) s.startup_s = 0.2 * s.end_s;
    for (double* iv : {&s.porosity_frame_interval_s, &s.pressure_sample_interval_s, &s.tracer_interval_s})
      *iv = std::min(*iv, s.end_s);
  }
  if (o.name) s.name = *o.name;
  s.validate();
  return s;
}

std::string tfm_scene_to_toml(const TfmScene& scene) {
  scene.validate();
  return header_text(scene) + body_text(scene);
}

std::string tfm_scene_hash(const TfmScene& scene) { return io::scene_text_hash(tfm_scene_to_toml(scene)); }

TfmScene tfm_scene_from_toml(const std::string& text, const std::string& source) {
  const toml::table root = scene_toml::parse(text, source);
  TfmScene s;
  TableReader top(root, "", source);
  top.string("name", s.name);
  top.string("preset", s.preset);
  if (const toml::table* t = top.table("domain")) {
    TableReader r(*t, "domain", source);
    r.triple("cells", s.cells);
    r.triple("size_m", s.size_m);
    r.choice(kTfmShapeNames, "shape", s.shape);
    r.choice(kTfmWallNames, "wall", s.wall);
    r.number("specularity", s.specularity);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("particles")) {
    TableReader r(*t, "particles", source);
    r.number("diameter_m", s.diameter_m);
    r.number("density_kg_m3", s.density_kg_m3);
    r.number("restitution", s.restitution);
    r.number("packed_height_m", s.packed_height_m);
    r.number("packed_solids_fraction", s.packed_solids_fraction);
    r.number("bubble_radius_m", s.bubble_radius_m);
    r.number("bubble_height_m", s.bubble_height_m);
    std::int64_t n = s.tracers_per_axis;
    r.integer("tracers_per_axis", n);
    if (n < 0 || n > 10)
      throw OptionError(source + ": particles.tracers_per_axis = " + std::to_string(n) + " violates in [0, 10]");
    s.tracers_per_axis = static_cast<int>(n);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("closures")) {
    TableReader r(*t, "closures", source);
    r.choice(kRadialModelNames, "radial", s.radial);
    r.number("eps_s_max", s.eps_s_max);
    r.choice(kTfmDragNames, "drag", s.drag);
    r.choice(kFrictionModelNames, "friction", s.friction);
    r.number("plastic_eps_s_star", s.plastic_eps_s_star);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("gas")) {
    TableReader r(*t, "gas", source);
    r.number("pressure_bar", s.pressure_bar);
    r.number("temperature_k", s.temperature_k);
    r.number("molar_mass_kg_mol", s.molar_mass_kg_mol);
    r.number("viscosity_pa_s", s.viscosity_pa_s);
    std::optional<double> excess, absolute, umf;
    r.optional_number("excess_velocity_m_s", excess);
    r.optional_number("superficial_velocity_m_s", absolute);
    r.optional_number("u_mf_m_s", umf);
    r.reject_unknown();
    if (excess && absolute)
      throw OptionError(source + ": gas.excess_velocity_m_s and gas.superficial_velocity_m_s exclude each other: "
                        "give one");
    if (excess) {
      s.excess_mode = true;
      s.velocity_m_s = *excess;
    }
    if (absolute) {
      s.excess_mode = false;
      s.velocity_m_s = *absolute;
    }
    if (excess || absolute || umf) s.u_mf_m_s = umf;
  }
  if (const toml::table* t = top.table("time")) {
    TableReader r(*t, "time", source);
    r.number("dt_s", s.dt_s);
    r.number("dt_max_s", s.dt_max_s);
    r.boolean("adaptive_dt", s.adaptive_dt);
    r.number("end_s", s.end_s);
    r.number("startup_s", s.startup_s);
    r.number("porosity_frame_interval_s", s.porosity_frame_interval_s);
    r.number("pressure_sample_interval_s", s.pressure_sample_interval_s);
    r.number("tracer_interval_s", s.tracer_interval_s);
    r.reject_unknown();
  }
  if (const toml::table* t = top.table("numerics")) {
    TableReader r(*t, "numerics", source);
    r.choice(kTfmConvectionNames, "convection", s.convection);
    r.choice(kTfmLinearSolverNames, "linear_solver", s.linear_solver);
    r.number("max_courant", s.max_courant);
    r.number("theta_initial_m2_s2", s.theta_initial_m2_s2);
    r.reject_unknown();
  }
  top.reject_unknown();
  s.validate(source);
  return s;
}

TfmScene read_tfm_scene(const std::string& path) {
  return tfm_scene_from_toml(scene_toml::read_text_file(path), path);
}

void write_tfm_scene(const TfmScene& scene, const std::string& path) {
  scene_toml::write_text_atomic(path, tfm_scene_to_toml(scene));
}

TfmOptions tfm_options(const TfmScene& s, int threads) {
  s.validate();
  TfmOptions o;
  o.cells = s.cells;
  o.size_m = s.size_m;
  if (s.shape == TfmShape::kCylinder) {
    o.mask.assign(static_cast<std::size_t>(o.cell_count()), 0);
    const double r = 0.5 * s.size_m[0], cx = 0.5 * s.size_m[0], cy = 0.5 * s.size_m[1];
    for (long c = 0; c < o.cell_count(); ++c) {
      const long i = c % s.cells[0], j = (c / s.cells[0]) % s.cells[1];
      const double x = (i + 0.5) * o.spacing(0) - cx, y = (j + 0.5) * o.spacing(1) - cy;
      o.mask[c] = x * x + y * y <= r * r ? 1 : 0;
    }
  }
  o.closures.ktgf.radial = s.radial;
  o.closures.ktgf.eps_s_max = s.eps_s_max;
  o.closures.ktgf.restitution = s.restitution;
  o.closures.ktgf.d_m = s.diameter_m;
  o.closures.ktgf.rho_s_kg_m3 = s.density_kg_m3;
  o.closures.drag = s.drag;
  o.closures.friction = s.friction;
  o.closures.plastic.eps_s_star = s.plastic_eps_s_star;
  if (s.friction == FrictionModel::kJohnsonJackson) o.closures.johnson_jackson.eps_s_max = std::min(0.62, s.eps_s_max);
  o.gas_density_kg_m3 = s.gas_density_kg_m3();
  o.gas_viscosity_pa_s = s.gas_viscosity_pa_s();
  o.superficial_velocity_m_s = s.superficial_velocity_m_s();
  o.wall = s.wall;
  o.specularity = s.specularity;
  o.convection = s.convection;
  o.linear_solver = s.linear_solver;
  o.dt_s = s.dt_s;
  o.dt_max_s = s.dt_max_s;
  o.dt_min_s = std::min(1e-8, s.dt_s);
  o.adaptive_dt = s.adaptive_dt;
  o.max_courant = s.max_courant;
  o.theta_initial_m2_s2 = s.theta_initial_m2_s2;
  o.threads = std::max(1, threads);
  o.validate();
  return o;
}

void set_initial_state(const TfmScene& s, TfmSolver& solver) {
  const auto& o = solver.options();
  const double w = s.size_m[0];
  for (long c = 0; c < solver.cell_count(); ++c) {
    if (!solver.in_domain(c)) continue;
    const auto x = solver.cell_centre(c);
    double eps = x[2] < s.packed_height_m ? s.packed_solids_fraction : 0.0;
    if (s.bubble_radius_m > 0.0) {
      for (double xw : {0.0, w}) {
        const double dx = x[0] - xw, dz = x[2] - s.bubble_height_m;
        if (dx * dx + dz * dz < s.bubble_radius_m * s.bubble_radius_m) eps = 0.0;
      }
    }
    solver.eps_s()[c] = eps;
    solver.theta()[c] = s.theta_initial_m2_s2;
  }
  // eps_g u_g = U on every z face between domain cells and at the inflow and outlet.
  const long nxy = static_cast<long>(o.cells[0]) * o.cells[1];
  auto& wz = solver.gas_velocity(2);
  for (long f = 0; f < static_cast<long>(wz.size()); ++f) {
    const long above = f < solver.cell_count() ? f : -1, below = f >= nxy ? f - nxy : -1;
    const bool a_in = above >= 0 && solver.in_domain(above), b_in = below >= 0 && solver.in_domain(below);
    if (!a_in && !b_in) continue;
    if (above >= 0 && below >= 0 && !(a_in && b_in)) continue;  // wall against a masked cell
    double es = 0.0;
    if (a_in && b_in) es = 0.5 * (solver.eps_s()[above] + solver.eps_s()[below]);
    else es = solver.eps_s()[a_in ? above : below];
    wz[f] = o.superficial_velocity_m_s / (1.0 - es);
  }
}

std::array<std::vector<double>, 3> initial_tracers(const TfmScene& s) {
  std::array<std::vector<double>, 3> p;
  if (s.tracers_per_axis == 0) return p;
  TfmOptions o = tfm_options(s, 1);
  TfmSolver tmp(o);
  set_initial_state(s, tmp);
  const int n = s.tracers_per_axis;
  int na[3];
  for (int a = 0; a < 3; ++a) na[a] = s.cells[a] > 1 ? n : 1;
  for (long c = 0; c < tmp.cell_count(); ++c) {
    if (!tmp.in_domain(c) || tmp.eps_s()[c] <= 0.0) continue;
    const auto x = tmp.cell_centre(c);
    for (int k = 0; k < na[2]; ++k)
      for (int j = 0; j < na[1]; ++j)
        for (int i = 0; i < na[0]; ++i) {
          const int q[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            const double h = o.spacing(a);
            p[a].push_back(x[a] - 0.5 * h + (q[a] + 0.5) * h / na[a]);
          }
        }
  }
  return p;
}

}  // namespace ect::sim::tfm
