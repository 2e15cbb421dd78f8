#pragma once
// A TFM run from a scene (`ect tfm run`): builds the solver (solver.hpp) and the tracers (tracers.hpp)
// from the scene (scene.hpp), advances them to the end time, samples what the simulation file kind
// holds (data-schema/simulation.md: gas fraction frames, absolute pressure at the inflow plane and the
// top, bed height, tracer snapshots as particle snapshots with the particle diameter, and the cell
// fields chosen in the options: velocities and granular temperature) and writes the
// file once, atomically, at the end, with the scene, its hash and a summary of speed and accuracy.
//
// Steps are those of the time-step control; the last one may pass the end time by less than a step.
// Sampling as the DPM run: a quantity with interval dt is recorded after the step that reaches
// t = k dt within half a step. The bottom pressure is the gauge pressure extrapolated to the inflow
// plane plus the operating pressure; the top is the operating pressure (the outlet condition).
// Checkpoints: the solver state, the tracers and every sample so far, atomically; a restart gives the
// same file bit for bit as the uninterrupted run (wall-time figures excepted), at any thread count.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/answer.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "ect/sim/tfm/solver.hpp"
#include "ect/sim/tfm/tracers.hpp"

namespace ect::sim::tfm {

struct TfmRunOptions {
  std::string output_path;
  int threads = 0;                // 0 = the OpenMP default; results do not depend on it
  double end_time_s = -1.0;       // < 0: the scene's end_s
  double checkpoint_every_s = 0;  // simulated seconds between checkpoints; 0 = none
  std::string checkpoint_path;    // empty: output_path + ".checkpoint"
  std::string restart_path;
  bool float64 = false;
  // Cell fields written with every porosity frame (data-schema/simulation.md): cell-centred solids and
  // gas velocity, granular temperature. They cost 7 values per cell and frame beside the gas fraction
  // (in memory until the end, then on disk): leave them out of long runs on large grids.
  std::vector<io::CellField> cell_fields{io::CellField::kSolidsVelocity, io::CellField::kGasVelocity,
                                         io::CellField::kGranularTemperature};
  void validate() const;
};

struct TfmProgress {
  double time_s = 0, end_time_s = 0;
  double cell_steps_per_s = 0;
  double remaining_wall_s = 0;
};
using TfmProgressCallback = std::function<void(const TfmProgress&)>;

struct TfmRunSummary {
  TfmSummary solver;
  TracerSummary tracers;
  SceneAnswer answer;
  long frames = 0, pressure_samples = 0, snapshots = 0, checkpoints = 0;
  long tracer_count = 0;
  double restarted_from_s = -1;
  double theta_mean_m2_s2 = 0;  // solids-weighted mean granular temperature after start-up
  double wall_s = 0;
  int threads = 0;
};

nlohmann::json tfm_run_summary_json(const TfmScene& scene, const TfmRunSummary& summary);

// Runs the scene and writes options.output_path. progress (if set) is called after every step; it may
// throw to abandon the run (no output file; the last checkpoint stays). TfmDivergence propagates
// (no output file either).
TfmRunSummary run_tfm(const TfmScene& scene, const TfmRunOptions& options, const TfmProgressCallback& progress = {});

}  // namespace ect::sim::tfm
