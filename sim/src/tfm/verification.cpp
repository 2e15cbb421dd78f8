#include "ect/sim/tfm/verification.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/sim/tfm/point_kernels.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "ect/sim/tfm/solver.hpp"
#include "ect/sim/tfm/tracers.hpp"

namespace ect::sim::tfm {
namespace {

constexpr double kG = 9.81;

TfmVerificationRow row(std::string name, std::string quantity, double expected, double measured, double tol,
                       bool relative = true) {
  TfmVerificationRow r;
  r.name = std::move(name);
  r.quantity = std::move(quantity);
  r.expected = expected;
  r.measured = measured;
  r.tolerance = tol;
  r.relative = relative;
  const double err = relative ? std::fabs(measured / expected - 1.0) : std::fabs(measured - expected);
  r.pass = std::isfinite(measured) && err <= tol;
  return r;
}

std::string conservation_note(const TfmSolver& s) {
  std::ostringstream os;
  os.precision(2);
  os << "solids volume error " << s.summary().solids_volume_relative_error << ", mixture divergence "
     << s.summary().max_mixture_divergence << ", eps_s clamped " << s.summary().eps_s_clamped << ", steps "
     << s.summary().steps;
  return os.str();
}

}  // namespace

TfmOptions verification_column(int nx, int nz, double width_m, double height_m) {
  TfmOptions o;
  o.cells = {nx, 1, nz};
  o.size_m = {width_m, 0.003, height_m};
  o.closures.friction = FrictionModel::kPlastic;
  return o;
}

void fill_verification_bed(TfmSolver& s, double h0_m, double eps_s0) {
  for (long c = 0; c < s.cell_count(); ++c) s.eps_s()[c] = s.cell_centre(c)[2] < h0_m ? eps_s0 : 0.0;
  const auto& o = s.options();
  const long nxy = static_cast<long>(o.cells[0]) * o.cells[1];
  auto& w = s.gas_velocity(2);
  for (long f = 0; f < static_cast<long>(w.size()); ++f) {
    const long c = f < s.cell_count() ? f : f - nxy;
    w[f] = o.superficial_velocity_m_s / (1.0 - s.eps_s()[c]);
  }
}

TfmVerificationRow verify_packed_bed(double pressure_bar) {
  TfmOptions o = verification_column(1, 40, 0.025, 0.1);
  o.wall = TfmWall::kSlip;
  o.frozen_solids = true;
  o.gas_density_kg_m3 = 1.149 * pressure_bar;
  o.superficial_velocity_m_s = pressure_bar < 8.0 ? 0.04 : 0.02;
  TfmSolver s(o);
  fill_verification_bed(s, 1.0, 0.6);
  s.advance_to(0.02);
  const double ug = o.superficial_velocity_m_s / 0.4;
  const double re = 0.4 * o.gas_density_kg_m3 * ug * o.closures.ktgf.d_m / o.gas_viscosity_pa_s;
  const double beta = tfm_drag_beta(o.closures.drag, 0.6, re, o.gas_viscosity_pa_s, o.closures.ktgf.d_m);
  const double expected = (beta * o.superficial_velocity_m_s / (0.4 * 0.4) + o.gas_density_kg_m3 * kG) * 0.1;
  std::ostringstream q;
  q << "dP [Pa], " << pressure_bar << " bar, U " << o.superficial_velocity_m_s << " m/s";
  auto r = row("packed bed", q.str(), expected, s.pressure_drop_pa(), 1e-6);
  r.note = "frozen eps_s 0.6, Koch-Hill";
  return r;
}

TfmVerificationRow verify_haff() {
  TfmOptions o = verification_column(4, 4, 0.01, 0.01);
  o.solve_gas = false;
  o.gravity_m_s2 = 0.0;
  o.closures.friction = FrictionModel::kNone;
  o.theta_initial_m2_s2 = 1e-2;
  const double tau = 1.0 / haff_inverse_time(o.closures.ktgf, 0.3, 1e-2);
  o.dt_s = o.dt_max_s = tau / 100.0;
  o.dt_min_s = o.dt_s;
  o.adaptive_dt = false;
  TfmSolver s(o);
  std::fill(s.eps_s().begin(), s.eps_s().end(), 0.3);
  s.advance_to(tau);
  double worst = s.theta()[0];
  for (double th : s.theta())
    if (std::fabs(th / 2.5e-3 - 1.0) > std::fabs(worst / 2.5e-3 - 1.0)) worst = th;
  auto r = row("homogeneous cooling", "theta(tau) [m2/s2], tau 8.352 ms, dt tau/100", 1e-2 / 4.0, worst, 0.01);
  r.note = conservation_note(s);
  return r;
}

TfmVerificationRow verify_drag_relaxation() {
  TfmOptions o = verification_column(1, 40, 0.025, 0.1);
  o.wall = TfmWall::kSlip;
  o.gravity_m_s2 = 0.0;
  o.gas_density_kg_m3 = 925.0;
  o.closures.drag = TfmDrag::kVdh2005Stokes;
  o.closures.friction = FrictionModel::kNone;
  o.solve_theta = false;
  o.theta_initial_m2_s2 = kThetaMin;
  o.superficial_velocity_m_s = 0.7 * 0.1;
  o.dt_s = o.dt_max_s = o.dt_min_s = 2e-5;
  o.adaptive_dt = false;
  TfmSolver s(o);
  std::fill(s.eps_s().begin(), s.eps_s().end(), 0.3);
  auto& ug = s.gas_velocity(2);
  for (double& u : ug) u = 0.1;
  const double beta = tfm_drag_beta(TfmDrag::kVdh2005Stokes, 0.3, 0.0, o.gas_viscosity_pa_s, o.closures.ktgf.d_m);
  const double k = beta * (1.0 / (0.3 * 925.0) + 1.0 / (0.7 * 925.0));
  const int steps = 50;
  s.advance_to(steps * 2e-5);
  const long mid = 20;
  const double slip = s.gas_velocity(2)[mid] - s.solids_velocity(2)[mid];
  // Tolerance 1e-5: the point-implicit upwind convection adds dt rho |F|/h (the Courant number times
  // the inertia, 0.08 % here) to each phase's inertia, which slows the discrete relaxation by 2.3e-6.
  auto r = row("drag relaxation", "slip after 50 steps [m/s] vs 0.1 (1 + k dt)^-50", 0.1 * std::pow(1.0 + k * 2e-5, -steps),
               slip, 1e-5);
  std::ostringstream os;
  os << "k = " << k << " 1/s; exact exp(-k t) = " << 0.1 * std::exp(-k * steps * 2e-5) << "; mixture momentum "
     << 0.7 * s.gas_velocity(2)[mid] + 0.3 * s.solids_velocity(2)[mid] << " (0.07 conserved)";
  r.note = os.str();
  return r;
}

TfmVerificationRow verify_fluidised(bool quick, int threads) {
  TfmOptions o = verification_column(10, 40, 0.025, 0.1);
  o.superficial_velocity_m_s = 0.15;  // 2 u_mf at 1 bar
  o.threads = threads;
  TfmSolver s(o);
  fill_verification_bed(s, 0.05, 0.6);
  s.advance_to(0.2);
  const int samples = quick ? 150 : 500;
  double sum = 0.0;
  for (int i = 1; i <= samples; ++i) {
    s.advance_to(0.2 + 0.002 * i);
    sum += s.pressure_drop_pa();
  }
  const double expected = 0.6 * 0.05 * (925.0 - 1.149) * kG + 1.149 * kG * 0.1;
  std::ostringstream q;
  q << "mean dP [Pa] over " << 0.002 * samples << " s";
  auto r = row("fluidised bed", q.str(), expected, sum / samples, quick ? 0.05 : 0.03);
  r.note = conservation_note(s);
  r.pass = r.pass && s.summary().solids_volume_relative_error < 1e-12 && s.summary().eps_s_clamped == 0;
  return r;
}

TfmVerificationRow verify_bed_at_rest() {
  // The gas pressure gradient inside the bed (rows 2 to 15 of 40, the bed fills 20) equals the gas head:
  // the solids carry their own weight. The surface row is excluded: its half-filled face transmits part
  // of its weight to the gas through the drag (docs/tfm.md section 7.4); the whole dP is in the note.
  TfmOptions o = verification_column(4, 40, 0.025, 0.1);
  o.superficial_velocity_m_s = 0.0;
  TfmSolver s(o);
  fill_verification_bed(s, 0.05, 0.6);
  s.advance_to(0.3);
  const double h = o.spacing(2);
  double grad = 0.0;
  long n = 0;
  for (long c = 0; c < s.cell_count(); ++c) {
    const long k = c / o.cells[0];
    if (k < 2 || k > 15) continue;
    grad += -(s.pressure()[c + o.cells[0]] - s.pressure()[c]) / h;
    ++n;
  }
  grad /= n;
  double flux = 0.0;
  for (std::size_t f = 0; f < s.solids_velocity(2).size(); ++f) {
    const long below = static_cast<long>(f) - o.cells[0], above = static_cast<long>(f);
    const double es = std::min(below >= 0 ? s.eps_s()[below] : 0.0, above < s.cell_count() ? s.eps_s()[above] : 0.0);
    flux = std::max(flux, std::fabs(es * s.solids_velocity(2)[f]));
  }
  auto r = row("bed at rest", "-dp/dz in the bed [Pa/m] = rho_g g, U = 0", 1.149 * kG, grad, 0.01);
  std::ostringstream os;
  os << "max solids flux " << flux << " m/s; whole dP " << s.pressure_drop_pa() << " Pa vs gas head "
     << 1.149 * kG * 0.1 << " Pa; " << conservation_note(s);
  r.note = os.str();
  return r;
}

TfmVerificationRow verify_umf_ramp(double ramp_s) {
  TfmOptions o = verification_column(1, 40, 0.025, 0.1);
  o.wall = TfmWall::kSlip;
  o.closures.plastic.eps_s_star = 0.6;
  TfmSolver s(o);
  fill_verification_bed(s, 0.05, 0.6);
  const double weight = 0.6 * 0.05 * (925.0 - 1.149) * kG + 1.149 * kG * 0.1;
  const double u_end = 0.12;
  double u_hit = -1.0, eps_hit = 0.0;
  const int samples = static_cast<int>(1000 * ramp_s);
  for (int i = 1; i <= samples && u_hit < 0.0; ++i) {
    const double t = ramp_s * i / samples;
    s.set_superficial_velocity(u_end * t / ramp_s);
    s.advance_to(t);
    if (s.pressure_drop_pa() >= 0.999 * weight) {
      u_hit = s.options().superficial_velocity_m_s;
      double vs = 0.0, ve = 0.0;
      for (long c = 0; c < s.cell_count(); ++c)
        if (s.eps_s()[c] > 0.3) {
          vs += s.eps_s()[c];
          ve += 1.0;
        }
      eps_hit = ve > 0 ? vs / ve : 0.0;
    }
  }
  const double expected =
      u_hit > 0 ? tfm_closure_u_mf(o.closures.drag, eps_hit, o.closures.ktgf.d_m, o.closures.ktgf.rho_s_kg_m3,
                                   o.gas_density_kg_m3, o.gas_viscosity_pa_s)
                : tfm_closure_u_mf(o.closures.drag, 0.6, o.closures.ktgf.d_m, o.closures.ktgf.rho_s_kg_m3,
                                   o.gas_density_kg_m3, o.gas_viscosity_pa_s);
  std::ostringstream q;
  q << "u_mf [m/s], 1 bar, ramp to 0.12 m/s in " << ramp_s << " s";
  auto r = row("u_mf ramp", q.str(), expected, u_hit, 0.05);
  std::ostringstream os;
  os << "bed-mean eps_s at u_mf " << eps_hit << "; closure at 0.6: "
     << tfm_closure_u_mf(o.closures.drag, 0.6, o.closures.ktgf.d_m, o.closures.ktgf.rho_s_kg_m3, o.gas_density_kg_m3,
                         o.gas_viscosity_pa_s)
     << " m/s";
  r.note = os.str();
  return r;
}

TfmVerificationRow verify_tracer_rotation(int steps_per_revolution) {
  // 1 m x 1 m box, 20 x 20 cells, rotation about the centre, omega = 2 pi rad/s (T = 1 s).
  const int n = 20;
  const double omega = 2.0 * std::numbers::pi, h = 1.0 / n;
  std::array<std::vector<double>, 3> u;
  u[0].assign(static_cast<std::size_t>((n + 1) * n), 0.0);
  u[1].clear();
  u[2].assign(static_cast<std::size_t>(n * (n + 1)), 0.0);
  for (int k = 0; k < n; ++k)
    for (int i = 0; i <= n; ++i) u[0][static_cast<std::size_t>(k * (n + 1) + i)] = -omega * ((k + 0.5) * h - 0.5);
  for (int k = 0; k <= n; ++k)
    for (int i = 0; i < n; ++i) u[2][static_cast<std::size_t>(k * n + i)] = omega * ((i + 0.5) * h - 0.5);
  std::vector<double> empty;
  FaceVelocityField f;
  f.cells = {n, 1, n};
  f.size_m = {1.0, 0.003, 1.0};
  f.u = {&u[0], &empty, &u[2]};
  std::vector<double> x, y, z;
  for (int q = 0; q < 16; ++q) {
    const double a = 2.0 * std::numbers::pi * q / 16.0;
    x.push_back(0.5 + 0.3 * std::cos(a));
    y.push_back(0.0015);
    z.push_back(0.5 + 0.3 * std::sin(a));
  }
  TfmTracers t(x, y, z);
  const double dt = 1.0 / steps_per_revolution;
  for (int k = 0; k < steps_per_revolution; ++k) t.advance(f, f, dt);
  double worst = 0.0;
  for (long i = 0; i < t.size(); ++i)
    worst = std::max(worst, std::hypot(t.x()[static_cast<std::size_t>(i)] - x[static_cast<std::size_t>(i)],
                                       t.z()[static_cast<std::size_t>(i)] - z[static_cast<std::size_t>(i)]));
  const double theta = 2.0 * std::numbers::pi / steps_per_revolution;
  const double bound = 0.3 * theta * theta * 2.0 * std::numbers::pi / 6.0;  // r N theta^3 / 6
  std::ostringstream q;
  q << "return error [m] after one revolution, " << steps_per_revolution << " Heun steps";
  auto r = row("tracers", q.str(), bound, worst, 0.05);
  r.note = "16 tracers at r = 0.3 m; error = Heun's phase error r N theta^3/6 (relative tolerance 5 %)";
  return r;
}

TfmVerificationRow verify_poiseuille(int nx) {
  // Single phase (eps_s = 0, solids frozen): plane Poiseuille flow between the x walls (gas no-slip),
  // mean velocity U = 0.01 m/s from the distributor, W = 0.01 m, mu = 1e-3 Pa s (Re = 0.115 with the
  // gas density, fully developed within a fraction of W), steady state after 1 s (W^2/nu = 0.115 s).
  // Exact: u(x) = 1.5 U (1 - (2x/W - 1)^2), -dp/dz = 12 mu U / W^2 + rho_g g.
  TfmOptions o;
  o.cells = {nx, 1, 40};
  o.size_m = {0.01, 0.003, 0.04};
  o.frozen_solids = true;
  o.solve_theta = false;
  o.gas_viscosity_pa_s = 1e-3;
  o.superficial_velocity_m_s = 0.01;
  o.dt_s = 1e-4;
  o.dt_max_s = 2e-3;
  TfmSolver s(o);
  for (auto& u : s.gas_velocity(2)) u = 0.01;
  s.advance_to(1.0);
  const double w = o.size_m[0], u_mean = 0.01;
  double err = 0.0;
  const int k = 30;  // 3 W from the distributor: the entrance disturbance has decayed by exp(-3 pi)
  for (int i = 0; i < nx; ++i) {
    const double x = (i + 0.5) * w / nx;
    const double exact = 1.5 * u_mean * (1.0 - std::pow(2.0 * x / w - 1.0, 2));
    err = std::max(err, std::fabs(s.gas_velocity(2)[static_cast<std::size_t>(k * nx + i)] - exact));
  }
  const double h = o.spacing(2);
  double grad = 0.0;
  for (int i = 0; i < nx; ++i) grad += -(s.pressure()[static_cast<std::size_t>(26 * nx + i)] - s.pressure()[static_cast<std::size_t>(25 * nx + i)]) / h;
  grad /= nx;
  std::ostringstream q;
  q << "max |u_z - u_exact| / (1.5 U), " << nx << " cells across";
  auto r = row("poiseuille", q.str(), 0.0, err / (1.5 * u_mean), 0.02, false);
  std::ostringstream os;
  os << "-dp/dz " << grad << " Pa/m vs 12 mu U/W^2 + rho_g g = " << 12.0 * 1e-3 * u_mean / (w * w) + o.gas_density_kg_m3 * kG;
  r.note = os.str();
  return r;
}

std::vector<TfmVerificationRow> run_tfm_verification(const TfmVerificationOptions& o) {
  require(o.threads >= 1, "tfm verification", "threads", o.threads, ">= 1");
  std::vector<TfmVerificationRow> rows;
  rows.push_back(verify_packed_bed(1.0));
  rows.push_back(verify_packed_bed(64.0));
  rows.push_back(verify_haff());
  rows.push_back(verify_drag_relaxation());
  rows.push_back(verify_bed_at_rest());
  rows.push_back(verify_fluidised(o.quick, o.threads));
  rows.push_back(verify_umf_ramp());
  rows.push_back(verify_poiseuille(16));
  rows.push_back(verify_tracer_rotation());
  return rows;
}

}  // namespace ect::sim::tfm
