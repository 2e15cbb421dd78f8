// ect synth: a synthetic twin-plane rig recording (plus empty/full calibration
// recordings) from the finite-difference solver on moving bubble shapes.
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "options.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/sim/synthetic_recording.hpp"

namespace ect::cli {
namespace {

struct SynthArgs {
  std::string sensor;
  std::string out_dir;
  sim::SyntheticRunOptions opt;  // library defaults, bound to the options below
  bool json = false;
};

int run(SynthArgs a) {
  namespace fs = std::filesystem;
  const auto sensor = geometry::load_sensor(a.sensor);
  const auto r = sim::make_synthetic_run(sensor, a.opt);
  fs::create_directories(a.out_dir);
  const std::string run_path = (fs::path(a.out_dir) / "run.h5").string();
  const std::string empty_path = (fs::path(a.out_dir) / "empty.h5").string();
  const std::string full_path = (fs::path(a.out_dir) / "full.h5").string();
  io::write_recording(run_path, r.run);
  io::write_recording(empty_path, r.empty);
  io::write_recording(full_path, r.full);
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
  auto* sub = app.add_subcommand("synth",
                                 "Make a synthetic twin-plane recording (run.h5) and calibration recordings "
                                 "(empty.h5, full.h5) with the finite-difference solver on rising bubbles");
  sub->add_option("--sensor", a->sensor, "Sensor file (TOML)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a->out_dir, "Output directory")->required();
  auto& o = a->opt;
  Binder bind(sub, "sim::SyntheticRunOptions");
  bind.value("--pressure-bar", o.pressure_bar, "pressure_bar", "Absolute operating pressure [bar]");
  bind.value("--velocity", o.bubble_velocity_m_s, "bubble_velocity_m_s", "Bubble rise velocity [m/s]");
  bind.value("--interval", o.mean_bubble_interval_s, "mean_bubble_interval_s", "Mean time between bubbles [s]");
  bind.value("--emulsion-porosity", o.emulsion_porosity, "emulsion_porosity", "Porosity of the fluidised emulsion");
  bind.value("--noise", o.noise_fraction, "noise_fraction", "Noise std as a fraction of C_H - C_L");
  bind.value("--drift", o.drift_fraction, "drift_fraction", "Linear drift over the run, fraction of C_H - C_L");
  bind.value("--jump", o.jump_fraction, "jump_fraction", "Step at --jump-time, fraction of C_H - C_L");
  bind.value("--jump-time", o.jump_time_s, "jump_time_s", "Time of the jump [s]");
  bind.value("--packed-start", o.packed_start_s, "packed_start_s", "Packed bed at the start [s]");
  bind.value("--ramp", o.ramp_s, "ramp_s", "Ramp duration [s]");
  bind.value("--bubbling", o.bubbling_s, "bubbling_s", "Bubbling (analysis) duration [s]");
  bind.value("--packed-end", o.packed_end_s, "packed_end_s", "Packed bed at the end [s]");
  bind.value("--rate", o.frame_rate_hz, "frame_rate_hz", "Frame rate [Hz]");
  bind.value("--shapes", o.bubble_shapes, "bubble_shapes", "Distinct bubble shapes solved with FD");
  bind.scaled("--spacing-mm", o.mesh.spacing_m, 1e-3, "mesh.spacing_m",
              "FD grid spacing for the synthetic capacitances [mm]");
  bind.value("--seed", o.seed, "seed", "Random seed");
  sub->add_flag("--json", a->json, "Print a JSON summary");
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
