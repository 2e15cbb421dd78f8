#pragma once
// Helpers shared by every test executable (the ect_test_support library): where the
// source tree and the build tree are, the bundled sensors, and a fresh folder for a
// test's outputs.
#include <filesystem>
#include <string>

#include "ect/geometry/sensor.hpp"

namespace ect::test {

// `rel` below the repository root, e.g. source_path("sensors/pvc300-12e.toml").
std::string source_path(const std::string& rel);
// `rel` below the build directory.
std::string binary_path(const std::string& rel);
// A bundled sensor file, sensors/<file_name>.
std::string sensor_path(const std::string& file_name);
// The thesis's 30 cm, 12-electrode sensor (sensors/pvc300-12e.toml), loaded once.
const geometry::Sensor& thesis_sensor();
// <build>/test-output/<name>, emptied and created: each test writes only below it.
std::filesystem::path fresh_output_dir(const std::string& name);

}  // namespace ect::test
