#include "ect/sim/tfm/run.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "../run_samples.hpp"
#include "../scene_toml.hpp"
#include "ect/core/error.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/version.hpp"

namespace ect::sim::tfm {
namespace {

constexpr char kCheckpointMagic[9] = "ECTTFMCK";
constexpr std::uint32_t kCheckpointVersion = 2;  // 2: cell fields

FaceVelocityField solids_field(const TfmSolver& s, const std::array<std::vector<double>, 3>& u) {
  FaceVelocityField f;
  f.cells = s.options().cells;
  f.size_m = s.options().size_m;
  for (int a = 0; a < 3; ++a) f.u[a] = &u[a];
  if (!s.options().mask.empty()) f.mask = &s.options().mask;
  return f;
}

// The solver's current solids velocity (no copy).
FaceVelocityField solids_field(const TfmSolver& s) {
  FaceVelocityField f = solids_field(s, s.solids_velocity_faces());
  return f;
}

// One frame of a cell field in the file's layout (cell order, components fastest; 0 outside the domain).
void append_cell_field(const TfmSolver& s, io::CellField field, std::vector<double>& out) {
  const long nc = s.cell_count();
  if (field == io::CellField::kGranularTemperature) {
    for (long c = 0; c < nc; ++c) out.push_back(s.in_domain(c) ? s.theta()[c] : 0.0);
    return;
  }
  const bool solids = field == io::CellField::kSolidsVelocity;
  const std::array<std::vector<double>, 3> u{s.cell_velocity(solids, 0), s.cell_velocity(solids, 1),
                                             s.cell_velocity(solids, 2)};
  for (long c = 0; c < nc; ++c)
    for (int a = 0; a < 3; ++a) out.push_back(s.in_domain(c) ? u[a][c] : 0.0);
}

}  // namespace

void TfmRunOptions::validate() const {
  run_io::validate_run_paths("tfm run options", output_path, threads, end_time_s, checkpoint_every_s, checkpoint_path,
                             restart_path);
  io::SimulationWriteOptions w;
  w.cell_fields = cell_fields;
  w.validate();
}

nlohmann::json tfm_run_summary_json(const TfmScene& scene, const TfmRunSummary& r) {
  const TfmSummary& s = r.solver;
  nlohmann::json j;
  j["model"] = "tfm";
  j["scene"] = scene.name;
  j["speed"] = {{"cell_steps_per_s", s.cell_steps_per_s},
                {"solver_wall_s", s.wall_time_s},
                {"wall_s", r.wall_s},
                {"threads", r.threads},
                {"linear_solver", s.linear_solver},
                {"outer_iterations_per_step", 1}};
  j["accuracy"] = {{"solids_volume_relative_error", s.solids_volume_relative_error},
                   {"max_mixture_divergence", s.max_mixture_divergence},
                   {"max_eps_s", s.max_eps_s},
                   {"eps_s_clamped_cell_steps", s.eps_s_clamped},
                   {"theta_clamped_cell_steps", s.theta_clamped_high},
                   {"max_courant", s.max_courant},
                   {"rejected_steps", s.rejected_steps},
                   {"last_rejection", s.last_rejection}};
  j["run"] = {{"time_s", s.time_s},
              {"steps", s.steps},
              {"dt_last_s", s.dt_s},
              {"dt_min_used_s", s.dt_min_used_s},
              {"dt_max_used_s", s.dt_max_used_s},
              {"dt_reason", to_string(s.dt_reason)},
              {"cells", s.cell_steps / std::max<long>(1, s.steps)},
              {"tracers", r.tracer_count},
              {"tracer_reflections", r.tracers.reflections},
              {"tracers_held_in_mask", r.tracers.held_in_mask},
              {"frames", r.frames},
              {"pressure_samples", r.pressure_samples},
              {"snapshots", r.snapshots},
              {"checkpoints", r.checkpoints},
              {"restarted_from_s", r.restarted_from_s}};
  const SceneAnswer& a = r.answer;
  j["answer"] = answer_json(a);
  j["answer"]["theta_mean_m2_s2"] = r.theta_mean_m2_s2;
  nlohmann::json simp = nlohmann::json::array(
      {"constant gas density at the operating pressure", "laminar gas, stress mu (grad u + grad u^T - 2/3 div u I)",
       "time step control: dt_max " + scene_toml::short_num(scene.dt_max_s) + " s, Courant " +
           scene_toml::short_num(scene.max_courant),
       "drag " + to_string(scene.drag), "radial " + to_string(scene.radial),
       "friction " + to_string(scene.friction) +
           (scene.friction == FrictionModel::kPlastic ? " (packing limiter above eps_s " +
                                                            scene_toml::short_num(scene.plastic_eps_s_star) + ")"
                                                      : std::string()),
       "convection of eps_s " + to_string(scene.convection) + "; momentum and theta first-order upwind"});
  if (scene.cells[1] == 1) simp.push_back("2-D (one cell deep, no front and back walls)");
  if (scene.shape == TfmShape::kCylinder) simp.push_back("cylinder as a staircase mask of the box");
  j["simplifications"] = simp;
  j["simplifications_measured_in"] = "docs/tfm.md section 8 (time step, convection, drag, friction, grid)";
  return j;
}

TfmRunSummary run_tfm(const TfmScene& scene, const TfmRunOptions& options, const TfmProgressCallback& progress) {
  options.validate();
  const auto t_start = std::chrono::steady_clock::now();
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const TfmOptions o = tfm_options(scene, threads);
  const double end = options.end_time_s >= 0 ? options.end_time_s : scene.end_s;
  const std::string scene_text = tfm_scene_to_toml(scene);
  const std::string hash = io::scene_text_hash(scene_text);
  const std::string checkpoint =
      options.checkpoint_path.empty() ? options.output_path + ".checkpoint" : options.checkpoint_path;

  TfmSolver solver(o);
  set_initial_state(scene, solver);
  TfmTracers tracers;
  {
    auto p = initial_tracers(scene);
    tracers = TfmTracers(std::move(p[0]), std::move(p[1]), std::move(p[2]));
  }
  run_io::Samples smp;
  // Cell-field frames (cells x components per frame, concatenated), one vector per options.cell_fields.
  std::vector<std::vector<double>> field_frames(options.cell_fields.size());
  TfmRunSummary r;
  r.threads = threads;
  double theta_sum = 0.0, theta_weight = 0.0;
  if (!options.restart_path.empty()) {
    const auto bytes = run_io::read_bytes(options.restart_path);
    state::ByteReader rd(bytes, "checkpoint '" + options.restart_path + "'");
    run_io::check_checkpoint_header(rd, options.restart_path, kCheckpointMagic, kCheckpointVersion, hash, "TFM");
    solver.restore_state(rd.get_array<std::uint8_t>());
    auto tx = rd.get_array<double>(), ty = rd.get_array<double>(), tz = rd.get_array<double>();
    tracers.set_positions(std::move(tx), std::move(ty), std::move(tz));
    TracerSummary ts;
    ts.steps = rd.get<long>();
    ts.reflections = rd.get<long>();
    ts.held_in_mask = rd.get<long>();
    tracers.set_summary(ts);
    smp.get(rd);
    const std::string fields = rd.get_string();
    if (fields != io::cell_fields_to_string(options.cell_fields))
      throw DataError("checkpoint '" + options.restart_path + "': its run stores cell fields " + fields +
                      ", this run asks for " + io::cell_fields_to_string(options.cell_fields) +
                      " (restart with the same --cell-fields)");
    for (auto& v : field_frames) v = rd.get_array<double>();
    r.checkpoints = rd.get<std::int64_t>();
    theta_sum = rd.get<double>();
    theta_weight = rd.get<double>();
    if (!rd.at_end()) throw DataError("checkpoint '" + options.restart_path + "': trailing bytes");
    r.restarted_from_s = solver.time_s();
  }
  solver.start();
  const long nc = solver.cell_count();
  double next_checkpoint =
      options.checkpoint_every_s > 0
          ? (std::floor(solver.time_s() / options.checkpoint_every_s + 0.5) + 1) * options.checkpoint_every_s
          : 1e300;
  const long cells0 = solver.summary().cell_steps;
  std::array<std::vector<double>, 3> u_prev;
  std::vector<double> gas_fraction(static_cast<std::size_t>(nc), 1.0);
  while (solver.time_s() < end - 1e-12) {
    for (int a = 0; a < 3; ++a) u_prev[a] = solver.solids_velocity(a);
    const double t0 = solver.time_s();
    // Whole steps of the control (the last one may pass the end time): an interrupted run and a restart
    // then make the same steps as the uninterrupted run.
    solver.step();
    const double dt = solver.time_s() - t0;
    if (tracers.size() > 0)
      tracers.advance(solids_field(solver, u_prev), solids_field(solver), dt, threads);
    const double t = solver.time_s();
    if (t >= scene.startup_s) {
      for (long c = 0; c < nc; ++c) {
        if (!solver.in_domain(c)) continue;
        theta_sum += solver.eps_s()[c] * solver.theta()[c];
        theta_weight += solver.eps_s()[c];
      }
    }
    if (run_io::due(t, smp.next_frame, scene.porosity_frame_interval_s, dt)) {
      for (long c = 0; c < nc; ++c) gas_fraction[c] = solver.in_domain(c) ? 1.0 - solver.eps_s()[c] : 1.0;
      smp.frame_time.push_back(t);
      smp.frames.insert(smp.frames.end(), gas_fraction.begin(), gas_fraction.end());
      for (std::size_t k = 0; k < options.cell_fields.size(); ++k)
        append_cell_field(solver, options.cell_fields[k], field_frames[k]);
      smp.bed_time.push_back(t);
      smp.bed_height.push_back(solver.bed_height_m());
      ++smp.next_frame;
    }
    if (run_io::due(t, smp.next_pressure, scene.pressure_sample_interval_s, dt)) {
      smp.pressure_time.push_back(t);
      smp.p_bottom.push_back(scene.pressure_pa() + solver.pressure_drop_pa());
      smp.p_top.push_back(scene.pressure_pa());
      ++smp.next_pressure;
    }
    if (tracers.size() > 0 && run_io::due(t, smp.next_snapshot, scene.tracer_interval_s, dt)) {
      const auto v = tracers.velocities(solids_field(solver));
      const std::size_t n = static_cast<std::size_t>(tracers.size());
      smp.snap_time.push_back(t);
      smp.snap_size.push_back(n);
      for (const auto* q : {&tracers.x(), &tracers.y(), &tracers.z(), &v[0], &v[1], &v[2]})
        smp.snap_data.insert(smp.snap_data.end(), q->begin(), q->end());
      smp.snap_data.insert(smp.snap_data.end(), n, scene.diameter_m);
      for (std::size_t i = 0; i < n; ++i) smp.snap_id.push_back(static_cast<std::int64_t>(i));
      ++smp.next_snapshot;
    }
    if (t >= next_checkpoint - 0.5 * dt) {
      state::ByteWriter w;
      run_io::put_checkpoint_header(w, kCheckpointMagic, kCheckpointVersion, hash);
      w.put_array(solver.save_state());
      w.put_array(tracers.x());
      w.put_array(tracers.y());
      w.put_array(tracers.z());
      w.put(tracers.summary().steps);
      w.put(tracers.summary().reflections);
      w.put(tracers.summary().held_in_mask);
      smp.put(w);
      w.put_string(io::cell_fields_to_string(options.cell_fields));
      for (const auto& v : field_frames) w.put_array(v);
      w.put<std::int64_t>(r.checkpoints + 1);
      w.put(theta_sum);
      w.put(theta_weight);
      run_io::write_bytes_atomic(checkpoint, w.finish());
      ++r.checkpoints;
      next_checkpoint += options.checkpoint_every_s;
    }
    if (progress) {
      TfmProgress pr;
      pr.time_s = t;
      pr.end_time_s = end;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      pr.cell_steps_per_s = wall > 0 ? (solver.summary().cell_steps - cells0) / wall : 0;
      const double remaining = std::max(0.0, (end - t) / std::max(solver.next_dt_s(), 1e-12)) * solver.domain_cell_count();
      pr.remaining_wall_s = pr.cell_steps_per_s > 0 ? remaining / pr.cell_steps_per_s : 0;
      progress(pr);
    }
  }

  r.solver = solver.summary();
  r.tracers = tracers.summary();
  r.tracer_count = tracers.size();
  r.frames = static_cast<long>(smp.frame_time.size());
  r.pressure_samples = static_cast<long>(smp.pressure_time.size());
  r.snapshots = static_cast<long>(smp.snap_time.size());
  r.theta_mean_m2_s2 = theta_weight > 0 ? theta_sum / theta_weight : 0.0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  io::SimulationFile f;
  io::SimulationHeader& h = f.header;
  h.model = io::SimulationModel::kTfm;
  h.scene_text = scene_text;
  h.scene_hash = hash;
  for (int a = 0; a < 3; ++a) {
    h.grid.cells[a] = o.cells[a];
    h.grid.lo_m[a] = 0.0;
    h.grid.hi_m[a] = o.size_m[a];
  }
  h.grid.mask = o.mask;
  h.pressure_pa = scene.pressure_pa();
  h.temperature_k = scene.temperature_k;
  h.gas_density_kg_m3 = scene.gas_density_kg_m3();
  h.gas_viscosity_pa_s = scene.gas_viscosity_pa_s();
  h.superficial_velocity_m_s = scene.superficial_velocity_m_s();
  h.particle_diameter_m = scene.diameter_m;
  h.particle_density_kg_m3 = scene.density_kg_m3;
  h.particle_count = 0;
  h.frame_interval_s = scene.porosity_frame_interval_s;
  h.pressure_interval_s = scene.pressure_sample_interval_s;
  h.provenance = std::string("libect ") + kVersion + " ect tfm run";
  run_io::fill_series(f, smp, nc);
  for (std::size_t k = 0; k < options.cell_fields.size(); ++k) {
    const long rows = nc * io::cell_field_components(options.cell_fields[k]);
    f.cell_fields[options.cell_fields[k]] =
        Eigen::Map<const Eigen::MatrixXd>(field_frames[k].data(), rows, static_cast<long>(field_frames[k].size()) / rows);
  }
  r.answer = scene_answer(f, scene.startup_s);
  f.summary = tfm_run_summary_json(scene, r);
  io::SimulationWriteOptions wo;
  wo.precision = options.float64 ? io::FieldPrecision::kFloat64 : io::FieldPrecision::kFloat32;
  io::write_simulation_file(options.output_path, f, wo);
  return r;
}

}  // namespace ect::sim::tfm
