// TFM runs (ect/sim/tfm/run.hpp): the simulation file, its summary, checkpoints and restart.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "ect/io/simulation_file.hpp"
#include "ect/sim/tfm/run.hpp"
#include "ect/sim/tfm/scene.hpp"

using namespace ect::sim::tfm;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ect-tfm-run-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TfmScene small_scene() {
  TfmSceneOptions o;
  o.preset = TfmPreset::kCi;
  TfmScene s = make_tfm_scene(o);
  s.end_s = 0.06;
  s.startup_s = 0.02;
  s.tracer_interval_s = 0.02;
  return s;
}

}  // namespace

TEST(InvariantTfmRun, FileHoldsTheRunAndRestartIsBitIdentical) {
  const fs::path d = scratch("restart");
  const TfmScene s = small_scene();
  TfmRunOptions o;
  o.output_path = (d / "full.h5").string();
  o.float64 = true;
  const auto r = run_tfm(s, o);
  EXPECT_EQ(r.frames, 6);
  EXPECT_EQ(r.snapshots, 3);
  EXPECT_GT(r.tracer_count, 0);
  const auto f = ect::io::read_simulation_file(o.output_path);
  EXPECT_EQ(f.header.model, ect::io::SimulationModel::kTfm);
  EXPECT_EQ(f.header.scene_hash, tfm_scene_hash(s));
  EXPECT_EQ(f.frame_count(), 6);
  EXPECT_EQ(f.summary["model"], "tfm");
  EXPECT_LT(f.summary["accuracy"]["solids_volume_relative_error"].get<double>(), 1e-12);
  EXPECT_GT(f.summary["speed"]["cell_steps_per_s"].get<double>(), 0.0);
  // Interrupted at 0.03 s (checkpoint every 0.03 s), restarted on two threads: the same file.
  TfmRunOptions a = o;
  a.output_path = (d / "first.h5").string();
  a.checkpoint_every_s = 0.03;
  a.end_time_s = 0.03;
  run_tfm(s, a);
  TfmRunOptions b = o;
  b.output_path = (d / "second.h5").string();
  b.restart_path = (d / "first.h5.checkpoint").string();
  b.threads = 2;
  const auto rb = run_tfm(s, b);
  EXPECT_NEAR(rb.restarted_from_s, 0.03, 1e-9);
  const auto g = ect::io::read_simulation_file(b.output_path);
  EXPECT_EQ(g.porosity, f.porosity);
  EXPECT_EQ(g.p_bottom_pa, f.p_bottom_pa);
  ASSERT_EQ(g.snapshots.size(), f.snapshots.size());
  EXPECT_EQ(g.snapshots.back().x, f.snapshots.back().x);
  EXPECT_EQ(g.snapshots.back().vz, f.snapshots.back().vz);
  fs::remove_all(d);
}
