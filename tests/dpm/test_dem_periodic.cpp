// Periodic boundaries of the DEM: collisions across the boundary, conservation in a fully
// periodic box, determinism with periodic axes, wrapping, and input validation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "dem_fixtures.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/dpm/dem.hpp"

using namespace ect::sim::dpm;
using dem_test::kD;
using dem_test::kR;
using dem_test::kRho;
using dem_test::bit_equal;
using dem_test::expect_same_state;
using dem_test::message_of;

namespace {


// The slab of the DPM (25 x 2.5 x 100 mm), periodic in y, walls on x and z.
DemOptions slab_options() {
  DemOptions o;
  o.box_lo_m = {0, 0, 0};
  o.box_hi_m = {0.025, 0.0025, 0.1};
  o.periodic = {false, true, false};
  o.add_box_walls();
  return o;
}

struct Collision {
  double en;                // -(v_rel after . n) / (v_rel before . n), n along y
  double va[3], vb[3];      // velocities after
  double wa[3], wb[3];      // angular velocities after
  bool a_wrapped;           // a's centre was in the lowest quarter of the period at some step
};

// Two particles approach along y (0.5 m/s each, plus opposite x velocities of 0.1 m/s so the
// contact slides and then sticks: the tangential history matters). The first touch happens with
// a's centre 5 um short of y_contact; with y_contact = L, a's centre crosses the boundary during
// the contact and the pair straddles it throughout.
Collision head_on(double y_touch_a) {
  DemOptions o = slab_options();
  o.gravity_m_s2 = {0, 0, 0};
  o.threads = 1;
  const double L = o.box_hi_m[1];
  const double v = 0.5, t0 = 20e-6;  // time to first touch [s]
  auto wrap = [L](double y) { return y >= L ? y - L : (y < 0 ? y + L : y); };
  const double ya = y_touch_a - v * t0;
  const double yb = wrap(y_touch_a + kD + v * t0);
  ParticleStore p;
  p.add_sphere(0.0125, wrap(ya), 0.05, kD, kRho, 0.1, v, 0.0);
  p.add_sphere(0.0125, yb, 0.05, kD, kRho, -0.1, -v, 0.0);
  DemSystem s(o, p);
  bool wrapped = false;
  for (int k = 0; k < 200; ++k) {  // 200 us: touch at 20 us, contact time 39 us
    s.run(1);
    wrapped = wrapped || s.particles().y[0] < 0.25 * L;
  }
  const ParticleStore& q = s.particles();
  Collision c;
  c.en = -(q.vy[0] - q.vy[1]) / (2.0 * v);
  c.va[0] = q.vx[0], c.va[1] = q.vy[0], c.va[2] = q.vz[0];
  c.vb[0] = q.vx[1], c.vb[1] = q.vy[1], c.vb[2] = q.vz[1];
  c.wa[0] = q.wx[0], c.wa[1] = q.wy[0], c.wa[2] = q.wz[0];
  c.wb[0] = q.wx[1], c.wb[1] = q.wy[1], c.wb[2] = q.wz[1];
  c.a_wrapped = wrapped;
  return c;
}

}  // namespace

TEST(VerificationDemPeriodic, CollisionAcrossTheBoundaryEqualsInteriorCollision) {
  const double L = 0.0025;
  const Collision inner = head_on(0.5 * L - 5e-6);
  const Collision across = head_on(L - 5e-6);
  // A real collision: en within the O(dt) bound of 0.8 (docs/dpm.md section 4).
  EXPECT_NEAR(inner.en, 0.8, 0.0129);
  EXPECT_NEAR(across.en, inner.en, 1e-12);
  // a crossed y = L during the contact (and crosses back after the rebound).
  EXPECT_TRUE(across.a_wrapped);
  EXPECT_FALSE(inner.a_wrapped);
  EXPECT_LT(across.va[1], 0.0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(across.va[k], inner.va[k], 1e-12) << k;
    EXPECT_NEAR(across.vb[k], inner.vb[k], 1e-12) << k;
    EXPECT_NEAR(across.wa[k], inner.wa[k], 1e-12 * std::abs(inner.wa[2]) + 1e-12) << k;
    EXPECT_NEAR(across.wb[k], inner.wb[k], 1e-12 * std::abs(inner.wb[2]) + 1e-12) << k;
  }
  // Friction acted: the x velocities changed and the particles spin about z.
  EXPECT_LT(inner.va[0], 0.1 - 1e-3);
  EXPECT_GT(std::abs(inner.wa[2]), 1.0);
}

TEST(VerificationDemPeriodic, FullyPeriodicGasConservesMomentumAndEnergy) {
  // en = 1, mu = 0, no gravity, no walls, 200 particles at ~1 m/s in a fully periodic 5 mm box.
  auto run = [](double dt, long& events, long& crossings, double& worst_p, double& worst_e) {
    DemOptions o;
    o.contact.en = 1.0;
    o.contact.et = 1.0;
    o.contact.mu = 0.0;
    o.integrator = Integrator::kVelocityVerlet;
    o.dt_s = dt;
    o.max_dt_over_contact_time = 0.2;
    o.gravity_m_s2 = {0, 0, 0};
    o.box_lo_m = {0, 0, 0};
    o.box_hi_m = {0.005, 0.005, 0.005};
    o.periodic = {true, true, true};
    o.add_box_walls();
    EXPECT_TRUE(o.planes.empty());
    o.threads = 1;
    DemSystem s(o, dem_test::jittered_lattice(200, 0.005, 1.2 * kD, 1.0, 11));
    auto momentum = [&s](double out[3]) {
      const ParticleStore& p = s.particles();
      out[0] = out[1] = out[2] = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i)
        out[0] += p.mass[i] * p.vx[i], out[1] += p.mass[i] * p.vy[i], out[2] += p.mass[i] * p.vz[i];
    };
    double p0[3];
    momentum(p0);
    double scale = 0;  // sum of |m v|, the size of the round-off
    for (std::size_t i = 0; i < s.particles().size(); ++i)
      scale += s.particles().mass[i] * std::sqrt(std::pow(s.particles().vx[i], 2) +
                                                 std::pow(s.particles().vy[i], 2) +
                                                 std::pow(s.particles().vz[i], 2));
    const double e0 = s.kinetic_energy() + s.elastic_energy();
    std::vector<double> prev_x = s.particles().x;
    const long block = static_cast<long>(std::lround(2e-3 / dt / 100));
    events = crossings = 0;
    worst_p = worst_e = 0;
    for (int b = 0; b < 100; ++b) {
      events += s.run(block).contact_events;
      const ParticleStore& p = s.particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        if (std::abs(p.x[i] - prev_x[i]) > 0.0025) ++crossings;  // moved < 0.1 mm in a block
      prev_x = p.x;
      double pm[3];
      momentum(pm);
      for (int k = 0; k < 3; ++k) worst_p = std::max(worst_p, std::abs(pm[k] - p0[k]) / scale);
      worst_e = std::max(worst_e, std::abs((s.kinetic_energy() + s.elastic_energy()) / e0 - 1.0));
    }
    EXPECT_EQ(s.rotational_energy(), 0.0);
  };
  long ev_c, cr_c, ev_f, cr_f;
  double p_c, e_c, p_f, e_f;
  run(1e-7, ev_c, cr_c, p_c, e_c);
  run(5e-8, ev_f, cr_f, p_f, e_f);
  EXPECT_GT(ev_f, 500);
  EXPECT_GT(cr_f, 50);  // particles cross the x boundary often
  EXPECT_LT(p_c, 1e-13);
  EXPECT_LT(p_f, 1e-13);
  EXPECT_LT(e_f, 1e-6);
  EXPECT_GT(e_c / e_f, 2.5);  // second order (4 in the limit)
  std::printf("periodic gas: events %ld / %ld, x crossings %ld, momentum %.3g / %.3g, energy %.3g / %.3g\n", ev_c,
              ev_f, cr_f, p_c, p_f, e_c, e_f);
}

namespace {
// A buckling column stack in the slab (periodic in y) with friction: 25 x 4 columns of 10
// touching layers, lateral jitter, small random velocities; the y columns are 0.625 mm apart,
// and the first and last rows move towards each other (-y and +y at 0.2 m/s), so that they
// collide across y = 0 = L.
ParticleStore slab_bed() {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> jx(0.0, 0.5 * (0.52e-3 - kD)), jy(0.0, 0.5 * (0.625e-3 - kD));
  std::normal_distribution<double> vel(0.0, 0.002);
  ParticleStore p;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 25; ++i)
        p.add_sphere(kR + 1e-6 + i * 0.52e-3 + jx(rng), kR + j * 0.625e-3 + jy(rng), kR * (1.0 + 1e-9) + k * kD * (1.0 + 1e-9),
                     kD, kRho, vel(rng), vel(rng) + (j == 0 ? -0.2 : j == 3 ? 0.2 : 0.0), vel(rng));
  return p;
}
}  // namespace

TEST(InvariantDemPeriodic, ThreadCountDoesNotChangeOneBit) {
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory})
    for (Integrator integ : {Integrator::kEuler, Integrator::kVelocityVerlet}) {
      DemOptions o1 = slab_options();
      o1.contact.model = model;
      if (model == ContactModel::kLammpsHookeHistory) o1.contact.gamma_n_1_s = 11518.0;
      o1.integrator = integ;
      o1.dt_s = 1.9e-6;
      o1.threads = 1;
      DemOptions o3 = o1;
      o3.threads = 3;
      DemSystem a(o1, slab_bed()), b(o3, slab_bed());
      const DemSummary sa = a.run(600), sb = b.run(600);
      ASSERT_GT(sa.contacts, 200);
      ASSERT_GT(sa.contact_events, 1000);
      // The first row (y ~ 0, moving -y at 0.2 m/s) can only be stopped by the last row across
      // y = 0 = L: its mean y velocity must have turned.
      double vy_row0 = 0;
      for (std::size_t i = 0; i < a.particles().size(); ++i)
        if ((i / 25) % 4 == 0) vy_row0 += a.particles().vy[i] / 250.0;
      EXPECT_GT(vy_row0, -0.1);
      const std::string what = to_string(model) + " " + to_string(integ);
      expect_same_state(a.particles(), b.particles(), what);
      EXPECT_EQ(sa.list_rebuilds, sb.list_rebuilds) << what;
      EXPECT_EQ(sa.kinetic_energy_j, sb.kinetic_energy_j) << what;
    }
}

TEST(InvariantDemPeriodic, SkinDoesNotChangeOneBit) {
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory}) {
    DemOptions thin = slab_options();
    thin.contact.model = model;
    if (model == ContactModel::kLammpsHookeHistory) thin.contact.gamma_n_1_s = 11518.0;
    thin.integrator = Integrator::kVelocityVerlet;
    thin.dt_s = 1.9e-6;
    thin.skin_m = 0.001e-3;
    thin.threads = 1;
    DemOptions thick = thin;
    thick.skin_m = 0.2e-3;
    DemSystem a(thin, slab_bed()), b(thick, slab_bed());
    const DemSummary sa = a.run(1000), sb = b.run(1000);
    EXPECT_GT(sa.list_rebuilds, 5 * sb.list_rebuilds);
    EXPECT_GT(sa.contacts, 50);
    EXPECT_GT(sa.contact_events, 1000);
    expect_same_state(a.particles(), b.particles(), to_string(model));
  }
}

TEST(InvariantDemPeriodic, ParticleCrossingManyTimesStaysInsideTheBox) {
  // One particle flying diagonally through a box periodic on all three axes (no walls, no
  // gravity), a second one at rest in its way once per period along x only.
  DemOptions o;
  o.gravity_m_s2 = {0, 0, 0};
  o.box_lo_m = {-0.001, 0.002, 0.0};
  o.box_hi_m = {0.0015, 0.0045, 0.0025};
  o.periodic = {true, true, true};
  o.threads = 1;
  o.dt_s = 1e-6;
  ParticleStore p;
  p.add_sphere(0.0, 0.003, 0.001, kD, kRho, 3.0, -2.0, 1.3);
  DemSystem s(o, p);
  long crossings = 0;
  double prev[3] = {0.0, 0.003, 0.001};
  for (int b = 0; b < 2000; ++b) {
    s.run(10);
    const double pos[3] = {s.particles().x[0], s.particles().y[0], s.particles().z[0]};
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(pos[a], o.box_lo_m[a]) << "axis " << a << " block " << b;
      ASSERT_LT(pos[a], o.box_hi_m[a]) << "axis " << a << " block " << b;
      if (std::abs(pos[a] - prev[a]) > 0.5 * (o.box_hi_m[a] - o.box_lo_m[a])) ++crossings;
      prev[a] = pos[a];
    }
  }
  // 20 ms at (3, -2, 1.3) m/s over 2.5 mm periods: 24 + 16 + 10 crossings.
  EXPECT_EQ(crossings, 50);
  EXPECT_EQ(s.particles().vx[0], 3.0);  // free flight: no spurious contact with its own image
}

TEST(BadInputDemPeriodic, MessagesNameTheField) {
  ParticleStore p;
  p.add_sphere(0.0125, 0.001, 0.05, kD, kRho);
  EXPECT_EQ(message_of(slab_options(), p), "");
  {
    // 2 (2 R + skin) = 1.2 mm > 1 mm period.
    DemOptions o = slab_options();
    o.box_hi_m[1] = 0.001;
    ParticleStore q;
    q.add_sphere(0.0125, 0.0005, 0.05, kD, kRho);
    const std::string m = message_of(o, q);
    EXPECT_NE(m.find("box_hi_m[y] - box_lo_m[y] (periodic[y])"), std::string::npos) << m;
    EXPECT_NE(m.find("0.0012"), std::string::npos) << m;
  }
  {
    // A thick skin makes the same slab too short: 2 (0.5 + 0.8) mm = 2.6 mm > 2.5 mm.
    DemOptions o = slab_options();
    o.skin_m = 0.8e-3;
    EXPECT_NE(message_of(o, p).find("periodic[y]"), std::string::npos) << message_of(o, p);
  }
  {
    DemOptions o = slab_options();
    o.planes.push_back(PlaneWall{{0, 0, 0}, {0, 1, 0}});  // a wall across the periodic axis
    const std::string m = message_of(o, p);
    EXPECT_NE(m.find("normal[y]"), std::string::npos) << m;
  }
  {
    DemOptions o = slab_options();
    o.cylinder = CylinderWall{0.0125, 0.00125, 0.01};
    EXPECT_NE(message_of(o, p).find("cylinder"), std::string::npos) << message_of(o, p);
  }
  {
    ParticleStore q = p;
    q.y[0] = 0.0025;  // y = hi is outside [lo, hi) on a periodic axis
    const std::string m = message_of(slab_options(), q);
    EXPECT_NE(m.find("periodic axis"), std::string::npos) << m;
  }
  {
    // An overlap across the boundary is found through the minimum image.
    ParticleStore q;
    q.add_sphere(0.0125, 0.0001, 0.05, kD, kRho);
    q.add_sphere(0.0125, 0.0024, 0.05, kD, kRho);  // 0.2 mm apart across y = 0
    const std::string m = message_of(slab_options(), q);
    EXPECT_NE(m.find("overlap"), std::string::npos) << m;
  }
}
