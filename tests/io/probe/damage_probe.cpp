// ect_damage_probe KIND FILE: reads FILE with the libect reader of KIND (recording,
// calibration, sensitivity, tomogram, check) in a process of its own, for the
// damaged-file corpus test (tests/io/test_damaged_files.cpp), which must survive a
// crash or a hang of the reader.
// Prints one line and exits with:
//   0  read: "ok <fingerprint>" (FNV-1a 64 over every value the reader returned)
//   10 ect::io::DamagedFileError: "damaged <message>"
//   11 another ect::DataError: "error <message>"
//   12 any other exception: "other <message>"
// KIND check runs ect::io::check_file and prints "ok valid", "ok damaged" or "ok invalid".
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "ect/io/calibration_file.hpp"
#include "ect/io/check.hpp"
#include "ect/io/formats.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"

namespace {

struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  void str(const std::string& s) {
    num(static_cast<double>(s.size()));
    bytes(s.data(), s.size());
  }
  void num(double v) { bytes(&v, sizeof v); }
  template <class M>
  void mat(const M& m) {
    num(static_cast<double>(m.rows()));
    num(static_cast<double>(m.cols()));
    bytes(m.data(), sizeof(*m.data()) * static_cast<std::size_t>(m.size()));
  }
};

std::uint64_t fingerprint(const std::string& kind, const std::string& path) {
  using namespace ect;
  Fnv f;
  if (kind == "recording") {
    const auto r = io::read_recording(path);
    for (const auto* s : {&r.sensor_name, &r.sensor_sha256, &r.description, &r.provenance, &r.conditions.gas,
                          &r.conditions.particles})
      f.str(*s);
    for (double v : {double(r.electrode_count), r.frame_rate_hz, r.conditions.pressure_pa, r.conditions.temperature_k,
                     r.conditions.superficial_velocity_m_s})
      f.num(v);
    f.mat(r.time_s);
    for (const auto& p : r.planes) {
      f.str(p.name);
      f.mat(p.capacitance);
    }
    for (const auto& s : r.segments) {
      f.str(s.name);
      f.num(double(s.begin));
      f.num(double(s.end));
    }
  } else if (kind == "calibration") {
    const auto c = io::read_calibration(path);
    for (const auto* s : {&c.sensor_name, &c.sensor_sha256, &c.measured_at, &c.provenance}) f.str(*s);
    for (double v : {double(c.electrode_count), c.low_pressure_pa, c.high_pressure_pa, c.low_gas_permittivity})
      f.num(v);
    for (const auto& p : c.planes) {
      f.str(p.name);
      for (const auto* v : {&p.c_low, &p.c_high, &p.noise_low, &p.noise_high}) f.mat(*v);
    }
  } else if (kind == "sensitivity") {
    const auto s = io::read_sensitivity(path);
    const auto& g = s.sensor;
    for (const auto* t : {&s.toolkit_version, &s.rim_attribution, &g.name, &g.description, &g.source,
                          &g.source_sha256, &g.particle_name})
      f.str(*t);
    for (double v : {double(g.electrode_count), g.electrode_span_rad, g.first_electrode_angle_rad, g.electrode_radius_m,
                     g.electrode_length_m, g.pipe_inner_radius_m, g.pipe_outer_radius_m, g.wall_permittivity,
                     g.screen_radius_m, g.gap_permittivity, double(g.radial_guards), g.guard_inner_radius_m,
                     g.guard_outer_radius_m, double(g.grid_size), g.empty_permittivity, g.particle_permittivity,
                     g.packing_fraction, double(static_cast<int>(g.numbering)),
                     double(static_cast<int>(g.pixel_rule))})
      f.num(v);
    for (const auto& p : g.planes) {
      f.str(p.name);
      f.num(p.z_m);
    }
    for (const auto* m : {&s.c_empty, &s.c_full, &s.raw, &s.normalised}) f.mat(*m);
    for (const auto* v : {&s.pair_empty, &s.pair_full, &s.gas_derivative}) f.mat(*v);
    for (double v : {s.resolution.spacing_m, double(s.resolution.refinement), double(s.resolution.nodes),
                     double(s.resolution.radial_nodes), double(s.resolution.angular_nodes)})
      f.num(v);
  } else if (kind == "tomogram") {
    const auto t = io::read_tomogram(path);
    for (const auto* s : {&t.sensor_name, &t.sensor_sha256, &t.method, &t.parameters_json, &t.model,
                          &t.calibration_source, &t.sensitivity_source, &t.recording_source, &t.provenance})
      f.str(*s);
    for (double v : {double(t.grid_size), t.frame_rate_hz, t.packing_fraction, t.pressure_pa}) f.num(v);
    f.bytes(t.mask.data(), t.mask.size());
    f.mat(t.time_s);
    for (const auto& p : t.planes) {
      f.str(p.name);
      f.mat(p.permittivity);
      f.mat(p.porosity);
      f.bytes(p.frame_flags.data(), p.frame_flags.size());
      f.num(double(p.range.out_of_range));
    }
  } else {
    throw std::invalid_argument("unknown kind '" + kind + "'");
  }
  return f.h;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: ect_damage_probe recording|calibration|sensitivity|tomogram|check FILE\n");
    return 2;
  }
  const std::string kind = argv[1], path = argv[2];
  try {
    if (kind == "check") {
      const auto report = ect::io::check_file(path);
      std::printf("ok %s\n", report.ok ? "valid" : report.damaged ? "damaged" : "invalid");
      return 0;
    }
    std::printf("ok %016llx\n", static_cast<unsigned long long>(fingerprint(kind, path)));
    return 0;
  } catch (const ect::io::DamagedFileError& e) {
    std::printf("damaged %s\n", e.what());
    return 10;
  } catch (const ect::DataError& e) {
    std::printf("error %s\n", e.what());
    return 11;
  } catch (const std::exception& e) {
    std::printf("other %s\n", e.what());
    return 12;
  }
}
