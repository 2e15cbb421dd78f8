// The shared benchmark case: the in-memory port of gen_data.py, the data-file round trip, and a
// short run's physics (the step-5000 figure itself is a benchmark, docs/benchmarks.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/bench_case.hpp"

using namespace ect::sim::dpm;

TEST(KnownAnswerBenchCase, PackingMatchesGenDataPy) {
  // Lines of `python3 gen_data.py 20000 out 1.2` (shared/bench): atoms 1, 2 and 20000 and
  // velocities 1, 2 and 20000.
  const BenchPacking p = generate_bench_packing(20000, 1.2);
  ASSERT_EQ(p.position.size(), 20000u);
  EXPECT_EQ(p.position[0][0], 0.00026666592);
  EXPECT_EQ(p.position[0][1], 0.00026016271);
  EXPECT_EQ(p.position[0][2], 0.0002732033);
  EXPECT_EQ(p.position[1][0], 0.00086477824);
  EXPECT_EQ(p.position[19999][0], 0.023662064);
  EXPECT_EQ(p.position[19999][1], 0.011663069);
  EXPECT_EQ(p.position[19999][2], 0.0074692076);
  EXPECT_EQ(p.velocity[0][0], -0.0033827);
  EXPECT_EQ(p.velocity[0][1], 0.027401);
  EXPECT_EQ(p.velocity[0][2], 0.042618);
  EXPECT_EQ(p.velocity[1][0], 0.064878);
  EXPECT_EQ(p.velocity[19999][0], 0.035911);
  EXPECT_EQ(p.velocity[19999][2], -0.029653);
}

TEST(InvariantBenchCase, DataFileRoundTrip) {
  const BenchPacking p = generate_bench_packing(500, 1.2);
  const std::string path = (std::filesystem::temp_directory_path() / "ect_test_bench_case.data").string();
  write_lammps_data(p, path);
  const BenchPacking q = read_lammps_data(path);
  std::filesystem::remove(path);
  ASSERT_EQ(q.position.size(), p.position.size());
  EXPECT_EQ(q.diameter_m, 0.5e-3);
  EXPECT_EQ(q.density_kg_m3, 925.0);
  for (std::size_t i = 0; i < p.position.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(q.position[i][a], p.position[i][a]);
      EXPECT_EQ(q.velocity[i][a], p.velocity[i][a]);
    }
}

TEST(InvariantBenchCase, ReverseOrderIsTheSamePhysicsAtFirst) {
  // Storing the particles in reverse order changes only the round-off: after a few hundred
  // steps the kinetic energy agrees to many digits (the chaos has not grown yet).
  BenchCaseOptions o;
  o.nsettle = 200;
  o.nrun = 0;
  const BenchCaseSummary a = run_bench_case(o);
  o.reverse_order = true;
  const BenchCaseSummary b = run_bench_case(o);
  EXPECT_EQ(a.particles, 20000);
  EXPECT_NEAR(b.settle.kinetic_energy_j / a.settle.kinetic_energy_j, 1.0, 1e-9);
  EXPECT_GT(a.settle.coordination, 0.0);
}

TEST(BadInputBenchCase, MissingOrMalformedDataFile) {
  EXPECT_THROW(read_lammps_data("/nonexistent/ect.data"), ect::DataError);
  const std::string path = (std::filesystem::temp_directory_path() / "ect_test_bad.data").string();
  {
    std::ofstream f(path);
    f << "header\n\n2 atoms\n1 atom types\n\nAtoms\n\n1 1 0.0005 925 0.001 0.001 0.001\n";
  }
  EXPECT_THROW(read_lammps_data(path), ect::DataError);
  std::filesystem::remove(path);
  BenchCaseOptions o;
  o.threads = 0;
  EXPECT_THROW(run_bench_case(o), ect::OptionError);
  EXPECT_THROW(bench_case_from_string("20K"), ect::OptionError);
}
