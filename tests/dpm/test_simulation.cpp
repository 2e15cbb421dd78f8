// The coupled DPM (gas + DEM + mapping, thesis Table 2.2): packed-bed pressure drop against the
// closure (design note 1.10.5), conservation of the mapping and of the momentum exchange
// (1.10.8-9), threads = serial, and bad options.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/simulation.hpp"

using namespace ect::sim::dpm;

namespace {

constexpr double kD = 0.5e-3, kCell = 1.25e-3;

double n2_density(double bar) { return bar * 1e5 * 0.0280134 / (8.314462618 * 293.15); }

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
  g.density_kg_m3 = n2_density(pressure_bar);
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

// Mean -dp/dz over the cell rows whose window sum is entirely inside the bed.
double interior_pressure_gradient(const DpmSimulation& s, double lo_m, double hi_m) {
  const GasOptions& g = s.options().gas;
  const int layer = g.cells[0] * g.cells[1];
  const double h = g.spacing(2);
  const int k0 = static_cast<int>(std::ceil(lo_m / h - 0.5)), k1 = static_cast<int>(std::floor(hi_m / h - 0.5));
  double p0 = 0, p1 = 0;
  for (int c = 0; c < layer; ++c) {
    p0 += s.gas().pressure()[k0 * layer + c];
    p1 += s.gas().pressure()[k1 * layer + c];
  }
  return (p0 - p1) / layer / ((k1 - k0) * h);
}

}  // namespace

// 1.10.5: steady flow through a frozen packing, dP/L = 18 mu phi U F(phi, Re) / d^2 with
// Re = rho U d / mu, at the packing's mapped phi. BCC at lattice 1.25 d: phi = 2 (pi/6) / 1.25^3.
TEST(VerificationDpmPackedBed, PressureDropMatchesClosureAt1And64Bar) {
  for (const auto& [bar, u] : {std::pair{1.0, 0.04}, std::pair{64.0, 0.02}}) {
    PackedBed b = packed_bed(bar, u, 24);
    DpmSimulation s(b.options, b.particles);
    s.run_until(0.01);  // 100 flow steps; the implicit drag settles the flow within a few
    const double phi_exact = 2.0 * std::numbers::pi / 6.0 / std::pow(1.25, 3);
    // The window sum is uniform at n = 1 cell inside the lattice's first and last layers; the
    // sink also carries the closure of particles whose own window reaches the edge: 2 n + a cell.
    const double lo = 0.5 * b.lattice_m + 3 * kCell, hi = b.bed_top_m - 3 * kCell;
    const GasOptions& g = b.options.gas;
    const int layer = g.cells[0] * g.cells[1];
    for (int k = 0; k < g.cells[2]; ++k) {
      const double zc = (k + 0.5) * kCell;
      if (zc - 0.5 * kCell < lo || zc + 0.5 * kCell > hi) continue;
      for (int c = 0; c < layer; ++c) EXPECT_NEAR(1.0 - s.gas_fraction()[k * layer + c], phi_exact, 1e-10) << k;
    }
    const double mu = g.viscosity_pa_s, rho = g.density_kg_m3;
    const double re = rho * u * kD / mu;
    const double expected = 18.0 * mu * phi_exact * u * drag_f(DragModel::kKochHill, phi_exact, re) / (kD * kD);
    const double measured = interior_pressure_gradient(s, lo, hi);
    RecordProperty(bar > 32 ? "ratio_64bar" : "ratio_1bar", std::to_string(measured / expected));
    EXPECT_NEAR(measured / expected, 1.0, 1e-3) << bar << " bar: " << measured << " vs " << expected << " Pa/m";
    // At 64 bar the inertial term is a third of the drag: the test sees the Re dependence.
    const double stokes = 18.0 * mu * phi_exact * u * drag_f(DragModel::kKochHill, phi_exact, 0.0) / (kD * kD);
    if (bar > 32) EXPECT_GT(expected / stokes - 1.0, 0.3);
  }
}

// 1.10.6: in a fluidised bed, periodic in x and y (no side walls, so no wall friction), the
// time-mean pressure difference carries the bed and the gas: N V (rho_p - rho_g) g / A + rho_g g H.
TEST(VerificationDpmFluidisedBed, MeanPressureDropEqualsWeightPlusGasHead) {
  // 64 bar, where the gas head is as large as the bed's weight; 3 u_mf (Table 4.2: 0.033 m/s) keeps
  // the expanded bed clear of the top wall, which would otherwise carry part of the weight.
  const double bar = 64.0, u_sup = 0.21;
  const int nx = 4, ny = 2, nz = 40;
  const double w = nx * kCell, dep = ny * kCell, h = nz * kCell;
  DpmOptions o;
  o.dem.dt_s = 2e-6;  // t_c / 19.4 (t_c = 3.875e-5 s)
  o.dem.box_lo_m = {0, 0, 0};
  o.dem.box_hi_m = {w, dep, h};
  o.dem.periodic = {true, true, false};
  o.dem.threads = 1;
  o.dem.add_box_walls();
  o.gas.cells = {nx, ny, nz};
  o.gas.lo_m = {0, 0, 0};
  o.gas.hi_m = {w, dep, h};
  o.gas.lower = {GasBoundary::kPeriodic, GasBoundary::kPeriodic, GasBoundary::kInflow};
  o.gas.upper = {GasBoundary::kPeriodic, GasBoundary::kPeriodic, GasBoundary::kPressure};
  o.gas.density_kg_m3 = n2_density(bar);
  o.gas.inflow_superficial_m_s = u_sup;
  ParticleStore p;
  const double a = 1.02 * kD;
  const int ix = static_cast<int>(w / a), iy = static_cast<int>(dep / a);
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < iy; ++j)
      for (int i = 0; i < ix; ++i) {
        // Staggered layers and small random velocities, so that the columns of a cubic stack do
        // not stand on each other (a metastable state the gas cannot lift).
        const double sx = (k % 2) * 0.5 * w / ix, sy = (k % 4 >= 2) * 0.5 * dep / iy;
        const double r = std::sin(12.9898 * (i + 37 * j + 1009 * k)) * 43758.5453;
        const double q = r - std::floor(r) - 0.5;
        p.add_sphere(std::fmod((i + 0.5) * w / ix + sx, w), std::fmod((j + 0.5) * dep / iy + sy, dep), (k + 0.5) * a,
                     kD, 925.0, 0.05 * q, -0.05 * q, 0.02 * q);
      }
  const double vp = std::numbers::pi / 6.0 * kD * kD * kD, g = 9.81;
  const double expected = p.size() * vp * (925.0 - o.gas.density_kg_m3) * g / (w * dep) + o.gas.density_kg_m3 * g * h;
  DpmSimulation s(o, p);
  s.run_until(0.1);  // start-up
  auto momentum_z = [&] {
    double m = 0;
    for (std::size_t i = 0; i < s.dem().particles().size(); ++i) m += s.dem().particles().mass[i] * s.dem().particles().vz[i];
    return m;
  };
  const double t1 = s.time_s(), m1 = momentum_z();
  double sum = 0;
  long n = 0;
  s.run_until(0.4, [&](const DpmSimulation& sim) {
    sum += sim.bottom_pressure_pa() - sim.top_pressure_pa();
    ++n;
  });
  const double measured = sum / n;
  // Newton for the whole content: the mean force (dP A - weights) is the particles' momentum
  // change over the interval (the gas's is below 1e-4 of it).
  const double rate = (momentum_z() - m1) / (s.time_s() - t1) / (w * dep);
  RecordProperty("dp_measured_pa", std::to_string(measured));
  RecordProperty("dp_expected_pa", std::to_string(expected));
  RecordProperty("bed_height_m", std::to_string(s.bed_height_m()));
  RecordProperty("particle_steps_per_s", std::to_string(s.summary().particle_steps_per_s));
  RecordProperty("coupled_over_dem", std::to_string(s.summary().coupled_over_dem));
  RecordProperty("momentum_rate_pa", std::to_string(rate));
  EXPECT_NEAR(measured / (expected + rate), 1.0, 0.01) << measured << " vs " << expected << " + " << rate << " Pa";
  EXPECT_NEAR(measured / expected, 1.0, 0.02) << measured << " vs " << expected << " Pa";
  // The bed is fluidised (expanded above its packed height), so this is not a packed-bed balance.
  EXPECT_GT(s.bed_height_m(), 10 * a * 1.05);
  EXPECT_LT(s.bed_height_m(), 0.8 * h);
  EXPECT_LT(s.summary().max_momentum_exchange_error, 1e-12);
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
