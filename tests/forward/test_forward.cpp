#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/forward/solver.hpp"
#include "support/support.hpp"

using namespace ect;
using forward::ForwardSolver;
using forward::Medium;
using forward::MeshOptions;

namespace {

MeshOptions coarse() {
  MeshOptions m;
  m.spacing_m = 5e-3;
  return m;
}

// An off-centre bubble-like phantom that breaks every symmetry.
double phantom(double x, double y) {
  const double dx = x - 0.05, dy = y + 0.03;
  return (dx * dx + dy * dy < 0.04 * 0.04) ? 1.0 : 1.75;
}
}  // namespace

TEST(VerificationCoaxial, TiedRingMatchesExactCapacitanceWithSecondOrder) {
  const auto s = geometry::load_sensor(test::source_path("tests/data/coaxial-verification.toml"));
  const double exact = 2 * std::numbers::pi * forward::kEpsilon0 /
                       (std::log(0.160 / 0.150) / 4.5 + std::log(0.200 / 0.160) / 1.3);
  std::vector<double> err;
  for (int ref : {1, 2, 4}) {
    MeshOptions m;
    m.spacing_m = 1e-2;
    m.refinement = ref;
    m.tie_electrodes = true;
    ForwardSolver solver(s, m);
    const auto sol = solver.solve(Medium::uniform(1.0));
    err.push_back(std::abs(sol.capacitance_per_length(0, 0) - exact) / exact);
  }
  const double order1 = std::log2(err[0] / err[1]), order2 = std::log2(err[1] / err[2]);
  RecordProperty("coaxial_errors", std::to_string(err[0]) + "," + std::to_string(err[1]) + "," + std::to_string(err[2]));
  EXPECT_NEAR(order1, 2.0, 0.25) << err[0] << " " << err[1];
  EXPECT_NEAR(order2, 2.0, 0.25) << err[1] << " " << err[2];
  EXPECT_LT(err[2], 1e-3);
}

TEST(InvariantForward, ReciprocityFromChargesOnAsymmetricPhantom) {
  const auto s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  ForwardSolver solver(s, coarse());
  const auto sol = solver.solve(Medium::function(phantom));
  const auto q = solver.charge_matrix(sol.potential, sol.cell_permittivity);
  const double scale = sol.capacitance_per_length.cwiseAbs().maxCoeff();
  // Flux-form charges are symmetric (C_ab = C_ba) and equal the energy form.
  EXPECT_LT((q - q.transpose()).cwiseAbs().maxCoeff() / scale, 1e-9);
  EXPECT_LT((q - sol.capacitance_per_length).cwiseAbs().maxCoeff() / scale, 1e-9);
  // Opposite pairs are tiny: check their reciprocity relative to themselves too.
  const int e = s.electrode_count;
  for (int a = 0; a < e; ++a)
    for (int b = a + 1; b < e; ++b)
      EXPECT_NEAR(q(a, b), q(b, a), 1e-7 * std::abs(q(a, b))) << a << "," << b;
  // Rows of the Maxwell matrix sum to minus the capacitance to earth: negative off-diagonal, positive diagonal.
  for (int a = 0; a < e; ++a) {
    EXPECT_GT(q(a, a), 0);
    for (int b = 0; b < e; ++b)
      if (a != b) EXPECT_LT(q(a, b), 0);
  }
}

TEST(InvariantForward, RotationSymmetryOfTheEmptySensor) {
  for (const char* file : {"sensors/pvc300-12e.toml", "sensors/lab100-8e-guarded.toml"}) {
    SCOPED_TRACE(file);
    const auto s = geometry::load_sensor(test::source_path(file));
    MeshOptions m = coarse();
    m.spacing_m = s.electrode_radius_m * 0.03;
    ForwardSolver solver(s, m);
    ASSERT_TRUE(solver.rotation_symmetric());
    const auto cells = solver.cell_permittivity(Medium::uniform(1.0));
    const auto general = solver.solve_cells(cells, false, /*use_symmetry=*/false);
    const auto fast = solver.solve_cells(cells, false, /*use_symmetry=*/true);
    const int e = s.electrode_count;
    const auto& k = general.capacitance;
    for (int d = 1; d < e; ++d)
      for (int a = 0; a < e; ++a) {
        const int b = (a + d) % e;
        EXPECT_NEAR(k(a, b), k(0, d), 1e-8 * std::abs(k(0, d))) << a << "->" << b;
      }
    EXPECT_LT((general.capacitance - fast.capacitance).cwiseAbs().maxCoeff() / k.cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(InvariantForward, FullAboveEmptyAndAdjacentAboveOpposite) {
  const auto s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  ForwardSolver solver(s, coarse());
  const auto empty = solver.solve(Medium::uniform(s.empty_permittivity), false);
  const auto full = solver.solve(Medium::uniform(s.full_permittivity()), false);
  for (int m = 0; m < s.pair_count(); ++m) EXPECT_GT(full.pair_capacitance[m], empty.pair_capacitance[m]) << m;
  const double c12 = empty.pair_capacitance[s.pair_index(0, 1)], c17 = empty.pair_capacitance[s.pair_index(0, 6)];
  EXPECT_GT(c12, 20 * c17);
  // Monotone decrease from adjacent to opposite.
  for (int d = 1; d < 6; ++d)
    EXPECT_GT(empty.pair_capacitance[s.pair_index(0, d)], empty.pair_capacitance[s.pair_index(0, d + 1)]);
}

TEST(InvariantForward, MirrorSymmetryOfNumbering) {
  // Clockwise numbering of the same sensor mirrors the geometry: a phantom mirrored
  // in x gives the same capacitances.
  auto ccw = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  auto cw = ccw;
  cw.numbering = geometry::Numbering::kClockwise;
  ForwardSolver a(ccw, coarse()), b(cw, coarse());
  const auto sa = a.solve(Medium::function(phantom), false);
  const auto sb = b.solve(Medium::function([](double x, double y) { return phantom(x, -y); }), false);
  EXPECT_LT((sa.pair_capacitance - sb.pair_capacitance).cwiseAbs().maxCoeff() / sa.pair_capacitance.maxCoeff(), 2e-3);
}

TEST(InvariantForward, BatchEqualsSingleSolves) {
  const auto s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  ForwardSolver solver(s, coarse());
  std::vector<Eigen::VectorXd> media = {solver.cell_permittivity(Medium::function(phantom)),
                                        solver.cell_permittivity(Medium::uniform(1.5))};
  const auto batch = solver.solve_batch(media);
  for (std::size_t k = 0; k < media.size(); ++k) {
    const auto single = solver.solve_cells(media[k], false);
    EXPECT_LT((batch[k].pair_capacitance - single.pair_capacitance).cwiseAbs().maxCoeff(),
              1e-12 * single.pair_capacitance.maxCoeff());
  }
}

TEST(UnitForward, BatchReportsEachSolvedMapOnceAndItsResultsDoNotDependOnIt) {
  // The progress callback of solve_batch (what `ect sensitivity` and `ect synth` show).
  const auto s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  ForwardSolver solver(s, coarse());
  std::vector<Eigen::VectorXd> media;
  for (double eps : {1.0, 1.5, 2.0, 2.5, 3.0}) media.push_back(solver.cell_permittivity(Medium::uniform(eps)));
  std::vector<long> seen;
  const auto reported = solver.solve_batch(media, false, [&](long done, long total) {
    EXPECT_EQ(total, 5);
    seen.push_back(done);  // one call at a time: no lock needed here
  });
  EXPECT_EQ(seen, (std::vector<long>{1, 2, 3, 4, 5}));
  const auto plain = solver.solve_batch(media, false);
  for (std::size_t k = 0; k < media.size(); ++k)
    EXPECT_EQ((reported[k].pair_capacitance - plain[k].pair_capacitance).cwiseAbs().maxCoeff(), 0.0);
  // A callback that throws stops the batch with its exception.
  EXPECT_THROW(solver.solve_batch(media, false, [](long, long) { throw std::runtime_error("stop"); }),
               std::runtime_error);
}

TEST(UnitForward, MeshHasGridLinesAtInterfacesAndEqualElectrodes) {
  const auto s = geometry::load_sensor(test::source_path("sensors/lab100-8e-guarded.toml"));
  forward::PolarMesh mesh(s, coarse());
  std::vector<int> count(s.electrode_count + 1, 0);
  for (int c : mesh.conductor())
    if (c >= 0) ++count[c];
  for (int k = 1; k < s.electrode_count; ++k) EXPECT_EQ(count[k], count[0]);
  EXPECT_GT(count[s.electrode_count], mesh.angular_count());  // screen + guards
  int found = 0;
  for (double r : mesh.radii())
    for (double want : {0.050, 0.055, 0.070}) found += std::abs(r - want) < 1e-12;
  EXPECT_EQ(found, 3);
}

TEST(BadInputForward, InvalidMediaAndOptions) {
  const auto s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  EXPECT_THROW(Medium::uniform(-0.5), OptionError);
  EXPECT_THROW(Medium::uniform(std::nan("")), OptionError);
  geometry::PixelGrid grid(s);
  EXPECT_THROW(Medium::pixel_image(grid, Eigen::VectorXd::Ones(10)), OptionError);
  Eigen::VectorXd bad = Eigen::VectorXd::Ones(grid.pixel_count());
  bad[3] = std::nan("");
  EXPECT_THROW(Medium::pixel_image(grid, bad), OptionError);
  MeshOptions m;
  m.spacing_m = -1;
  try {
    ForwardSolver solver(s, m);
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("spacing_m = -1"), std::string::npos) << e.what();
  }
}

// A mesh finer than max_cells is refused at once, before any 2-D storage: 1 um on the 300 mm
// sensor would need about 2e11 cells (hundreds of TB); the message names spacing_m, the
// cells, the estimated memory and the bound.
TEST(BadInputMesh, TooFineAMeshIsRefusedBeforeItIsBuilt) {
  const auto& s = test::thesis_sensor();
  MeshOptions m;
  m.spacing_m = 1e-6;
  try {
    forward::PolarMesh mesh(s, m);
    ADD_FAILURE() << "built";
  } catch (const OptionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("spacing_m = 1e-06 m"), std::string::npos) << msg;
    EXPECT_NE(msg.find("max_cells = 5000000"), std::string::npos) << msg;
    EXPECT_NE(msg.find("estimated memory"), std::string::npos) << msg;
  }
  // The bound is on the cells actually built: the default mesh (177 157 cells) passes a bound
  // just above it and is refused by one just below.
  MeshOptions d;
  const forward::PolarMesh built(s, d);
  d.max_cells = built.cell_count();
  EXPECT_NO_THROW((void)forward::PolarMesh(s, d));
  d.max_cells = built.cell_count() - 1;
  EXPECT_THROW((void)forward::PolarMesh(s, d), OptionError);
  d.max_cells = 0;
  EXPECT_THROW(d.validate(), OptionError);
}
