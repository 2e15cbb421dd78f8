// DEM-only benchmark on the shared LIGGGHTS/LAMMPS case (shared/bench: in.lammps_bench,
// in.liggghts_bench, gen_data.py); the case itself lives in the library
// (ect/sim/dpm/bench_case.hpp) and is also `ect dpm bench`.
// Phase 1 (NSETTLE steps) collapses the lattice; phase 2 (NRUN steps) is the timed figure,
// particle-steps/s = N * NRUN / phase-2 wall time, as the README measures LAMMPS and LIGGGHTS.
//
// usage: bench_dpm [--case 20k|286k] [--data FILE] [--nsettle N] [--nrun N] [--threads N]
//                  [--reverse-order] [--write-data FILE] [--save-state FILE] [--load-state FILE]
// --write-data writes the generated packing as a LAMMPS data file (byte-identical to
// gen_data.py's); --reverse-order stores the particles in reverse order: the same physics with
// different round-off, i.e. another realisation of the chaotic settling.
// --save-state F runs NSETTLE steps and writes DemSystem::save_state() to F; --load-state F
// restores such a state and times NRUN steps from there (profiling the packed bed without
// re-running the settling; the figures continue the uninterrupted run bit for bit).
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>

#include "ect/sim/dpm/bench_case.hpp"

using namespace ect::sim::dpm;

int main(int argc, char** argv) {
  BenchCaseOptions o;
  std::string write_path, save_path, load_path;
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
      else if (a == "--save-state") save_path = next();
      else if (a == "--load-state") load_path = next();
      else throw std::runtime_error("unknown argument " + a);
    }
    if (!write_path.empty()) {
      const bool big = o.which == BenchCase::k286k;
      write_lammps_data(generate_bench_packing(big ? 286000 : 20000, big ? 1.02 : 1.2), write_path);
      std::cout << "wrote " << write_path << "\n";
      return 0;
    }
    if (!save_path.empty() || !load_path.empty()) {
      const bool big = o.which == BenchCase::k286k;
      const BenchPacking pk = o.data_path.empty() ? generate_bench_packing(big ? 286000 : 20000, big ? 1.02 : 1.2)
                                                  : read_lammps_data(o.data_path);
      ParticleStore particles;
      for (std::size_t i = 0; i < pk.position.size(); ++i)
        particles.add_sphere(pk.position[i][0], pk.position[i][1], pk.position[i][2], pk.diameter_m,
                             pk.density_kg_m3, pk.velocity[i][0], pk.velocity[i][1], pk.velocity[i][2],
                             static_cast<std::int64_t>(i + 1));
      DemSystem s(lammps_bench_options(o.threads), std::move(particles));
      if (!save_path.empty()) {
        s.run(o.nsettle >= 0 ? o.nsettle : 15000);
        const std::vector<std::uint8_t> bytes = s.save_state();
        std::ofstream f(save_path, std::ios::binary);
        f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        if (!f) throw std::runtime_error("cannot write " + save_path);
        std::printf("saved the state at step %ld (%zu bytes) to %s\n", s.step_count(), bytes.size(), save_path.c_str());
        return 0;
      }
      std::ifstream f(load_path, std::ios::binary);
      if (!f) throw std::runtime_error("cannot read " + load_path);
      const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      s.restore_state(bytes);
      const long steps = o.nrun >= 0 ? o.nrun : 3000;
      const double c0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
      const DemSummary r = s.run(steps);
      const double cpu = static_cast<double>(std::clock()) / CLOCKS_PER_SEC - c0;
      std::printf("from state: steps %ld-%ld  KE %.17g J  rebuilds %ld  wall %.2f s  cpu %.2f s  %.3e particle-steps/s "
                  "(wall)  %.3e (cpu), threads %d\n",
                  s.step_count() - steps, s.step_count(), r.kinetic_energy_j, r.list_rebuilds, r.wall_seconds, cpu,
                  r.particle_steps_per_s, static_cast<double>(s.particles().size()) * steps / cpu, o.threads);
      return 0;
    }
    long np = 0;
    const BenchCaseSummary s = run_bench_case(o, [&](const char* name, const BenchPhase& b) {
      // Wall-clock particle-steps/s is the README's figure; the process CPU time (all threads) is
      // printed too, because on a shared machine the wall clock also counts waiting for a core.
      std::printf(
          "%-8s step %6ld  KE %.4e J  rot KE %.4e J  coordination %.3f  bed top %.3f mm  rebuilds %ld  max "
          "overlap %.3g d  wall %.2f s  cpu %.2f s  %.3e particle-steps/s (wall)  %.3e (cpu)  digest %016llx\n",
          name, b.end_step, b.kinetic_energy_j, b.rotational_energy_j, b.coordination, b.bed_top_m * 1e3,
          b.list_rebuilds, b.max_overlap_fraction, b.wall_seconds, b.cpu_seconds, b.particle_steps_per_s,
          b.particle_steps_per_cpu_s, static_cast<unsigned long long>(b.state_digest));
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
