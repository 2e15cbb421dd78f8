#pragma once
// Circular ECT sensor description, read from a TOML sensor file (sensors/*.toml,
// format documented in data-schema/sensor.md).
//
// Conventions (used everywhere in libect):
//  * Electrodes are numbered 1..E in files and messages, 0..E-1 in code.
//    Electrode k (0-based) is centred at angle
//        theta_k = first_angle + s * k * 2*pi/E,   s = +1 counter-clockwise, -1 clockwise,
//    measured counter-clockwise from the +x axis, and spans `electrode_span` radians.
//  * Electrodes are zero-thickness conducting arcs at radius `electrode_radius`;
//    the field exists on both sides of them.
//  * Measurement pairs are ordered (1,2),(1,3)..(1,E),(2,3)..(E-1,E), giving
//    M = E(E-1)/2 (thesis eq. 3.2). pair_index(a,b) gives the position, a < b.
//  * All lengths in metres, permittivities relative (dimensionless).
#include <string>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::geometry {

enum class Numbering { kCounterClockwise, kClockwise };
inline constexpr std::array<std::pair<Numbering, std::string_view>, 2> kNumberingNames{{
    {Numbering::kCounterClockwise, "counter-clockwise"},
    {Numbering::kClockwise, "clockwise"},
}};
inline std::string to_string(Numbering n) { return enum_to_string(kNumberingNames, n); }
inline Numbering numbering_from_string(std::string_view s) {
  return enum_from_string(kNumberingNames, s, "direction");
}

// Which pixels of the square grid belong to the image (the mask).
enum class PixelRule {
  kCentreInside,  // pixel centre within the pipe inner radius (812 of 32x32)
  kHalfArea,      // at least half of the pixel's area inside the pipe
};
inline constexpr std::array<std::pair<PixelRule, std::string_view>, 2> kPixelRuleNames{{
    {PixelRule::kCentreInside, "centre-inside"},
    {PixelRule::kHalfArea, "half-area"},
}};
inline std::string to_string(PixelRule r) { return enum_to_string(kPixelRuleNames, r); }
inline PixelRule pixel_rule_from_string(std::string_view s) {
  return enum_from_string(kPixelRuleNames, s, "pixel_rule");
}

struct Plane {
  std::string name;  // e.g. "P1"
  double z_m = 0.0;  // axial position of the plane centre above the distributor [m]
};

struct Sensor {
  std::string name;
  std::string description;
  std::string source;  // file the sensor was read from ("" if built in code)
  std::string source_sha256;  // hash of that file's bytes ("" if built in code)

  // Electrodes.
  int electrode_count = 12;
  double electrode_span_rad = 0.0;       // angular width of one electrode [rad]
  double first_electrode_angle_rad = 0;  // centre of electrode 1, CCW from +x [rad]
  Numbering numbering = Numbering::kCounterClockwise;
  double electrode_radius_m = 0.0;
  double electrode_length_m = 0.0;  // axial length: farads = (F/m) * length

  // Pipe wall and screen.
  double pipe_inner_radius_m = 0.0;
  double pipe_outer_radius_m = 0.0;
  double wall_permittivity = 1.0;
  double screen_radius_m = 0.0;   // earthed outer screen
  double gap_permittivity = 1.0;  // medium between wall and screen

  // Optional earthed radial guards midway between neighbouring electrodes,
  // thin conductors along theta = theta_k + pi/E for r in [guard_inner, guard_outer].
  bool radial_guards = false;
  double guard_inner_radius_m = 0.0;
  double guard_outer_radius_m = 0.0;

  std::vector<Plane> planes;

  // Image.
  int grid_size = 32;
  PixelRule pixel_rule = PixelRule::kCentreInside;

  // Reference materials for the two-point calibration (relative permittivity).
  double empty_permittivity = 1.0;     // gas at calibration conditions
  std::string particle_name = "LLDPE";
  double particle_permittivity = 2.25;
  double packing_fraction = 0.6;       // solids fraction of the packed bed, alpha

  // Packed-bed permittivity, thesis eq. 3.25 (parallel mixing of particles and gas):
  //   K_H = eps_p * alpha + eps_gas * (1 - alpha).
  double full_permittivity() const {
    return particle_permittivity * packing_fraction + empty_permittivity * (1.0 - packing_fraction);
  }

  int pair_count() const { return electrode_count * (electrode_count - 1) / 2; }
  // Centre angle of electrode k (0-based) [rad], in (-pi, pi] not guaranteed.
  double electrode_angle(int k) const;
  // Ordered pairs (a, b), 0-based, a < b.
  std::vector<std::pair<int, int>> pairs() const;
  // Position of pair (a, b) (either order, a != b) in pairs().
  int pair_index(int a, int b) const;

  // Throws OptionError naming source, key, value and constraint on the first violation.
  void validate() const;
};

// Reads and validates a sensor file. Unknown keys are rejected. Throws
// ect::OptionError / ect::DataError with "<file>: <key> = <value> violates <constraint>".
Sensor load_sensor(const std::string& path);
// Same, from TOML text; `source` names the origin in messages.
Sensor parse_sensor(const std::string& toml_text, const std::string& source);

}  // namespace ect::geometry
