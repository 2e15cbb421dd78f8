// `ect check` on simulation files: a good file (exit 0, text and JSON report), a damaged one
// (exit 3, the problem names the dataset) and an unreadable one (exit 1), as docs/cli.md says.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "ect/io/simulation_file.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;

namespace {

// A small DPM-like run: 4 x 2 x 6 cells, 20 frames at 100 Hz, pressure every 4 ms, two snapshots.
ect::io::SimulationFile small_run() {
  ect::io::SimulationFile s;
  auto& h = s.header;
  h.model = ect::io::SimulationModel::kDpm;
  h.scene_text = "[scene]\npreset = \"ci\"\n";
  h.grid.cells = {4, 2, 6};
  h.grid.lo_m = {0.0, 0.0, 0.0};
  h.grid.hi_m = {0.02, 0.01, 0.06};
  h.pressure_pa = 1.0e5;
  h.temperature_k = 293.0;
  h.gas_density_kg_m3 = 1.19;
  h.gas_viscosity_pa_s = 1.8e-5;
  h.superficial_velocity_m_s = 0.5;
  h.particle_diameter_m = 1e-3;
  h.particle_density_kg_m3 = 925.0;
  h.particle_count = 3;
  h.frame_interval_s = 0.01;
  h.pressure_interval_s = 0.004;
  const long frames = 20, cells = h.grid.cell_count();
  s.frame_time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, 0.19);
  s.porosity.resize(cells, frames);
  for (long f = 0; f < frames; ++f)
    for (long c = 0; c < cells; ++c) s.porosity(c, f) = 0.4 + 0.5 * static_cast<double>((c * 7 + f * 3) % 11) / 10.0;
  s.pressure_time_s = Eigen::VectorXd::LinSpaced(50, 0.0, 0.196);
  s.p_bottom_pa = Eigen::VectorXd::Constant(50, 1.004e5);
  s.p_top_pa = Eigen::VectorXd::Constant(50, 1.0e5);
  s.bed_height_time_s = s.frame_time_s;
  s.bed_height_m = Eigen::VectorXd::Constant(frames, 0.031);
  for (int k = 0; k < 2; ++k) {
    ect::io::ParticleSnapshot p;
    p.time_s = 0.04 * (k + 1);
    p.id = {2, 0, 1};
    p.x = {0.005, 0.01, 0.015};
    p.y = {0.005, 0.005, 0.005};
    p.z = {0.001, 0.002, 0.003 + 0.001 * k};
    p.vx = {0.0, 0.1, -0.1};
    p.vy = {0.0, 0.0, 0.0};
    p.vz = {0.2, 0.0, -0.2};
    p.diameter = {1e-3, 1e-3, 1e-3};
    s.snapshots.push_back(p);
  }
  s.summary = {{"speed", {{"particle_steps_per_s", 1.0e6}, {"threads", 1}}}, {"accuracy", {{"max_overlap", 0.01}}}};
  return s;
}

}  // namespace

TEST(CliCheckSimulation, GoodDamagedAndUnreadableFiles) {
  const fs::path dir = ect::test::fresh_output_dir("check-simulation");
  const std::string good = (dir / "run.h5").string(), bad = (dir / "bad.h5").string();
  ect::io::write_simulation_file(good, small_run());
  ect::io::write_simulation_file(bad, small_run());

  const auto ok = ect::test::run_ect("check " + good);
  EXPECT_EQ(ok.code, 0) << ok.out << ok.err;
  EXPECT_NE(ok.out.find("simulation, valid"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("dpm simulation, scene hash " + ect::io::scene_text_hash(small_run().header.scene_text)),
            std::string::npos)
      << ok.out;
  EXPECT_NE(ok.out.find("grid 4x2x6 cells"), std::string::npos) << ok.out;

  const auto js = ect::test::run_ect("check " + good + " --json");
  ASSERT_EQ(js.code, 0) << js.err;
  const auto j = nlohmann::json::parse(js.out);
  EXPECT_EQ(j.at("kind"), "simulation");
  EXPECT_EQ(j.at("ok"), true);
  EXPECT_EQ(j.at("summary").at("frames"), 20);
  EXPECT_EQ(j.at("summary").at("pressure_samples"), 50);
  EXPECT_EQ(j.at("summary").at("particle_snapshots"), 2);
  EXPECT_EQ(j.at("summary").at("model"), "dpm");

  {
    // A NaN in frame 5, cell 9 of the porosity field.
    const hid_t f = H5Fopen(bad.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t ds = H5Dopen2(f, "/fields/porosity", H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    const hid_t space = H5Dget_space(ds);
    const hsize_t point[4] = {5, 0, 1, 1};  // iz 0, iy 1, ix 1: c = (0*2 + 1)*4 + 1 = 5
    H5Sselect_elements(space, H5S_SELECT_SET, 1, point);
    const hsize_t one = 1;
    const hid_t mem = H5Screate_simple(1, &one, nullptr);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &nan), 0);
    H5Sclose(mem);
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(f);
  }
  const auto damaged = ect::test::run_ect("check " + bad);
  EXPECT_EQ(damaged.code, 3) << damaged.out << damaged.err;
  EXPECT_NE(damaged.out.find("INVALID"), std::string::npos) << damaged.out;
  EXPECT_NE(damaged.out.find("/fields/porosity: frame 5: cell 5 (ix 1, iy 1, iz 0) = nan"), std::string::npos)
      << damaged.out;

  fs::resize_file(bad, fs::file_size(bad) / 3);
  const auto unreadable = ect::test::run_ect("check " + bad);
  EXPECT_EQ(unreadable.code, 1) << unreadable.out << unreadable.err;
  EXPECT_NE(unreadable.err.find(bad), std::string::npos) << unreadable.err;
}
