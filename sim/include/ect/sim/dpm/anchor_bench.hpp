#pragma once
// The DEM benchmark run side by side with the anchors LAMMPS and LIGGGHTS (shared/bench): the
// same packing (bench_case.hpp writes gen_data.py's data file byte for byte), the same physics
// (gran/hooke/history: kn 200 N/m, kt 2/7 kn, gamma_n 11518 1/s, gamma_t gamma_n / 2, mu 0.1,
// six frictional walls, gravity, nve/sphere, dt 1.9e-6 s, skin 0.1 mm), two runs (NSETTLE, NRUN)
// in one process, thermo every 5000 steps with kinetic and rotational energy, mean coordination
// and the highest centre. The input files are written by this library from those values.
//
// The programs are Debian's `lmp` (package lammps) and `liggghts` (package liggghts); they are
// found on PATH and never needed by the tests (scripts/bench-anchors.sh installs them). With
// ranks > 1 they run under `mpirun --allow-run-as-root -np N --bind-to core`; the inputs force
// `processors * * 1` (the bed fills only the bottom: a z split would put every particle on one rank).
//
// Metric: particle-steps/s of the second run = atoms x steps / its "Loop time".
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"

namespace ect::sim::dpm {

enum class AnchorCode { kLammps, kLiggghts };
inline constexpr std::array<std::pair<AnchorCode, std::string_view>, 2> kAnchorCodeNames{{
    {AnchorCode::kLammps, "lammps"},
    {AnchorCode::kLiggghts, "liggghts"},
}};
inline std::string to_string(AnchorCode c) { return enum_to_string(kAnchorCodeNames, c); }
inline AnchorCode anchor_code_from_string(std::string_view s) { return enum_from_string(kAnchorCodeNames, s, "anchor"); }

// The input script of the shared benchmark for `code` (variables NSETTLE, NRUN, DATA).
std::string anchor_input(AnchorCode code);

struct AnchorPhase {
  long steps = 0;
  long atoms = 0;
  int procs = 0;
  double loop_s = 0;                // "Loop time"
  double particle_steps_per_s = 0;  // atoms x steps / loop_s
  // Last thermo line of the phase (step, ke, rotational ke, mean contacts per atom, highest z).
  long end_step = 0;
  double kinetic_energy_j = 0, rotational_energy_j = 0, coordination = 0, bed_top_m = 0;
};

struct AnchorRun {
  AnchorCode code = AnchorCode::kLammps;
  std::string program;  // the command that ran
  std::string log_path;
  AnchorPhase settle, run;
};

// Parses a LAMMPS/LIGGGHTS log (screen output) of the benchmark input: two "Loop time of T on P
// procs for N steps with M atoms" lines and the thermo lines before them. Throws DataError naming
// the log if a phase is missing.
AnchorRun parse_anchor_log(AnchorCode code, const std::string& text, const std::string& log_name);

struct AnchorOptions {
  AnchorCode code = AnchorCode::kLammps;
  std::string data_path;      // LAMMPS data file (write_lammps_data of the case's packing)
  std::string work_dir;       // input and log go here
  long nsettle = 5000, nrun = 20000;
  int ranks = 1;              // MPI ranks (mpirun when > 1)
  void validate() const;
};

// Writes the input into work_dir, runs the program and parses its log. Throws Error with the
// install command if the program is not on PATH, or with the log's path if it fails.
AnchorRun run_anchor(const AnchorOptions& options);

}  // namespace ect::sim::dpm
