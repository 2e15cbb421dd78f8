#include "support/support.hpp"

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

}  // namespace ect::test
