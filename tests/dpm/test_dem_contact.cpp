// Binary collisions against the analytic linear spring-dashpot (design note 1.10.3 and 1.10.4).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "dem_fixtures.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/dpm/dem.hpp"

using namespace ect::sim::dpm;
using dem_test::kD;
using dem_test::kR;
using dem_test::kRho;

namespace {

DemOptions free_space(Integrator integrator, double dt) {
  DemOptions o;
  o.integrator = integrator;
  o.dt_s = dt;
  o.max_dt_over_contact_time = 0.2;
  o.gravity_m_s2 = {0, 0, 0};
  o.box_lo_m = {-0.005, -0.005, -0.005};
  o.box_hi_m = {0.005, 0.005, 0.005};
  o.threads = 1;
  return o;
}

// Runs until a contact that has started is over; returns false if it never ended.
bool run_through_contact(DemSystem& s, long max_steps) {
  bool touched = false;
  for (long k = 0; k < max_steps; ++k) {
    s.run(1);
    const bool now = s.contact_count() > 0 || s.particles().fz[0] != 0.0 || s.particles().fx[0] != 0.0;
    if (now) touched = true;
    if (touched && !now) return true;
  }
  return false;
}

// Head-on pair at 1 m/s relative velocity: measured normal restitution. `phase` in [0, 1)
// shifts the moment of first touch within a time step.
double pair_restitution(Integrator integrator, double dt, bool limit = false, double phase = 0.0) {
  DemOptions o = free_space(integrator, dt);
  o.contact.limit_normal_force = limit;
  ParticleStore p;
  const double gap = 2e-6 + 0.5 * phase * dt;  // each particle closes at 0.5 m/s
  p.add_sphere(-kR - gap, 0, 0, kD, kRho, 0.5, 0, 0);
  p.add_sphere(kR + gap, 0, 0, kD, kRho, -0.5, 0, 0);
  DemSystem s(o, p);
  EXPECT_TRUE(run_through_contact(s, 100000));
  return s.particles().vx[1] - s.particles().vx[0];
}

// Particle hitting the plane z = 0 with velocity (vt, 0, -vn).
DemSystem wall_impact(Integrator integrator, double dt, double vn, double vt, double mu = 0.1) {
  DemOptions o = free_space(integrator, dt);
  o.contact.mu = mu;
  o.planes.push_back(PlaneWall{{0, 0, 0}, {0, 0, 1}});
  o.box_lo_m[2] = 0.0;
  ParticleStore p;
  p.add_sphere(0, 0, kR + 2e-6, kD, kRho, vt, 0, -vn);
  DemSystem s(o, p);
  EXPECT_TRUE(run_through_contact(s, 100000));
  return s;
}

double thesis_contact_time(double m_ab) { return contact_time(ContactOptions{}, m_ab); }

double particle_mass() { return kRho * std::numbers::pi / 6.0 * kD * kD * kD; }

}  // namespace

TEST(UnitDemContact, DerivedThesisParameters) {
  const ContactDerived d = derive_contact(ContactOptions{});
  EXPECT_NEAR(d.kt_n_m, 58.3592, 1e-4);  // 2/7 kn (pi^2 + ln^2 0.6) / (pi^2 + ln^2 0.8)
  const double m = particle_mass();
  EXPECT_NEAR(d.eta_n_factor * std::sqrt(0.5 * m * 200.0), 3.4866e-4, 1e-8);  // pp
  EXPECT_NEAR(d.eta_n_factor * std::sqrt(m * 200.0), 4.9307e-4, 1e-8);        // pw
  EXPECT_NEAR(thesis_contact_time(0.5 * m), 3.8747e-5, 1e-9);
  EXPECT_NEAR(thesis_contact_time(m), 5.4797e-5, 1e-9);
  for (const auto& [model, name] : kContactModelNames) EXPECT_EQ(contact_model_from_string(name), model);
  for (const auto& [model, name] : kIntegratorNames) EXPECT_EQ(integrator_from_string(name), model);
}

TEST(VerificationDemContact, HeadOnRestitutionConvergesFirstOrderEuler) {
  // The error comes from the force jump at the end of the contact (the dashpot force drops from
  // eta_n v_n to zero within one step), so its sign and size depend on where in a step the
  // contact starts and ends: the worst case over the phase of first touch is O(dt).
  const double tc = thesis_contact_time(0.5 * particle_mass());
  std::vector<double> dts{4e-6, 2e-6, 1e-6, 0.5e-6, 0.25e-6};
  std::vector<double> worst;
  for (double dt : dts) {
    double w = 0;
    for (int k = 0; k < 8; ++k) {
      const double en = pair_restitution(Integrator::kEuler, dt, false, k / 8.0);
      EXPECT_LE(std::abs(en - 0.8), 0.5 * dt / tc) << "dt = " << dt << ", phase " << k << "/8";
      w = std::max(w, std::abs(en - 0.8));
    }
    worst.push_back(w);
  }
  // Least-squares slope of log(worst error) against log(dt): first order.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < dts.size(); ++k) {
    const double lx = std::log(dts[k]), ly = std::log(worst[k]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  const double n = static_cast<double>(dts.size());
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_NEAR(slope, 1.0, 0.25);
}

TEST(InvariantDemContact, VelocityVerletMatchesEulerForOneCollision) {
  // With the damping evaluated at the half-step velocity (LAMMPS nve/sphere), velocity Verlet's
  // half-step velocities follow symplectic Euler's exactly: same restitution to round-off.
  for (double dt : {1.9e-6, 1e-6}) {
    EXPECT_NEAR(pair_restitution(Integrator::kVelocityVerlet, dt), pair_restitution(Integrator::kEuler, dt), 1e-12);
  }
}

TEST(VerificationDemContact, HeadOnRestitutionVelocityVerlet) {
  const double tc = thesis_contact_time(0.5 * particle_mass());
  for (double dt : {1.9e-6, 1e-6, 0.25e-6}) {
    const double en = pair_restitution(Integrator::kVelocityVerlet, dt);
    EXPECT_LE(std::abs(en - 0.8), 0.5 * dt / tc) << "dt = " << dt;
  }
}

TEST(VerificationDemContact, ClippedAttractionRaisesRestitution) {
  // Without the attractive end-of-contact dashpot force the rebound is faster than en.
  const double free = pair_restitution(Integrator::kEuler, 0.125e-6, false);
  const double clipped = pair_restitution(Integrator::kEuler, 0.125e-6, true);
  EXPECT_GT(clipped, free);
  EXPECT_GT(clipped, 0.8);
  EXPECT_LT(clipped, 0.82);
}

TEST(VerificationDemContact, WallRestitution) {
  const double tc = thesis_contact_time(particle_mass());
  for (double dt : {1e-6, 0.25e-6}) {
    const DemSystem s = wall_impact(Integrator::kEuler, dt, 1.0, 0.0);
    EXPECT_LE(std::abs(s.particles().vz[0] - 0.8), 0.5 * dt / tc) << "dt = " << dt;
    EXPECT_EQ(s.particles().vx[0], 0.0);
  }
}

TEST(VerificationDemContact, CylinderWallRestitutionEqualsPlane) {
  DemOptions o = free_space(Integrator::kEuler, 0.25e-6);
  o.cylinder = CylinderWall{0.0, 0.0, 0.004};
  ParticleStore p;
  // Radial impact at 45 degrees in the x-y plane.
  const double r0 = 0.004 - kR - 2e-6, c = std::sqrt(0.5);
  p.add_sphere(r0 * c, r0 * c, 0, kD, kRho, c, c, 0);
  DemSystem s(o, p);
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    s.run(1);
    const bool now = s.particles().fx[0] != 0.0;
    if (now) touched = true;
    if (touched && !now) break;
  }
  const DemSystem plane = wall_impact(Integrator::kEuler, 0.25e-6, 1.0, 0.0);
  const double vr = -(s.particles().vx[0] * c + s.particles().vy[0] * c);
  EXPECT_NEAR(vr, plane.particles().vz[0], 2e-3);  // the curved wall shifts contact timing slightly
  EXPECT_NEAR(s.particles().vx[0], s.particles().vy[0], 1e-12);  // no tangential kick
}

TEST(VerificationDemContact, StickingWallImpactReversesTangentialVelocityByEt) {
  // v_n = 1 m/s, v_t = 0.05 m/s, w = 0, a contact that never slides (mu = 10): the tangential
  // oscillator has the normal contact time (kt choice), so the contact-point tangential velocity
  // after is -et * 0.05 exactly in the limit dt -> 0. (With the thesis mu = 0.1 the contact
  // slides while the normal force fades at the start and end: docs/dpm.md gives the numbers.)
  for (double dt : {1e-6, 1e-7}) {
    const DemSystem s = wall_impact(Integrator::kEuler, dt, 1.0, 0.05, 10.0);
    const auto& p = s.particles();
    const double vc = p.vx[0] - kR * p.wy[0];  // contact point at -R e_z
    EXPECT_NEAR(vc / (-0.6 * 0.05), 1.0, dt < 5e-7 ? 0.002 : 0.02) << "dt = " << dt;
  }
}

TEST(VerificationDemContact, SlidingWallImpactFollowsCoulomb) {
  // v_n = 1 m/s, v_t = 1 m/s: dv_t = mu (1 + en) v_n = 0.18 m/s, w' = (5/2) dv_t / R = 1800 rad/s.
  const DemSystem s = wall_impact(Integrator::kEuler, 0.1e-6, 1.0, 1.0);
  const auto& p = s.particles();
  const double en = p.vz[0];
  EXPECT_NEAR((1.0 - p.vx[0]) / (0.1 * (1.0 + en)), 1.0, 0.02);
  EXPECT_NEAR((1.0 - p.vx[0]) / 0.18, 1.0, 0.02);
  EXPECT_NEAR(p.wy[0] / 1800.0, 1.0, 0.02);  // friction at the bottom spins the sphere forward
}

TEST(VerificationDemContact, LammpsModeRestitutionFromGammaN) {
  // gamma_n = 11518 1/s per unit m_eff gives en = 0.8 between equal particles (shared bench).
  for (Integrator integ : {Integrator::kEuler, Integrator::kVelocityVerlet}) {
    DemOptions o = free_space(integ, 0.125e-6);
    o.contact.model = ContactModel::kLammpsHookeHistory;
    o.contact.gamma_n_1_s = 11518.0;
    ParticleStore p;
    p.add_sphere(-kR - 2e-6, 0, 0, kD, kRho, 0.5, 0, 0);
    p.add_sphere(kR + 2e-6, 0, 0, kD, kRho, -0.5, 0, 0);
    DemSystem s(o, p);
    ASSERT_TRUE(run_through_contact(s, 100000));
    EXPECT_NEAR(s.particles().vx[1] - s.particles().vx[0], 0.8, 0.01);
  }
}

TEST(VerificationDemContact, FreeFallIsExactForVelocityVerlet) {
  DemOptions o = free_space(Integrator::kVelocityVerlet, 1e-6);
  o.gravity_m_s2 = {0, 0, -9.81};
  ParticleStore p;
  p.add_sphere(0, 0, 0.004, kD, kRho, 0, 0, 0.3);
  DemSystem s(o, p);
  s.run(1000);
  const double t = s.time_s();
  EXPECT_NEAR(s.particles().z[0], 0.004 + 0.3 * t - 0.5 * 9.81 * t * t, 1e-15);
  EXPECT_NEAR(s.particles().vz[0], 0.3 - 9.81 * t, 1e-14);
}
