#pragma once
// Helpers shared by every test executable (the ect_test_support library): where the
// source tree and the build tree are, the bundled sensors, and a fresh folder for a
// test's outputs.
#include <filesystem>
#include <string>

#include "ect/geometry/sensor.hpp"
#include "ect/sim/dpm/scene.hpp"
#include "ect/sim/synthetic_recording.hpp"

namespace ect::test {

// `rel` below the repository root, e.g. source_path("sensors/pvc300-12e.toml").
std::string source_path(const std::string& rel);
// `rel` below the build directory.
std::string binary_path(const std::string& rel);
// A bundled sensor file, sensors/<file_name>.
std::string sensor_path(const std::string& file_name);
// The thesis's 30 cm, 12-electrode sensor (sensors/pvc300-12e.toml), loaded once.
const geometry::Sensor& thesis_sensor();
// A short synthetic twin-plane run for pipeline and CLI tests (seconds to make): 1 s packed
// bed, 0.5 s ramp, 3 s bubbling, 1 s packed bed, `bubble_shapes` FD-solved bubble shapes on a
// 6 mm mesh, the given drift of the calibration span between the packed beds.
sim::SyntheticRunOptions short_synthetic_run(double drift_fraction, int bubble_shapes = 3);
// A DPM scene of 400 particles in a 5 x 2.5 x 20 mm column periodic in y (a cut-down ci preset,
// seconds to run), samples every 5 ms (frames), 2 ms (pressure) and 10 ms (snapshots).
sim::dpm::DpmScene small_dpm_scene(double end_time_s);
// <build>/test-output/<name>, emptied and created: each test writes only below it.
std::filesystem::path fresh_output_dir(const std::string& name);
// The whole content of a file ("" if it cannot be read).
std::string read_text(const std::filesystem::path& path);

// The built `ect` program (<build>/cli/ect).
std::string ect_program();
// Exit code and captured output of one run of a command.
struct CommandResult {
  int code = -1;  // exit status; 128 + signal if the command was killed by a signal
  std::string out, err;
};
// Runs `ect <args>` through the shell (args are shell words, quoted by the caller),
// capturing stdout and stderr in files of a per-process scratch folder.
CommandResult run_ect(const std::string& args);

}  // namespace ect::test
