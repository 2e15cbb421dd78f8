#include "ect/sim/dpm/run.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "ect/core/error.hpp"
#include "ect/version.hpp"
#include "ect/io/simulation_file.hpp"
#include "state_bytes.hpp"
#include "../run_samples.hpp"

namespace ect::sim::dpm {

namespace {

constexpr char kCheckpointMagic[9] = "ECTDPMCK";
constexpr std::uint32_t kCheckpointVersion = 1;

using run_io::due;
using run_io::read_bytes;
using run_io::Samples;
using run_io::write_bytes_atomic;

}  // namespace

DpmOptions dpm_options(const DpmScene& scene, int threads) {
  scene.validate();
  DpmOptions o;
  o.dem = dem_options(scene);
  o.dem.threads = threads;
  o.gas = gas_options(scene);
  o.drag = scene.drag;
  o.window_semi_width_m = scene.window_semi_width_m;
  return o;
}

void DpmRunOptions::validate() const {
  run_io::validate_run_paths("dpm run options", output_path, threads, end_time_s, checkpoint_every_s, checkpoint_path,
                             restart_path);
}

nlohmann::json run_summary_json(const DpmScene& scene, const DpmRunSummary& r) {
  const DpmSummary& s = r.simulation;
  nlohmann::json j;
  j["model"] = "dpm";
  j["scene"] = scene.name;
  j["speed"] = {{"particle_steps_per_s", s.particle_steps_per_s},
                {"wall_s", s.wall_s},
                {"dem_wall_s", s.dem_wall_s},
                {"gas_wall_s", s.gas_wall_s},
                {"coupling_wall_s", s.coupling_wall_s},
                {"coupled_over_dem", s.coupled_over_dem},
                {"threads", r.threads}};
  j["accuracy"] = {{"solids_volume_conservation_error", s.max_solids_volume_error},
                   {"momentum_exchange_error", s.max_momentum_exchange_error},
                   {"min_gas_fraction", s.min_gas_fraction},
                   {"floored_cell_steps", s.floored_cells},
                   {"dense_cell_steps", s.dense_cell_steps},
                   {"max_overlap_fraction", s.max_overlap_fraction},
                   {"max_gas_courant", s.max_gas_courant},
                   {"max_gas_mass_defect", s.max_gas_mass_defect}};
  j["run"] = {{"time_s", s.time_s},
              {"flow_steps", s.flow_steps},
              {"collision_steps", s.collision_steps},
              {"particles", s.particles},
              {"frames", r.frames},
              {"pressure_samples", r.pressure_samples},
              {"snapshots", r.snapshots},
              {"checkpoints", r.checkpoints},
              {"restarted_from_s", r.restarted_from_s}};
  const DpmAnswer& a = r.answer;
  j["answer"] = answer_json(a);
  // Simplifications of the model for this scene; their measured effects are in docs/dpm.md.
  j["simplifications"] = nlohmann::json::array(
      {"constant gas density at the operating pressure (ideal-gas N2)",
       "viscous term mu div(eps grad u) (no transpose and -2/3 div terms)",
       "gas fraction floored at " + std::to_string(dpm_options(scene, 1).min_gas_fraction) +
           " for the gas solver and the closure",
       "collision step " + std::to_string(scene.collision_dt_s) + " s",
       "drag " + to_string(scene.drag), "gas convection " + to_string(scene.convection)});
  if (scene.cylinder_diameter_m > 0)
    j["simplifications"].push_back("cylinder wall for the particles only: the gas grid is the whole box");
  // Their effect is measured by pairs of runs that differ in one of them, not per run.
  j["simplifications_measured_in"] = "docs/dpm.md section 9.1 (collision step, convection scheme, drag form)";
  return j;
}

DpmRunSummary run_dpm(const DpmScene& scene, const DpmRunOptions& options, const DpmProgressCallback& progress) {
  options.validate();
  const auto t_start = std::chrono::steady_clock::now();
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const DpmOptions o = dpm_options(scene, threads);
  const double end = options.end_time_s >= 0 ? options.end_time_s : scene.end_time_s;
  const std::string scene_text = scene_to_toml(scene);
  const std::string hash = io::scene_text_hash(scene_text);
  const std::string checkpoint = options.checkpoint_path.empty() ? options.output_path + ".checkpoint" : options.checkpoint_path;

  DpmSimulation sim(o, initial_particles(scene));
  Samples smp;
  DpmRunSummary r;
  r.threads = threads;
  const std::size_t nc = o.gas.cell_count();
  if (!options.restart_path.empty()) {
    const auto bytes = read_bytes(options.restart_path);
    state::ByteReader rd(bytes, "checkpoint '" + options.restart_path + "'");
    run_io::check_checkpoint_header(rd, options.restart_path, kCheckpointMagic, kCheckpointVersion, hash, "DPM");
    sim.restore_state(rd.get_array<std::uint8_t>());
    smp.get(rd);
    r.checkpoints = rd.get<std::int64_t>();
    if (!rd.at_end()) throw DataError("checkpoint '" + options.restart_path + "': trailing bytes");
    r.restarted_from_s = sim.time_s();
  }
  const double dt = o.gas.dt_s;
  const std::uint64_t n = sim.dem().particles().size();
  double next_checkpoint = options.checkpoint_every_s > 0
                               ? (std::floor(sim.time_s() / options.checkpoint_every_s + 0.5) + 1) * options.checkpoint_every_s
                               : 1e300;
  const long steps0 = sim.summary().collision_steps;
  auto sample = [&](const DpmSimulation& s) {
    const double t = s.time_s();
    if (due(t, smp.next_frame, scene.porosity_frame_interval_s, dt)) {
      smp.frame_time.push_back(t);
      smp.frames.insert(smp.frames.end(), s.gas_fraction().begin(), s.gas_fraction().end());
      smp.bed_time.push_back(t);
      smp.bed_height.push_back(s.bed_height_m());
      ++smp.next_frame;
    }
    if (due(t, smp.next_pressure, scene.pressure_sample_interval_s, dt)) {
      smp.pressure_time.push_back(t);
      smp.p_bottom.push_back(scene.pressure_pa() + s.bottom_pressure_pa());
      smp.p_top.push_back(scene.pressure_pa() + s.top_pressure_pa());
      ++smp.next_pressure;
    }
    if (due(t, smp.next_snapshot, scene.snapshot_interval_s, dt)) {
      const ParticleStore& p = s.dem().particles();
      smp.snap_time.push_back(t);
      smp.snap_size.push_back(n);
      for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz}) smp.snap_data.insert(smp.snap_data.end(), v->begin(), v->end());
      for (double rad : p.radius) smp.snap_data.push_back(2.0 * rad);
      smp.snap_id.insert(smp.snap_id.end(), p.id.begin(), p.id.end());
      ++smp.next_snapshot;
    }
    if (t >= next_checkpoint - 0.5 * dt) {
      state::ByteWriter w;
      run_io::put_checkpoint_header(w, kCheckpointMagic, kCheckpointVersion, hash);
      w.put_array(s.save_state());
      smp.put(w);
      w.put<std::int64_t>(r.checkpoints + 1);
      write_bytes_atomic(checkpoint, w.finish());
      ++r.checkpoints;
      next_checkpoint += options.checkpoint_every_s;
    }
    if (progress) {
      DpmProgress pr;
      pr.time_s = t;
      pr.end_time_s = end;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      pr.particle_steps_per_s = wall > 0 ? static_cast<double>(n) * (s.summary().collision_steps - steps0) / wall : 0;
      const double remaining_steps = std::max(0.0, (end - t) / o.dem.dt_s);
      pr.remaining_wall_s = pr.particle_steps_per_s > 0 ? remaining_steps * n / pr.particle_steps_per_s : 0;
      progress(pr);
    }
  };
  sim.run_until(end, sample);

  r.simulation = sim.summary();
  r.frames = static_cast<long>(smp.frame_time.size());
  r.pressure_samples = static_cast<long>(smp.pressure_time.size());
  r.snapshots = static_cast<long>(smp.snap_time.size());
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  io::SimulationFile f;
  io::SimulationHeader& h = f.header;
  h.model = io::SimulationModel::kDpm;
  h.scene_text = scene_text;
  h.scene_hash = hash;
  for (int a = 0; a < 3; ++a) {
    h.grid.cells[a] = o.gas.cells[a];
    h.grid.lo_m[a] = o.gas.lo_m[a];
    h.grid.hi_m[a] = o.gas.hi_m[a];
  }
  h.pressure_pa = scene.pressure_pa();
  h.temperature_k = scene.temperature_k;
  h.gas_density_kg_m3 = scene.gas_density_kg_m3();
  h.gas_viscosity_pa_s = scene.gas_viscosity_pa_s();
  h.superficial_velocity_m_s = scene.superficial_velocity_m_s();
  h.particle_diameter_m = scene.particle_diameter_m;
  h.particle_density_kg_m3 = scene.particle_density_kg_m3;
  h.particle_count = static_cast<long>(n);
  h.frame_interval_s = scene.porosity_frame_interval_s;
  h.pressure_interval_s = scene.pressure_sample_interval_s;
  h.provenance = std::string("libect ") + kVersion + " ect dpm run";
  run_io::fill_series(f, smp, static_cast<long>(nc));
  r.answer = scene_answer(f, scene.startup_time_s);
  f.summary = run_summary_json(scene, r);
  io::SimulationWriteOptions wo;
  wo.precision = options.float64 ? io::FieldPrecision::kFloat64 : io::FieldPrecision::kFloat32;
  io::write_simulation_file(options.output_path, f, wo);
  return r;
}

}  // namespace ect::sim::dpm
