#pragma once
// What an imported simulation (particle dump, OpenFOAM case) does not say about itself and the
// synthetic-tomogram chain needs: the bed's shape and the operating conditions.
namespace ect::sim::import {

struct ImportedBed {
  double cylinder_diameter_m = 0.0;  // > 0: a cylindrical bed (axis at the box centre, vertical) inside the box
  double pressure_pa = 1e5;          // absolute operating pressure (sets the gas permittivity)
  double temperature_k = 293.15;
  void validate(const char* where) const;  // throws OptionError naming the field
};

}  // namespace ect::sim::import
