#include "support/support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace ect::test {

std::string source_path(const std::string& rel) { return std::string(ECT_SOURCE_DIR) + "/" + rel; }

std::string binary_path(const std::string& rel) { return std::string(ECT_BINARY_DIR) + "/" + rel; }

std::string sensor_path(const std::string& file_name) { return source_path("sensors/" + file_name); }

const geometry::Sensor& thesis_sensor() {
  static const geometry::Sensor sensor = geometry::load_sensor(sensor_path("pvc300-12e.toml"));
  return sensor;
}

std::filesystem::path fresh_output_dir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(ECT_BINARY_DIR) / "test-output" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

sim::dpm::DpmScene small_dpm_scene(double end_time_s) {
  sim::dpm::DpmScene s = sim::dpm::preset_scene(sim::dpm::ScenePreset::kCi, 1.0);
  s.name = "small";
  s.preset = "custom";
  s.hi_m = {5e-3, 2.5e-3, 20e-3};
  s.cells = {4, 2, 16};
  s.particle_count = 400;
  s.packed_height_m = 6e-3;
  s.bubble_radius_m = 0.0;
  s.bubble_height_m = 3e-3;
  s.end_time_s = end_time_s;
  s.startup_time_s = 0.0;
  s.porosity_frame_interval_s = 0.005;
  s.pressure_sample_interval_s = 0.002;
  s.snapshot_interval_s = 0.01;
  s.validate();
  return s;
}

sim::SyntheticRunOptions short_synthetic_run(double drift_fraction, int bubble_shapes) {
  sim::SyntheticRunOptions o;
  o.packed_start_s = 1.0;
  o.ramp_s = 0.5;
  o.bubbling_s = 3.0;
  o.packed_end_s = 1.0;
  o.bubble_shapes = bubble_shapes;
  o.mesh.spacing_m = 6e-3;
  o.drift_fraction = drift_fraction;
  return o;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string ect_program() { return binary_path("cli/ect"); }

CommandResult run_ect(const std::string& args) {
  namespace fs = std::filesystem;
  // Removed when the process exits (no ect-test-run-<pid> folders left in the temporary directory).
  struct RemovedAtExit {
    fs::path path;
    ~RemovedAtExit() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const RemovedAtExit scratch{[] {
    const fs::path d = fs::temp_directory_path() / ("ect-test-run-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }()};
  const fs::path& dir = scratch.path;
  const fs::path o = dir / "stdout", e = dir / "stderr";
  const int status = std::system((ect_program() + " " + args + " >" + o.string() + " 2>" + e.string()).c_str());
  CommandResult r;
  if (WIFEXITED(status))
    r.code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status))
    r.code = 128 + WTERMSIG(status);
  r.out = read_text(o);
  r.err = read_text(e);
  return r;
}

}  // namespace ect::test
