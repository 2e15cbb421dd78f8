// Importers of cluster results into the synthetic-tomogram chain: LAMMPS/LIGGGHTS text dumps
// (mapped with the DPM's kernel) and OpenFOAM case directories (blockMesh grid, alpha fields),
// on small files the tests write with known answers; malformed files refused with the file,
// the line and what was expected.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "ect/core/error.hpp"
#include "ect/sim/import/simulation_source.hpp"
#include "support/support.hpp"

using namespace ect;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// One dump snapshot; rows are the ATOMS lines.
std::string snapshot(long step, const std::string& bounds, const std::array<double, 6>& box, const std::string& columns,
                     const std::vector<std::string>& rows) {
  std::ostringstream o;
  o.precision(12);
  o << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ATOMS\n" << rows.size() << "\nITEM: BOX BOUNDS " << bounds
    << "\n" << box[0] << " " << box[1] << "\n" << box[2] << " " << box[3] << "\n" << box[4] << " " << box[5]
    << "\nITEM: ATOMS " << columns << "\n";
  for (const auto& r : rows) o << r << "\n";
  return o.str();
}

// A 12 mm cube, 4 x 4 x 4 cells of 3 mm (the default grid for d = 1 mm), 8 particles of
// diameter 1 mm in every cell at (+-h/4, +-h/4, +-h/4) from its centre. The lattice is invariant
// under cell translations and under the mirror at a wall (a face), so the DPM window deposits the
// same solids fraction in every cell: phi = 8 (pi/6) d^3 / h^3.
std::vector<std::string> lattice_rows(bool radius_column, bool scaled) {
  std::vector<std::string> rows;
  const double h = 0.003, d = 0.001;
  long id = 1;
  for (int iz = 0; iz < 4; ++iz)
    for (int iy = 0; iy < 4; ++iy)
      for (int ix = 0; ix < 4; ++ix)
        for (int s = 0; s < 8; ++s) {
          const double x = (ix + 0.5) * h + ((s & 1) ? 0.25 : -0.25) * h;
          const double y = (iy + 0.5) * h + ((s & 2) ? 0.25 : -0.25) * h;
          const double z = (iz + 0.5) * h + ((s & 4) ? 0.25 : -0.25) * h;
          std::ostringstream o;
          o.precision(12);
          const double f = scaled ? 1.0 / 0.012 : 1.0;
          o << id++ << " 1 " << x * f << " " << y * f << " " << z * f << " " << (radius_column ? d / 2 : d) << " 0.5";
          rows.push_back(o.str());
        }
  return rows;
}

const std::array<double, 6> kCube{0, 0.012, 0, 0.012, 0, 0.012};

template <class F>
void expect_data_error(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " | " << p;
  }
}

}  // namespace

TEST(KnownAnswerParticleDump, UniformLatticeGivesItsSolidsFraction) {
  const auto dir = test::fresh_output_dir("import-dump-lattice");
  const fs::path path = dir / "bed.dump";
  write_file(path, snapshot(1000, "pp pp ff", kCube, "id type x y z radius vz", lattice_rows(true, false)) +
                       snapshot(2000, "pp pp ff", kCube, "id type x y z radius vz", lattice_rows(true, false)));
  sim::import::ParticleDumpOptions o;
  o.timestep_s = 1e-5;  // 1000 steps = 0.01 s
  const auto s = sim::import::read_particle_dump_simulation(path.string(), o);
  EXPECT_EQ(s.header.grid.cells, (std::array<long, 3>{4, 4, 4}));
  ASSERT_EQ(s.frame_count(), 2);
  EXPECT_NEAR(s.header.frame_interval_s, 0.01, 1e-15);
  const double expected = 1.0 - 8.0 * kPi / 6.0 * 1e-9 / 27e-9;
  for (long f = 0; f < 2; ++f)
    for (long c = 0; c < s.porosity.rows(); ++c) ASSERT_NEAR(s.porosity(c, f), expected, 1e-12) << c << " " << f;
  // The scene tells the cross-section map the box and its periodic axes.
  const auto bed = sim::BedGeometry::from_header(s.header);
  EXPECT_TRUE(bed.periodic[0] && bed.periodic[1] && !bed.periodic[2]);
  EXPECT_NE(s.header.provenance.find("sha256:"), std::string::npos);
  // A diameter column and scaled coordinates give the same field.
  const fs::path p2 = dir / "bed2.dump";
  write_file(p2, snapshot(0, "pp pp ff", kCube, "id type xs ys zs diameter vz", lattice_rows(false, true)));
  const auto s2 = sim::import::read_particle_dump_simulation(p2.string(), {});
  ASSERT_EQ(s2.frame_count(), 1);
  ASSERT_EQ(s2.header.grid.cells, s.header.grid.cells);
  EXPECT_LT((s2.porosity.col(0) - s.porosity.col(0)).cwiseAbs().maxCoeff(), 1e-9);
  fs::remove_all(dir);
}

// Random particles in a walled box: the window's weights sum to one and walls mirror, so the
// solids volume on the grid equals the particles' volume (no clamping at this dilution).
TEST(InvariantParticleDump, SolidsVolumeIsConserved) {
  const auto dir = test::fresh_output_dir("import-dump-volume");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::string> rows;
  double volume = 0.0;
  for (int i = 0; i < 300; ++i) {
    const double d = 0.0008 + 0.0004 * u(rng);
    std::ostringstream o;
    o.precision(12);
    o << i + 1 << " " << u(rng) * 0.012 << " " << u(rng) * 0.012 << " " << u(rng) * 0.024 << " " << d;
    rows.push_back(o.str());
    volume += kPi / 6.0 * d * d * d;
  }
  write_file(dir / "r.dump", snapshot(5, "ff ff ff", {0, 0.012, 0, 0.012, 0, 0.024}, "id x y z diameter", rows));
  sim::import::ParticleDumpOptions o;
  o.cells = {6, 6, 12};
  const auto s = sim::import::read_particle_dump_simulation((dir / "r.dump").string(), o);
  const double vc = 0.002 * 0.002 * 0.002;
  EXPECT_NEAR((1.0 - s.porosity.col(0).array()).sum() * vc, volume, 1e-9 * volume);
  EXPECT_GT(s.porosity.minCoeff(), 0.0);
  fs::remove_all(dir);
}

// The dump goes through the whole chain: the uniform lattice gives a uniform truth.
TEST(KnownAnswerParticleDump, ThroughTheChain) {
  const auto dir = test::fresh_output_dir("import-dump-chain");
  const fs::path path = dir / "bed.dump";
  write_file(path, snapshot(0, "pp pp ff", kCube, "id type x y z radius vz", lattice_rows(true, false)));
  const auto sensor = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  sim::FromSimulationOptions o;
  o.mesh.spacing_m = 8e-3;
  o.height_map = sim::HeightMap::kLengthScale;  // s = 0.15 / 0.006 = 25: P1, P2 in the lowest 4 mm
  o.packed_start_s = o.packed_end_s = o.calibration_s = 0.05;
  o.truth_subsamples = 2;
  o.noise_fraction = 0.0;
  const auto r = sim::import::synthesize_from_source(path.string(), {}, sensor, o);
  EXPECT_EQ(r.summary.map, "concentric s=25");
  const double expected = 1.0 - 8.0 * kPi / 6.0 * 1e-9 / 27e-9;
  for (const auto& pt : r.truth.planes)
    for (long p = 0; p < pt.porosity.rows(); ++p)
      if (r.truth.mask[p]) ASSERT_NEAR(pt.porosity(p, 0), expected, 1e-6);
  EXPECT_NE(r.run.provenance.find("particle_dump_to_simulation"), std::string::npos);
  // Uniform layers are one field: solved once (plus the 3 reference solves).
  EXPECT_EQ(r.summary.fd_solves, 4);
  // The relative height map needs a packed height the dump does not give.
  sim::FromSimulationOptions rel = o;
  rel.height_map = sim::HeightMap::kRelative;
  EXPECT_THROW(sim::import::synthesize_from_source(path.string(), {}, sensor, rel), OptionError);
  fs::remove_all(dir);
}

TEST(BadInputParticleDump, MalformedDumpsNameFileLineAndExpectation) {
  const auto dir = test::fresh_output_dir("import-dump-bad");
  const std::string good = snapshot(0, "pp pp ff", kCube, "id x y z radius", {"1 0.001 0.001 0.001 0.0005"});
  struct Case {
    std::string name, text;
    std::vector<std::string> parts;
  };
  std::string no_count = good;
  no_count.replace(no_count.find("ITEM: NUMBER OF ATOMS"), 21, "ITEM: NATOMS");
  std::string short_line = good;
  short_line.replace(short_line.find("0.0005"), 6, "");
  std::string bad_number = good;
  bad_number.replace(bad_number.find("0.001 0.001"), 5, "abc");
  const std::vector<Case> cases{
      {"empty", "", {"no snapshot"}},
      {"garbage", "hello\n", {"line 1", "ITEM: TIMESTEP"}},
      {"no_count", no_count, {"line 3", "ITEM: NUMBER OF ATOMS", "NATOMS"}},
      {"short_line", short_line, {"line 10", "5 values"}},
      {"bad_number", bad_number, {"line 10", "column 'x'", "abc"}},
      {"no_radius", snapshot(0, "pp pp ff", kCube, "id x y z", {"1 0.001 0.001 0.001"}), {"line 9", "radius"}},
      {"no_position", snapshot(0, "pp pp ff", kCube, "id radius", {"1 0.001"}), {"line 9", "position columns"}},
      {"triclinic", snapshot(0, "xy xz yz pp pp ff", kCube, "id x y z radius", {"1 0.001 0.001 0.001 0.0005"}),
       {"line 5", "triclinic"}},
      {"truncated", good.substr(0, good.find("ITEM: ATOMS")), {"line 8", "ITEM: ATOMS"}},
      {"negative_size", snapshot(0, "pp pp ff", kCube, "id x y z radius", {"1 0.001 0.001 0.001 -1"}),
       {"line 10", "positive number"}},
  };
  for (const auto& c : cases) {
    const fs::path p = dir / (c.name + ".dump");
    write_file(p, c.text);
    std::vector<std::string> parts = c.parts;
    parts.push_back(p.string());
    expect_data_error([&] { sim::import::read_particle_dump(p.string()); }, parts);
  }
  // Boxes that differ between snapshots, and non-uniform intervals.
  write_file(dir / "box.dump", good + snapshot(1, "pp pp ff", {0, 0.02, 0, 0.012, 0, 0.012}, "id x y z radius",
                                               {"1 0.001 0.001 0.001 0.0005"}));
  expect_data_error([&] { sim::import::read_particle_dump_simulation((dir / "box.dump").string(), {}); },
                    {"another box"});
  write_file(dir / "dt.dump", good + snapshot(10, "pp pp ff", kCube, "id x y z radius", {"1 0.001 0.001 0.001 0.0005"}) +
                                  snapshot(30, "pp pp ff", kCube, "id x y z radius", {"1 0.001 0.001 0.001 0.0005"}));
  sim::import::ParticleDumpOptions o;
  o.timestep_s = 1e-3;
  expect_data_error([&] { sim::import::read_particle_dump_simulation((dir / "dt.dump").string(), o); }, {"not uniform"});
  o.window_factor = 0.0;
  EXPECT_THROW(o.validate(), OptionError);
  fs::remove_all(dir);
}

namespace {

std::string block_mesh_dict(const std::string& blocks, const std::string& extra = "") {
  return "/*--------------------------------*- C++ -*----------------------------------*\\\n"
         "  =========                 |\n"
         "\\*---------------------------------------------------------------------------*/\n"
         "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       dictionary;\n"
         "    object      blockMeshDict;\n}\n\nconvertToMeters 0.001;\n\nvertices\n(\n"
         "    (0 0 0)\n    (20 0 0)\n    (20 30 0)\n    (0 30 0)\n"
         "    (0 0 40)\n    (20 0 40)\n    (20 30 40)\n    (0 30 40)\n);\n\nblocks\n(\n" +
         blocks + "\n);\n\nedges\n(\n);\n" + extra +
         "\nboundary\n(\n    walls\n    {\n        type wall;\n        faces\n        (\n            (0 4 7 3)\n"
         "        );\n    }\n);\n// ************************************************************************* //\n";
}

const std::string kHex = "    hex (0 1 2 3 4 5 6 7) (2 3 4) simpleGrading (1 1 1)";

std::string alpha_file(const std::string& phase, const std::string& internal) {
  return "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       volScalarField;\n"
         "    object      alpha." + phase + ";\n}\n\ndimensions      [0 0 0 0 0 0 0];\n\ninternalField   " + internal +
         ";\n\nboundaryField\n{\n    walls\n    {\n        type zeroGradient;\n    }\n}\n";
}

// alpha in OpenFOAM cell c: 0.01 c (0 .. 0.23), 24 cells of the 2 x 3 x 4 grid.
std::string ramp_field() {
  std::ostringstream o;
  o << "nonuniform List<scalar> 24\n(\n";
  for (int c = 0; c < 24; ++c) o << 0.01 * c << "\n";
  o << ")\n";
  return o.str();
}

void write_case(const fs::path& dir, const std::string& g) {
  write_file(dir / "system" / "blockMeshDict", block_mesh_dict(kHex));
  write_file(dir / "system" / "controlDict", "FoamFile\n{\n format ascii;\n}\napplication twoPhaseEulerFoam;\n");
  write_file(dir / "constant" / "g",
             "FoamFile\n{\n    format ascii;\n    class uniformDimensionedVectorField;\n}\ndimensions [0 1 -2 0 0 0 0];\n"
             "value           " + g + ";\n");
  write_file(dir / "0.1" / "alpha.particles", alpha_file("particles", ramp_field()));
  write_file(dir / "0.2" / "alpha.particles", alpha_file("particles", "uniform 0.3"));
  write_file(dir / "0.3" / "alpha.particles", alpha_file("particles", "nonuniform List<scalar> 24{0.55}"));
  write_file(dir / "0.3" / "alpha.air", alpha_file("air", "uniform 0.45"));
  write_file(dir / "0.3" / "U.air", "not read");
}

}  // namespace

TEST(KnownAnswerOpenFoamCase, AlphaValuesLandInTheirCells) {
  const auto dir = test::fresh_output_dir("import-foam");
  write_case(dir, "(0 0 -9.81)");
  EXPECT_EQ(sim::import::resolve_simulation_format(dir.string(), sim::import::SimulationFormat::kAuto),
            sim::import::SimulationFormat::kOpenFoam);
  const auto s = sim::import::read_openfoam_case(dir.string(), {});
  EXPECT_EQ(s.header.grid.cells, (std::array<long, 3>{2, 3, 4}));
  EXPECT_NEAR(s.header.grid.hi_m[2], 0.04, 1e-15);
  ASSERT_EQ(s.frame_count(), 3);
  EXPECT_NEAR(s.header.frame_interval_s, 0.1, 1e-12);
  EXPECT_NEAR(s.frame_time_s[0], 0.1, 1e-15);
  // Vertical z: libect's cell order is blockMesh's (x fastest, then y, then z).
  for (long iz = 0; iz < 4; ++iz)
    for (long iy = 0; iy < 3; ++iy)
      for (long ix = 0; ix < 2; ++ix) {
        const long of = (iz * 3 + iy) * 2 + ix;
        ASSERT_NEAR(s.porosity(s.header.grid.cell_index(ix, iy, iz), 0), 1.0 - 0.01 * of, 1e-12);
      }
  EXPECT_NEAR(s.porosity(5, 1), 0.7, 1e-12);
  EXPECT_NEAR(s.porosity(7, 2), 0.45, 1e-12);
  // The gas phase directly, from the one directory that holds it.
  sim::import::OpenFoamReadOptions gas;
  gas.phase = "air";
  gas.phase_is_gas = true;
  const auto a = sim::import::read_openfoam_case(dir.string(), gas);
  ASSERT_EQ(a.frame_count(), 1);
  EXPECT_NEAR(a.porosity(3, 0), 0.45, 1e-12);
  // A time range.
  sim::import::OpenFoamReadOptions range;
  range.first_time_s = 0.15;
  EXPECT_EQ(sim::import::read_openfoam_case(dir.string(), range).frame_count(), 2);
  fs::remove_all(dir);
}

// Gravity along -y (the fluidisedBed tutorial): libect (x, y, z) = OpenFOAM (z, x, y).
TEST(KnownAnswerOpenFoamCase, VerticalAxisFromGravity) {
  const auto dir = test::fresh_output_dir("import-foam-y");
  write_case(dir, "(0 -9.81 0)");
  const auto s = sim::import::read_openfoam_case(dir.string(), {});
  EXPECT_EQ(s.header.grid.cells, (std::array<long, 3>{4, 2, 3}));
  EXPECT_NEAR(s.header.grid.hi_m[2], 0.03, 1e-15);  // OpenFOAM's y extent is the height
  for (long k = 0; k < 3; ++k)        // libect z = OpenFOAM y
    for (long j = 0; j < 2; ++j)      // libect y = OpenFOAM x
      for (long i = 0; i < 4; ++i) {  // libect x = OpenFOAM z
        const long of = (i * 3 + k) * 2 + j;
        ASSERT_NEAR(s.porosity(s.header.grid.cell_index(i, j, k), 0), 1.0 - 0.01 * of, 1e-12);
      }
  fs::remove_all(dir);
}

TEST(BadInputOpenFoamCase, UnsupportedOrMalformedCasesAreRefused) {
  const auto dir = test::fresh_output_dir("import-foam-bad");
  struct Case {
    std::string name, dict;
    std::vector<std::string> parts;
  };
  const std::vector<Case> dicts{
      {"two_blocks", block_mesh_dict(kHex + "\n" + kHex), {"line 29", "one block"}},
      {"grading", block_mesh_dict("    hex (0 1 2 3 4 5 6 7) (2 3 4) simpleGrading (2 1 1)"),
       {"line 28", "grading 1 along x", "'2'"}},
      {"edge_grading", block_mesh_dict("    hex (0 1 2 3 4 5 6 7) (2 3 4) edgeGrading (1 1 1 1 1 1 1 1 1 1 1 1)"),
       {"line 28", "simpleGrading"}},
      {"variable", block_mesh_dict("    hex (0 1 2 3 4 5 6 7) ($nx 3 4) simpleGrading (1 1 1)"),
       {"line 28", "cell count nx", "$nx"}},
      {"include", "#include \"params\"\n" + block_mesh_dict(kHex), {"line 1", "#directives"}},
      {"arc", block_mesh_dict(kHex).replace(block_mesh_dict(kHex).find("edges\n(\n);"), 10,
                                             "edges\n(\n arc 0 1 (10 -2 0)\n);"),
       {"line 33", "curved edges"}},
      {"rotated", block_mesh_dict("    hex (1 2 3 0 5 6 7 4) (2 3 4) simpleGrading (1 1 1)"), {"axis-aligned box"}},
      {"binary", [] {
         std::string d = block_mesh_dict(kHex);
         d.replace(d.find("ascii"), 5, "binary");
         return d;
       }(),
       {"line 7", "format ascii"}},
  };
  for (const auto& c : dicts) {
    const fs::path cd = dir / c.name;
    write_case(cd, "(0 0 -9.81)");
    write_file(cd / "system" / "blockMeshDict", c.dict);
    std::vector<std::string> parts = c.parts;
    parts.push_back((cd / "system" / "blockMeshDict").string());
    expect_data_error([&] { sim::import::read_openfoam_case(cd.string(), {}); }, parts);
  }
  // Fields: wrong count, a non-number, out of range, compressed, missing phase.
  const fs::path fc = dir / "fields";
  write_case(fc, "(0 0 -9.81)");
  write_file(fc / "0.2" / "alpha.particles", alpha_file("particles", "nonuniform List<scalar> 23 ( 0 0 )"));
  expect_data_error([&] { sim::import::read_openfoam_case(fc.string(), {}); },
                    {(fc / "0.2" / "alpha.particles").string(), "line 11", "24 values", "'23'"});
  write_file(fc / "0.2" / "alpha.particles", alpha_file("particles", "nonuniform List<scalar> 24 (\n0\n0\nx\n)"));
  expect_data_error([&] { sim::import::read_openfoam_case(fc.string(), {}); },
                    {"line 14", "value 3 of 24", "'x'"});
  write_file(fc / "0.2" / "alpha.particles", alpha_file("particles", "uniform 1.5"));
  expect_data_error([&] { sim::import::read_openfoam_case(fc.string(), {}); }, {"not a volume fraction"});
  fs::remove(fc / "0.2" / "alpha.particles");
  write_file(fc / "0.2" / "alpha.particles.gz", "x");
  expect_data_error([&] { sim::import::read_openfoam_case(fc.string(), {}); }, {"compressed"});
  sim::import::OpenFoamReadOptions o;
  o.phase = "solids";
  expect_data_error([&] { sim::import::read_openfoam_case(fc.string(), o); },
                    {"alpha.solids", "0.1, 0.2, 0.3"});
  // Non-uniform write times.
  const fs::path nu = dir / "nonuniform";
  write_case(nu, "(0 0 -9.81)");
  write_file(nu / "0.7" / "alpha.particles", alpha_file("particles", "uniform 0.3"));
  expect_data_error([&] { sim::import::read_openfoam_case(nu.string(), {}); }, {"not uniformly spaced"});
  // A directory that is no case.
  fs::create_directories(dir / "plain");
  expect_data_error(
      [&] { sim::import::resolve_simulation_format((dir / "plain").string(), sim::import::SimulationFormat::kAuto); },
      {"not an OpenFOAM case"});
  fs::remove_all(dir);
}
