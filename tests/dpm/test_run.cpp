// DPM runs from a scene (`ect dpm run`'s library side): checkpoint + restart = uninterrupted bit for
// bit (simulation state and the written file), the file holds what the scene asks for, and bad
// restarts are refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ect/core/error.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/sim/dpm/run.hpp"
#include "support/support.hpp"

using namespace ect::sim::dpm;

namespace {


void expect_same_data(const ect::io::SimulationFile& a, const ect::io::SimulationFile& b) {
  ASSERT_EQ(a.frame_count(), b.frame_count());
  EXPECT_EQ(a.frame_time_s, b.frame_time_s);
  EXPECT_EQ(a.porosity, b.porosity);
  EXPECT_EQ(a.pressure_time_s, b.pressure_time_s);
  EXPECT_EQ(a.p_bottom_pa, b.p_bottom_pa);
  EXPECT_EQ(a.p_top_pa, b.p_top_pa);
  EXPECT_EQ(a.bed_height_m, b.bed_height_m);
  ASSERT_EQ(a.snapshots.size(), b.snapshots.size());
  for (std::size_t k = 0; k < a.snapshots.size(); ++k) {
    EXPECT_EQ(a.snapshots[k].x, b.snapshots[k].x) << k;
    EXPECT_EQ(a.snapshots[k].vz, b.snapshots[k].vz) << k;
    EXPECT_EQ(a.snapshots[k].id, b.snapshots[k].id) << k;
  }
  EXPECT_EQ(a.header.scene_hash, b.header.scene_hash);
}

}  // namespace

TEST(InvariantDpmRestart, SimulationStateContinuesBitForBit) {
  const DpmScene scene = ect::test::small_dpm_scene(0.02);
  const DpmOptions o = dpm_options(scene, 1);
  DpmSimulation whole(o, initial_particles(scene));
  whole.run_until(0.006);
  DpmSimulation first(o, initial_particles(scene));
  first.run_until(0.003);
  const auto bytes = first.save_state();
  DpmSimulation second(o, initial_particles(scene));
  second.restore_state(bytes);
  EXPECT_EQ(second.time_s(), first.time_s());
  second.run_until(0.006);
  EXPECT_EQ(second.dem().particles().z, whole.dem().particles().z);
  EXPECT_EQ(second.dem().particles().wx, whole.dem().particles().wx);
  EXPECT_EQ(second.gas().pressure(), whole.gas().pressure());
  EXPECT_EQ(second.gas().velocity(2), whole.gas().velocity(2));
  EXPECT_EQ(second.gas_fraction(), whole.gas_fraction());
  EXPECT_EQ(second.summary().max_momentum_exchange_error, whole.summary().max_momentum_exchange_error);
}

TEST(InvariantDpmRestart, RestartedRunWritesTheSameFileAsAnUninterruptedOne) {
  const DpmScene scene = ect::test::small_dpm_scene(0.02);
  const auto dir = ect::test::fresh_output_dir("dpm_restart");
  DpmRunOptions whole;
  whole.output_path = (dir / "whole.h5").string();
  whole.float64 = true;
  const DpmRunSummary w = run_dpm(scene, whole);
  EXPECT_EQ(w.frames, 4);
  EXPECT_EQ(w.pressure_samples, 10);
  EXPECT_EQ(w.snapshots, 2);

  DpmRunOptions part = whole;
  part.output_path = (dir / "part.h5").string();
  part.end_time_s = 0.01;
  part.checkpoint_every_s = 0.005;
  const DpmRunSummary p = run_dpm(scene, part);
  EXPECT_EQ(p.checkpoints, 2);
  ASSERT_TRUE(std::filesystem::exists(part.output_path + ".checkpoint"));

  DpmRunOptions rest = whole;
  rest.output_path = (dir / "rest.h5").string();
  rest.restart_path = part.output_path + ".checkpoint";
  rest.threads = 2;  // and another thread count
  const DpmRunSummary r = run_dpm(scene, rest);
  EXPECT_NEAR(r.restarted_from_s, 0.01, 1e-12);
  expect_same_data(ect::io::read_simulation_file(whole.output_path), ect::io::read_simulation_file(rest.output_path));
  const auto f = ect::io::read_simulation_file(whole.output_path);
  EXPECT_EQ(f.header.scene_hash, scene_hash(scene));
  EXPECT_EQ(f.header.particle_count, 400);
  EXPECT_EQ(f.porosity.rows(), 4 * 2 * 16);
  EXPECT_GT(f.p_bottom_pa.minCoeff(), 1e5);  // absolute pressures
  EXPECT_TRUE(f.summary.contains("speed"));
  EXPECT_TRUE(f.summary.contains("accuracy"));
  EXPECT_LT(f.summary["accuracy"]["solids_volume_conservation_error"].get<double>(), 1e-12);
}

TEST(BadInputDpmRestart, OtherSceneOrDamagedCheckpointIsRefused) {
  const DpmScene scene = ect::test::small_dpm_scene(0.02);
  const auto dir = ect::test::fresh_output_dir("dpm_restart_bad");
  DpmRunOptions part;
  part.output_path = (dir / "part.h5").string();
  part.end_time_s = 0.004;
  part.checkpoint_every_s = 0.002;
  run_dpm(scene, part);
  const std::string ck = part.output_path + ".checkpoint";
  DpmScene other = scene;
  other.particle_density_kg_m3 = 950.0;
  DpmRunOptions rest;
  rest.output_path = (dir / "rest.h5").string();
  rest.restart_path = ck;
  try {
    run_dpm(other, rest);
    ADD_FAILURE() << "restart with another scene accepted";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("scene hash"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(rest.output_path));
  // Truncate the checkpoint.
  const auto size = std::filesystem::file_size(ck);
  std::filesystem::resize_file(ck, size / 2);
  EXPECT_THROW(run_dpm(scene, rest), ect::DataError);
  EXPECT_FALSE(std::filesystem::exists(rest.output_path));
  // Options.
  DpmRunOptions bad;
  EXPECT_THROW(bad.validate(), ect::OptionError);
  bad.output_path = "x.h5";
  bad.checkpoint_every_s = -1;
  EXPECT_THROW(bad.validate(), ect::OptionError);
}

TEST(BadInputDpmRun, AnAbandonedRunLeavesNoOutputAndKeepsItsCheckpoint) {
  const DpmScene scene = ect::test::small_dpm_scene(0.02);
  const auto dir = ect::test::fresh_output_dir("dpm_abandon");
  DpmRunOptions o;
  o.output_path = (dir / "run.h5").string();
  o.checkpoint_every_s = 0.002;
  struct Stop {};
  EXPECT_THROW(run_dpm(scene, o,
                       [](const DpmProgress& p) {
                         if (p.time_s > 0.005) throw Stop{};
                       }),
               Stop);
  EXPECT_FALSE(std::filesystem::exists(o.output_path));
  EXPECT_TRUE(std::filesystem::exists(o.output_path + ".checkpoint"));
  EXPECT_FALSE(std::filesystem::exists(o.output_path + ".checkpoint.tmp"));
}

TEST(KnownAnswerDpmAnswer, StatisticsOfAKnownFile) {
  // 2 x 1 x 10 cells of 1 mm; bed height 5 mm: rows 0-4 are bed cells. Row 0 is a bubble (1.0),
  // rows 1-4 emulsion at 0.45; above the bed 1.0 (not counted). Frames at 0.1 (before from_s) and
  // 0.2, 0.3 s; pressure drops 100 and 110 Pa after from_s.
  ect::io::SimulationFile f;
  auto& h = f.header;
  h.grid.cells = {2, 1, 10};
  h.grid.hi_m = {2e-3, 1e-3, 10e-3};
  const long nc = 20;
  f.frame_time_s = Eigen::Vector3d(0.1, 0.2, 0.3);
  f.porosity = Eigen::MatrixXd::Constant(nc, 3, 1.0);
  for (int fr = 0; fr < 3; ++fr)
    for (int c = 2; c < 10; ++c) f.porosity(c, fr) = fr == 0 ? 0.6 : 0.45;
  f.bed_height_time_s = f.frame_time_s;
  f.bed_height_m = Eigen::Vector3d(5e-3, 5e-3, 5e-3);
  f.pressure_time_s = Eigen::Vector3d(0.1, 0.2, 0.3);
  f.p_bottom_pa = Eigen::Vector3d(1e5 + 50, 1e5 + 100, 1e5 + 110);
  f.p_top_pa = Eigen::Vector3d::Constant(1e5);
  const DpmAnswer a = scene_answer(f, 0.15);
  EXPECT_EQ(a.frames, 2);
  EXPECT_EQ(a.pressure_samples, 2);
  EXPECT_NEAR(a.pressure_drop_mean_pa, 105.0, 1e-9);
  EXPECT_NEAR(a.pressure_drop_std_pa, 5.0, 1e-6);
  EXPECT_NEAR(a.bed_height_mean_m, 5e-3, 1e-15);
  EXPECT_NEAR(a.bed_gas_fraction_mean, (2 * 1.0 + 8 * 0.45) / 10, 1e-12);
  EXPECT_NEAR(a.fraction_above_0_9, 0.2, 1e-12);
  EXPECT_NEAR(a.emulsion_peak, 0.455, 1e-12);
  double integral = 0;
  for (double p : a.pdf) integral += 0.01 * p;
  EXPECT_NEAR(integral, 1.0, 1e-12);
}
