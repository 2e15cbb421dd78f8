// `ect synth --from-sim`: the CLI writes what sim::synthesize_from_simulation_file makes (same
// options, bit for bit), its outputs feed `ect calibrate` unchanged, and bad input (a slab without
// --extrude, options of the other mode) is refused with one line on stderr.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/io/recording_file.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/sim/from_simulation.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
using namespace ect;

namespace {

// A 12.5 mm box bed (10 x 10 x 40 cells, H0 = 25 mm) with a gas column moving along x, or a
// 2-cell periodic slab; 4 frames.
std::string write_sim(const fs::path& dir, bool slab) {
  io::SimulationFile s;
  auto& h = s.header;
  const double w = slab ? 0.025 : 0.0125, d = slab ? 0.0025 : 0.0125;
  const long ny = slab ? 2 : 10;
  h.scene_text = std::string("[domain]\nperiodic = [false, ") + (slab ? "true" : "false") +
                 ", false]\ncylinder_diameter_m = 0\n[particles]\npacked_height_m = 0.025\n";
  h.grid.cells = {10, ny, 40};
  h.grid.hi_m = {w, d, 0.05};
  h.pressure_pa = 1e5;
  h.temperature_k = 293.15;
  h.gas_density_kg_m3 = 1.15;
  h.gas_viscosity_pa_s = 1.8e-5;
  h.particle_diameter_m = 5e-4;
  h.particle_density_kg_m3 = 925;
  h.frame_interval_s = 0.01;
  h.pressure_interval_s = 0.004;
  h.provenance = "test";
  const long nf = 4;
  s.frame_time_s = Eigen::VectorXd::LinSpaced(nf, 0.0, 0.03);
  s.porosity.resize(h.grid.cell_count(), nf);
  for (long f = 0; f < nf; ++f)
    for (long iz = 0; iz < 40; ++iz)
      for (long iy = 0; iy < ny; ++iy)
        for (long ix = 0; ix < 10; ++ix)
          s.porosity(h.grid.cell_index(ix, iy, iz), f) = (ix == 3 + f && iy > 2 && iy < 7) ? 0.95 : 0.42;
  const std::string path = (dir / (slab ? "slab.h5" : "box.h5")).string();
  io::write_simulation_file(path, s);
  return path;
}

const std::string kQuick =
    " --sim-spacing-mm 6 --sim-packed-start 0.2 --sim-packed-end 0.2 --calibration-s 0.2 --truth-subsamples 2";

}  // namespace

TEST(CliSynthFromSim, WritesTheLibraryResultAndCalibrates) {
  const auto dir = test::fresh_output_dir("synth-from-sim");
  const std::string sim = write_sim(dir, false);
  const std::string sensor = test::source_path("sensors/pvc300-12e.toml");
  const auto out = dir / "out";
  const auto r = test::run_ect("synth --from-sim " + sim + " --sensor " + sensor + " -o " + out.string() + kQuick +
                               " --rule looyenga --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rule"], "looyenga");
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["map"], "concentric s=24");
  EXPECT_EQ(j["slices"], 5);
  for (const char* f : {"run.h5", "empty.h5", "full.h5", "truth.h5", "synth.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;

  sim::FromSimulationOptions o;
  o.mesh.spacing_m = 6e-3;
  o.packed_start_s = 0.2;
  o.packed_end_s = 0.2;
  o.calibration_s = 0.2;
  o.truth_subsamples = 2;
  o.rule = sim::MixingRule::kLooyenga;
  const auto lib = sim::synthesize_from_simulation_file(sim, geometry::load_sensor(sensor), o);
  const auto run = io::read_recording((out / "run.h5").string());
  ASSERT_EQ(run.planes.size(), lib.run.planes.size());
  for (std::size_t p = 0; p < run.planes.size(); ++p)
    EXPECT_EQ((run.planes[p].capacitance - lib.run.planes[p].capacitance).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_TRUE(run.has_segment("packed-start"));
  EXPECT_TRUE(run.has_segment("packed-end"));
  EXPECT_NE(run.provenance.find("sha256:"), std::string::npos);
  const auto truth = io::read_tomogram((out / "truth.h5").string());
  EXPECT_EQ(truth.planes.size(), 2u);
  EXPECT_EQ(truth.planes[0].porosity.cols(), 4);

  const auto cal = test::run_ect("calibrate --empty " + (out / "empty.h5").string() + " --full " +
                                 (out / "full.h5").string() + " -o " + (dir / "cal.h5").string());
  EXPECT_EQ(cal.code, 0) << cal.err;
  fs::remove_all(dir);
}

TEST(BadInputCliSynthFromSim, SlabAndOptionsOfTheOtherMode) {
  const auto dir = test::fresh_output_dir("synth-from-sim-bad");
  const std::string sensor = test::source_path("sensors/pvc300-12e.toml");
  const std::string slab = write_sim(dir, true);
  auto one_line = [](const std::string& s) { return s.find('\n') == s.size() - 1; };
  const auto r = test::run_ect("synth --from-sim " + slab + " --sensor " + sensor + " -o " + (dir / "o").string() + kQuick);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--extrude"), std::string::npos) << r.err;
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o" / "run.h5"));

  const std::string box = write_sim(dir, false);
  const auto mixed = test::run_ect("synth --from-sim " + box + " --sensor " + sensor + " -o " + (dir / "o").string() +
                                   " --velocity 0.5");
  EXPECT_NE(mixed.code, 0);
  EXPECT_NE(mixed.err.find("--velocity does not apply with --from-sim"), std::string::npos) << mixed.err;
  const auto orphan = test::run_ect("synth --sensor " + sensor + " -o " + (dir / "o").string() + " --rule parallel");
  EXPECT_NE(orphan.code, 0);
  EXPECT_NE(orphan.err.find("--rule needs --from-sim"), std::string::npos) << orphan.err;
  fs::remove_all(dir);
}

// An OpenFOAM case and a particle dump enter the same command; --forward linear reports its error;
// a malformed dump is one line on stderr naming the file and line, and writes nothing.
TEST(CliSynthFromSim, ImportedCaseDumpAndLinearModel) {
  const auto dir = test::fresh_output_dir("synth-from-sim-import");
  const std::string sensor = test::source_path("sensors/pvc300-12e.toml");
  auto write = [](const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  };
  // 12 x 12 x 48 mm box, 4 x 4 x 16 cells, gravity -z; alpha.particles 0.6 (porosity 0.4) in two frames.
  const fs::path foam = dir / "case";
  write(foam / "system" / "blockMeshDict",
        "FoamFile { format ascii; class dictionary; object blockMeshDict; }\nconvertToMeters 0.001;\n"
        "vertices ( (0 0 0) (12 0 0) (12 12 0) (0 12 0) (0 0 48) (12 0 48) (12 12 48) (0 12 48) );\n"
        "blocks ( hex (0 1 2 3 4 5 6 7) (4 4 16) simpleGrading (1 1 1) );\nedges ( );\n");
  for (const char* t : {"0.01", "0.02"})
    write(foam / t / "alpha.particles", "FoamFile { format ascii; class volScalarField; }\n"
                                        "dimensions [0 0 0 0 0 0 0];\ninternalField uniform 0.6;\n");
  const std::string common = " --sensor " + sensor + kQuick + " --sim-noise 0 --height-map scale";
  const auto r = test::run_ect("synth --from-sim " + foam.string() + common + " -o " + (dir / "of").string() +
                               " --forward linear --linear-check-every 1 --sensitivity-spacing-mm 6 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["simulation_format"], "openfoam");
  EXPECT_EQ(j["forward"], "linear");
  EXPECT_EQ(j["frames"], 2);
  EXPECT_EQ(j["linear_error"]["check_frames"], 2);
  EXPECT_GT(j["linear_error"]["cn_max"].get<double>(), 0.0);
  const auto truth = io::read_tomogram((dir / "of" / "truth.h5").string());
  for (long p = 0; p < truth.planes[0].porosity.rows(); ++p)
    if (truth.mask[p]) ASSERT_NEAR(truth.planes[0].porosity(p, 1), 0.4, 1e-6);

  const fs::path dump = dir / "bed.dump";
  write(dump, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n0 0.012\n0 0.012\n0 0.048\n"
              "ITEM: ATOMS id type x y z radius\n1 1 0.003 0.003 0.003 0.0005\n2 1 0.009 0.009 0.002 0.0005\n");
  const auto d = test::run_ect("synth --from-sim " + dump.string() + common + " -o " + (dir / "dump").string() + " --json");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_EQ(nlohmann::json::parse(d.out)["simulation_format"], "lammps-dump");

  write(dump, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n0 0.012\n0 0.012\n0 0.048\n"
              "ITEM: ATOMS id type x y z radius\n1 1 0.003 0.003 0.003\n");
  const auto bad = test::run_ect("synth --from-sim " + dump.string() + common + " -o " + (dir / "bad").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_EQ(bad.err.find('\n'), bad.err.size() - 1) << bad.err;
  EXPECT_NE(bad.err.find(dump.string() + ", line 10: expected 6 values"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "run.h5"));
  fs::remove_all(dir);
}
