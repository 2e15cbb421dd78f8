// ect dpm bench: the DEM-only benchmark of shared/bench (20k or 286k case, LAMMPS hooke/history
// physics), printing particle-steps/s of both phases and the physics cross-check figures. The
// case lives in the library (ect/sim/dpm/bench_case.hpp).
#include <cstdio>
#include <filesystem>
#include <vector>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "dpm_command.hpp"
#include "ect/sim/dpm/anchor_bench.hpp"
#include "ect/sim/dpm/bench_case.hpp"
#include "options.hpp"

namespace ect::cli {
namespace {

struct DpmBenchArgs {
  sim::dpm::BenchCaseOptions options;  // the library's defaults, bound below
  bool lammps = false, liggghts = false;
  int ranks = 1;
  std::string work_dir = "dpm-bench";
  bool json = false;
};

nlohmann::json anchor_phase_json(const sim::dpm::AnchorPhase& p) {
  return {{"steps", p.steps},
          {"end_step", p.end_step},
          {"procs", p.procs},
          {"loop_s", p.loop_s},
          {"particle_steps_per_s", p.particle_steps_per_s},
          {"kinetic_energy_j", p.kinetic_energy_j},
          {"rotational_energy_j", p.rotational_energy_j},
          {"coordination", p.coordination},
          {"bed_top_m", p.bed_top_m}};
}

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
  const sim::dpm::BenchCaseOptions& o = a.options;
  const auto s = sim::dpm::run_bench_case(o, [&](const char* name, const sim::dpm::BenchPhase& b) {
    if (a.json) return;
    std::printf("%-7s step %6ld  KE %.4e J  coordination %.3f  bed top %.3f mm  rebuilds %ld  %.3e particle-steps/s "
                "(wall, %.2f s)  %.3e (cpu)\n",
                name, b.end_step, b.kinetic_energy_j, b.coordination, b.bed_top_m * 1e3, b.list_rebuilds,
                b.particle_steps_per_s, b.wall_seconds, b.particle_steps_per_cpu_s);
    std::fflush(stdout);
  });
  nlohmann::json j = {{"case", sim::dpm::to_string(o.which)},         {"particles", s.particles},        {"threads", s.threads},
                      {"setup_s", s.setup_seconds}, {"settle", phase_json(s.settle)}, {"run", phase_json(s.run)}};
  // The anchors on the same packing, the same machine, one after the other.
  std::vector<sim::dpm::AnchorCode> codes;
  if (a.lammps) codes.push_back(sim::dpm::AnchorCode::kLammps);
  if (a.liggghts) codes.push_back(sim::dpm::AnchorCode::kLiggghts);
  if (!codes.empty()) {
    std::filesystem::create_directories(a.work_dir);
    const std::string data = (std::filesystem::path(a.work_dir) / "data.bench").string();
    const bool big = o.which == sim::dpm::BenchCase::k286k;
    if (o.data_path.empty())
      sim::dpm::write_lammps_data(sim::dpm::generate_bench_packing(big ? 286000 : 20000, big ? 1.02 : 1.2), data);
    for (const auto code : codes) {
      sim::dpm::AnchorOptions ao;
      ao.code = code;
      ao.data_path = o.data_path.empty() ? data : o.data_path;
      ao.work_dir = a.work_dir;
      ao.nsettle = s.settle.steps;
      ao.nrun = s.run.steps;
      ao.ranks = a.ranks;
      const sim::dpm::AnchorRun r = sim::dpm::run_anchor(ao);
      const double ratio = s.run.particle_steps_per_s / r.run.particle_steps_per_s;
      j[sim::dpm::to_string(code)] = {{"command", r.program},
                                      {"settle", anchor_phase_json(r.settle)},
                                      {"run", anchor_phase_json(r.run)},
                                      {"ours_over_theirs", ratio}};
      if (!a.json) {
        for (const auto* ph : {&r.settle, &r.run})
          std::printf("%-8s %-4s step %6ld  KE %.4e J  coordination %.3f  bed top %.3f mm  %.3e particle-steps/s "
                      "(%d procs, loop %.2f s)\n",
                      sim::dpm::to_string(code).c_str(), ph == &r.settle ? "set" : "run", ph->end_step,
                      ph->kinetic_energy_j, ph->coordination, ph->bed_top_m * 1e3, ph->particle_steps_per_s, ph->procs,
                      ph->loop_s);
        std::printf("ours / %s (run phase, %d threads vs %d ranks): %.2f\n", sim::dpm::to_string(code).c_str(),
                    s.threads, a.ranks, ratio);
        std::fflush(stdout);
      }
    }
  }
  if (a.json) std::cout << j.dump(2) << "\n";
  return kExitOk;
}

const DpmCommandRegistrar kRegistrar("bench", [](CLI::App& dpm) {
  auto a = std::make_shared<DpmBenchArgs>();
  auto* bench = dpm.add_subcommand("bench", "DEM-only benchmark (LAMMPS gran/hooke/history physics)");
  bench->footer("DEM-only benchmark of shared/bench (LAMMPS gran/hooke/history physics, velocity Verlet, dt 1.9e-6 s)");
  Binder bind(bench, "sim::dpm::BenchCaseOptions");
  auto& o = a->options;
  bind.choice("--case", o.which, sim::dpm::kBenchCaseNames, "which",
              "20k (NSETTLE 5000, NRUN 20000) | 286k (1000, 2000)");
  bind.value("--data", o.data_path, "data_path",
             "LAMMPS data file to read instead of generating the case (gen_data.py format)");
  bind.value("--nsettle", o.nsettle, "nsettle", "Phase-1 steps (< 0: the case's NSETTLE)");
  bind.value("--nrun", o.nrun, "nrun", "Phase-2 steps, the timed phase (< 0: the case's NRUN)");
  bind.value("--threads", o.threads, "threads", "OpenMP threads (results independent of it)");
  bind.flag("--reverse-order", o.reverse_order, "reverse_order",
            "Store particles in reverse order (another realisation, same physics)");
  bench->add_flag("--lammps", a->lammps, "Also run Debian's `lmp` on the same packing and physics (not needed by the tests)");
  bench->add_flag("--liggghts", a->liggghts, "Also run Debian's `liggghts` on the same packing and physics");
  bench->add_option("--ranks", a->ranks, "MPI ranks of the anchors, mpirun when > 1 (default 1)");
  bench->add_option("--work-dir", a->work_dir, "Folder for the anchors' data file, inputs and logs (default dpm-bench)");
  bench->add_flag("--json", a->json, "Print JSON instead of a table");
  return [a] { return run_bench(*a); };
});

}  // namespace
}  // namespace ect::cli
