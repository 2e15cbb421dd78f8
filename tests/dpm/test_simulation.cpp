// The coupled DPM (gas + DEM + mapping, thesis Table 2.2): packed-bed pressure drop against the
// closure (design note 1.10.5), conservation of the mapping and of the momentum exchange
// (1.10.8-9), threads = serial, and bad options.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/simulation.hpp"
#include "ect/sim/dpm/verification.hpp"

using namespace ect::sim::dpm;

namespace {

constexpr double kD = 0.5e-3, kCell = 1.25e-3;


// A frozen body-centred cubic packing (lattice constant 1.25 d = half a cell, so the window sum
// is exactly uniform inside the bed) in a box periodic in x and y, inflow at the bottom. The
// particles are made so heavy (and gravity is off) that they do not move in the test's time.
struct PackedBed {
  DpmOptions options;
  ParticleStore particles;
  double lattice_m = 1.25 * kD;
  double bed_top_m = 0;
};

PackedBed packed_bed(double pressure_bar, double superficial_m_s, int layers) {
  PackedBed b;
  const double a = b.lattice_m;
  const int nxy = 2;                      // cells across (periodic)
  const int nz = 2 * layers / 2 + 8;      // cells up
  const double w = nxy * kCell, h = nz * kCell;
  DemOptions& d = b.options.dem;
  d.dt_s = 1e-4;
  d.gravity_m_s2 = {0, 0, 0};
  d.box_lo_m = {0, 0, 0};
  d.box_hi_m = {w, w, h};
  d.periodic = {true, true, false};
  d.skin_m = 0.1 * kD;
  d.threads = 1;
  d.add_box_walls();
  GasOptions& g = b.options.gas;
  g.cells = {nxy, nxy, nz};
  g.lo_m = {0, 0, 0};
  g.hi_m = {w, w, h};
  g.lower = {GasBoundary::kPeriodic, GasBoundary::kPeriodic, GasBoundary::kInflow};
  g.upper = {GasBoundary::kPeriodic, GasBoundary::kPeriodic, GasBoundary::kPressure};
  g.gravity_m_s2 = {0, 0, 0};
  g.density_kg_m3 = nitrogen_density(pressure_bar);
  g.viscosity_pa_s = 1.747e-5;
  g.dt_s = 1e-4;
  g.inflow_superficial_m_s = superficial_m_s;
  const int per_axis = static_cast<int>(std::lround(w / a));
  for (int k = 0; k < 2 * layers; ++k) {
    const double z = (0.5 + 0.5 * k) * a;  // two interleaved simple-cubic lattices
    const double shift = (k % 2) * 0.5 * a;
    for (int j = 0; j < per_axis; ++j)
      for (int i = 0; i < per_axis; ++i)
        b.particles.add_sphere(std::fmod((0.5 + i) * a + shift, w), std::fmod((0.5 + j) * a + shift, w), z, kD, 1e12);
    b.bed_top_m = z;
  }
  return b;
}

}  // namespace

// 1.10.5: steady flow through a frozen packing, dP/L = 18 mu phi U F(phi, Re) / d^2 with
// Re = rho U d / mu, at the packing's mapped phi. BCC at lattice 1.25 d: phi = 2 (pi/6) / 1.25^3.
TEST(VerificationDpmPackedBed, PressureDropMatchesClosureAt1And64Bar) {
  for (const auto& [bar, u] : {std::pair{1.0, 0.04}, std::pair{64.0, 0.02}}) {
    const PackedBedCase c = packed_bed(bar, u);
    EXPECT_NEAR(c.phi_exact, 0.536165, 1e-6);
    EXPECT_LT(c.max_phi_deviation, 1e-10);  // the window sum is uniform inside the bed
    RecordProperty(bar > 32 ? "ratio_64bar" : "ratio_1bar", std::to_string(c.measured_pa_m / c.expected_pa_m));
    EXPECT_NEAR(c.measured_pa_m / c.expected_pa_m, 1.0, 1e-3) << bar << " bar: " << c.measured_pa_m << " vs "
                                                              << c.expected_pa_m << " Pa/m";
    // At 64 bar the inertial term is a third of the drag: the case sees the Re dependence.
    const double mu = kNitrogenViscosity;
    const double stokes = 18.0 * mu * c.phi * u * drag_f(DragModel::kKochHill, c.phi, 0.0) / (kD * kD);
    if (bar > 32) EXPECT_GT(c.expected_pa_m / stokes - 1.0, 0.3);
  }
}

// 1.10.6: in a fluidised bed, periodic in x and y (no side walls, so no wall friction), the
// time-mean pressure difference carries the bed and the gas: N V (rho_p - rho_g) g / A + rho_g g H.
// 64 bar, where the gas head is twice the bed's weight; u = 0.21 m/s (Table 4.2).
TEST(VerificationDpmFluidisedBed, MeanPressureDropEqualsWeightPlusGasHead) {
  const FluidisedBedCase c = fluidised_bed(64.0, 0.21, 0.1, 0.4);
  RecordProperty("dp_measured_pa", std::to_string(c.measured_pa));
  RecordProperty("dp_expected_pa", std::to_string(c.expected_pa));
  RecordProperty("momentum_rate_pa", std::to_string(c.momentum_rate_pa));
  RecordProperty("bed_height_m", std::to_string(c.bed_height_m));
  RecordProperty("particle_steps_per_s", std::to_string(c.summary.particle_steps_per_s));
  RecordProperty("coupled_over_dem", std::to_string(c.summary.coupled_over_dem));
  // Newton for the whole content: mean force = the particles' momentum change (the gas's is
  // below 1e-4 of it).
  EXPECT_NEAR(c.measured_pa / (c.expected_pa + c.momentum_rate_pa), 1.0, 0.01)
      << c.measured_pa << " vs " << c.expected_pa << " + " << c.momentum_rate_pa << " Pa";
  EXPECT_NEAR(c.measured_pa / c.expected_pa, 1.0, 0.02) << c.measured_pa << " vs " << c.expected_pa << " Pa";
  // The bed is fluidised (expanded above its packed height) and clear of the top wall.
  EXPECT_GT(c.bed_height_m, 1.5 * c.packed_height_m);
  EXPECT_LT(c.bed_height_m, 0.8 * 40 * kCell);
  EXPECT_LT(c.summary.max_momentum_exchange_error, 1e-12);
  EXPECT_LT(c.summary.max_solids_volume_error, 1e-12);
}

// 1.10.7: u_mf from a decreasing velocity ramp against the closure at the measured packed phi.
TEST(VerificationDpmUmf, RampMatchesClosureAtMeasuredPacking) {
  const UmfRampCase c = umf_ramp(1.0, 0.12, 0.05, 0.2);
  RecordProperty("umf_measured", std::to_string(c.measured_m_s));
  RecordProperty("umf_predicted", std::to_string(c.predicted_m_s));
  RecordProperty("packed_phi", std::to_string(c.packed_phi));
  RecordProperty("umf_predicted_cellwise", std::to_string(c.predicted_cellwise_m_s));
  EXPECT_NEAR(c.measured_m_s / c.predicted_m_s, 1.0, 0.05) << c.measured_m_s << " vs " << c.predicted_m_s
                                                           << " m/s at phi " << c.packed_phi;
  EXPECT_GT(c.packed_phi, 0.5);
  EXPECT_LT(c.packed_phi, 0.66);
}

// The closure's u_mf (design note 1.10.7: 0.0745 / 0.0888 m/s at eps 0.40 / 0.42, 1 bar;
// 0.0626 / 0.0734 at 8 bar; 0.0357 / 0.0408 at 64 bar).
TEST(KnownAnswerDpmUmf, ClosurePredictionAtThreePressures) {
  const double mu = kNitrogenViscosity;
  const std::array<std::array<double, 3>, 3> table{{{1, 0.0745, 0.0888}, {8, 0.0626, 0.0734}, {64, 0.0357, 0.0408}}};
  for (const auto& row : table) {
    const double rho = nitrogen_density(row[0]);
    EXPECT_NEAR(closure_umf(DragModel::kKochHill, 0.60, rho, mu, kD, 925.0), row[1], 6e-4) << row[0] << " bar";
    EXPECT_NEAR(closure_umf(DragModel::kKochHill, 0.58, rho, mu, kD, 925.0), row[2], 6e-4) << row[0] << " bar";
  }
}

TEST(InvariantDpmCoupling, MappingAndMomentumExchangeConserveToRoundOff) {
  PackedBed b = packed_bed(1.0, 0.1, 6);
  // Let the particles move: light particles with gravity in a walled box.
  b.options.dem.gravity_m_s2 = {0, 0, -9.81};
  b.options.gas.gravity_m_s2 = {0, 0, -9.81};
  b.options.dem.dt_s = 2e-6;
  b.options.dem.max_dt_over_contact_time = 0.1;
  ParticleStore p;
  for (std::size_t i = 0; i < b.particles.size(); ++i)
    p.add_sphere(b.particles.x[i], b.particles.y[i], b.particles.z[i], kD, 925.0, 0.0, 0.0, 0.05 * std::sin(1.0 * i));
  DpmSimulation s(b.options, p);
  s.run_until(0.002);
  EXPECT_LT(s.summary().max_solids_volume_error, 1e-12);
  EXPECT_LT(s.summary().max_momentum_exchange_error, 1e-12);
  EXPECT_GT(s.summary().collision_steps, 0);
  // The drag force is non-trivial (so the identity is not 0 = 0).
  std::vector<double> fx, fy, fz;
  s.drag_forces(fx, fy, fz);
  double total = 0;
  for (double f : fz) total += std::abs(f);
  EXPECT_GT(total, 1e-9);
}

TEST(InvariantDpmCoupling, TwoThreadsEqualOneBitForBit) {
  auto run = [](int threads) {
    PackedBed b = packed_bed(1.0, 0.3, 6);
    b.options.dem.gravity_m_s2 = {0, 0, -9.81};
    b.options.gas.gravity_m_s2 = {0, 0, -9.81};
    b.options.dem.dt_s = 2e-6;
    b.options.dem.threads = threads;
    ParticleStore p;
    for (std::size_t i = 0; i < b.particles.size(); ++i)
      p.add_sphere(b.particles.x[i], b.particles.y[i], b.particles.z[i], kD, 925.0);
    DpmSimulation s(b.options, p);
    s.run_until(0.003);
    return std::make_pair(s.dem().particles().z, s.gas().pressure());
  };
  const auto one = run(1), two = run(2);
  ASSERT_EQ(one.first.size(), two.first.size());
  for (std::size_t i = 0; i < one.first.size(); ++i) ASSERT_EQ(one.first[i], two.first[i]) << i;
  for (std::size_t c = 0; c < one.second.size(); ++c) ASSERT_EQ(one.second[c], two.second[c]) << c;
}

TEST(BadInputDpmOptions, MismatchedBoxesAndStepsAreRefusedByName) {
  PackedBed b = packed_bed(1.0, 0.1, 2);
  auto expect_message = [&](DpmOptions o, const std::string& field) {
    try {
      o.validate();
      ADD_FAILURE() << "accepted " << field;
    } catch (const ect::OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  DpmOptions o = b.options;
  o.gas.dt_s = 1.5e-4;  // not a multiple of dem.dt_s = 1e-4
  expect_message(o, "gas.dt_s");
  o = b.options;
  o.gas.hi_m[2] *= 1.1;
  expect_message(o, "gas.hi_m[z]");
  o = b.options;
  o.dem.periodic[0] = false;
  o.dem.add_box_walls();
  expect_message(o, "dem.periodic[x]");
  o = b.options;
  o.min_gas_fraction = 0.0;
  expect_message(o, "min_gas_fraction");
  o = b.options;
  o.window_semi_width_m = std::nan("");
  expect_message(o, "window_semi_width_m");
}
