#pragma once
// A DPM run from a scene (`ect dpm run`): builds the coupled simulation (simulation.hpp) from
// the scene's builders (scene.hpp), advances it to the end time, samples what the simulation
// file kind holds (data-schema/simulation.md: gas fraction frames, pressure at the bottom and
// the top, bed height, particle snapshots) and writes the file once, atomically, at the end,
// with the scene, its hash and a summary of speed and accuracy.
//
// Sampling: a quantity with interval dt_s is recorded after the flow step that reaches
// t = k dt_s (k = 1, 2, ...), within half a flow step. Pressures in the file are absolute
// (operating pressure + the simulation's gauge pressure).
//
// Checkpoints: every checkpoint_every_s of simulated time the complete state and every sample so
// far go to checkpoint_path (temporary name + rename, so an interrupted write leaves the previous
// checkpoint). A run restarted from a checkpoint (restart_path) writes the same file, bit for
// bit in every field, series and snapshot, as the uninterrupted run (the summary's wall-time
// figures excepted). Memory: every sample is kept until the end (the checkpoint holds them too);
// the thesis scene at the default intervals needs about 2 GB, the slab 30 MB.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/answer.hpp"
#include "ect/sim/dpm/scene.hpp"
#include "ect/sim/dpm/simulation.hpp"

namespace ect::sim::dpm {

// The coupled model's options for a scene (its builders, the drag and the window).
DpmOptions dpm_options(const DpmScene& scene, int threads);

struct DpmRunOptions {
  std::string output_path;        // simulation file to write (never an existing input)
  int threads = 0;                // OpenMP threads, 0 = the OpenMP default; results do not depend on it
  double end_time_s = -1.0;       // < 0: the scene's end_time_s
  double checkpoint_every_s = 0;  // simulated seconds between checkpoints; 0 = none
  std::string checkpoint_path;    // empty: output_path + ".checkpoint"
  std::string restart_path;       // continue from this checkpoint (same scene)
  bool float64 = false;           // store fields and snapshots as float64 (default float32)
  void validate() const;          // throws OptionError naming the field
};

struct DpmProgress {
  double time_s = 0, end_time_s = 0;
  double particle_steps_per_s = 0;  // over the run so far (this process)
  double remaining_wall_s = 0;      // estimate at the current rate
};
using DpmProgressCallback = std::function<void(const DpmProgress&)>;

// The scene's answer (ect/sim/answer.hpp), shared with the TFM.
using DpmAnswer = ::ect::sim::SceneAnswer;
using ::ect::sim::scene_answer;

struct DpmRunSummary {
  DpmSummary simulation;
  DpmAnswer answer;
  long frames = 0, pressure_samples = 0, snapshots = 0, checkpoints = 0;
  double restarted_from_s = -1;  // simulated time of the checkpoint restarted from, < 0 if none
  double wall_s = 0;             // this process
  int threads = 0;
};

// The JSON summary stored in the file (speed, accuracy, run, answer, simplifications).
nlohmann::json run_summary_json(const DpmScene& scene, const DpmRunSummary& summary);

// Runs the scene and writes options.output_path. progress (if set) is called after every flow
// step; it may throw to abandon the run (then no output file is written and the last
// checkpoint stays as it was).
DpmRunSummary run_dpm(const DpmScene& scene, const DpmRunOptions& options, const DpmProgressCallback& progress = {});

}  // namespace ect::sim::dpm
