#pragma once
// What `ect dpm run` and `ect tfm run` share: the run options (bound to a library run-options struct
// with the fields output_path, threads, end_time_s, checkpoint_every_s, checkpoint_path, restart_path,
// float64), the refusal to overwrite an input, and the progress line.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <string>

#include "ect/core/error.hpp"
#include "command.hpp"
#include "options.hpp"

namespace ect::cli {

template <class RunOptions>
void bind_run_options(Binder& bind, RunOptions& o) {
  bind.value("-o,--output", o.output_path, "output_path", "Simulation file to write (HDF5, written when complete)")
      ->required();
  bind.value("--threads", o.threads, "threads", "OpenMP threads, 0 = the OpenMP default (results do not depend on it)");
  bind.value("--end-time", o.end_time_s, "end_time_s", "Simulated end time [s] (< 0: the scene's)");
  bind.value("--checkpoint-every", o.checkpoint_every_s, "checkpoint_every_s",
             "Simulated seconds between checkpoints (0: none)");
  bind.value("--checkpoint", o.checkpoint_path, "checkpoint_path", "Checkpoint file (default: <output>.checkpoint)");
  bind.value("--restart", o.restart_path, "restart_path",
             "Continue from this checkpoint (same scene); the file equals the uninterrupted run's")
      ->check(CLI::ExistingFile);
  bind.flag("--float64", o.float64, "float64", "Store fields and snapshots as float64 (default float32)");
}

// Throws if `output` is one of the (non-empty) inputs.
inline void refuse_overwriting_inputs(const std::string& output, std::initializer_list<std::string> inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto& in : inputs)
    if (!in.empty() && fs::exists(output) && fs::equivalent(output, in, ec))
      throw Error("output " + output + " is an input file; refusing to overwrite an input");
}

// A progress line on stderr, redrawn at most every 200 ms, only on a terminal and unless quiet.
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet) : draw_(!quiet && stderr_is_terminal()) {}
  ~ProgressLine() { clear(); }
  // Erases the line (before the summary is printed).
  void clear() {
    if (draw_) std::fprintf(stderr, "\r%90s\r", "");
    draw_ = false;
  }
  // True when a line should be drawn now (the caller prints it with "\r...").
  bool due(double time_s, double end_s) {
    if (!draw_) return false;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(200) && time_s < end_s) return false;
    last_ = now;
    return true;
  }

 private:
  bool draw_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now() - std::chrono::seconds(1);
};

}  // namespace ect::cli
