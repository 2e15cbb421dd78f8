#pragma once
// Fixtures for the io tests: a scratch directory and synthetic, fully
// populated data objects with random (non-round) values, so that bit-exact
// round trips are meaningful.
#include <unistd.h>

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/geometry/sensor.hpp"
#include "io/hdf5.hpp"  // private to the io module (libect/src)
#include "ect/data/sensitivity_matrix.hpp"
#include "support/support.hpp"

namespace ect::io::test {

using ect::test::source_path;

using ect::test::thesis_sensor;

// A fresh directory, removed with its contents at the end of the test.
class ScratchDir {
 public:
  ScratchDir() {
    static std::atomic<int> counter{0};
    dir_ = std::filesystem::temp_directory_path() /
           ("ect-io-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  const std::filesystem::path& dir() const { return dir_; }
  // Names of the entries in the directory.
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    return out;
  }

 private:
  std::filesystem::path dir_;
};

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, double scale, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = scale * u(rng);
  return m;
}

inline data::Recording make_recording(const geometry::Sensor& s, long frames, int planes) {
  data::Recording r;
  r.sensor_name = s.name;
  r.sensor_sha256 = s.source_sha256;
  r.electrode_count = s.electrode_count;
  r.frame_rate_hz = 100.0;
  r.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) / 100.0).array() + 12.345;
  for (int p = 0; p < planes; ++p)
    r.planes.push_back({s.planes[p].name, random_matrix(s.pair_count(), frames, 1e-14, 17 + p)});
  r.segments = {{data::kSegmentPackedStart, 0, frames / 4},
                {data::kSegmentAnalysis, frames / 4, 3 * frames / 4},
                {data::kSegmentPackedEnd, 3 * frames / 4, frames}};
  r.conditions.pressure_pa = 5.0e5;
  r.conditions.temperature_k = 295.5;
  r.conditions.gas = "nitrogen";
  r.conditions.particles = "LLDPE";
  r.conditions.superficial_velocity_m_s = 0.3125;
  r.description = "synthetic recording, µ-test ü";
  r.provenance = "io test";
  return r;
}

inline data::Calibration make_calibration(const geometry::Sensor& s, int planes) {
  data::Calibration c;
  c.sensor_name = s.name;
  c.sensor_sha256 = s.source_sha256;
  c.electrode_count = s.electrode_count;
  for (int p = 0; p < planes; ++p) {
    data::PlaneCalibration pc;
    pc.name = s.planes[p].name;
    pc.c_low = random_matrix(s.pair_count(), 1, 1e-14, 3 + p);
    pc.c_high = pc.c_low + random_matrix(s.pair_count(), 1, 1e-15, 5 + p);
    pc.noise_low = random_matrix(s.pair_count(), 1, 1e-17, 7 + p);
    pc.noise_high = random_matrix(s.pair_count(), 1, 1e-17, 9 + p);
    c.planes.push_back(pc);
  }
  c.low_pressure_pa = 101325.0;
  c.high_pressure_pa = 2.0e5;
  c.low_gas_permittivity = 1.000547;
  c.measured_at = "2011-03-04T10:00:00Z";
  c.provenance = "io test";
  return c;
}

inline data::SensitivityMatrix make_sensitivity(const geometry::Sensor& s) {
  data::SensitivityMatrix m;
  m.sensor = s;
  m.resolution = {0.00123, 2, 123456, 96, 1286};
  m.toolkit_version = "0.0.9-test";
  const int e = s.electrode_count, np = s.grid_size * s.grid_size;
  m.c_empty = random_matrix(e, e, 1e-12, 1);
  m.c_full = random_matrix(e, e, 1e-12, 2);
  m.pair_empty = random_matrix(s.pair_count(), 1, 1e-14, 3);
  m.pair_full = random_matrix(s.pair_count(), 1, 1e-14, 4);
  m.gas_derivative = random_matrix(s.pair_count(), 1, 1e-14, 5);
  m.raw = random_matrix(s.pair_count(), np, 1e-16, 6);
  m.normalised = random_matrix(s.pair_count(), np, 1e-3, 7);
  const geometry::PixelGrid grid(s);
  for (int p = 0; p < np; ++p)
    if (!grid.in_mask(p)) m.normalised.col(p).setZero();
  return m;
}

inline data::Tomogram make_tomogram(const geometry::Sensor& s, long frames, int planes) {
  data::Tomogram t;
  t.sensor_name = s.name;
  t.sensor_sha256 = s.source_sha256;
  t.sensor = s;
  t.grid_size = s.grid_size;
  const geometry::PixelGrid grid(s);
  for (int p = 0; p < grid.pixel_count(); ++p) t.mask.push_back(grid.in_mask(p) ? 1 : 0);
  t.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) / 100.0);
  t.frame_rate_hz = 100.0;
  for (int k = 0; k < planes; ++k) {
    data::PlaneTomogram pt;
    pt.name = s.planes[k].name;
    pt.permittivity = random_matrix(grid.pixel_count(), frames, 0.5, 11 + k).cast<float>();
    pt.porosity = random_matrix(grid.pixel_count(), frames, 0.4, 13 + k).cast<float>();
    pt.frame_flags.assign(static_cast<std::size_t>(frames), 0);
    pt.frame_flags[1] = 1;
    pt.frame_flags[static_cast<std::size_t>(frames - 1)] = 2;
    pt.range = {100000, 4000 + k, 321, 0, 4321 + k};
    t.planes.push_back(pt);
  }
  t.method = "landweber";
  t.parameters_json = R"({"iterations": 100, "relaxation": 1.5})";
  t.model = "maxwell";
  t.packing_fraction = 0.6;
  t.calibration_source = "cal.h5 (sha256 00)";
  t.sensitivity_source = "sens.h5 (sha256 11)";
  t.recording_source = "rec.h5 (sha256 22)";
  t.pressure_pa = 3.0e5;
  t.provenance = "io test";
  t.range_policy = "extrapolate";
  data::OperatingConditions c;
  c.pressure_pa = t.pressure_pa;
  c.temperature_k = 300.0;
  c.superficial_velocity_m_s = 0.25;
  t.conditions = c;
  t.segments = {{"analysis", 0, frames}};
  return t;
}

// Opens a file read-write with the plain C API (for tests that damage files).
// True if some message contains `needle`; all messages joined (for failure output).
inline bool any_contains(const std::vector<std::string>& v, const std::string& needle) {
  for (const auto& s : v)
    if (s.find(needle) != std::string::npos) return true;
  return false;
}
inline std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " | ";
  return s;
}

inline h5::Id open_rw(const std::string& path) {
  h5::silence_error_stack();
  return h5::Id(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
}

inline bool bit_equal(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

}  // namespace ect::io::test
