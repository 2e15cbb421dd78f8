#pragma once
// Where `ect synth --from-sim` takes its porosity frames from: a libect simulation file (DPM/TFM
// runs, read in batches), a LAMMPS/LIGGGHTS text dump (particle_dump.hpp) or an OpenFOAM case
// directory (openfoam_reader.hpp), the last two converted in memory.
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/enum_names.hpp"
#include "ect/sim/from_simulation.hpp"
#include "ect/sim/import/openfoam_reader.hpp"
#include "ect/sim/import/particle_dump.hpp"

namespace ect::sim::import {

enum class SimulationFormat { kAuto, kLibect, kParticleDump, kOpenFoam };
inline constexpr std::array<std::pair<SimulationFormat, std::string_view>, 4> kSimulationFormatNames{{
    {SimulationFormat::kAuto, "auto"},
    {SimulationFormat::kLibect, "libect"},
    {SimulationFormat::kParticleDump, "lammps-dump"},
    {SimulationFormat::kOpenFoam, "openfoam"},
}};
inline std::string to_string(SimulationFormat f) { return enum_to_string(kSimulationFormatNames, f); }
inline SimulationFormat simulation_format_from_string(std::string_view s) {
  return enum_from_string(kSimulationFormatNames, s, "simulation format");
}

// auto: a directory that looks like an OpenFOAM case -> openfoam; a file starting with
// "ITEM: TIMESTEP" -> lammps-dump; any other file -> libect. Throws DataError for a directory
// that is no OpenFOAM case.
SimulationFormat resolve_simulation_format(const std::string& path, SimulationFormat format);

struct ImportOptions {
  SimulationFormat format = SimulationFormat::kAuto;
  ImportedBed bed;               // replaces dump.bed and openfoam.bed
  ParticleDumpOptions dump;
  OpenFoamReadOptions openfoam;
};

// The chain of from_simulation.hpp on any of the formats.
FromSimulationResult synthesize_from_source(const std::string& path, const ImportOptions& import,
                                            const geometry::Sensor& sensor, const FromSimulationOptions& options);

}  // namespace ect::sim::import
