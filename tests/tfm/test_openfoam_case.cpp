// The OpenFOAM side-by-side (ect/sim/tfm/openfoam_case.hpp): the case written from a scene, the log and
// field parsers, the bed profile, and the case read back by the importer of `ect synth --from-sim`. OpenFOAM itself is never run here (not needed by the tests).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "ect/core/error.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/sim/import/openfoam_reader.hpp"
#include "ect/sim/tfm/openfoam_case.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "ect/sim/tfm/solver.hpp"
#include "support/expect_error.hpp"

using namespace ect::sim::tfm;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ect-tfm-openfoam-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TfmScene preset(TfmPreset p) {
  TfmSceneOptions o;
  o.preset = p;
  return make_tfm_scene(o);
}

using ect::test::expect_error;

}  // namespace

TEST(UnitOpenFoamCase, FluidisedBedCaseHoldsTheSceneAndItsBed) {
  const fs::path d = scratch("fb");
  std::vector<std::string> changes;
  const TfmScene s = openfoam_comparable(preset(TfmPreset::kFluidisedBed), &changes);
  EXPECT_TRUE(changes.empty());  // the preset already uses closures v1912 has
  OpenFoamCaseOptions o;
  o.steps = 250;
  write_openfoam_case(s, d.string(), o);
  for (const char* f : {"system/blockMeshDict", "system/controlDict", "system/fvSchemes", "system/fvSolution",
                        "constant/g", "constant/phaseProperties", "constant/turbulenceProperties.air",
                        "constant/turbulenceProperties.particles", "constant/thermophysicalProperties.air",
                        "constant/thermophysicalProperties.particles", "0/alpha.particles", "0/alpha.air", "0/U.air",
                        "0/U.particles", "0/p", "0/p_rgh", "0/Theta.particles", "0/T.air", "0/T.particles",
                        "0/nut.particles", "0/alphat.particles"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  const std::string mesh = slurp(d / "system/blockMeshDict");
  EXPECT_NE(mesh.find("(30 200 1) simpleGrading (1 1 1)"), std::string::npos) << mesh;
  EXPECT_NE(mesh.find("type empty;"), std::string::npos);  // 2-D
  const std::string control = slurp(d / "system/controlDict");
  EXPECT_NE(control.find("deltaT          0.0002;"), std::string::npos) << control;
  EXPECT_NE(control.find("endTime         0.05;"), std::string::npos) << control;
  EXPECT_NE(control.find("adjustTimeStep  no;"), std::string::npos);
  const std::string kt = slurp(d / "constant/turbulenceProperties.particles");
  EXPECT_NE(kt.find("radialModel             SinclairJackson;"), std::string::npos) << kt;
  EXPECT_NE(kt.find("equilibrium             off;"), std::string::npos);
  EXPECT_NE(slurp(d / "constant/phaseProperties").find("GidaspowErgunWenYu"), std::string::npos);
  EXPECT_NE(slurp(d / "0/U.air").find("inletVelocity   uniform (0 0.25 0)"), std::string::npos);
  EXPECT_NE(slurp(d / "0/U.particles").find("JohnsonJacksonParticleSlip;\n        specularityCoefficient 1;"),
            std::string::npos);
  // The bed: the same solids fractions as ours, in blockMesh's cell order (x, then our z).
  const std::vector<double> alpha = ect::sim::import::read_internal_field((d / "0/alpha.particles").string(), 6000);
  TfmSolver solver(tfm_options(s, 1));
  set_initial_state(s, solver);
  double sum = 0;
  for (long c = 0; c < 6000; ++c) {
    EXPECT_DOUBLE_EQ(alpha[static_cast<std::size_t>(c)], solver.eps_s()[static_cast<std::size_t>(c)]) << c;
    sum += alpha[static_cast<std::size_t>(c)];
  }
  EXPECT_NEAR(sum, 30 * 100 * 0.55, 1e-9);  // 0.55 below 0.5 m of 1 m (200 layers)
  const std::vector<double> air = ect::sim::import::read_internal_field((d / "0/alpha.air").string(), 6000);
  EXPECT_NEAR(air[0] + alpha[0], 1.0, 1e-12);
  // The importer of `ect synth --from-sim` reads the written case back: OpenFOAM's y is vertical (constant/g),
  // so libect's (x, y, z) are OpenFOAM's (z, x, y) and the bed is 1 x 30 x 200 cells.
  ect::sim::import::OpenFoamReadOptions ro;
  const ect::io::SimulationFile f = ect::sim::import::read_openfoam_case(d.string(), ro);
  ASSERT_EQ(f.frame_count(), 1);
  EXPECT_EQ(f.header.grid.cells, (std::array<long, 3>{1, 30, 200}));
  EXPECT_NEAR(f.header.grid.hi_m[2] - f.header.grid.lo_m[2], 1.0, 1e-12);
  for (long iz = 0; iz < 200; iz += 7)
    for (long ix = 0; ix < 30; ++ix)
      EXPECT_NEAR(f.porosity(f.header.grid.cell_index(0, ix, iz), 0),
                  1.0 - solver.eps_s()[static_cast<std::size_t>(iz * 30 + ix)], 1e-12)
          << ix << " " << iz;
  fs::remove_all(d);
}

TEST(BadInputOpenFoamCase, WhatOpenFoamLacksIsRefusedOrReplaced) {
  const fs::path d = scratch("bad");
  const TfmScene t = preset(TfmPreset::kTable54);  // Koch-Hill, Ma-Ahmadi, plastic friction
  expect_error<ect::OptionError>([&] { write_openfoam_case(t, d.string(), {}); }, {"closures.drag", "koch-hill"});
  std::vector<std::string> changes;
  const TfmScene c = openfoam_comparable(t, &changes);
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_NE(changes[0].find("koch-hill -> ergun-wen-yu"), std::string::npos);
  EXPECT_EQ(c.drag, TfmDrag::kErgunWenYu);
  EXPECT_EQ(c.radial, RadialModel::kSinclairJackson);
  EXPECT_EQ(c.friction, FrictionModel::kJohnsonJackson);
  write_openfoam_case(c, d.string(), {});
  EXPECT_NE(slurp(d / "system/blockMeshDict").find("(20 80 1)"), std::string::npos);
  // A cylinder is a mask: no structured blockMesh equivalent.
  const TfmScene rig = openfoam_comparable(preset(TfmPreset::kRig30));
  expect_error<ect::OptionError>([&] { write_openfoam_case(rig, d.string(), {}); }, {"domain.shape", "cylinder"});
  OpenFoamCaseOptions o;
  o.steps = 0;
  expect_error<ect::OptionError>([&] { write_openfoam_case(c, d.string(), o); }, {"steps", ">= 1"});
  fs::remove_all(d);
}

TEST(UnitOpenFoamLog, StepsExecutionTimesAndOuterIterations) {
  std::string log = "Starting time loop\n\n";
  for (int k = 1; k <= 20; ++k) {
    log += "Courant Number mean: 0.01 max: 0.1\nTime = " + std::to_string(k * 2e-4) + "\n\n";
    for (int i = 1; i <= 3; ++i) log += "PIMPLE: iteration " + std::to_string(i) + "\nsmoothSolver: ...\n";
    log += "ExecutionTime = " + std::to_string(0.5 + 0.05 * k) + " s  ClockTime = 1 s\n\n";
  }
  log += "Time = 0.0042\n\nPIMPLE: iteration 1\n";  // cut off mid-step
  const OpenFoamLog l = parse_openfoam_log(log, "log.test");
  EXPECT_EQ(l.steps(), 20);
  EXPECT_FALSE(l.ended);
  EXPECT_EQ(l.outer_iterations, 61);
  EXPECT_NEAR(l.time_s.back(), 0.004, 1e-12);
  // Steps 3..20 (after the first tenth, 2 steps): 18 steps in 0.9 s of CPU for 6000 cells.
  EXPECT_NEAR(l.cell_steps_per_s(6000), 6000.0 * 18 / 0.9, 1e-6);
  expect_error<ect::DataError>([] { (void)parse_openfoam_log("FOAM FATAL ERROR\n", "log.bad"); },
                               {"log.bad", "no completed time step"});
}

TEST(UnitBedProfile, HeightAndBandMeansOfAKnownBed) {
  // 4 x 1 x 10 cells of 0.1 m: solids 0.5 in the lowest 6 layers.
  std::vector<double> e(40, 0.0);
  for (int c = 0; c < 24; ++c) e[static_cast<std::size_t>(c)] = 0.5;
  const BedProfile p = bed_profile(e, {4, 1, 10}, {0.4, 0.01, 1.0}, 5);
  EXPECT_NEAR(p.bed_height_m, 0.6 * 0.99, 1e-12);  // 99 % of the solids below, linear in the top layer
  ASSERT_EQ(p.band_eps_s.size(), 5u);
  EXPECT_DOUBLE_EQ(p.band_eps_s[0], 0.5);
  EXPECT_DOUBLE_EQ(p.band_eps_s[2], 0.5);
  EXPECT_DOUBLE_EQ(p.band_eps_s[3], 0.0);
  EXPECT_DOUBLE_EQ(p.band_height_m, 0.2);
}

TEST(UnitTfmBench, OursAloneRunsTheComparableSceneForTheStepsOfItsDt) {
  TfmBenchOptions o;
  o.steps = 20;
  const TfmBenchResult r = run_tfm_bench(preset(TfmPreset::kCi), o);
  EXPECT_EQ(r.closure_changes.size(), 3u);  // ci is table5.4's closures
  EXPECT_FALSE(r.openfoam.has_value());
  EXPECT_NEAR(r.ours.simulated_s, 20 * r.dt_s, 1e-12);
  EXPECT_GE(r.ours.steps, 20);
  EXPECT_GT(r.ours.cell_steps_per_s, 0.0);
  EXPECT_GT(r.ours.profile.bed_height_m, 0.0);
  o.steps = 5;
  expect_error<ect::OptionError>([&] { (void)run_tfm_bench(preset(TfmPreset::kCi), o); }, {"steps", ">= 10"});
}
