#pragma once
// The TFM side by side with OpenFOAM v1912's twoPhaseEulerFoam (`ect tfm bench --openfoam`; Debian
// package openfoam, installed by scripts/bench-tfm.sh, never needed by the tests): a case written from
// a TfmScene, run with blockMesh + twoPhaseEulerFoam, its log and fields parsed, and ours run on the
// same scene for the same simulated time.
//
// The case (write_openfoam_case), every file written here from the scene's values:
//   axes: our z (vertical) is OpenFOAM's y (g = (0 -9.81 0), as its tutorials); our y (depth) is its z.
//     One hex block of nx x nz x ny cells, simpleGrading (1 1 1); ny = 1 makes the depth patches `empty`
//     (2-D). blockMesh numbers cells x fastest, then its y (our z), then its z (our y): for ny = 1 that is
//     our cell order c = iz nx + ix.
//   patches: inlet (bottom), outlet (top), walls (x sides; and the depth sides when ny > 1).
//   gas (air): laminar, perfectGas with the scene's molar mass and viscosity, T uniform at the scene's
//     temperature (twoPhaseEulerFoam always solves the energy equations; with no temperature difference
//     they change nothing but cost time, which is counted), interstitialInletVelocity U/(1 - eps_s) at
//     the inlet, prghPressure at the outlet at the scene's pressure.
//   solids: kineticTheory with equilibrium off (a granular-temperature PDE, as ours), restitution e,
//     alphaMax = eps_s_max, Lun granular pressure, Gidaspow viscosity and conductivity, radial model and
//     frictional stress as the scene (below), drag GidaspowErgunWenYu, no virtual mass, lift or
//     turbulent dispersion (ours has none); at the walls JohnsonJacksonParticleSlip with the scene's
//     specularity (ours: Johnson-Jackson partial slip) and zeroGradient theta (ours: no theta flux);
//     solids at rest at inlet and outlet; theta fixedValue theta_initial at the inlet.
//   time: deltaT = the scene's dt_s, fixed (adjustTimeStep no), endTime = steps x dt, written once at the
//     end (ASCII); 3 outer correctors (the tutorial's), p_rgh GAMG to p_tolerance (1e-8 Pa, the
//     tutorial's), alpha with MULES, van Leer for alpha as ours.
//   initial state: alpha.particles per cell from set_initial_state (the same bed as ours).
// What v1912 lacks is refused by write_openfoam_case and replaced by openfoam_comparable: Koch-Hill,
// Van der Hoef and HKL drag (-> ergun-wen-yu, which v1912 calls GidaspowErgunWenYu), the Ma-Ahmadi g0
// (-> sinclair-jackson), the plastic packing limiter (-> johnson-jackson), a cylinder (mask; refused),
// slip walls (refused). The viscosity and conductivity differ (ours: Table 2.3 / Nieuwland; OpenFOAM:
// Gidaspow), as the bench prints.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "ect/sim/tfm/scene.hpp"

namespace ect::sim::tfm {

struct OpenFoamCaseOptions {
  long steps = 500;           // time steps at the scene's dt_s, >= 1
  int outer_correctors = 3;   // PIMPLE nOuterCorrectors, >= 1
  double p_tolerance_pa = 1e-8;  // absolute tolerance of p_rgh, > 0
  void validate() const;
};

// The scene with the closures both codes have (changes listed in *changes when given, one line each,
// e.g. "drag koch-hill -> ergun-wen-yu"). Validated; a cylinder or slip walls stay (and are refused
// by write_openfoam_case).
TfmScene openfoam_comparable(const TfmScene& scene, std::vector<std::string>* changes = nullptr);

// Writes the case into `dir` (created; files inside it are overwritten, nothing else is touched).
// Throws OptionError naming the scene key if the scene is not representable (see above).
void write_openfoam_case(const TfmScene& scene, const std::string& dir, const OpenFoamCaseOptions& options);

// What a twoPhaseEulerFoam log says: one entry per "Time = t" step with the "ExecutionTime = s"
// that follows it, and the "PIMPLE: iteration k" lines (outer iterations) of all steps.
struct OpenFoamLog {
  std::vector<double> time_s, execution_s;
  long outer_iterations = 0;
  bool ended = false;  // the log has "End"
  long steps() const { return static_cast<long>(time_s.size()); }
  // cells x steps / CPU seconds over the steps after the first tenth (start-up and the first, slow
  // steps excluded, as shared/bench/README.md); 0 with fewer than 10 steps.
  double cell_steps_per_s(long cells) const;
};
// Throws DataError naming `name` if no step is found.
OpenFoamLog parse_openfoam_log(const std::string& text, const std::string& name);

// The physics cross-check of the bench: bed height (below which 99 % of the solids volume lies) and
// the mean solids fraction in `bands` equal horizontal bands of the domain, from a solids-fraction
// field in our cell order (nx x ny x nz; mask ignored: box scenes only).
struct BedProfile {
  double bed_height_m = 0;
  double band_height_m = 0;
  std::vector<double> band_eps_s;  // bottom first
};
BedProfile bed_profile(const std::vector<double>& eps_s, const std::array<int, 3>& cells,
                       const std::array<double, 3>& size_m, int bands);

struct TfmBenchOptions {
  long steps = 500;       // steps of the scene's dt_s (OpenFOAM's count; ours runs the same simulated time)
  int threads = 1;        // ours; OpenFOAM runs serial
  bool openfoam = false;  // run twoPhaseEulerFoam too
  std::string work_dir = "tfm-bench";
  int bands = 10;
  void validate() const;
};

struct TfmBenchSide {
  std::string code;         // "libect" or "openfoam"
  std::string command;      // what ran
  long steps = 0;
  double simulated_s = 0;
  double wall_s = 0;        // whole run (OpenFOAM: its last ExecutionTime, CPU s)
  double cell_steps_per_s = 0;
  double outer_iterations_per_step = 0;  // ours: 1 pass per accepted step, rejected steps counted
  BedProfile profile;
};

struct TfmBenchResult {
  std::string scene;
  long cells = 0;
  double dt_s = 0;
  std::vector<std::string> closure_changes;  // what openfoam_comparable changed (both codes run them)
  TfmBenchSide ours;
  std::optional<TfmBenchSide> openfoam;
  std::string case_dir;
};

// Runs ours (and OpenFOAM with options.openfoam) on openfoam_comparable(scene). Throws Error with the
// install command if blockMesh or twoPhaseEulerFoam is not found (OpenFOAM's bashrc is sourced from
// /usr/share/openfoam/etc/bashrc), or with the log's path if a program fails.
TfmBenchResult run_tfm_bench(const TfmScene& scene, const TfmBenchOptions& options);

}  // namespace ect::sim::tfm
