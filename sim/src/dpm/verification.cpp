#include "ect/sim/dpm/verification.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {

namespace {

constexpr double kD = 0.5e-3, kR = 0.25e-3, kRho = 925.0, kG = 9.81, kCell = 1.25e-3;

double sphere_volume(double d) { return std::numbers::pi / 6.0 * d * d * d; }

// Free space without gravity for single contacts.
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

// Steps until a contact that has started is over (force back to zero).
void run_through_contact(DemSystem& s) {
  bool touched = false;
  for (long k = 0; k < 1000000; ++k) {
    s.run(1);
    const auto& p = s.particles();
    const bool now = p.fx[0] != 0.0 || p.fy[0] != 0.0 || p.fz[0] != 0.0;
    if (now) touched = true;
    if (touched && !now) return;
  }
  throw Error("verification: the contact did not end within 1e6 steps");
}

// Box periodic in x and y (no side walls), inflow at the bottom, outlet at the top.
DpmOptions periodic_column(int nx, int ny, int nz, double pressure_bar, double superficial_m_s, double dt_coll_s,
                           int threads) {
  DpmOptions o;
  const std::array<double, 3> hi{nx * kCell, ny * kCell, nz * kCell};
  o.dem.dt_s = dt_coll_s;
  o.dem.box_lo_m = {0, 0, 0};
  o.dem.box_hi_m = hi;
  o.dem.periodic = {true, true, false};
  o.dem.skin_m = 0.1 * kD;
  o.dem.threads = threads;
  o.dem.add_box_walls();
  o.gas.cells = {nx, ny, nz};
  o.gas.lo_m = {0, 0, 0};
  o.gas.hi_m = hi;
  o.gas.lower = {GasBoundary::kPeriodic, GasBoundary::kPeriodic, GasBoundary::kInflow};
  o.gas.upper = {GasBoundary::kPeriodic, GasBoundary::kPeriodic, GasBoundary::kPressure};
  o.gas.density_kg_m3 = nitrogen_density(pressure_bar);
  o.gas.viscosity_pa_s = kNitrogenViscosity;
  o.gas.dt_s = 1e-4;
  o.gas.inflow_superficial_m_s = superficial_m_s;
  return o;
}

// A loose stack of `layers` staggered layers with small deterministic velocities, so that the
// columns of a cubic stack do not stand on each other (a metastable state the gas cannot lift).
ParticleStore loose_stack(const DpmOptions& o, int layers) {
  ParticleStore p;
  const double w = o.dem.box_hi_m[0], dep = o.dem.box_hi_m[1], a = 1.02 * kD;
  const int ix = static_cast<int>(w / a), iy = static_cast<int>(dep / a);
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < iy; ++j)
      for (int i = 0; i < ix; ++i) {
        const double sx = (k % 2) * 0.5 * w / ix, sy = (k % 4 >= 2) * 0.5 * dep / iy;
        const double r = std::sin(12.9898 * (i + 37 * j + 1009 * k)) * 43758.5453;
        const double q = r - std::floor(r) - 0.5;
        p.add_sphere(std::fmod((i + 0.5) * w / ix + sx, w), std::fmod((j + 0.5) * dep / iy + sy, dep), (k + 0.5) * a,
                     kD, kRho, 0.05 * q, -0.05 * q, 0.02 * q);
      }
  return p;
}

double momentum_z(const DpmSimulation& s) {
  const ParticleStore& p = s.dem().particles();
  double m = 0;
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.vz[i];
  return m;
}

double weight_per_area(const DpmSimulation& s) {
  const DpmOptions& o = s.options();
  const double area = (o.gas.hi_m[0] - o.gas.lo_m[0]) * (o.gas.hi_m[1] - o.gas.lo_m[1]);
  double v = 0;
  for (double r : s.dem().particles().radius) v += sphere_volume(2.0 * r);
  return v * (kRho - o.gas.density_kg_m3) * kG / area;
}

}  // namespace

double nitrogen_density(double pressure_bar) { return pressure_bar * 1e5 * 0.0280134 / (8.314462618 * 293.15); }

TerminalVelocityCase terminal_velocity(double rho_g, double mu) {
  TerminalVelocityCase r;
  const double volume = sphere_volume(kD), net_weight = volume * (kRho - rho_g) * kG;
  double lo = 0.0, hi = 20.0;
  for (int k = 0; k < 200; ++k) {
    const double v = 0.5 * (lo + hi);
    const double c = drag_coefficient(DragModel::kKochHill, 0.0, particle_reynolds(1.0, rho_g, v, kD, mu), mu, kD);
    (c * v > net_weight ? hi : lo) = v;
  }
  r.expected_m_s = 0.5 * (lo + hi);
  DemOptions o;
  o.integrator = Integrator::kEuler;
  o.dt_s = 1e-4;  // no contacts: the drag relaxation time (>= 0.013 s) limits dt
  o.max_dt_over_contact_time = 1e3;
  o.skin_m = 1.0;  // one particle: a 1 m skin keeps the cell grid tiny and rebuilds rare
  o.box_lo_m = {-1e-3, -1e-3, -5.0};
  o.box_hi_m = {1e-3, 1e-3, 0.01};
  o.threads = 1;
  ParticleStore p;
  p.add_sphere(0, 0, 0, kD, kRho);
  DemSystem s(o, p);
  s.set_external_force_hook([&](double, const ParticleStore& st, ExternalForce& f) {
    const double speed = std::sqrt(st.vx[0] * st.vx[0] + st.vy[0] * st.vy[0] + st.vz[0] * st.vz[0]);
    const double c = drag_coefficient(DragModel::kKochHill, 0.0, particle_reynolds(1.0, rho_g, speed, kD, mu), mu, kD);
    f.fx[0] = -c * st.vx[0];
    f.fy[0] = -c * st.vy[0];
    f.fz[0] = -c * st.vz[0] + volume * rho_g * kG;  // -V grad p of the hydrostatic gas
  });
  s.run(20000);  // 2 s: more than ten relaxation times at every pressure here
  r.measured_m_s = -s.particles().vz[0];
  return r;
}

TerminalVelocityCase terminal_velocity_two_way(double rho_g, double mu) {
  const int n = 8;
  const double l = n * kCell, h = 4 * n * kCell;
  DpmOptions o;
  o.dem.dt_s = 1e-4;  // no contacts
  o.dem.max_dt_over_contact_time = 1e3;
  o.dem.skin_m = 1e-3;
  o.dem.threads = 1;
  o.dem.box_lo_m = {0, 0, 0};
  o.dem.box_hi_m = {l, l, h};
  o.dem.add_box_walls();
  o.gas.cells = {n, n, 4 * n};
  o.gas.lo_m = {0, 0, 0};
  o.gas.hi_m = {l, l, h};
  o.gas.lower = o.gas.upper = {GasBoundary::kWall, GasBoundary::kWall, GasBoundary::kWall};
  o.gas.density_kg_m3 = rho_g;
  o.gas.viscosity_pa_s = mu;
  o.gas.dt_s = 1e-4;
  ParticleStore p;
  p.add_sphere(0.5 * l + 0.1 * kCell, 0.5 * l + 0.1 * kCell, 0.85 * h, kD, kRho);
  DpmSimulation s(o, p);
  TerminalVelocityCase r;
  r.expected_m_s = terminal_velocity(rho_g, mu).expected_m_s;
  // Ten relaxation times of the Stokes particle (tau = 0.0128 s at mu = 1e-3), within the box.
  const double tau = kRho * kD * kD / (18.0 * mu);
  s.run_until(std::min(10.0 * tau, 0.5 * 0.85 * h / r.expected_m_s));
  r.measured_m_s = -s.dem().particles().vz[0];
  return r;
}

RestitutionCase head_on_restitution(Integrator integrator, double dt_s) {
  DemOptions o = free_space(integrator, dt_s);
  ParticleStore p;
  p.add_sphere(-kR - 2e-6, 0, 0, kD, kRho, 0.5, 0, 0);
  p.add_sphere(kR + 2e-6, 0, 0, kD, kRho, -0.5, 0, 0);
  DemSystem s(o, p);
  run_through_contact(s);
  RestitutionCase r;
  r.expected = o.contact.en;
  r.measured = s.particles().vx[1] - s.particles().vx[0];
  r.contact_time_s = contact_time(o.contact, 0.5 * s.particles().mass[0]);
  return r;
}

WallImpactCase wall_impact(double vt, double dt_s) {
  const bool sticking = vt < 0.2;
  DemOptions o = free_space(Integrator::kEuler, dt_s);
  // Sticking: a contact that never slides (mu = 10), so that the tangential oscillator alone acts.
  if (sticking) o.contact.mu = 10.0;
  o.planes.push_back(PlaneWall{{0, 0, 0}, {0, 0, 1}});
  o.box_lo_m[2] = 0.0;
  ParticleStore p;
  p.add_sphere(0, 0, kR + 2e-6, kD, kRho, vt, 0, -1.0);
  DemSystem s(o, p);
  run_through_contact(s);
  const ParticleStore& q = s.particles();
  WallImpactCase r;
  if (sticking) {
    r.expected_m_s = -o.contact.et * vt;
    r.measured_m_s = q.vx[0] - kR * q.wy[0];  // contact point at -R e_z
  } else {
    const double en = q.vz[0];
    r.expected_m_s = o.contact.mu * (1.0 + o.contact.en) * 1.0;
    r.measured_m_s = vt - q.vx[0];
    r.expected_spin_rad_s = 2.5 * r.expected_m_s / kR;
    r.measured_spin_rad_s = q.wy[0];
    (void)en;
  }
  return r;
}

PackedBedCase packed_bed(double pressure_bar, double u, DragModel drag) {
  // BCC with lattice constant a = 1.25 d = half a cell: the sum of the hat windows of each
  // simple-cubic sub-lattice is exactly uniform, so the interior phi is 2 (pi/6) (d/a)^3.
  // The particles are so heavy (and gravity is off) that they do not move in the case's time.
  const int layers = 24, nz = layers + 8;
  DpmOptions o = periodic_column(2, 2, nz, pressure_bar, u, 1e-4, 1);
  o.drag = drag;
  o.dem.gravity_m_s2 = {0, 0, 0};
  o.gas.gravity_m_s2 = {0, 0, 0};
  const double a = 1.25 * kD, w = 2 * kCell;
  const int per_axis = static_cast<int>(std::lround(w / a));
  ParticleStore p;
  double top = 0;
  for (int k = 0; k < 2 * layers; ++k) {
    const double z = (0.5 + 0.5 * k) * a, shift = (k % 2) * 0.5 * a;
    for (int j = 0; j < per_axis; ++j)
      for (int i = 0; i < per_axis; ++i)
        p.add_sphere(std::fmod((0.5 + i) * a + shift, w), std::fmod((0.5 + j) * a + shift, w), z, kD, 1e12);
    top = z;
  }
  DpmSimulation s(o, p);
  s.run_until(0.01);  // 100 flow steps; the implicit drag settles the flow within a few
  PackedBedCase r;
  r.phi_exact = 2.0 * std::numbers::pi / 6.0 / std::pow(1.25, 3);
  // The window sum is uniform from one cell inside the first and last layers; the sink also
  // carries the closure of particles whose own window reaches the edge: 2 n + a margin.
  const double lo = 0.5 * a + 3 * kCell, hi = top - 3 * kCell;
  const int layer = 4;
  int k0 = -1, k1 = -1;
  double phi_sum = 0;
  int count = 0;
  for (int k = 0; k < nz; ++k) {
    if (k * kCell < lo || (k + 1) * kCell > hi) continue;
    if (k0 < 0) k0 = k;
    k1 = k;
    for (int c = 0; c < layer; ++c) {
      const double phi = 1.0 - s.gas_fraction()[k * layer + c];
      phi_sum += phi;
      ++count;
      r.max_phi_deviation = std::max(r.max_phi_deviation, std::abs(phi - r.phi_exact));
    }
  }
  r.phi = phi_sum / count;
  double p0 = 0, p1 = 0;
  for (int c = 0; c < layer; ++c) {
    p0 += s.gas().pressure()[k0 * layer + c];
    p1 += s.gas().pressure()[k1 * layer + c];
  }
  r.measured_pa_m = (p0 - p1) / layer / ((k1 - k0) * kCell);
  const double mu = o.gas.viscosity_pa_s, rho = o.gas.density_kg_m3;
  r.expected_pa_m = 18.0 * mu * r.phi * u * drag_f(drag, r.phi, rho * u * kD / mu) / (kD * kD);
  r.summary = s.summary();
  return r;
}

FluidisedBedCase fluidised_bed(double pressure_bar, double u, double startup_s, double end_s, int threads) {
  DpmOptions o = periodic_column(4, 2, 40, pressure_bar, u, 2e-6, threads);  // dt_coll = t_c / 19.4
  const int layers = 10;
  const ParticleStore p = loose_stack(o, layers);
  FluidisedBedCase r;
  r.packed_height_m = layers * 1.02 * kD;
  DpmSimulation s(o, p);
  r.expected_pa = weight_per_area(s) + o.gas.density_kg_m3 * kG * o.gas.hi_m[2];
  s.run_until(startup_s);
  const double t0 = s.time_s(), m0 = momentum_z(s);
  double sum = 0;
  long n = 0;
  s.run_until(end_s, [&](const DpmSimulation& sim) {
    sum += sim.bottom_pressure_pa() - sim.top_pressure_pa();
    ++n;
  });
  r.measured_pa = n > 0 ? sum / n : 0.0;
  r.momentum_rate_pa = (momentum_z(s) - m0) / (s.time_s() - t0) / (o.gas.hi_m[0] * o.gas.hi_m[1]);
  r.bed_height_m = s.bed_height_m();
  r.summary = s.summary();
  return r;
}

double closure_umf(DragModel drag, double phi, double rho_g, double mu, double d, double rho_p, double g) {
  const double target = phi * (rho_p - rho_g) * g;
  double lo = 0.0, hi = 10.0;
  for (int k = 0; k < 200; ++k) {
    const double u = 0.5 * (lo + hi);
    const double grad = 18.0 * mu * phi * u * drag_f(drag, phi, rho_g * u * d / mu) / (d * d);
    (grad > target ? hi : lo) = u;
  }
  return 0.5 * (lo + hi);
}

UmfRampCase umf_ramp(double pressure_bar, double u_start, double settle_s, double ramp_s, int threads) {
  DpmOptions o = periodic_column(4, 2, 40, pressure_bar, u_start, 2e-6, threads);
  const int layers = 20;
  UmfRampCase r;
  DpmSimulation s(o, loose_stack(o, layers));
  r.weight_pa = weight_per_area(s);
  const double head = o.gas.density_kg_m3 * kG * o.gas.hi_m[2];
  s.run_until(settle_s);
  // Decreasing ramp, averaged in bins of 1/40 of the ramp.
  const int bins = 40;
  const long steps = std::lround(ramp_s / o.gas.dt_s), per_bin = std::max(1L, steps / bins);
  double sum_u = 0, sum_p = 0;
  long n = 0;
  for (long k = 0; k < steps; ++k) {
    const double u = u_start * (1.0 - static_cast<double>(k + 1) / steps);
    s.set_inflow_superficial(u);
    s.step();
    sum_u += u;
    sum_p += s.bottom_pressure_pa() - s.top_pressure_pa() - head;
    if (++n == per_bin) {
      r.velocity_m_s.push_back(sum_u / n);
      r.bed_pressure_drop_pa.push_back(sum_p / n);
      sum_u = sum_p = 0;
      n = 0;
    }
  }
  // Packed branch: the bins clearly below the weight, fitted by dP = a u + b u^2 (Ergun-like;
  // through the origin); u_mf where it reaches the weight.
  Eigen::MatrixXd A(0, 2);
  Eigen::VectorXd b(0);
  for (std::size_t k = 0; k < r.velocity_m_s.size(); ++k) {
    if (r.bed_pressure_drop_pa[k] > 0.7 * r.weight_pa || r.velocity_m_s[k] <= 0) continue;
    A.conservativeResize(A.rows() + 1, 2);
    b.conservativeResize(b.rows() + 1);
    A(A.rows() - 1, 0) = r.velocity_m_s[k];
    A(A.rows() - 1, 1) = r.velocity_m_s[k] * r.velocity_m_s[k];
    b(b.rows() - 1) = r.bed_pressure_drop_pa[k];
  }
  if (A.rows() < 3) throw Error("umf_ramp: fewer than 3 packed-bed points below 0.7 x the weight");
  const Eigen::Vector2d ab = A.colPivHouseholderQr().solve(b);
  const double qa = ab[1], qb = ab[0], qc = -r.weight_pa;
  r.measured_m_s = std::abs(qa) < 1e-300 ? -qc / qb : (-qb + std::sqrt(qb * qb - 4 * qa * qc)) / (2 * qa);
  // The closure's prediction at the measured packing: the settled bed's mapped solids
  // fraction, cell by cell. Cells of a row carry the gas in parallel (their resistances
  // R_c = 18 mu phi_c F(phi_c, rho U d / mu) / d^2 combine harmonically), rows in series:
  //   dP(U) = sum_k h U / mean_(cells c of row k) (1 / R_c),
  // and u_mf is where dP(U) = the weight (the surface and the wall layer are included as they are).
  const int layer = o.gas.cells[0] * o.gas.cells[1];
  const double mu = o.gas.viscosity_pa_s, rho = o.gas.density_kg_m3, h = o.gas.spacing(2);
  auto predicted_dp = [&](double u) {
    double dp = 0;
    for (int k = 0; k < o.gas.cells[2]; ++k) {
      double conductance = 0;
      for (int c = 0; c < layer; ++c) {
        const double phi = std::clamp(1.0 - s.gas_fraction()[k * layer + c], 0.0, 1.0 - o.min_gas_fraction);
        const double resistance = 18.0 * mu * phi * drag_f(o.drag, phi, rho * u * kD / mu) / (kD * kD);
        conductance += resistance > 0 ? 1.0 / (resistance * layer) : 1e300;
      }
      dp += h * u / conductance;
    }
    return dp;
  };
  double lo = 0.0, hi = 10.0;
  for (int k = 0; k < 200; ++k) (predicted_dp(0.5 * (lo + hi)) > r.weight_pa ? hi : lo) = 0.5 * (lo + hi);
  r.predicted_cellwise_m_s = 0.5 * (lo + hi);
  // As an experimenter measures it: bed-mean solids fraction from the bed's volume and height
  // (surface = the 99 % centre height plus a radius), and the closure's u_mf at that phi.
  double vp = 0;
  for (double rad : s.dem().particles().radius) vp += sphere_volume(2.0 * rad);
  r.packed_phi = vp / (o.gas.hi_m[0] * o.gas.hi_m[1] * (s.bed_height_m() + kR));
  r.predicted_m_s = closure_umf(o.drag, r.packed_phi, rho, mu, kD, kRho, kG);
  r.summary = s.summary();
  return r;
}

bool VerificationRow::passed() const { return std::isfinite(measured) && error() <= tolerance; }
double VerificationRow::error() const {
  return absolute ? std::abs(measured - expected) : std::abs(measured / expected - 1.0);
}

void VerificationOptions::validate() const {
  require(threads >= 1, "dpm verification options", "threads", threads, ">= 1");
}

std::vector<VerificationRow> run_verification(const VerificationOptions& opt,
                                              const std::function<void(const VerificationRow&)>& on_row) {
  opt.validate();
  std::vector<VerificationRow> rows;
  auto t0 = std::chrono::steady_clock::now();
  auto add = [&](VerificationRow r) {
    const auto now = std::chrono::steady_clock::now();
    r.wall_s = std::chrono::duration<double>(now - t0).count();
    t0 = now;
    rows.push_back(r);
    if (on_row) on_row(rows.back());
  };
  double conservation = 0;
  // 1.10.2 terminal velocity, one-way.
  for (double bar : opt.quick ? std::vector<double>{1, 64} : std::vector<double>{1, 8, 64}) {
    const TerminalVelocityCase c = terminal_velocity(nitrogen_density(bar), kNitrogenViscosity);
    char name[96];
    std::snprintf(name, sizeof name, "terminal velocity, one particle, one-way, %g bar", bar);
    add({"1.10.2", name, c.expected_m_s, c.measured_m_s, 0.005, false, "m/s"});
  }
  if (!opt.quick) {
    const TerminalVelocityCase c = terminal_velocity_two_way(1.15, 1e-3);
    add({"1.10.2", "terminal velocity two-way in a closed box vs one-way, mu 1e-3 Pa s", c.expected_m_s,
         c.measured_m_s, 0.03, false, "m/s"});
  }
  // 1.10.3 restitution.
  {
    const RestitutionCase c = head_on_restitution(Integrator::kEuler, 1e-6);
    add({"1.10.3", "head-on restitution e_n, euler, dt 1e-6 s (tol 0.5 dt/t_c)", c.expected, c.measured,
         0.5 * 1e-6 / c.contact_time_s, true, ""});
  }
  // 1.10.4 tangential impacts.
  {
    const WallImpactCase st = wall_impact(0.05, 1e-7);
    add({"1.10.4", "sticking wall impact: contact-point v_t after = -e_t v_t", st.expected_m_s, st.measured_m_s, 0.02,
         false, "m/s"});
    const WallImpactCase sl = wall_impact(1.0, 1e-7);
    add({"1.10.4", "sliding wall impact: dv_t = mu (1 + e_n) v_n", sl.expected_m_s, sl.measured_m_s, 0.02, false, "m/s"});
    add({"1.10.4", "sliding wall impact: spin = (5/2) dv_t / R", sl.expected_spin_rad_s, sl.measured_spin_rad_s, 0.02,
         false, "rad/s"});
  }
  // 1.10.5 packed bed.
  for (const auto& [bar, u] : {std::pair{1.0, 0.04}, std::pair{64.0, 0.02}}) {
    const PackedBedCase c = packed_bed(bar, u);
    conservation = std::max({conservation, c.summary.max_solids_volume_error, c.summary.max_momentum_exchange_error});
    char name[96];
    std::snprintf(name, sizeof name, "packed-bed dP/L, BCC phi %.4f, U %g m/s, %g bar", c.phi, u, bar);
    add({"1.10.5", name, c.expected_pa_m, c.measured_pa_m, 1e-3, false, "Pa/m"});
  }
  // 1.10.6 fluidised bed.
  {
    const FluidisedBedCase c = fluidised_bed(64.0, 0.21, 0.1, opt.quick ? 0.25 : 1.0, opt.threads);
    conservation = std::max({conservation, c.summary.max_solids_volume_error, c.summary.max_momentum_exchange_error});
    add({"1.10.6", "fluidised bed mean dP = weight + gas head, 64 bar", c.expected_pa, c.measured_pa, 0.02, false, "Pa"});
    add({"1.10.6", "  the same with the particles' momentum change (Newton)", c.expected_pa + c.momentum_rate_pa,
         c.measured_pa, 0.01, false, "Pa"});
  }
  // 1.10.7 u_mf ramp.
  if (!opt.quick) {
    const UmfRampCase c = umf_ramp(1.0, 0.12, 0.05, 0.2, opt.threads);
    conservation = std::max({conservation, c.summary.max_solids_volume_error, c.summary.max_momentum_exchange_error});
    char name[96];
    std::snprintf(name, sizeof name, "u_mf from a ramp vs the closure at phi %.3f, 1 bar", c.packed_phi);
    add({"1.10.7", name, c.predicted_m_s, c.measured_m_s, 0.05, false, "m/s"});
  }
  add({"1.10.8-9", "solids volume and momentum exchange, worst relative error", 0.0, conservation, 1e-12, true, ""});
  return rows;
}

}  // namespace ect::sim::dpm
