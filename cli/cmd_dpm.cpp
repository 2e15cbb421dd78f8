// ect dpm bench: the DEM-only benchmark of shared/bench (20k or 286k case, LAMMPS hooke/history
// physics), printing particle-steps/s of both phases and the physics cross-check figures. The
// case lives in the library (ect/sim/dpm/bench_case.hpp). Other `ect dpm` subcommands (scene,
// run, verify) come with the gas solver.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "ect/sim/dpm/bench_case.hpp"

namespace ect::cli {
namespace {

struct DpmBenchArgs {
  std::string which = "20k";
  std::string data;
  long nsettle = -1, nrun = -1;
  int threads = 1;
  bool reverse_order = false;
  bool json = false;
};

nlohmann::json phase_json(const sim::dpm::BenchPhase& b) {
  return {{"steps", b.steps},
          {"end_step", b.end_step},
          {"wall_s", b.wall_seconds},
          {"cpu_s", b.cpu_seconds},
          {"particle_steps_per_s", b.particle_steps_per_s},
          {"particle_steps_per_cpu_s", b.particle_steps_per_cpu_s},
          {"kinetic_energy_j", b.kinetic_energy_j},
          {"rotational_energy_j", b.rotational_energy_j},
          {"coordination", b.coordination},
          {"bed_top_m", b.bed_top_m},
          {"list_rebuilds", b.list_rebuilds},
          {"max_overlap_fraction", b.max_overlap_fraction}};
}

int run_bench(const DpmBenchArgs& a) {
  sim::dpm::BenchCaseOptions o;
  o.which = sim::dpm::bench_case_from_string(a.which);
  o.data_path = a.data;
  o.nsettle = a.nsettle;
  o.nrun = a.nrun;
  o.threads = a.threads;
  o.reverse_order = a.reverse_order;
  const auto s = sim::dpm::run_bench_case(o, [&](const char* name, const sim::dpm::BenchPhase& b) {
    if (a.json) return;
    std::printf("%-7s step %6ld  KE %.4e J  coordination %.3f  bed top %.3f mm  rebuilds %ld  %.3e particle-steps/s "
                "(wall, %.2f s)  %.3e (cpu)\n",
                name, b.end_step, b.kinetic_energy_j, b.coordination, b.bed_top_m * 1e3, b.list_rebuilds,
                b.particle_steps_per_s, b.wall_seconds, b.particle_steps_per_cpu_s);
    std::fflush(stdout);
  });
  if (a.json) {
    nlohmann::json j = {{"case", a.which},         {"particles", s.particles},        {"threads", s.threads},
                        {"setup_s", s.setup_seconds}, {"settle", phase_json(s.settle)}, {"run", phase_json(s.run)}};
    std::cout << j.dump(2) << "\n";
  }
  return kExitOk;
}

const CommandRegistrar kRegistrar("dpm", [](CLI::App& app) {
  auto a = std::make_shared<DpmBenchArgs>();
  auto* dpm = app.add_subcommand("dpm", "Discrete particle model (soft-sphere CFD-DEM); for now the DEM benchmark");
  dpm->require_subcommand(1);
  auto* bench = dpm->add_subcommand(
      "bench", "DEM-only benchmark of shared/bench (LAMMPS gran/hooke/history physics, velocity Verlet, dt 1.9e-6 s)");
  bench->add_option("--case", a->which, "20k (NSETTLE 5000, NRUN 20000) | 286k (1000, 2000)")->capture_default_str();
  bench->add_option("--data", a->data, "LAMMPS data file to read instead of generating the case (gen_data.py format)");
  bench->add_option("--nsettle", a->nsettle, "Phase-1 steps (default: the case's)");
  bench->add_option("--nrun", a->nrun, "Phase-2 steps, the timed phase (default: the case's)");
  bench->add_option("--threads", a->threads, "OpenMP threads")->capture_default_str();
  bench->add_flag("--reverse-order", a->reverse_order, "Store particles in reverse order (another realisation)");
  bench->add_flag("--json", a->json, "Print JSON instead of a table");
  return [a] { return run_bench(*a); };
});

}  // namespace
}  // namespace ect::cli
