#pragma once
// OpenFOAM case directories -> porosity frames (the in-memory io::SimulationFile that
// sim::synthesize_from_simulation reads), for users who run twoPhaseEulerFoam / multiphaseEulerFoam
// on a cluster (docs/synthetic.md, "Importers"). Reads, does not write (the TFM benchmark's case
// writer is tfm/openfoam_case.hpp).
//
// What is read (ASCII only; anything else is refused with the file, line and what was expected):
//  * system/blockMeshDict: `convertToMeters` or `scale` (default 1), `vertices` ( (x y z) ... ),
//    and exactly one block `hex (v0 .. v7) (nx ny nz) simpleGrading (1 1 1)` whose vertices form
//    an axis-aligned box in blockMesh order: v0 the lower corner, v1 = v0 + Lx ex, v3 = v0 + Ly ey,
//    v4 = v0 + Lz ez (v2, v5, v6, v7 the remaining corners). Curved `edges`, several blocks, other
//    gradings, `$variables` and `#directives` are refused: only the uniform structured grid has a
//    cell order we can know without reading the polyMesh.
//  * Time directories (names that are numbers) holding `alpha.<phase>`: a volScalarField whose
//    `internalField` is `uniform v` or `nonuniform List<scalar> n ( v ... )` (also `n{v}`), with
//    n = nx ny nz values in blockMesh's cell order (x fastest, then y, then z); `format binary`
//    and compressed (.gz) files are refused. Values within 1e-6 of [0, 1] are clamped into it.
//  * Porosity: 1 - alpha.<phase> for a solids phase (default `particles`, as in the
//    twoPhaseEulerFoam fluidisedBed tutorial), alpha.<phase> itself with phase_is_gas (`air`).
//  * Vertical axis: the axis of constant/g (e.g. `value (0 -9.81 0)`), z if the file is absent;
//    the grid is relabelled so that the vertical is libect's z: (a, b, v) cyclic, e.g. vertical y
//    gives libect (x, y, z) = OpenFOAM (z, x, y).
//  * Frames: the time directories in increasing time; their intervals must be uniform to 1 %
//    (writeInterval); one directory gives one frame at frame_interval_s.
#include <array>
#include <string>
#include <vector>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/import/imported_bed.hpp"

namespace ect::sim::import {

// The uniform grid of a one-block blockMeshDict, in OpenFOAM's axes.
struct BlockMeshGrid {
  std::array<long, 3> cells{0, 0, 0};
  std::array<double, 3> lo_m{0, 0, 0}, hi_m{0, 0, 0};
};
// Throws DataError "<file>, line <n>: expected <what>, found '<token>'".
BlockMeshGrid read_block_mesh_dict(const std::string& path);

// internalField of a volScalarField file: `cells` values (a uniform field is expanded).
// Throws DataError naming the file and line on malformed input or a wrong value count.
std::vector<double> read_internal_field(const std::string& path, long cells);

struct OpenFoamReadOptions {
  std::string phase = "particles";  // alpha.<phase>
  bool phase_is_gas = false;        // porosity = alpha (true) or 1 - alpha (false)
  double frame_interval_s = 0.01;   // when the case has one time directory
  double first_time_s = 0.0;        // time directories with t >= this ...
  double last_time_s = -1.0;        // ... and <= this (< 0: no limit)
  ImportedBed bed;                  // shape (cells outside a cylinder masked) and conditions
  void validate() const;            // throws OptionError naming the field
};

// The case as a simulation (model tfm), scene text [domain] lo_m, hi_m, cylinder_diameter_m (no
// packed height: give FromSimulationOptions::bed_packed_height_m). Throws DataError for a missing blockMeshDict, no time directory
// with alpha.<phase> (naming the directories seen), non-uniform time intervals, or a malformed file.
io::SimulationFile read_openfoam_case(const std::string& case_dir, const OpenFoamReadOptions& options);

// True if `path` is a directory with system/blockMeshDict or system/controlDict.
bool looks_like_openfoam_case(const std::string& path);

}  // namespace ect::sim::import
