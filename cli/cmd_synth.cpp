// ect synth: a synthetic twin-plane rig recording (plus empty/full calibration
// recordings) from the finite-difference solver on moving bubble shapes, or, with
// --from-sim, from the porosity frames of a simulation file (sim/from_simulation.hpp).
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "ect/core/error.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/sim/from_simulation.hpp"
#include "ect/sim/import/simulation_source.hpp"
#include "ect/sim/synthetic_recording.hpp"

namespace ect::cli {
namespace {

// The output files of one run, all or none: each is written under a temporary name
// and the set is renamed into place only once every file was written, so that a full
// disk never leaves run.h5 and empty.h5 without full.h5. Temporaries of a failed run
// are removed.
class OutputSet {
 public:
  // Temporary name to write `path` under.
  std::string add(const std::string& path) {
    const std::filesystem::path p(path);
    const std::string tmp = (p.parent_path() / ("." + p.filename().string() + ".synth-" + std::to_string(::getpid())))
                                .string();
    files_.push_back({path, tmp});
    return tmp;
  }
  void commit() {
    for (const auto& f : files_) {
      std::error_code ec;
      std::filesystem::rename(f.tmp, f.path, ec);
      if (ec) throw Error("file " + f.path + ": cannot rename temporary " + f.tmp + " into place: " + ec.message());
    }
    files_.clear();
  }
  ~OutputSet() {
    for (const auto& f : files_) {
      std::error_code ec;
      std::filesystem::remove(f.tmp, ec);
    }
  }

 private:
  struct File {
    std::string path, tmp;
  };
  std::vector<File> files_;
};

struct SynthArgs {
  std::string sensor;
  std::string out_dir;
  sim::SyntheticRunOptions opt;  // library defaults, bound to the options below
  std::string from_sim;          // simulation file: the --from-sim mode
  sim::FromSimulationOptions sim_opt;
  sim::import::ImportOptions import_opt;
  std::string sensitivity;       // --forward linear: S from this file (else built)
  std::vector<CLI::Option*> bubble_only, sim_only;  // options of one mode, refused in the other
  bool json = false;
  ProgressArgs progress;
};

int run_from_sim(const SynthArgs& a, const geometry::Sensor& sensor) {
  namespace fs = std::filesystem;
  sim::FromSimulationOptions opt = a.sim_opt;
  if (!a.sensitivity.empty()) {
    if (opt.forward != sim::ForwardModel::kLinear) throw OptionError("synth: --sensitivity needs --forward linear");
    opt.sensitivity = std::make_shared<const data::SensitivityMatrix>(io::read_sensitivity(a.sensitivity));
  }
  const auto format = sim::import::resolve_simulation_format(a.from_sim, a.import_opt.format);
  // The synthesis from a simulation reports no progress of its own: two stages only.
  ProgressReporter reporter(a.progress);
  reporter.update(0.0, "synthesizing from the simulation");
  const auto r = sim::import::synthesize_from_source(a.from_sim, a.import_opt, sensor, opt);
  reporter.update(0.95, "writing");
  fs::create_directories(a.out_dir);
  const fs::path dir(a.out_dir);
  const std::string run_path = (dir / "run.h5").string(), empty_path = (dir / "empty.h5").string(),
                    full_path = (dir / "full.h5").string(), truth_path = (dir / "truth.h5").string(),
                    json_path = (dir / "synth.json").string();
  OutputSet out;
  io::write_recording(out.add(run_path), r.run);
  io::write_recording(out.add(empty_path), r.empty);
  io::write_recording(out.add(full_path), r.full);
  io::write_tomogram(out.add(truth_path), r.truth);
  out.commit();
  const auto& s = r.summary;
  nlohmann::json j;
  j["sensor"] = sensor.name;
  j["simulation"] = a.from_sim;
  j["simulation_format"] = sim::import::to_string(format);
  j["forward"] = s.forward;
  j["map"] = s.map;
  j["scale"] = s.scale;
  j["height_map"] = sim::to_string(a.sim_opt.height_map);
  j["rule"] = sim::to_string(a.sim_opt.rule);
  j["slices"] = a.sim_opt.slices;
  j["mesh_spacing_m"] = a.sim_opt.mesh.spacing_m;
  j["planes"] = s.planes;
  j["bed_heights_m"] = s.bed_heights_m;
  j["slice_layers"] = s.slice_layers;
  j["eps_gas"] = s.eps_gas;
  j["eps_packed"] = s.eps_packed;
  j["noise_fraction"] = a.sim_opt.noise_fraction;
  j["drift_fraction"] = a.sim_opt.drift_fraction;
  j["jump_fraction"] = a.sim_opt.jump_fraction;
  j["seed"] = a.sim_opt.seed;
  j["frames"] = s.frames;
  j["fd_solves"] = s.fd_solves;
  j["fd_reused"] = s.fd_reused;
  if (opt.forward == sim::ForwardModel::kLinear)
    j["linear_error"] = {{"check_frames", s.linear_error.frames},
                         {"cn_rms", s.linear_error.cn_rms},
                         {"cn_max", s.linear_error.cn_max},
                         {"relative_rms", s.linear_error.relative_rms},
                         {"porosity_rms", s.linear_error.porosity_rms},
                         {"porosity_mean_max", s.linear_error.porosity_mean_max}};
  j["seconds_fd"] = s.seconds_fd;
  j["frames_per_s"] = s.seconds_fd > 0 ? s.frames / s.seconds_fd : 0.0;
  j["seconds"] = s.seconds;
  j["provenance"] = s.provenance;
  j["files"] = {run_path, empty_path, full_path, truth_path, json_path};
  write_text_file_atomic(json_path, j.dump(1) + "\n");
  reporter.finish();
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "synthetic recording of " << sensor.name << " from " << a.from_sim << ": " << s.frames
              << " simulation frames x " << s.planes.size() << " planes, map " << s.map << ", rule "
              << sim::to_string(a.sim_opt.rule) << ", " << a.sim_opt.slices << " slices, " << s.fd_solves
              << " FD solves in " << s.seconds_fd << " s (" << (s.seconds_fd > 0 ? s.frames / s.seconds_fd : 0.0)
              << " frames/s)\n";
    if (opt.forward == sim::ForwardModel::kLinear)
      std::cout << "linear forward model against FD: " << s.linear_error.describe() << "\n";
    std::cout << "wrote " << run_path << ", " << empty_path << ", " << full_path << ", " << truth_path
              << ", synth.json\n";
  }
  return kExitOk;
}

int run(SynthArgs a) {
  namespace fs = std::filesystem;
  const InterruptScope interrupt_scope(std::vector<std::string>{a.out_dir});  // SIGINT/SIGTERM: temporaries removed
  const bool from_sim = !a.from_sim.empty();
  for (const auto* o : from_sim ? a.bubble_only : a.sim_only)
    if (o->count() > 0)
      throw OptionError("synth: " + o->get_name() + (from_sim ? " does not apply with --from-sim" : " needs --from-sim"));
  const auto sensor = geometry::load_sensor(a.sensor);
  if (from_sim) return run_from_sim(a, sensor);
  ProgressReporter reporter(a.progress);
  // The synthesis fills 95 % of the bar, writing the files the rest.
  const auto r = sim::make_synthetic_run(sensor, a.opt, [&reporter](double f, const char* stage) {
    if (std::string_view(stage) != "done") reporter.update(0.95 * f, stage);
  });
  reporter.update(0.95, "writing");
  fs::create_directories(a.out_dir);
  const std::string run_path = (fs::path(a.out_dir) / "run.h5").string();
  const std::string empty_path = (fs::path(a.out_dir) / "empty.h5").string();
  const std::string full_path = (fs::path(a.out_dir) / "full.h5").string();
  OutputSet out;
  io::write_recording(out.add(run_path), r.run);
  io::write_recording(out.add(empty_path), r.empty);
  io::write_recording(out.add(full_path), r.full);
  out.commit();
  nlohmann::json truth;
  truth["sensor"] = sensor.name;
  truth["bubble_velocity_m_s"] = a.opt.bubble_velocity_m_s;
  truth["plane_spacing_m"] = r.plane_spacing_m;
  truth["delay_s"] = r.plane_spacing_m / a.opt.bubble_velocity_m_s;
  truth["pressure_bar"] = a.opt.pressure_bar;
  truth["emulsion_porosity"] = a.opt.emulsion_porosity;
  truth["noise_fraction"] = a.opt.noise_fraction;
  truth["drift_fraction"] = a.opt.drift_fraction;
  truth["jump_fraction"] = a.opt.jump_fraction;
  truth["jump_time_s"] = a.opt.jump_time_s;
  truth["seed"] = a.opt.seed;
  truth["fd_solves"] = r.fd_solves;
  truth["seconds"] = r.seconds;
  for (const auto& b : r.bubbles)
    truth["bubbles"].push_back({{"x_m", b.x_m}, {"y_m", b.y_m}, {"radius_m", b.radius_m}, {"t0_s", b.t0_s}});
  write_text_file_atomic((fs::path(a.out_dir) / "truth.json").string(), truth.dump(1) + "\n");
  reporter.finish();
  if (a.json) {
    nlohmann::json j = truth;
    j.erase("bubbles");
    j["bubble_count"] = r.bubbles.size();
    j["files"] = {run_path, empty_path, full_path};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "synthetic run of " << sensor.name << ": " << r.run.frame_count() << " frames x "
              << r.run.planes.size() << " planes at " << a.opt.frame_rate_hz << " Hz, " << r.bubbles.size()
              << " bubbles at " << a.opt.bubble_velocity_m_s << " m/s, " << r.fd_solves << " FD solves in "
              << r.seconds << " s\nwrote " << run_path << ", " << empty_path << ", " << full_path << ", truth.json\n";
  }
  return kExitOk;
}

const CommandRegistrar kRegistrar("synth", [](CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  auto* sub = app.add_subcommand("synth", "Synthetic twin-plane recording and its calibration recordings");
  sub->footer("Make a synthetic twin-plane recording (run.h5) and calibration recordings "
              "(empty.h5, full.h5) with the finite-difference solver on rising bubbles, or "
              "with --from-sim from a simulation file's porosity frames (+ truth.h5)");
  sub->add_option("--sensor", a->sensor, "Sensor file (TOML)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a->out_dir, "Output directory")->required();
  auto& o = a->opt;
  Binder bind(sub, "sim::SyntheticRunOptions");
  within(bind.value("--pressure-bar", o.pressure_bar, "pressure_bar", "Absolute operating pressure [bar]"), 0, 100, "bar");
  positive(bind.value("--velocity", o.bubble_velocity_m_s, "bubble_velocity_m_s", "Bubble rise velocity [m/s]"), "m/s");
  positive(bind.value("--interval", o.mean_bubble_interval_s, "mean_bubble_interval_s", "Mean time between bubbles [s]"), "s");
  bind.value("--emulsion-porosity", o.emulsion_porosity, "emulsion_porosity", "Porosity of the fluidised emulsion");
  within(bind.value("--noise", o.noise_fraction, "noise_fraction", "Noise std as a fraction of C_H - C_L"), 0, 1, "", true);
  bind.value("--drift", o.drift_fraction, "drift_fraction", "Linear drift over the run, fraction of C_H - C_L");
  bind.value("--jump", o.jump_fraction, "jump_fraction", "Step at --jump-time, fraction of C_H - C_L");
  bind.value("--jump-time", o.jump_time_s, "jump_time_s", "Time of the jump [s]");
  positive(bind.value("--packed-start", o.packed_start_s, "packed_start_s", "Packed bed at the start [s]"), "s");
  at_least(bind.value("--ramp", o.ramp_s, "ramp_s", "Ramp duration [s]"), 0, "s");
  positive(bind.value("--bubbling", o.bubbling_s, "bubbling_s", "Bubbling (analysis) duration [s]"), "s");
  positive(bind.value("--packed-end", o.packed_end_s, "packed_end_s", "Packed bed at the end [s]"), "s");
  within(bind.value("--rate", o.frame_rate_hz, "frame_rate_hz", "Frame rate [Hz]"), 0, 10000, "Hz");
  within(bind.value("--shapes", o.bubble_shapes, "bubble_shapes", "Distinct bubble shapes solved with FD"), 1, 64);
  positive(bind.scaled("--min-bubble-radius-mm", o.min_bubble_radius_m, 1e-3, "min_bubble_radius_m",
              "Smallest bubble radius [mm]"), "mm");
  positive(bind.scaled("--max-bubble-radius-mm", o.max_bubble_radius_m, 1e-3, "max_bubble_radius_m",
              "Largest bubble radius [mm] (< 0.9 x the pipe's inner radius; 8-electrode lab100 sensor: e.g. 30)"), "mm");
  positive(bind.scaled("--spacing-mm", o.mesh.spacing_m, 1e-3, "mesh.spacing_m",
              "FD grid spacing for the synthetic capacitances [mm]"), "mm");
  bind.value("--seed", o.seed, "seed", "Random seed");
  for (auto* opt : sub->get_options())
    if (opt->get_name() != "--sensor" && opt->get_name() != "--output-dir" && opt->get_name() != "--help")
      a->bubble_only.push_back(opt);

  sub->add_option("--from-sim", a->from_sim,
                  "Simulation: a libect-simulation file, a LAMMPS/LIGGGHTS text dump or an OpenFOAM case "
                  "directory: synthesize from its porosity frames")
      ->check(CLI::ExistingPath);
  auto& f = a->sim_opt;
  Binder fb(sub, "sim::FromSimulationOptions");
  std::vector<CLI::Option*>& so = a->sim_only;
  so.push_back(fb.choice("--map", f.map, sim::kBedMapNames, "map",
                         "Bed -> sensor map: auto, similarity, concentric, extrude (--from-sim)"));
  so.push_back(fb.flag("--extrude", f.extrude, "extrude",
                       "Allow a pseudo-2D slab: its profile extruded across the pipe, a visual aid only (--from-sim)"));
  so.push_back(fb.choice("--height-map", f.height_map, sim::kHeightMapNames, "height_map",
                         "Plane height -> bed height: relative (h/H0) or scale (1/s) (--from-sim)"));
  so.push_back(fb.value("--rig-packed-height", f.rig_packed_height_m, "rig_packed_height_m",
                        "Packed bed height of the rig H0 [m] (--from-sim)"));
  so.push_back(fb.value("--bed-packed-height", f.bed_packed_height_m, "bed_packed_height_m",
                        "Packed height of the simulated bed [m], 0 = the scene's packed_height_m (--from-sim)"));
  so.push_back(fb.value("--slices", f.slices, "slices", "Axial slices through the electrode length (--from-sim)"));
  so.push_back(fb.choice("--rule", f.rule, sim::kMixingRuleNames, "rule",
                         "Mixing rule solids fraction -> permittivity: maxwell-garnett, looyenga, parallel (--from-sim)"));
  so.push_back(fb.scaled("--sim-spacing-mm", f.mesh.spacing_m, 1e-3, "mesh.spacing_m",
                         "FD grid spacing of the forward solves [mm] (--from-sim)"));
  so.push_back(fb.choice("--forward", f.forward, sim::kForwardModelNames, "forward",
                         "Forward model: fd (a solve per frame and layer) or linear (C_L + (C_H - C_L) S K, "
                         "exploration; its error against FD reported) (--from-sim)"));
  so.push_back(fb.value("--linear-check-every", f.linear_check_every, "linear_check_every",
                        "--forward linear: also solve every n-th frame with FD for the error report (--from-sim)"));
  so.push_back(fb.scaled("--sensitivity-spacing-mm", f.sensitivity_mesh.spacing_m, 1e-3, "sensitivity_mesh.spacing_m",
                         "--forward linear: mesh spacing of the sensitivity matrix built when --sensitivity is not "
                         "given [mm] (--from-sim)"));
  so.push_back(sub->add_option("--sensitivity", a->sensitivity,
                               "--forward linear: sensitivity matrix file (ect sensitivity) instead of building one")
                   ->check(CLI::ExistingFile));
  so.push_back(fb.value("--sim-noise", f.noise_fraction, "noise_fraction",
                        "Noise std as a fraction of C_H - C_L (--from-sim)"));
  so.push_back(fb.value("--sim-drift", f.drift_fraction, "drift_fraction",
                        "Linear drift over the run, fraction of C_H - C_L (--from-sim)"));
  so.push_back(fb.value("--sim-jump", f.jump_fraction, "jump_fraction",
                        "Step at --sim-jump-time, fraction of C_H - C_L (--from-sim)"));
  so.push_back(fb.value("--sim-jump-time", f.jump_time_s, "jump_time_s", "Time of the jump in the run [s] (--from-sim)"));
  so.push_back(fb.value("--sim-packed-start", f.packed_start_s, "packed_start_s",
                        "Packed bed before the simulation frames [s] (--from-sim)"));
  so.push_back(fb.value("--sim-packed-end", f.packed_end_s, "packed_end_s",
                        "Packed bed after the simulation frames [s] (--from-sim)"));
  so.push_back(fb.choice("--packed", f.packed, sim::kPackedSourceNames, "packed",
                         "Packed segments: uniform (phi = alpha) or simulation (first/last frame) (--from-sim)"));
  so.push_back(fb.value("--calibration-s", f.calibration_s, "calibration_s",
                        "Length of the empty/full calibration recordings [s] (--from-sim)"));
  so.push_back(fb.value("--first-frame", f.first_frame, "first_frame", "First simulation frame used (--from-sim)"));
  so.push_back(fb.value("--frames", f.frames, "frames", "Simulation frames used, 0 = all (--from-sim)"));
  so.push_back(fb.value("--planes", f.planes, "planes", "Sensor planes, default the first two (--from-sim)")
                   ->delimiter(','));
  so.push_back(fb.value("--truth-subsamples", f.truth_subsamples, "truth_subsamples",
                        "Sub-samples per pixel and direction of the truth tomogram (--from-sim)"));
  so.push_back(fb.value("--sim-seed", f.seed, "seed", "Random seed (--from-sim)"));
  auto& im = a->import_opt;
  Binder ib(sub, "sim::import::ImportOptions");
  so.push_back(ib.choice("--sim-format", im.format, sim::import::kSimulationFormatNames, "format",
                         "Format of --from-sim: auto, libect, lammps-dump, openfoam"));
  so.push_back(ib.value("--import-cylinder-diameter", im.bed.cylinder_diameter_m, "bed.cylinder_diameter_m",
                        "Imported dump/OpenFOAM bed: cylinder diameter [m] inside the box, 0 = box bed"));
  so.push_back(ib.scaled("--import-pressure-bar", im.bed.pressure_pa, 1e5, "bed.pressure_pa",
                         "Imported dump/OpenFOAM bed: absolute operating pressure [bar]"));
  so.push_back(ib.value("--import-temperature", im.bed.temperature_k, "bed.temperature_k",
                        "Imported dump/OpenFOAM bed: gas temperature [K]"));
  so.push_back(ib.custom<std::array<long, 3>>(
      "--dump-cells", im.dump.cells,
      [](const std::string& t) {
        std::array<long, 3> c{};
        char x1 = 0, x2 = 0;
        std::istringstream in(t);
        if (!(in >> c[0] >> x1 >> c[1] >> x2 >> c[2]) || x1 != ',' || x2 != ',' || !in.eof())
          throw OptionError("synth: --dump-cells = '" + t + "' is not nx,ny,nz");
        return c;
      },
      [](const std::array<long, 3>& c) {
        return std::to_string(c[0]) + "," + std::to_string(c[1]) + "," + std::to_string(c[2]);
      },
      "dump.cells", "Particle dump: grid cells nx,ny,nz of the porosity field, 0,0,0 = cells of >= 3 mean diameters"));
  so.push_back(ib.value("--dump-window", im.dump.window_factor, "dump.window_factor",
                        "Particle dump: mapping window semi-width / mean diameter (DPM kernel, thesis 2.5)"));
  so.push_back(ib.value("--dump-length-scale", im.dump.length_scale, "dump.length_scale",
                        "Particle dump: metres per dump length unit"));
  so.push_back(ib.value("--dump-timestep", im.dump.timestep_s, "dump.timestep_s",
                        "Particle dump: seconds per timestep (frame times), 0 = --dump-frame-interval per snapshot"));
  so.push_back(ib.value("--dump-frame-interval", im.dump.frame_interval_s, "dump.frame_interval_s",
                        "Particle dump: seconds between snapshots when --dump-timestep is 0"));
  so.push_back(ib.value("--foam-phase", im.openfoam.phase, "openfoam.phase",
                        "OpenFOAM case: phase of the alpha.<phase> fields"));
  so.push_back(ib.flag("--foam-gas-phase", im.openfoam.phase_is_gas, "openfoam.phase_is_gas",
                       "OpenFOAM case: the phase is the gas (porosity = alpha), not the solids (1 - alpha)"));
  so.push_back(ib.value("--foam-first-time", im.openfoam.first_time_s, "openfoam.first_time_s",
                        "OpenFOAM case: first time directory used [s]"));
  so.push_back(ib.value("--foam-last-time", im.openfoam.last_time_s, "openfoam.last_time_s",
                        "OpenFOAM case: last time directory used [s], < 0 = all"));
  so.push_back(ib.value("--foam-frame-interval", im.openfoam.frame_interval_s, "openfoam.frame_interval_s",
                        "OpenFOAM case: frame interval when there is one time directory [s]"));
  sub->add_flag("--json", a->json, "Print a JSON summary");
  add_progress_options(sub, a->progress);
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
