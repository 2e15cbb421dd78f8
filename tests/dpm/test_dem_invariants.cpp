// Determinism, list invariance, energy conservation and input validation of the DEM.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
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

// A small packed bed: 1210 particles (11 x 11 columns of 10) buckling in a 6 mm box with
// frictional walls, plus random velocities so that the list is rebuilt often.
DemOptions small_box(ContactModel model, Integrator integrator) {
  DemOptions o;
  o.contact.model = model;
  if (model == ContactModel::kLammpsHookeHistory) o.contact.gamma_n_1_s = 11518.0;
  o.integrator = integrator;
  o.dt_s = 1.9e-6;
  o.skin_m = 1e-4;
  o.box_lo_m = {0, 0, 0};
  o.box_hi_m = {0.006, 0.006, 0.02};
  o.add_box_walls();
  return o;
}

ParticleStore small_bed() { return dem_test::jittered_stack(11, 11, 10, 1.04 * kD, 0.002, 7); }


}  // namespace

TEST(InvariantDem, ThreadCountDoesNotChangeOneBit) {
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory})
    for (Integrator integ : {Integrator::kEuler, Integrator::kVelocityVerlet}) {
      DemOptions o1 = small_box(model, integ);
      o1.threads = 1;
      DemOptions o3 = o1;
      o3.threads = 3;  // a different split of every loop (more threads than this machine's cores)
      DemSystem a(o1, small_bed()), b(o3, small_bed());
      const DemSummary sa = a.run(300), sb = b.run(300);
      ASSERT_GT(sa.contacts, 500);  // the bed is in enduring contact
      expect_same_state(a.particles(), b.particles(), to_string(model) + " " + to_string(integ));
      EXPECT_EQ(sa.list_rebuilds, sb.list_rebuilds);
      EXPECT_EQ(sa.max_overlap_m, sb.max_overlap_m);
      EXPECT_EQ(sa.kinetic_energy_j, sb.kinetic_energy_j);
    }
}

TEST(InvariantDem, SkinDoesNotChangeOneBit) {
  // Non-touching list entries contribute exact zeros and history is reset the moment a contact
  // opens, so a different skin (different rebuild times and list contents) gives the same bits
  // as long as the particle order is unchanged. History of enduring contacts must survive the
  // rebuilds for this to hold.
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory}) {
    DemOptions thin = small_box(model, Integrator::kVelocityVerlet);
    thin.skin_m = 0.001e-3;
    thin.threads = 1;
    DemOptions thick = thin;
    thick.skin_m = 0.2e-3;
    DemSystem a(thin, small_bed()), b(thick, small_bed());
    const DemSummary sa = a.run(1000), sb = b.run(1000);
    EXPECT_GT(sa.list_rebuilds, 10);
    EXPECT_GT(sa.list_rebuilds, 5 * sb.list_rebuilds);
    EXPECT_GT(sa.contacts, 500);
    expect_same_state(a.particles(), b.particles(), to_string(model));
  }
}

TEST(InvariantDem, ExternalForceHookActsLikeGravity) {
  DemOptions with_g = small_box(ContactModel::kThesis, Integrator::kEuler);
  with_g.threads = 1;
  DemOptions hooked = with_g;
  hooked.gravity_m_s2 = {0, 0, 0};
  DemSystem a(with_g, small_bed()), b(hooked, small_bed());
  b.set_external_force_hook([](double, const ParticleStore& p, ExternalForce& f) {
    for (std::size_t i = 0; i < p.size(); ++i) f.fz[i] = p.mass[i] * -9.81;
  });
  a.run(500);
  b.run(500);
  expect_same_state(a.particles(), b.particles(), "hook");
}

namespace {
// Worst relative change of kinetic + spring energy over 2 ms of an elastic, frictionless gas.
double elastic_gas_energy_error(double dt, long& events) {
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
  o.add_box_walls();
  o.threads = 1;
  DemSystem s(o, dem_test::jittered_lattice(200, 0.005, 1.2 * kD, 1.0, 11));
  const double e0 = s.kinetic_energy() + s.elastic_energy();
  const long block = static_cast<long>(std::lround(2e-3 / dt / 50));
  double worst = 0;
  events = 0;
  for (int b = 0; b < 50; ++b) {
    events += s.run(block).contact_events;
    worst = std::max(worst, std::abs((s.kinetic_energy() + s.elastic_energy()) / e0 - 1.0));
  }
  EXPECT_EQ(s.rotational_energy(), 0.0);  // no friction: no spin
  return worst;
}
}  // namespace

TEST(VerificationDem, EnergyConservedWithoutDampingAndFriction) {
  // en = 1, et = 1, mu = 0, no gravity, 200 particles at 1 m/s in a walled box: kinetic plus
  // spring energy is conserved through more than a thousand collisions, with the O(dt^2) error
  // of velocity Verlet (the conservative force is continuous in the overlap).
  long events_coarse = 0, events_fine = 0;
  const double coarse = elastic_gas_energy_error(1e-7, events_coarse);
  const double fine = elastic_gas_energy_error(5e-8, events_fine);
  EXPECT_GT(events_fine, 1000);
  EXPECT_LT(fine, 1e-6);
  EXPECT_GT(coarse / fine, 2.5);  // second order (4 in the limit)
}

TEST(BadInputDem, MessagesNameTheField) {
  const DemOptions good = small_box(ContactModel::kThesis, Integrator::kEuler);
  const ParticleStore bed = small_bed();
  EXPECT_EQ(message_of(good, bed), "");
  {
    DemOptions o = good;
    o.dt_s = 1e-5;  // > 0.1 t_c = 3.9e-6 s
    EXPECT_NE(message_of(o, bed).find("dt_s"), std::string::npos) << message_of(o, bed);
  }
  {
    DemOptions o = good;
    o.contact.en = 1.2;
    EXPECT_NE(message_of(o, bed).find("contact.en"), std::string::npos);
  }
  {
    DemOptions o = good;
    o.skin_m = -1e-4;
    EXPECT_NE(message_of(o, bed).find("skin_m"), std::string::npos);
  }
  {
    DemOptions o = good;
    o.contact.model = ContactModel::kLammpsHookeHistory;
    o.contact.gamma_n_1_s = 1e7;  // overdamped
    EXPECT_NE(message_of(o, bed).find("gamma_n_1_s"), std::string::npos);
  }
  {
    ParticleStore p = bed;
    p.x[5] = p.x[4] + 0.5 * kD;  // deep overlap
    p.y[5] = p.y[4];
    p.z[5] = p.z[4];
    const std::string m = message_of(good, p);
    EXPECT_NE(m.find("overlap"), std::string::npos) << m;
    EXPECT_NE(m.find("id 5"), std::string::npos) << m;
  }
  {
    ParticleStore p = bed;
    p.z[3] = 0.03;  // above the box
    EXPECT_NE(message_of(good, p).find("inside the box"), std::string::npos);
  }
  {
    ParticleStore p = bed;
    p.vy[2] = std::nan("");
    const std::string m = message_of(good, p);
    EXPECT_NE(m.find("vy"), std::string::npos) << m;
  }
  {
    ParticleStore p = bed;
    p.z[0] = 0.5 * kR;  // through the floor
    EXPECT_NE(message_of(good, p).find("planes[4]"), std::string::npos) << message_of(good, p);
  }
  {
    ParticleStore p = bed;
    p.radius[1] = -1;
    EXPECT_NE(message_of(good, p).find("radius"), std::string::npos);
  }
}
