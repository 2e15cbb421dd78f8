#pragma once
// The DEM-only benchmark cases of shared/bench (README, in.lammps_bench, in.liggghts_bench,
// gen_data.py), so that `ect dpm bench` and bench/bench_dpm run exactly the physics the LAMMPS and
// LIGGGHTS figures were measured with:
//   packing: gen_data.py N spacing (jittered lattice, d = 0.5 mm, rho = 925 kg/m^3, box
//            0.025 x 0.025 x 0.1 m, velocities N(0, 0.05 m/s), seed 12345), reproduced here with
//            CPython's Mersenne Twister stream and the data file's printed precision, so the
//            written data file is byte-identical to gen_data.py's;
//   physics: ContactModel::kLammpsHookeHistory, kn 200 N/m, kt 2/7 kn, gamma_n 11518 1/s,
//            gamma_t gamma_n / 2, mu 0.1, six frictional walls, gravity, velocity Verlet,
//            dt 1.9e-6 s, skin 0.1 mm;
//   cases:   20k (gen_data.py 20000 1.2; NSETTLE 5000, NRUN 20000) and 286k (286000 1.02;
//            1000, 2000). Metric: particle-steps/s = N * NRUN / wall time of phase 2.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"
#include "ect/sim/dpm/dem.hpp"

namespace ect::sim::dpm {

enum class BenchCase { k20k, k286k };
inline constexpr std::array<std::pair<BenchCase, std::string_view>, 2> kBenchCaseNames{{
    {BenchCase::k20k, "20k"},
    {BenchCase::k286k, "286k"},
}};
inline std::string to_string(BenchCase c) { return enum_to_string(kBenchCaseNames, c); }
inline BenchCase bench_case_from_string(std::string_view s) { return enum_from_string(kBenchCaseNames, s, "case"); }

// Monodisperse packing as in a LAMMPS data file (positions [m], velocities [m/s]).
struct BenchPacking {
  std::vector<std::array<double, 3>> position, velocity;
  double diameter_m = 0.5e-3;
  double density_kg_m3 = 925.0;
  double spacing_factor = 1.2;  // lattice spacing / d (written into the header line)
};

// gen_data.py N out spacing_factor, in memory.
BenchPacking generate_bench_packing(int n, double spacing_factor);
// LAMMPS data file with "Atoms" (id type diameter density x y z) and optional "Velocities".
BenchPacking read_lammps_data(const std::string& path);
// Writes the packing as gen_data.py does (temporary name, then rename).
void write_lammps_data(const BenchPacking& packing, const std::string& path);

// The shared benchmark's physics for a given thread count.
DemOptions lammps_bench_options(int threads);

struct BenchCaseOptions {
  BenchCase which = BenchCase::k20k;
  std::string data_path;  // read this data file instead of generating the case's packing
  long nsettle = -1;      // phase 1 steps; < 0: the case's NSETTLE
  long nrun = -1;         // phase 2 steps; < 0: the case's NRUN
  int threads = 1;
  bool reverse_order = false;  // particles stored in reverse id order: other round-off, same physics
  void validate() const;
};

struct BenchPhase {
  long steps = 0;
  long end_step = 0;
  double wall_seconds = 0, cpu_seconds = 0;  // cpu: process CPU time, all threads
  double particle_steps_per_s = 0;           // N * steps / wall time
  double particle_steps_per_cpu_s = 0;       // N * steps / CPU time
  double kinetic_energy_j = 0, rotational_energy_j = 0;
  double coordination = 0;  // 2 * touching pairs / N (LAMMPS compute contact/atom, averaged)
  double bed_top_m = 0;     // highest particle centre
  long list_rebuilds = 0;
  double max_overlap_fraction = 0;
  // FNV-1a 64 of the bits of positions, velocities and spins at the end of the phase: equal
  // digests mean bit-identical runs (for comparing builds and thread counts).
  std::uint64_t state_digest = 0;
};

struct BenchCaseSummary {
  long particles = 0;
  int threads = 1;
  double setup_seconds = 0;
  BenchPhase settle, run;
};

// Runs phase 1 and phase 2; `phase_done` (optional) is called after each phase.
BenchCaseSummary run_bench_case(const BenchCaseOptions& options,
                                const std::function<void(const char* phase, const BenchPhase&)>& phase_done = {});

}  // namespace ect::sim::dpm
