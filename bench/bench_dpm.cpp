// DEM-only benchmark on the shared LIGGGHTS/LAMMPS case (shared/bench: in.lammps_bench,
// in.liggghts_bench, gen_data.py); the case itself lives in the library
// (ect/sim/dpm/bench_case.hpp) and is also `ect dpm bench`.
// Phase 1 (NSETTLE steps) collapses the lattice; phase 2 (NRUN steps) is the timed figure,
// particle-steps/s = N * NRUN / phase-2 wall time, as the README measures LAMMPS and LIGGGHTS.
//
// usage: bench_dpm [--case 20k|286k] [--data FILE] [--nsettle N] [--nrun N] [--threads N]
//                  [--reverse-order] [--write-data FILE]
// --write-data writes the generated packing as a LAMMPS data file (byte-identical to
// gen_data.py's); --reverse-order stores the particles in reverse order: the same physics with
// different round-off, i.e. another realisation of the chaotic settling.
#include <cstdio>
#include <iostream>
#include <string>

#include "ect/sim/dpm/bench_case.hpp"

using namespace ect::sim::dpm;

int main(int argc, char** argv) {
  BenchCaseOptions o;
  std::string write_path;
  try {
    for (int k = 1; k < argc; ++k) {
      const std::string a = argv[k];
      auto next = [&]() -> std::string {
        if (k + 1 >= argc) throw std::runtime_error(a + " needs a value");
        return argv[++k];
      };
      if (a == "--case") o.which = bench_case_from_string(next());
      else if (a == "--data") o.data_path = next();
      else if (a == "--nsettle") o.nsettle = std::stol(next());
      else if (a == "--nrun") o.nrun = std::stol(next());
      else if (a == "--threads") o.threads = std::stoi(next());
      else if (a == "--write-data") write_path = next();
      else if (a == "--reverse-order") o.reverse_order = true;
      else throw std::runtime_error("unknown argument " + a);
    }
    if (!write_path.empty()) {
      const bool big = o.which == BenchCase::k286k;
      write_lammps_data(generate_bench_packing(big ? 286000 : 20000, big ? 1.02 : 1.2), write_path);
      std::cout << "wrote " << write_path << "\n";
      return 0;
    }
    long np = 0;
    const BenchCaseSummary s = run_bench_case(o, [&](const char* name, const BenchPhase& b) {
      // Wall-clock particle-steps/s is the README's figure; the process CPU time (all threads) is
      // printed too, because on a shared machine the wall clock also counts waiting for a core.
      std::printf(
          "%-8s step %6ld  KE %.4e J  rot KE %.4e J  coordination %.3f  bed top %.3f mm  rebuilds %ld  max "
          "overlap %.3g d  wall %.2f s  cpu %.2f s  %.3e particle-steps/s (wall)  %.3e (cpu)\n",
          name, b.end_step, b.kinetic_energy_j, b.rotational_energy_j, b.coordination, b.bed_top_m * 1e3,
          b.list_rebuilds, b.max_overlap_fraction, b.wall_seconds, b.cpu_seconds, b.particle_steps_per_s,
          b.particle_steps_per_cpu_s);
      std::fflush(stdout);
    });
    np = s.particles;
    std::printf("bench_dpm: case %s, N = %ld, threads = %d, setup %.3f s\n", to_string(o.which).c_str(), np,
                s.threads, s.setup_seconds);
  } catch (const std::exception& e) {
    std::cerr << "bench_dpm: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
