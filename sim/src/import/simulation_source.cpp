#include "ect/sim/import/simulation_source.hpp"

#include <filesystem>

#include "ect/core/error.hpp"

namespace ect::sim::import {

SimulationFormat resolve_simulation_format(const std::string& path, SimulationFormat format) {
  if (format != SimulationFormat::kAuto) return format;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    if (looks_like_openfoam_case(path)) return SimulationFormat::kOpenFoam;
    throw DataError("simulation " + path + ": a directory without system/blockMeshDict or system/controlDict "
                    "(not an OpenFOAM case)");
  }
  if (looks_like_particle_dump(path)) return SimulationFormat::kParticleDump;
  return SimulationFormat::kLibect;
}

FromSimulationResult synthesize_from_source(const std::string& path, const ImportOptions& import,
                                            const geometry::Sensor& sensor, const FromSimulationOptions& options) {
  switch (resolve_simulation_format(path, import.format)) {
    case SimulationFormat::kParticleDump: {
      ParticleDumpOptions o = import.dump;
      o.bed = import.bed;
      const auto sim = read_particle_dump_simulation(path, o);
      return synthesize_from_simulation(sim, sim.header.provenance, sensor, options);
    }
    case SimulationFormat::kOpenFoam: {
      OpenFoamReadOptions o = import.openfoam;
      o.bed = import.bed;
      const auto sim = read_openfoam_case(path, o);
      return synthesize_from_simulation(sim, sim.header.provenance, sensor, options);
    }
    case SimulationFormat::kLibect:
    case SimulationFormat::kAuto:
      break;
  }
  return synthesize_from_simulation_file(path, sensor, options);
}

}  // namespace ect::sim::import
