#pragma once
// Soft-sphere discrete element model: the particle half of the DPM (thesis section 2.2.1,
// eq. 2.4-2.6 and 2.11-2.27). FP64 structure-of-arrays state, linked cells + half Verlet list
// with skin, tangential history carried across list rebuilds, analytic plane and cylinder walls.
//
// Conventions (docs/dpm.md): for a contact of particle a with b (another particle or a wall)
//   n_ab  = (r_b - r_a) / |r_b - r_a|  (from a to b; the thesis's eq. 2.11 prints r_a - r_b,
//           which contradicts its own eq. 2.17 and the repulsive sign of eq. 2.18),
//   delta_n = R_a + R_b - |r_b - r_a|                                              (eq. 2.19)
//   v_ab  = v_a - v_b + (R_a w_a + R_b w_b) x n_ab       (relative velocity of the contact point)
//   v_ab,n = (v_ab . n_ab) n_ab,  v_ab,t = v_ab - v_ab,n                    (eq. 2.20, 2.23)
//   walls: b has infinite mass, R_b = 0, v_b = 0, so m_ab = m_a.
//
// ContactModel::kThesis (Van der Hoef et al. 2006 as in the thesis):
//   F_n = -kn delta_n n_ab - eta_n v_ab,n,  eta_n = -2 ln(en) sqrt(m_ab kn) / sqrt(pi^2 + ln^2 en)
//                                                                              (eq. 2.18, 2.21)
//   m_ab = (1/m_a + 1/m_b)^-1                                                         (eq. 2.15)
//   trial F_t = -kt delta_t - eta_t v_ab,t, eta_t = -2 ln(et) sqrt(2/7 m_ab kt)/sqrt(pi^2+ln^2 et)
//                                                                              (eq. 2.22, 2.24)
//   kt = 2/7 kn (pi^2 + ln^2 et) / (pi^2 + ln^2 en): equal normal and tangential contact times
//        (the thesis does not print kt; this is the choice that makes et the tangential
//        restitution of a sticking contact).
//   Coulomb: if |F_t| > mu |F_n|:  F_t <- mu |F_n| F_t / |F_t|,  delta_t = -F_t / kt  (eq. 2.25)
//        with |F_n| the magnitude of the total normal force (eq. 2.22 as printed; the small
//        attractive dashpot force at the end of a contact keeps a sticking contact sticking).
//   History: delta_t <- H delta_t + v_ab,t dt, H the rotation taking the previous n_ab into the
//        current one (Rodrigues, eq. 2.26 with its two misprinted entries corrected).
//   Torque on a: T_a = R_a n_ab x F_t (eq. 2.17); on b: R_b n_ab x F_t (same sense).
// ContactModel::kLammpsHookeHistory (LAMMPS pair gran/hooke/history + fix wall/gran):
//   damping per unit effective mass: F_n = -(kn delta_n + m_ab gamma_n v_n) n_ab,
//   F_t = -(kt s + m_ab gamma_t v_ab,t), shear s += v_ab,t dt then projected onto the tangent
//   plane; at the Coulomb limit mu |F_n| (absolute value of the total normal force) the force
//   is scaled and s rescaled to match it. kt defaults to 2/7 kn, gamma_t to gamma_n / 2.
// limit_normal_force (both models) clips the attractive end-of-contact dashpot force to zero.
//
// Integrators: kEuler = thesis eq. 2.27 (symplectic Euler: v += dt F/m, x += dt v_new,
//   w += dt T/I); kVelocityVerlet = LAMMPS nve/sphere (half kick, drift, forces, half kick).
//   I = 2/5 m R^2 (eq. 2.6).
//
// Periodic axes (DemOptions::periodic): a centre that leaves [lo, hi) after a move re-enters at
// the other side (x -= L or x += L), and every pair displacement r_b - r_a, in the list build,
// the forces and the overlap checks, is the minimum image (d -= L if d > L/2, d += L if
// d < -L/2). History belongs to the pair (i, j), not to an image, and the minimum-image normal
// is continuous across a wrap, so tangential history is carried across the boundary unchanged.
// Requires L >= 2 (2 R_max + skin) on a periodic axis, so one image at most is within reach.
// Planes with a normal component along a periodic axis, and the cylinder when x or y is
// periodic, are refused; add_box_walls() adds the faces of the walled axes only.
//
// Determinism: pair forces go into a per-pair array; each particle then gathers its pairs in a
// fixed order (pairs with higher-index partners, then lower-index partners, then walls, gravity,
// external force). Results are bit-identical for any thread count, and (because non-touching
// list entries add exact zeros and history is reset the moment a contact ends) also for any skin,
// as long as particles keep their index.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ect/core/enum_names.hpp"

namespace ect::sim::dpm {

enum class ContactModel { kThesis, kLammpsHookeHistory };
inline constexpr std::array<std::pair<ContactModel, std::string_view>, 2> kContactModelNames{{
    {ContactModel::kThesis, "thesis"},
    {ContactModel::kLammpsHookeHistory, "lammps-hooke-history"},
}};
inline std::string to_string(ContactModel m) { return enum_to_string(kContactModelNames, m); }
inline ContactModel contact_model_from_string(std::string_view s) {
  return enum_from_string(kContactModelNames, s, "contact");
}

enum class Integrator { kEuler, kVelocityVerlet };
inline constexpr std::array<std::pair<Integrator, std::string_view>, 2> kIntegratorNames{{
    {Integrator::kEuler, "euler"},
    {Integrator::kVelocityVerlet, "velocity-verlet"},
}};
inline std::string to_string(Integrator m) { return enum_to_string(kIntegratorNames, m); }
inline Integrator integrator_from_string(std::string_view s) {
  return enum_from_string(kIntegratorNames, s, "integrator");
}

// Particle state, one array per component (SoA, FP64, SI units).
struct ParticleStore {
  std::vector<double> x, y, z;     // centre [m]
  std::vector<double> vx, vy, vz;  // velocity [m/s]
  std::vector<double> wx, wy, wz;  // angular velocity [rad/s]
  std::vector<double> radius;      // [m]
  std::vector<double> mass;        // [kg]
  std::vector<double> fx, fy, fz;  // total force of the last evaluation [N]
  std::vector<double> tx, ty, tz;  // total torque of the last evaluation [N m]
  std::vector<std::int64_t> id;    // user label (kept with the particle; error messages use it)

  std::size_t size() const { return x.size(); }
  // Appends a sphere of diameter d_m and density rho_kg_m3 at rest (velocity optional).
  void add_sphere(double px, double py, double pz, double d_m, double rho_kg_m3, double pvx = 0.0,
                  double pvy = 0.0, double pvz = 0.0, std::int64_t label = -1);
};

// Infinite plane through `point`; `normal` points into the domain (normalised by the model).
struct PlaneWall {
  std::array<double, 3> point{0, 0, 0};
  std::array<double, 3> normal{0, 0, 1};
};

// Cylinder with axis parallel to z through (cx, cy); particles live inside.
struct CylinderWall {
  double cx_m = 0, cy_m = 0, radius_m = 0;
};

struct ContactOptions {
  ContactModel model = ContactModel::kThesis;
  double kn_n_m = 200.0;  // normal spring stiffness [N/m] (both models)
  double mu = 0.1;        // Coulomb friction coefficient (both models, walls too)
  // kThesis (Table 4.1 values):
  double en = 0.8;  // normal restitution, 0 < en <= 1
  double et = 0.6;  // tangential restitution of a sticking contact, 0 < et <= 1
  // kLammpsHookeHistory:
  double kt_n_m = 0.0;        // tangential stiffness [N/m]; <= 0 means 2/7 kn
  double gamma_n_1_s = 0.0;   // normal damping per unit effective mass [1/s]
  double gamma_t_1_s = -1.0;  // tangential damping per unit effective mass [1/s]; < 0 means gamma_n / 2
  bool limit_normal_force = false;  // clip attractive normal force at the end of a contact
};

struct DemOptions {
  ContactOptions contact;
  Integrator integrator = Integrator::kEuler;
  double dt_s = 1e-6;        // collision time step (thesis dt_coll)
  double skin_m = 1e-4;      // Verlet skin; the list is rebuilt when a particle moved > skin/2
  std::array<double, 3> gravity_m_s2{0.0, 0.0, -9.81};
  std::array<double, 3> box_lo_m{0, 0, 0};      // neighbour-search box; centres must stay inside
  std::array<double, 3> box_hi_m{0.025, 0.025, 0.1};
  std::array<bool, 3> periodic{false, false, false};  // per axis x, y, z: periodic instead of walled
  std::vector<PlaneWall> planes;
  std::optional<CylinderWall> cylinder;
  int threads = 0;                      // OpenMP threads; 0 = the OpenMP default
  double max_dt_over_contact_time = 0.1;  // dt_s must not exceed this fraction of the shortest t_c
  double initial_overlap_tolerance = 0.0;  // allowed initial overlap / smaller diameter

  // The faces of the box on the non-periodic axes as frictional plane walls (six if none is periodic).
  void add_box_walls();
  // Checks the options alone (message names the field, value and constraint).
  void validate() const;
  // Checks options and particles together: finite state, inside the box and walls, no initial
  // overlaps beyond the tolerance (minimum image on periodic axes), dt against the shortest
  // contact time, and L >= 2 (2 R_max + skin_m) on every periodic axis.
  void validate(const ParticleStore& particles) const;
};

// Derived contact parameters (for documentation, tests and validation).
struct ContactDerived {
  double kt_n_m = 0;                  // tangential stiffness
  double eta_n_factor = 0;            // thesis: eta_n = factor * sqrt(m_ab kn)
  double eta_t_factor = 0;            // thesis: eta_t = factor * sqrt(2/7 m_ab kt)
  double gamma_t_1_s = 0;             // LAMMPS tangential damping per unit mass
};
ContactDerived derive_contact(const ContactOptions& contact);
// Duration of a normal contact with reduced mass m_ab [s] (undamped spring with the model's
// dashpot); throws OptionError if the contact is overdamped.
double contact_time(const ContactOptions& contact, double m_ab_kg);

struct DemSummary {
  long steps = 0;
  double wall_seconds = 0;
  double particle_steps_per_s = 0;
  long list_rebuilds = 0;
  double max_overlap_m = 0;         // largest pair or wall overlap during the run
  double max_overlap_fraction = 0;  // the same / smallest particle diameter
  double kinetic_energy_j = 0;      // translational, at the end
  double rotational_energy_j = 0;   // at the end
  long contacts = 0;                // touching particle pairs at the end (walls not counted)
  long list_pairs = 0;              // pairs in the Verlet list at the end
  long contact_events = 0;          // particle pairs that came into contact during the run
};

// External per-particle force (drag coupling): called at every force evaluation with the time
// and state of that evaluation; writes fx, fy, fz [N] (sized to the particle count, and kept
// between calls, so a constant force may also be set once through external_force()).
struct ExternalForce {
  std::vector<double> fx, fy, fz;
};
using ExternalForceHook = std::function<void(double time_s, const ParticleStore& state, ExternalForce& out)>;

struct ContactKernel;  // contact parameters fixed for a run (implementation detail)

class DemSystem {
 public:
  DemSystem(DemOptions options, ParticleStore particles);

  // Advances `steps` collision steps.
  DemSummary run(long steps);

  void set_external_force_hook(ExternalForceHook hook) { hook_ = std::move(hook); }
  ExternalForce& external_force() { return external_; }

  const ParticleStore& particles() const { return p_; }
  const DemOptions& options() const { return options_; }
  double time_s() const { return time_s_; }
  long step_count() const { return steps_; }
  long list_rebuilds() const { return rebuilds_; }
  double kinetic_energy() const;     // translational [J]
  double rotational_energy() const;  // [J]
  long contact_count() const;        // touching particle pairs now
  double elastic_energy() const;     // normal springs of pair and wall contacts, sum kn delta^2 / 2 [J]
  double max_z() const;              // highest particle centre [m]

  // Checkpoint of the whole dynamic state, for bit-identical restarts:
  //   run(N); bytes = save_state();  DemSystem t(same options, any particles of the same count);
  //   t.restore_state(bytes); t.run(M)   gives the same bits as run(N + M) uninterrupted,
  // for any thread count on either side (DemOptions::threads is the one field that may differ).
  // The state holds the particles (radius, mass and id included, and the forces/torques of the
  // last evaluation that velocity Verlet reuses), the external force arrays, time and step,
  // rebuild and contact-event counters, the rebuild-pending and forces-valid flags, the positions
  // of the last list build (restore rebuilds the Verlet list from them, so the rebuild schedule
  // and the list are those of the uninterrupted run), the tangential history (and previous
  // normal) of every listed pair with non-zero history keyed by the pair (i, j), and the wall
  // histories of the particles touching a wall. The hook is not state: set it again.
  // Format (little-endian; docs/dpm.md section 2.6): magic "ECTDEMST", version, byte-order mark,
  // payload size, payload, FNV-1a 64 checksum of everything before it.
  static constexpr std::uint32_t kStateVersion = 1;
  std::vector<std::uint8_t> save_state() const;
  // Throws DataError, leaving this system unchanged, if the bytes are truncated or corrupt
  // (size or checksum), of another format version, of another particle count, or saved with
  // other options (the message names the first differing field).
  void restore_state(const std::vector<std::uint8_t>& bytes);

 private:
  // Inverse masses and inertias, and the cell grid (depends on R_max), from p_.
  void setup_particles();
  void build_list();
  void pair_forces(bool update_history);
  void gather_particle(const ContactKernel& K, std::size_t i, bool update_history, double& fx, double& fy,
                       double& fz, double& tx, double& ty, double& tz, double& wall_overlap);
  void evaluate_forces(bool update_history);  // VV: fills p_.f/t
  void step_euler();
  bool step_velocity_verlet(bool drifted, bool moved, bool fuse_next);
  bool vv_kick_drift(std::size_t i, double fx, double fy, double fz, double tx, double ty, double tz);
  // Wraps particle i into [lo, hi) on the periodic axes and returns its squared displacement
  // since the last list build (minimum image).
  double wrap_and_displacement2(std::size_t i);
  // r_j - r_i with the minimum image on periodic axes.
  void separation(std::size_t i, std::size_t j, double& rx, double& ry, double& rz) const;
  int threads() const;

  DemOptions options_;
  ParticleStore p_;
  ContactDerived derived_;
  ExternalForce external_;
  ExternalForceHook hook_;
  std::vector<double> inv_mass_, inv_inertia_;
  std::vector<std::array<double, 3>> plane_normals_;

  // Cells (bins) for the list build.
  std::array<int, 3> ncell_{1, 1, 1};
  std::array<double, 3> cell_width_{1, 1, 1};
  std::array<double, 3> box_len_{1, 1, 1};  // box_hi - box_lo [m]

  // Half Verlet list in CSR form: pairs (i, j), i < j, rows sorted by j.
  std::vector<std::int64_t> row_start_;
  std::vector<std::int32_t> pair_i_, pair_j_;
  // Transpose: slots q in [col_start_[j], col_start_[j + 1]) are the pairs (i, j) of particle j
  // in ascending pair index; col_slot_[k] is pair k's slot.
  std::vector<std::int64_t> col_start_;
  std::vector<std::int64_t> col_slot_;
  // Per-pair history (tangential displacement / shear and, thesis model, the previous normal).
  std::vector<double> hist_x_, hist_y_, hist_z_, n0_x_, n0_y_, n0_z_;
  // The pair pass walks the rows: it sums each particle's pairs with higher-index partners into
  // row_sum_ (6 per particle: force, then c = n_ab x F_t; torque on i is R_i c, on j R_j c) and
  // writes each touching pair's record (force on i, c) into its transpose slot, kPairStride
  // doubles (one cache line) each, so the gather of the lower-index partners reads them in order.
  // Records are written and read for touching pairs only (flags ctouch_, by slot).
  static constexpr std::size_t kPairStride = 8;
  std::vector<double> crec_;
  std::vector<double> row_sum_;
  std::vector<std::uint8_t> ptouch_;  // per pair: touching at the last evaluation
  std::vector<std::uint8_t> ctouch_;  // per transpose slot: the same (record valid)
  std::vector<std::uint8_t> phist_;   // per pair: history may be non-zero (cleared when zeroed)
  std::vector<double> pair_overlap_;  // per-pair overlap of the last evaluation (0 if apart)
  // Per-wall, per-particle history: [wall][3 * i + k] (and the previous normal for the cylinder).
  std::vector<std::vector<double>> wall_hist_;
  std::vector<double> cyl_n0_;
  std::vector<std::uint32_t> wall_touch_;  // per particle: bit w set while wall w's history is non-zero
  std::vector<double> x_build_, y_build_, z_build_;

  double time_s_ = 0;
  long steps_ = 0;
  long rebuilds_ = 0;
  long contact_events_ = 0;
  bool forces_valid_ = false;
  bool rebuild_pending_ = false;  // euler: a particle moved more than skin/2 in the last step
  double step_max_overlap_ = 0, step_max_wall_overlap_ = 0;  // of the last force evaluation
  bool parallel_ = true;  // false for small systems, where thread start-up costs more than it saves
  double run_max_overlap_ = 0;
};

}  // namespace ect::sim::dpm
