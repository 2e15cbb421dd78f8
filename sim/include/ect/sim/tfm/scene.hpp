#pragma once
// TFM scenes: everything one two-fluid run needs (box or cylinder, particles and closures, gas and
// inflow, time step and sampling, tracers), the presets of `ect tfm scene` (design note 2.7), their
// TOML files, and the builders that turn a scene into TfmOptions and the initial state.
//
// Gas: nitrogen at [gas] pressure_bar and temperature_k, constant density (ideal gas) and Sutherland
//   viscosity (the same derivation as the DPM scenes, analysis::nitrogen), or, for the OpenFOAM
//   side-by-side, [gas] molar_mass_kg_mol and viscosity_pa_s given explicitly (air of the tutorial).
// Inflow: excess mode u_sup = u_mf + excess (thesis 5.4: 0.177 m/s at every pressure; ch. 6: 0.30 m/s
//   for the rig) with u_mf from [gas] u_mf_m_s, or absolute mode (u_sup itself).
//   Presets fill u_mf_m_s from the thesis: Table 5.2 (table5.4, ci: 0.088 ... 0.033 m/s at 1 ... 64 bar)
//   and Table 6.1 (rig30: 0.30 ... 0.10 m/s at 1 ... 20 bar); at another pressure from the drag
//   closure's own u_mf at the packed solids fraction (tfm_closure_u_mf), which the header says.
// Initial state (thesis 2.3, Fig. 2.4; design note 2.4): eps_s = packed_solids_fraction below
//   packed_height_m, two empty half bubbles of bubble_radius_m centred on the two x walls at
//   bubble_height_m (defaults W/4 and H0/2, our choice), gas at eps_g u_g = U everywhere, solids at rest,
//   theta = theta_initial. A cylinder (rig30) is a mask of the box: cells whose centre lies inside the
//   circle of diameter size_m.x centred in the x-y box.
// Tracers (5.2.3): n x n (x n in 3-D) per cell holding solids at t = 0, on a regular sub-lattice.
// TOML: tables [domain], [particles], [closures], [gas], [time], [numerics]; a missing key takes
//   TfmScene{}'s value (table5.4 at 1 bar); unknown keys and wrong types are errors naming the file,
//   the key and the allowed keys; scene_to_toml() is canonical (write -> read -> write is identical).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/sim/tfm/solver.hpp"

namespace ect::sim::tfm {

// table5.4: the thesis's TFM (Table 5.4); rig30: the 30 cm pressurised rig of ch. 6 (cylinder, LLDPE
// 1.1 mm); fluidisedBed: OpenFOAM's twoPhaseEulerFoam tutorial (for the side-by-side); ci: a coarse
// table5.4 for CI (10 x 1 x 40, 0.5 s).
enum class TfmPreset { kTable54, kRig30, kFluidisedBed, kCi };
inline constexpr std::array<std::pair<TfmPreset, std::string_view>, 4> kTfmPresetNames{{
    {TfmPreset::kTable54, "table5.4"},
    {TfmPreset::kRig30, "rig30"},
    {TfmPreset::kFluidisedBed, "fluidisedBed"},
    {TfmPreset::kCi, "ci"},
}};
inline std::string to_string(TfmPreset p) { return enum_to_string(kTfmPresetNames, p); }
inline TfmPreset tfm_preset_from_string(std::string_view s) { return enum_from_string(kTfmPresetNames, s, "preset"); }

enum class TfmShape { kBox, kCylinder };
inline constexpr std::array<std::pair<TfmShape, std::string_view>, 2> kTfmShapeNames{{
    {TfmShape::kBox, "box"},
    {TfmShape::kCylinder, "cylinder"},
}};
inline std::string to_string(TfmShape s) { return enum_to_string(kTfmShapeNames, s); }
inline TfmShape tfm_shape_from_string(std::string_view s) { return enum_from_string(kTfmShapeNames, s, "shape"); }

// The defaults are table5.4 at 1 bar.
struct TfmScene {
  std::string name = "table5.4-1bar";  // letters, digits, '.', '_', '-'
  std::string preset = "table5.4";

  // [domain]
  std::array<int, 3> cells{20, 1, 80};
  std::array<double, 3> size_m{0.025, 0.003, 0.1};
  TfmShape shape = TfmShape::kBox;
  TfmWall wall = TfmWall::kPartialSlip;
  double specularity = 0.05;

  // [particles]
  double diameter_m = 0.5e-3;
  double density_kg_m3 = 925.0;
  double restitution = 0.8;
  double packed_height_m = 0.05;          // H0 (aspect ratio 2)
  double packed_solids_fraction = 0.6;    // eps_s below H0 at t = 0
  double bubble_radius_m = 6.25e-3;       // initial half bubbles, 0 = none
  double bubble_height_m = 0.025;
  int tracers_per_axis = 5;               // per active axis and filled cell; 0 = no tracers

  // [closures]
  RadialModel radial = RadialModel::kMaAhmadi;
  double eps_s_max = kMaAhmadiEpsMax;
  TfmDrag drag = TfmDrag::kKochHill;
  FrictionModel friction = FrictionModel::kPlastic;
  double plastic_eps_s_star = 0.63;

  // [gas]
  double pressure_bar = 1.0;
  double temperature_k = 293.15;
  double molar_mass_kg_mol = 0.0;  // 0 = nitrogen (28.0134 g/mol)
  double viscosity_pa_s = 0.0;     // 0 = Sutherland nitrogen at temperature_k
  bool excess_mode = true;         // true: velocity_m_s is u_sup - u_mf; false: u_sup itself
  double velocity_m_s = 0.177;
  std::optional<double> u_mf_m_s = 0.088;  // thesis Table 5.2 at 1 bar

  // [time]
  double dt_s = 2e-5;            // Table 5.4 (first step; the control may lower it)
  double dt_max_s = 2e-5;
  bool adaptive_dt = true;
  double end_s = 12.0;           // Table 5.4
  double startup_s = 1.0;        // thesis 5.3: the first second is start-up
  double porosity_frame_interval_s = 0.01;
  double pressure_sample_interval_s = 0.004;
  double tracer_interval_s = 0.1;

  // [numerics]
  TfmConvection convection = TfmConvection::kVanLeer;
  TfmLinearSolver linear_solver = TfmLinearSolver::kAuto;
  double max_courant = 0.3;
  double theta_initial_m2_s2 = 1e-4;

  double pressure_pa() const { return pressure_bar * 1e5; }
  double gas_density_kg_m3() const;
  double gas_viscosity_pa_s() const;
  double superficial_velocity_m_s() const;
  // Every value: the message names the key as in the file (e.g. particles.diameter_m), its value and the
  // constraint; `where` (default "tfm scene '<name>'") prefixes it.
  void validate(const std::string& where = "") const;
};
bool operator==(const TfmScene& a, const TfmScene& b);

// u_mf [m/s] from the force balance of the drag closure at incipient fluidisation:
// beta(eps_s, Re(U)) U = eps_s eps_g^2 (rho_s - rho_g) g (bisection, 1e-12 relative).
double tfm_closure_u_mf(TfmDrag drag, double eps_s, double d_m, double rho_s_kg_m3, double rho_g_kg_m3,
                        double mu_pa_s, double g_m_s2 = 9.81);

// The thesis's u_mf for the preset at this pressure (Table 5.2 or 6.1), if listed.
std::optional<double> thesis_tfm_u_mf(TfmPreset preset, double pressure_bar);

struct TfmSceneOptions {
  TfmPreset preset = TfmPreset::kTable54;
  double pressure_bar = 1.0;
  std::optional<double> excess_velocity_m_s;  // excludes velocity_m_s
  std::optional<double> velocity_m_s;         // u_sup
  std::optional<double> end_s;  // at or below the preset's start-up: start-up = end_s / 5
  std::optional<std::string> name;
};
// A preset at a pressure; the domain is twice as high at >= 32 bar for table5.4/ci (thesis 5.4:
// "extended" for high pressures; the factor is our choice). Validated.
TfmScene make_tfm_scene(const TfmSceneOptions& options);

TfmScene tfm_scene_from_toml(const std::string& text, const std::string& source);
TfmScene read_tfm_scene(const std::string& path);
std::string tfm_scene_to_toml(const TfmScene& scene);  // validates first
void write_tfm_scene(const TfmScene& scene, const std::string& path);  // temporary + rename
std::string tfm_scene_hash(const TfmScene& scene);  // io::scene_text_hash(tfm_scene_to_toml(scene))

// Builders (the scene is validated first).
TfmOptions tfm_options(const TfmScene& scene, int threads);
// Sets eps_s, theta and the gas velocity of a solver made from tfm_options(scene).
void set_initial_state(const TfmScene& scene, TfmSolver& solver);
// Tracer start positions (x, y, z each) [m].
std::array<std::vector<double>, 3> initial_tracers(const TfmScene& scene);

}  // namespace ect::sim::tfm
