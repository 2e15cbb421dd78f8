// TFM runs (ect/sim/tfm/run.hpp): the simulation file, its summary, checkpoints and restart.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "ect/core/error.hpp"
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
  ASSERT_EQ(g.cell_fields.size(), 3u);
  EXPECT_EQ(g.cell_fields, f.cell_fields);  // the cell fields survive the checkpoint too
  fs::remove_all(d);
}

TEST(InvariantTfmRun, CellFieldsCarryTheGasFluxAndPositiveTemperature) {
  const fs::path d = scratch("fields");
  TfmScene s = small_scene();
  s.end_s = 0.03;
  TfmRunOptions o;
  o.output_path = (d / "run.h5").string();
  o.float64 = true;
  o.checkpoint_every_s = 0.02;
  run_tfm(s, o);
  const auto f = ect::io::read_simulation_file(o.output_path);
  using ect::io::CellField;
  ASSERT_EQ(f.cell_fields.size(), 3u);
  const auto& g = f.header.grid;
  const long nx = g.cells[0], ny = g.cells[1], nz = g.cells[2], last = f.frame_count() - 1;
  const Eigen::MatrixXd& ug = f.cell_fields.at(CellField::kGasVelocity);
  const Eigen::MatrixXd& us = f.cell_fields.at(CellField::kSolidsVelocity);
  const Eigen::MatrixXd& th = f.cell_fields.at(CellField::kGranularTemperature);
  // Top layer: no solids, so the mixture flux through it is the gas's and its cross-section mean
  // vertical gas velocity is the superficial velocity (the projection conserves the mixture flux).
  double sum = 0, solids = 0;
  long n = 0;
  for (long iy = 0; iy < ny; ++iy)
    for (long ix = 0; ix < nx; ++ix) {
      const long c = g.cell_index(ix, iy, nz - 1);
      if (!g.mask.empty() && !g.mask[static_cast<std::size_t>(c)]) continue;
      sum += ug(3 * c + 2, last);
      solids += 1.0 - f.porosity(c, last);
      ++n;
    }
  ASSERT_GT(n, 0);
  EXPECT_LT(solids / n, 1e-6);
  EXPECT_NEAR(sum / n, f.header.superficial_velocity_m_s, 1e-6 * f.header.superficial_velocity_m_s);
  // The bed moves (solids velocity not all zero) and theta is positive in every domain cell.
  EXPECT_GT(us.col(last).cwiseAbs().maxCoeff(), 1e-4);
  for (long c = 0; c < g.cell_count(); ++c)
    if (g.mask.empty() || g.mask[static_cast<std::size_t>(c)]) EXPECT_GT(th(c, last), 0.0) << "cell " << c;
  // A restart must store the same cell fields as the run it continues.
  TfmRunOptions r = o;
  r.output_path = (d / "restart.h5").string();
  r.restart_path = o.output_path + ".checkpoint";
  r.cell_fields = {CellField::kGasVelocity};
  try {
    run_tfm(s, r);
    ADD_FAILURE() << "restart with other cell fields accepted";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("cell fields"), std::string::npos) << e.what();
  }
  // --cell-fields none: the file has porosity only.
  s.end_s = 0.01;
  s.startup_s = 0.0;
  s.tracer_interval_s = 0.01;
  o.output_path = (d / "plain.h5").string();
  o.checkpoint_every_s = 0;
  o.cell_fields.clear();
  run_tfm(s, o);
  EXPECT_TRUE(ect::io::read_simulation_file(o.output_path).cell_fields.empty());
  fs::remove_all(d);
}
