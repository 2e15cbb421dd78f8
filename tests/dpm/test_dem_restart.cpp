// DEM checkpoints: run(N); save; restore into a new system; run(M) must equal run(N + M)
// uninterrupted bit for bit, and a bad state must be refused with a clear message.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "dem_fixtures.hpp"
#include "ect/core/error.hpp"
#include "ect/sim/dpm/dem.hpp"

using namespace ect::sim::dpm;
using dem_test::bit_equal;
using dem_test::expect_same_state;
using dem_test::kD;

namespace {

enum class Scene { kBox, kBoxCylinder, kPeriodicZ };

// 1210 particles (11 x 11 columns of 10 touching layers) buckling into a packed bed with
// enduring, frictional (sticking) contacts. Cylinder scene: the columns inside a cylinder whose
// radius the outermost particle touches, the bed pushed sideways against it. Periodic scene: z
// periodic with the period of the 10 layers, so the top layer touches the bottom one across the
// boundary; walls on x and y. A thin skin makes the list rebuild within a few hundred steps.
ParticleStore scene_particles(Scene scene) {
  ParticleStore all = dem_test::jittered_stack(11, 11, 10, 1.04 * kD, 0.002, 7);
  if (scene != Scene::kBoxCylinder) return all;
  ParticleStore p;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (std::hypot(all.x[i] - 0.003, all.y[i] - 0.003) + all.radius[i] <= 0.0029)
      p.add_sphere(all.x[i], all.y[i], all.z[i], kD, dem_test::kRho, all.vx[i], all.vy[i], all.vz[i]);
  return p;
}

DemOptions scene_options(Scene scene, ContactModel model, Integrator integrator) {
  DemOptions o;
  o.contact.model = model;
  if (model == ContactModel::kLammpsHookeHistory) o.contact.gamma_n_1_s = 11518.0;
  o.integrator = integrator;
  o.dt_s = 1.9e-6;
  o.skin_m = 2e-6;
  o.box_lo_m = {0, 0, 0};
  o.box_hi_m = {0.006, 0.006, 0.02};
  if (scene == Scene::kPeriodicZ) {
    o.periodic = {false, false, true};
    o.box_hi_m[2] = 10 * kD * (1.0 + 1e-9);
    o.gravity_m_s2 = {3.0, 0.0, -9.81};
  }
  if (scene == Scene::kBoxCylinder) {
    const ParticleStore p = scene_particles(scene);
    double reach = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      reach = std::max(reach, std::hypot(p.x[i] - 0.003, p.y[i] - 0.003) + p.radius[i]);
    o.cylinder = CylinderWall{0.003, 0.003, reach * (1.0 + 1e-12)};
    o.gravity_m_s2 = {30.0, 0.0, -9.81};  // presses the bed against the cylinder
  }
  o.add_box_walls();
  o.threads = 1;
  return o;
}

// Other particles of the same count for the system that is restored into: smaller, lighter,
// at rest (restore replaces radius and mass too, and with them the cell grid).
ParticleStore other_particles(const ParticleStore& p) {
  ParticleStore q;
  for (std::size_t i = 0; i < p.size(); ++i) q.add_sphere(p.x[i], p.y[i], p.z[i], 0.8 * kD, 2500.0);
  return q;
}

// At the save point: particles touching the cylinder, or pairs touching across the periodic
// boundary (0 for the plain box).
long scene_contacts(Scene scene, const DemOptions& o, const ParticleStore& p) {
  long c = 0;
  if (scene == Scene::kBoxCylinder) {
    for (std::size_t i = 0; i < p.size(); ++i)
      if (o.cylinder->radius_m - std::hypot(p.x[i] - o.cylinder->cx_m, p.y[i] - o.cylinder->cy_m) < p.radius[i]) ++c;
  } else if (scene == Scene::kPeriodicZ) {
    const double L = o.box_hi_m[2] - o.box_lo_m[2];
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        double dz = p.z[j] - p.z[i];
        if (std::abs(dz) <= 0.5 * L) continue;  // not across the boundary
        dz -= dz > 0 ? L : -L;
        const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], rs = p.radius[i] + p.radius[j];
        if (dx * dx + dy * dy + dz * dz < rs * rs) ++c;
      }
  } else {
    c = 1;
  }
  return c;
}

const char* name(Scene s) {
  return s == Scene::kBox ? "box" : s == Scene::kBoxCylinder ? "box+cylinder" : "periodic z";
}

// Everything a test can see of two systems is equal, the saved states included.
void expect_same_system(const DemSystem& a, const DemSystem& b, const std::string& what) {
  expect_same_state(a.particles(), b.particles(), what);
  EXPECT_TRUE(bit_equal(a.particles().fx, b.particles().fx)) << what;
  EXPECT_TRUE(bit_equal(a.particles().tz, b.particles().tz)) << what;
  EXPECT_EQ(a.time_s(), b.time_s()) << what;
  EXPECT_EQ(a.step_count(), b.step_count()) << what;
  EXPECT_EQ(a.list_rebuilds(), b.list_rebuilds()) << what;
  EXPECT_EQ(a.contact_count(), b.contact_count()) << what;
  EXPECT_EQ(a.elastic_energy(), b.elastic_energy()) << what;
  EXPECT_TRUE(a.save_state() == b.save_state()) << what << ": saved states differ";
}

// Uninterrupted run(n + m) against run(n); save; restore into a system built from other particles
// of the same count with `restored_threads`; run(m).
void check_restart(Scene scene, ContactModel model, Integrator integ, long n, long m, int restored_threads) {
  const std::string what = std::string(name(scene)) + " " + to_string(model) + " " + to_string(integ) +
                           ", restored on " + std::to_string(restored_threads) + " threads";
  const DemOptions o = scene_options(scene, model, integ);
  // A constant external force on a few particles (kept in the state; no hook).
  auto push = [](DemSystem& s) {
    for (std::size_t i = 0; i < s.particles().size(); i += 97) s.external_force().fx[i] = 1e-7;
  };
  DemSystem whole(o, scene_particles(scene));
  push(whole);
  const DemSummary sw1 = whole.run(n);
  const DemSummary sw2 = whole.run(m);

  DemSystem first(o, scene_particles(scene));
  push(first);
  first.run(n);
  const std::vector<std::uint8_t> state = first.save_state();

  DemOptions o2 = o;
  o2.threads = restored_threads;
  DemSystem second(o2, other_particles(scene_particles(scene)));
  ASSERT_EQ(second.particles().size(), first.particles().size()) << what;
  second.restore_state(state);
  expect_same_system(first, second, what + ", just restored");
  const DemSummary s2 = second.run(m);
  expect_same_system(whole, second, what);
  EXPECT_GT(sw1.contacts, 100) << what;  // saved in the middle of enduring contacts
  EXPECT_GT(sw1.list_rebuilds, 0) << what;  // the saved build positions are not the initial ones
  EXPECT_GT(sw2.list_rebuilds, 0) << what;  // and the schedule after the restart matters
  EXPECT_GT(scene_contacts(scene, o, first.particles()), 0) << what << ": no contact of the kind under test";
  EXPECT_EQ(s2.list_rebuilds, sw2.list_rebuilds) << what;
  EXPECT_EQ(s2.contact_events, sw2.contact_events) << what;
  EXPECT_EQ(s2.max_overlap_m, sw2.max_overlap_m) << what;
  EXPECT_EQ(s2.kinetic_energy_j, sw2.kinetic_energy_j) << what;

  // Control: restarting from the particle state alone (no contact history, no counters) is not
  // the same run, so the comparison above does see the history.
  DemOptions loose = o;
  loose.initial_overlap_tolerance = 0.05;  // the bed overlaps (validation only)
  ParticleStore p = first.particles();
  DemSystem naive(loose, p);
  naive.run(m);
  EXPECT_FALSE(bit_equal(naive.particles().vx, whole.particles().vx)) << what << ": history made no difference";
}

}  // namespace

TEST(InvariantDemRestart, BoxWallsAllModelsAndIntegrators) {
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory})
    for (Integrator integ : {Integrator::kEuler, Integrator::kVelocityVerlet})
      check_restart(Scene::kBox, model, integ, 400, 300, 2);
}

TEST(InvariantDemRestart, CylinderAndPlanes) {
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory})
    for (Integrator integ : {Integrator::kEuler, Integrator::kVelocityVerlet})
      check_restart(Scene::kBoxCylinder, model, integ, 400, 300, 1);
}

TEST(InvariantDemRestart, PeriodicAxis) {
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory})
    for (Integrator integ : {Integrator::kEuler, Integrator::kVelocityVerlet})
      check_restart(Scene::kPeriodicZ, model, integ, 400, 300, 2);
}

TEST(InvariantDemRestart, SaveAtStepZeroAndRepeatedRestarts) {
  // A restart at step 0 (VV forces not evaluated yet) and a chain of restarts every 50 steps.
  const DemOptions o = scene_options(Scene::kBox, ContactModel::kThesis, Integrator::kVelocityVerlet);
  DemSystem whole(o, scene_particles(Scene::kBox));
  whole.run(200);
  DemSystem chain(o, scene_particles(Scene::kBox));
  for (int k = 0; k < 4; ++k) {
    const std::vector<std::uint8_t> st = chain.save_state();
    DemSystem next(o, other_particles(scene_particles(Scene::kBox)));
    next.restore_state(st);
    next.run(50);
    chain = std::move(next);
  }
  expect_same_system(whole, chain, "chain of restarts");
}

TEST(InvariantDemRestart, EulerSavedWithARebuildPending) {
  // Symplectic Euler decides at the end of a step that the list must be rebuilt and rebuilds at
  // the start of the next: a state saved in between must carry that decision.
  for (ContactModel model : {ContactModel::kThesis, ContactModel::kLammpsHookeHistory}) {
    const DemOptions o = scene_options(Scene::kBox, model, Integrator::kEuler);
    DemSystem a(o, scene_particles(Scene::kBox));
    std::vector<std::uint8_t> pending;
    for (int k = 0; k < 2000 && pending.empty(); ++k) {
      const long r0 = a.list_rebuilds();
      std::vector<std::uint8_t> st = a.save_state();
      a.run(1);
      if (a.list_rebuilds() > r0 && a.step_count() > 1) pending = std::move(st);
    }
    ASSERT_FALSE(pending.empty()) << "no rebuild in 2000 steps";
    DemSystem b(o, other_particles(scene_particles(Scene::kBox)));
    b.restore_state(pending);
    const long r0 = b.list_rebuilds();
    b.run(1);
    EXPECT_EQ(b.list_rebuilds(), r0 + 1) << to_string(model);  // the pending rebuild happened
    a.run(100);
    b.run(100);
    DemSystem c(o, other_particles(scene_particles(Scene::kBox)));
    c.restore_state(pending);
    c.run(101);
    expect_same_system(a, b, to_string(model) + " one step then 100");
    expect_same_system(a, c, to_string(model) + " 101 steps");
  }
}

namespace {
std::string restore_message(DemSystem& s, const std::vector<std::uint8_t>& bytes) {
  try {
    s.restore_state(bytes);
  } catch (const ect::DataError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(BadInputDemRestart, RefusesBadStatesAndLeavesTheSystemUnchanged) {
  const DemOptions o = scene_options(Scene::kBox, ContactModel::kLammpsHookeHistory, Integrator::kVelocityVerlet);
  DemSystem src(o, scene_particles(Scene::kBox));
  src.run(100);
  const std::vector<std::uint8_t> good = src.save_state();
  DemSystem dst(o, other_particles(scene_particles(Scene::kBox)));
  dst.run(20);
  const std::vector<std::uint8_t> before = dst.save_state();

  auto contains = [](const std::string& m, const std::string& part) {
    return m.find(part) != std::string::npos;
  };
  {
    std::vector<std::uint8_t> b = good;
    b.resize(b.size() - 1);
    const std::string m = restore_message(dst, b);
    EXPECT_TRUE(contains(m, "truncated")) << m;
  }
  {
    std::vector<std::uint8_t> b(good.begin(), good.begin() + 12);
    const std::string m = restore_message(dst, b);
    EXPECT_TRUE(contains(m, "not a DEM state")) << m;
  }
  {
    EXPECT_TRUE(contains(restore_message(dst, {}), "not a DEM state"));
  }
  {
    std::vector<std::uint8_t> b = good;
    b[b.size() / 2] ^= 0x10;
    const std::string m = restore_message(dst, b);
    EXPECT_TRUE(contains(m, "checksum")) << m;
  }
  {
    std::vector<std::uint8_t> b = good;
    b[8] = static_cast<std::uint8_t>(DemSystem::kStateVersion + 1);  // version field
    const std::string m = restore_message(dst, b);
    EXPECT_TRUE(contains(m, "version")) << m;
  }
  {
    ParticleStore fewer = scene_particles(Scene::kBox);
    for (auto* v : {&fewer.x, &fewer.y, &fewer.z, &fewer.vx, &fewer.vy, &fewer.vz, &fewer.wx, &fewer.wy, &fewer.wz,
                    &fewer.radius, &fewer.mass, &fewer.fx, &fewer.fy, &fewer.fz, &fewer.tx, &fewer.ty, &fewer.tz})
      v->pop_back();
    fewer.id.pop_back();
    DemSystem other(o, fewer);
    const std::string m = restore_message(other, good);
    EXPECT_TRUE(contains(m, "1210 particles")) << m;
    EXPECT_TRUE(contains(m, "1209")) << m;
  }
  {
    DemOptions d = o;
    d.dt_s = 1.8e-6;
    DemSystem other(d, other_particles(scene_particles(Scene::kBox)));
    const std::string m = restore_message(other, good);
    EXPECT_TRUE(contains(m, "other options")) << m;
    EXPECT_TRUE(contains(m, "dt_s")) << m;
  }
  {
    DemOptions d = o;
    d.contact.model = ContactModel::kThesis;
    DemSystem other(d, other_particles(scene_particles(Scene::kBox)));
    const std::string m = restore_message(other, good);
    EXPECT_TRUE(contains(m, "contact.model")) << m;
  }
  {
    DemOptions d = o;
    d.planes.pop_back();
    DemSystem other(d, other_particles(scene_particles(Scene::kBox)));
    const std::string m = restore_message(other, good);
    EXPECT_TRUE(contains(m, "planes.size()")) << m;
  }
  // Nothing above changed the target system.
  EXPECT_TRUE(dst.save_state() == before);
  // And the good state still restores.
  EXPECT_EQ(restore_message(dst, good), "");
  EXPECT_TRUE(dst.save_state() == good);
}
