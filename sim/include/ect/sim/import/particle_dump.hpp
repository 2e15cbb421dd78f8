#pragma once
// LAMMPS / LIGGGHTS text particle dumps -> porosity frames (the in-memory io::SimulationFile that
// sim::synthesize_from_simulation reads), so results of a cluster DEM / CFD-DEM run enter the
// same chain as our own DPM runs (docs/synthetic.md, "Importers").
//
// Format (LAMMPS `dump atom/custom`, text; one block per snapshot, any number of snapshots):
//   ITEM: TIMESTEP                      \n <integer>
//   ITEM: NUMBER OF ATOMS               \n <integer n >= 0>
//   ITEM: BOX BOUNDS <bx> <by> <bz>     \n xlo xhi \n ylo yhi \n zlo zhi
//   ITEM: ATOMS <name> <name> ...       \n n lines of as many numbers
// Boundary flags: "p" = periodic, anything else (f, s, m, fs, ...) a wall. Triclinic boxes
// ("xy xz yz" in the BOX BOUNDS line) are refused. Position columns: x y z (unscaled) or
// xs ys zs (scaled to the box, x = lo + xs (hi - lo)); size column: radius or diameter.
// Other columns (id, type, vx, ...) are ignored. Lengths in metres (LIGGGHTS `units si`);
// a run in other units needs length_scale.
//
// Mapping: the DPM's own kernel (dpm::MappingWindow, thesis eq. 2.28-2.29: separable hat of
// semi-width n = window_factor d_p (thesis 2.5 d_p), walls mirrored, periodic axes wrapped):
//   solids fraction phi_c = (1 / V_c) sum_i (pi/6 d_i^3) W_ic,   gas fraction eps_f = 1 - phi_c,
// clamped to [0, 1] (a window wider than the particles' packing can exceed 1 locally).
// Grid: `cells`, or by default the box split into cells of edge >= 3 d_mean per axis (the DPM's
// usual 2.5-4 d_p), at least one. In a cylindrical bed (bed.cylinder_diameter_m > 0, the
// cylinder's axis at the box's centre, vertical) cells whose centre lies outside are masked
// (gas fraction 1). Vertical axis: z (LIGGGHTS convention with gravity along -z).
// Frames: snapshot k at t_k = timestep_k * timestep_s when timestep_s > 0 (intervals must be
// uniform to 1 %), else k * frame_interval_s.
#include <array>
#include <string>
#include <vector>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/import/imported_bed.hpp"

namespace ect::sim::import {

struct ParticleSnapshot {
  long timestep = 0;
  std::array<double, 3> lo_m{0, 0, 0}, hi_m{0, 0, 0};  // box bounds [m] (after length_scale)
  std::array<bool, 3> periodic{false, false, false};
  std::vector<double> x, y, z, diameter;                // [m]
};

// Parses every snapshot of the dump, lengths multiplied by `length_scale`. Throws DataError
// "<file>, line <n>: expected <what>, found '<text>'" on malformed input (a missing ITEM line,
// a short or non-numeric atom line, no position or size column, a triclinic box, a
// non-positive size, an empty file).
std::vector<ParticleSnapshot> read_particle_dump(const std::string& path, double length_scale = 1.0);

struct ParticleDumpOptions {
  std::array<long, 3> cells{0, 0, 0};  // grid cells per axis; all 0 = default (>= 3 d_mean per cell)
  double window_factor = 2.5;          // mapping semi-width n / d_mean (thesis 2.5)
  double length_scale = 1.0;           // dump length unit -> m
  double timestep_s = 0.0;             // seconds per dump timestep; 0 = frame_interval_s per snapshot
  double frame_interval_s = 0.01;      // snapshot spacing when timestep_s = 0 (100 Hz, the rig's rate)
  ImportedBed bed;                     // shape and conditions (the dump has none)
  void validate() const;                  // throws OptionError naming the field
};

// Maps the snapshots onto the grid: a simulation (model dpm) with one porosity frame per
// snapshot, the scene text [domain] lo_m, hi_m, periodic, cylinder_diameter_m for the
// cross-section map (no packed height: give FromSimulationOptions::bed_packed_height_m), nominal gas properties, and a
// provenance naming `source`, the grid and the window. Throws DataError if the snapshots'
// boxes differ, there are none, or the timestep intervals are not uniform.
io::SimulationFile particle_dump_to_simulation(const std::vector<ParticleSnapshot>& snapshots,
                                               const ParticleDumpOptions& options, const std::string& source);

// read_particle_dump + particle_dump_to_simulation; source = "<path> sha256:<hash>".
io::SimulationFile read_particle_dump_simulation(const std::string& path, const ParticleDumpOptions& options);

// True if the file's first non-blank line is "ITEM: TIMESTEP" (cheap format detection).
bool looks_like_particle_dump(const std::string& path);

}  // namespace ect::sim::import
