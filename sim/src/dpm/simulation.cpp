#include "ect/sim/dpm/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include <omp.h>

#include "ect/core/error.hpp"
#include "state_bytes.hpp"

namespace ect::sim::dpm {

namespace {

const char* const kAxis[3] = {"x", "y", "z"};

MappingGrid grid_of(const GasOptions& g) {
  MappingGrid m;
  m.cells = g.cells;
  m.lo_m = g.lo_m;
  m.hi_m = g.hi_m;
  for (int a = 0; a < 3; ++a) m.boundary[a] = g.lower[a] == GasBoundary::kPeriodic ? GridBoundary::kPeriodic : GridBoundary::kWall;
  return m;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void DpmOptions::validate() const {
  const std::string w = "dpm options";
  dem.validate();
  gas.validate();
  require(std::isfinite(window_semi_width_m) && window_semi_width_m > 0, w, "window_semi_width_m", window_semi_width_m,
          "finite and > 0");
  require(std::isfinite(min_gas_fraction) && min_gas_fraction > 0 && min_gas_fraction < 1, w, "min_gas_fraction",
          min_gas_fraction, "in (0, 1)");
  const double ratio = gas.dt_s / dem.dt_s;
  require(ratio >= 1.0 - 1e-9 && std::abs(ratio - std::round(ratio)) <= 1e-9 * ratio, w, "gas.dt_s", gas.dt_s,
          "an integer multiple of dem.dt_s = " + detail::to_text(dem.dt_s));
  for (int a = 0; a < 3; ++a) {
    const std::string ax = kAxis[a];
    require(gas.lo_m[a] == dem.box_lo_m[a], w, "gas.lo_m[" + ax + "]", gas.lo_m[a],
            "== dem.box_lo_m[" + ax + "] = " + detail::to_text(dem.box_lo_m[a]) + " (one box for gas and particles)");
    require(gas.hi_m[a] == dem.box_hi_m[a], w, "gas.hi_m[" + ax + "]", gas.hi_m[a],
            "== dem.box_hi_m[" + ax + "] = " + detail::to_text(dem.box_hi_m[a]) + " (one box for gas and particles)");
    const bool gp = gas.lower[a] == GasBoundary::kPeriodic;
    require(gp == dem.periodic[a], w, "dem.periodic[" + ax + "]", dem.periodic[a] ? "true" : "false",
            std::string("equal to the gas's periodicity along ") + ax + " (" + (gp ? "periodic" : "bounded") + ")");
    require(gas.gravity_m_s2[a] == dem.gravity_m_s2[a], w, "gas.gravity_m_s2[" + ax + "]", gas.gravity_m_s2[a],
            "== dem.gravity_m_s2[" + ax + "] = " + detail::to_text(dem.gravity_m_s2[a]));
  }
}

int DpmOptions::collision_steps_per_flow_step() const { return static_cast<int>(std::lround(gas.dt_s / dem.dt_s)); }

// Per-particle window stencils (CSR), frozen gas fields at the particles and drag coefficients.
struct DpmSimulation::Impl {
  std::vector<std::int64_t> start;  // stencil of particle i: entries start[i] .. start[i + 1]
  std::vector<std::int32_t> cell;
  std::vector<double> weight;
  std::vector<double> volume;            // V_i [m^3]
  std::vector<double> diameter;          // d_i [m]
  std::vector<double> ux, uy, uz;        // u_f(x_i) [m/s]
  std::vector<double> gx, gy, gz;        // grad p(x_i) [Pa/m]
  std::vector<double> eps_p;             // eps_f(x_i)
  std::vector<double> coef;              // c_i [kg/s]
  std::array<std::vector<double>, 3> uc, gc;  // cell-centred gas velocity and pressure gradient
  std::vector<double> k;                      // K_c [kg m^-3 s^-1]
  std::array<std::vector<double>, 3> kv;      // K_c v_s,c
  std::array<std::vector<double>, 3> vs;      // v_s,c (0 where K_c = 0)
  std::vector<double> eps_gas, rate;          // floored eps_f handed to the gas; d eps/dt
  bool mapped = false;
};

DpmSimulation::DpmSimulation(DpmOptions options, ParticleStore particles)
    : opt_(std::move(options)), window_((opt_.validate(), grid_of(opt_.gas)), opt_.window_semi_width_m) {
  const std::size_t n = particles.size();
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  m.volume.resize(n);
  m.diameter.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    m.diameter[i] = 2.0 * particles.radius[i];
    m.volume[i] = std::numbers::pi / 6.0 * m.diameter[i] * m.diameter[i] * m.diameter[i];
  }
  for (auto* v : {&m.ux, &m.uy, &m.uz, &m.gx, &m.gy, &m.gz, &m.coef}) v->assign(n, 0.0);
  m.eps_p.assign(n, 1.0);
  gas_ = std::make_unique<GasSolver>(opt_.gas);
  dem_ = std::make_unique<DemSystem>(opt_.dem, std::move(particles));
  const std::size_t nc = opt_.gas.cell_count();
  for (int a = 0; a < 3; ++a) {
    m.uc[a].assign(nc, 0.0);
    m.gc[a].assign(nc, 0.0);
    m.kv[a].assign(nc, 0.0);
    m.vs[a].assign(nc, 0.0);
  }
  m.k.assign(nc, 0.0);
  m.rate.assign(nc, 0.0);
  // Drag and pressure force through the DEM's external-force hook, at the current velocity. The
  // per-particle loops use the DEM's thread count (one thread: no parallel region at all; an
  // OpenMP region per collision step with idle threads spinning costs more than the loop).
  threads_ = opt_.dem.threads > 0 ? opt_.dem.threads : omp_get_max_threads();
  dem_->set_external_force_hook([this](double, const ParticleStore& s, ExternalForce& f) {
    const Impl& q = *impl_;
    const long np = static_cast<long>(s.size());
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1 && np > 4096)
    for (long i = 0; i < np; ++i) {
      f.fx[i] = q.coef[i] * (q.ux[i] - s.vx[i]) - q.volume[i] * q.gx[i];
      f.fy[i] = q.coef[i] * (q.uy[i] - s.vy[i]) - q.volume[i] * q.gy[i];
      f.fz[i] = q.coef[i] * (q.uz[i] - s.vz[i]) - q.volume[i] * q.gz[i];
    }
  });
  map_particles();
  eps_prev_ = eps_;
  // Initial gas state: at rest with the hydrostatic gas head (a quiescent start; the inflow
  // and the particles' weight build up within the first flow steps).
  const GasOptions& g = opt_.gas;
  std::vector<double>& p = gas_->pressure();
  for (int kz = 0; kz < g.cells[2]; ++kz)
    for (int jy = 0; jy < g.cells[1]; ++jy)
      for (int ix = 0; ix < g.cells[0]; ++ix) {
        const auto c = gas_->cell_centre(ix, jy, kz);
        double head = 0.0;
        for (int a = 0; a < 3; ++a)
          if (g.upper[a] == GasBoundary::kPressure) head += g.density_kg_m3 * g.gravity_m_s2[a] * (c[a] - g.hi_m[a]);
        p[(static_cast<std::size_t>(kz) * g.cells[1] + jy) * g.cells[0] + ix] = g.outlet_pressure_pa + head;
      }
  summary_.particles = dem_->particles().size();
  update_coefficients();  // with the gas at rest
  build_sink();
}

DpmSimulation::~DpmSimulation() = default;

void DpmSimulation::map_particles() {
  Impl& m = *impl_;
  const ParticleStore& s = dem_->particles();
  const std::size_t n = s.size();
  const MappingGrid& grid = window_.grid();
  int cx[MappingWindow::kMaxCellsPerAxis], cy[MappingWindow::kMaxCellsPerAxis], cz[MappingWindow::kMaxCellsPerAxis];
  double wx[MappingWindow::kMaxCellsPerAxis], wy[MappingWindow::kMaxCellsPerAxis], wz[MappingWindow::kMaxCellsPerAxis];
  m.start.resize(n + 1);
  m.cell.clear();
  m.weight.clear();
  m.start[0] = 0;
  const std::size_t nc = grid.cell_count();
  std::vector<double> solids(nc, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const int nx = window_.weights_1d(0, s.x[i], cx, wx);
    const int ny = window_.weights_1d(1, s.y[i], cy, wy);
    const int nz = window_.weights_1d(2, s.z[i], cz, wz);
    for (int c = 0; c < nz; ++c)
      for (int b = 0; b < ny; ++b) {
        const double wyz = wy[b] * wz[c];
        for (int a = 0; a < nx; ++a) {
          const std::size_t idx = grid.index(cx[a], cy[b], cz[c]);
          const double w = wx[a] * wyz;
          m.cell.push_back(static_cast<std::int32_t>(idx));
          m.weight.push_back(w);
          solids[idx] += m.volume[i] * w;
        }
      }
    m.start[i + 1] = static_cast<std::int64_t>(m.cell.size());
  }
  const double vc = grid.cell_volume();
  double total_cells = 0.0, total_particles = 0.0;
  for (std::size_t c = 0; c < nc; ++c) total_cells += solids[c];
  for (std::size_t i = 0; i < n; ++i) total_particles += m.volume[i];
  if (total_particles > 0)
    summary_.max_solids_volume_error =
        std::max(summary_.max_solids_volume_error, std::abs(total_cells - total_particles) / total_particles);
  eps_.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    eps_[c] = 1.0 - solids[c] / vc;
    summary_.min_gas_fraction = std::min(summary_.min_gas_fraction, eps_[c]);
  }
  m.mapped = true;
}

void DpmSimulation::update_coefficients() {
  Impl& m = *impl_;
  const ParticleStore& s = dem_->particles();
  const GasOptions& g = opt_.gas;
  const std::array<int, 3> n = g.cells;
  // Cell-centred gas velocity and pressure gradient from the staggered fields.
  const std::vector<double>& p = gas_->pressure();
  auto cidx = [&](int i, int j, int k) { return (static_cast<std::size_t>(k) * n[1] + j) * n[0] + i; };
  for (int a = 0; a < 3; ++a) {
    const bool per = g.lower[a] == GasBoundary::kPeriodic;
    const std::vector<double>& u = gas_->velocity(a);
    const double h = g.spacing(a);
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          std::array<int, 3> lo{i, j, k}, hi{i, j, k};
          hi[a] += 1;
          if (per && hi[a] == n[a]) hi[a] = 0;
          const std::size_t c = cidx(i, j, k);
          m.uc[a][c] = (u.size() == 0) ? 0.0
                                       : 0.5 * (u[gas_->face_index(a, lo[0], lo[1], lo[2])] +
                                                u[gas_->face_index(a, hi[0], hi[1], hi[2])]);
          // Face gradients (lower and upper face of the cell).
          auto face_grad = [&](int f) -> double {  // f: face coordinate along a (0..n[a])
            if (per) {
              std::array<int, 3> q{i, j, k}, r{i, j, k};
              q[a] = ((f % n[a]) + n[a]) % n[a];
              r[a] = ((f - 1) % n[a] + n[a]) % n[a];
              return (p[cidx(q[0], q[1], q[2])] - p[cidx(r[0], r[1], r[2])]) / h;
            }
            if (f == n[a] && g.upper[a] == GasBoundary::kPressure) {
              std::array<int, 3> r{i, j, k};
              r[a] = n[a] - 1;
              return (g.outlet_pressure_pa - p[cidx(r[0], r[1], r[2])]) / (0.5 * h);
            }
            if (n[a] == 1) return 0.0;
            f = std::clamp(f, 1, n[a] - 1);  // boundary faces take the neighbouring interior gradient
            std::array<int, 3> q{i, j, k}, r{i, j, k};
            q[a] = f;
            r[a] = f - 1;
            return (p[cidx(q[0], q[1], q[2])] - p[cidx(r[0], r[1], r[2])]) / h;
          };
          m.gc[a][c] = (n[a] == 1 && per) ? 0.0 : 0.5 * (face_grad(lo[a]) + face_grad(lo[a] + 1));
        }
  }
  // Interpolation to the particles with the same weights, then the closure.
  const double mu = g.viscosity_pa_s, rho = g.density_kg_m3, floor = opt_.min_gas_fraction;
  const long np = static_cast<long>(s.size());
  const bool two_way = opt_.two_way;
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1 && np > 4096)
  for (long i = 0; i < np; ++i) {
    double u[3] = {0, 0, 0}, gp[3] = {0, 0, 0}, e = 0.0;
    for (std::int64_t q = m.start[i]; q < m.start[i + 1]; ++q) {
      const std::size_t c = static_cast<std::size_t>(m.cell[q]);
      const double w = m.weight[q];
      for (int a = 0; a < 3; ++a) {
        u[a] += w * m.uc[a][c];
        gp[a] += w * m.gc[a][c];
      }
      e += w * std::max(eps_[c], floor);
    }
    if (!two_way) e = 1.0;
    m.ux[i] = u[0];
    m.uy[i] = u[1];
    m.uz[i] = u[2];
    m.gx[i] = gp[0];
    m.gy[i] = gp[1];
    m.gz[i] = gp[2];
    m.eps_p[i] = e;
    const double sx = u[0] - s.vx[i], sy = u[1] - s.vy[i], sz = u[2] - s.vz[i];
    const double slip = std::sqrt(sx * sx + sy * sy + sz * sz);
    const double phi = std::clamp(1.0 - e, 0.0, 1.0 - floor);
    m.coef[i] = drag_coefficient(opt_.drag, phi, particle_reynolds(e, rho, slip, m.diameter[i], mu), mu, m.diameter[i]);
  }
}

void DpmSimulation::build_sink() {
  Impl& m = *impl_;
  const ParticleStore& s = dem_->particles();
  const std::size_t nc = eps_.size();
  std::fill(m.k.begin(), m.k.end(), 0.0);
  for (auto& v : m.kv) std::fill(v.begin(), v.end(), 0.0);
  if (!opt_.two_way) {
    for (auto& v : m.vs) std::fill(v.begin(), v.end(), 0.0);
    return;
  }
  const double inv_vc = 1.0 / window_.grid().cell_volume();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double c = m.coef[i] * inv_vc;
    for (std::int64_t q = m.start[i]; q < m.start[i + 1]; ++q) {
      const std::size_t cell = static_cast<std::size_t>(m.cell[q]);
      const double cw = c * m.weight[q];
      m.k[cell] += cw;
      m.kv[0][cell] += cw * s.vx[i];
      m.kv[1][cell] += cw * s.vy[i];
      m.kv[2][cell] += cw * s.vz[i];
    }
  }
  for (int a = 0; a < 3; ++a)
    for (std::size_t c = 0; c < nc; ++c) m.vs[a][c] = m.k[c] > 0.0 ? m.kv[a][c] / m.k[c] : 0.0;
}

double DpmSimulation::momentum_exchange_error() const {
  const Impl& m = *impl_;
  const ParticleStore& s = dem_->particles();
  const double vc = window_.grid().cell_volume();
  // Gas side: sum_c S_p,c V_c with S_p,c = K_c u_c - K_c v_s,c, from a fresh deposition of the
  // current coefficients and velocities (the same weights as the particle side).
  std::array<double, 3> gas{0, 0, 0}, part{0, 0, 0};
  double scale = 0.0;
  std::vector<double> k(eps_.size(), 0.0);
  std::array<std::vector<double>, 3> kv;
  for (auto& v : kv) v.assign(eps_.size(), 0.0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double v[3] = {s.vx[i], s.vy[i], s.vz[i]};
    double u[3] = {0, 0, 0};
    for (std::int64_t q = m.start[i]; q < m.start[i + 1]; ++q) {
      const std::size_t c = static_cast<std::size_t>(m.cell[q]);
      const double cw = m.coef[i] * m.weight[q] / vc;
      k[c] += cw;
      for (int a = 0; a < 3; ++a) {
        kv[a][c] += cw * v[a];
        u[a] += m.weight[q] * m.uc[a][c];
      }
    }
    for (int a = 0; a < 3; ++a) {
      const double f = m.coef[i] * (u[a] - v[a]);
      part[a] += f;
      scale += std::abs(f);
    }
  }
  for (std::size_t c = 0; c < eps_.size(); ++c)
    for (int a = 0; a < 3; ++a) gas[a] += (k[c] * m.uc[a][c] - kv[a][c]) * vc;
  if (scale == 0.0) return 0.0;
  double err = 0.0;
  for (int a = 0; a < 3; ++a) err = std::max(err, std::abs(gas[a] - part[a]) / scale);
  return err;
}

void DpmSimulation::drag_forces(std::vector<double>& fx, std::vector<double>& fy, std::vector<double>& fz) const {
  const Impl& m = *impl_;
  const ParticleStore& s = dem_->particles();
  fx.resize(s.size());
  fy.resize(s.size());
  fz.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    fx[i] = m.coef[i] * (m.ux[i] - s.vx[i]);
    fy[i] = m.coef[i] * (m.uy[i] - s.vy[i]);
    fz[i] = m.coef[i] * (m.uz[i] - s.vz[i]);
  }
}

void DpmSimulation::step() {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const double dt = opt_.gas.dt_s;
  const std::size_t nc = eps_.size();
  // 1. Gas step with eps^n, d eps/dt and the sink of step n.
  auto tc = std::chrono::steady_clock::now();
  m.eps_gas.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    if (!opt_.two_way) {
      m.eps_gas[c] = 1.0;
      m.rate[c] = 0.0;
      continue;
    }
    if (eps_[c] < opt_.min_gas_fraction) ++summary_.floored_cells;
    if (eps_[c] < 0.2) ++summary_.dense_cell_steps;
    m.eps_gas[c] = std::max(eps_[c], opt_.min_gas_fraction);
    m.rate[c] = (std::max(eps_[c], opt_.min_gas_fraction) - std::max(eps_prev_[c], opt_.min_gas_fraction)) / dt;
  }
  gas_->set_porosity(m.eps_gas);
  gas_->set_porosity_rate(m.rate);
  gas_->set_sink(m.k, m.vs);
  double coupling = seconds_since(tc);
  auto tg = std::chrono::steady_clock::now();
  gas_->step();
  summary_.gas_wall_s += seconds_since(tg);
  summary_.max_gas_courant = std::max(summary_.max_gas_courant, gas_->summary().max_courant);
  summary_.max_gas_mass_defect = std::max(summary_.max_gas_mass_defect, gas_->summary().relative_mass_defect);
  // 2-3. Fields at the particles and frozen drag coefficients.
  tc = std::chrono::steady_clock::now();
  update_coefficients();
  summary_.max_momentum_exchange_error = std::max(summary_.max_momentum_exchange_error, momentum_exchange_error());
  coupling += seconds_since(tc);
  // 4. Collision steps.
  auto td = std::chrono::steady_clock::now();
  const DemSummary ds = dem_->run(opt_.collision_steps_per_flow_step());
  summary_.dem_wall_s += seconds_since(td);
  summary_.max_overlap_fraction = std::max(summary_.max_overlap_fraction, ds.max_overlap_fraction);
  // 5. Mapping at the new positions and the sink for the next gas step.
  tc = std::chrono::steady_clock::now();
  eps_prev_.swap(eps_);
  map_particles();
  build_sink();
  coupling += seconds_since(tc);
  summary_.coupling_wall_s += coupling;
  time_s_ = opt_.gas.dt_s * static_cast<double>(summary_.flow_steps + 1);
  ++summary_.flow_steps;
  summary_.collision_steps = dem_->step_count();
  summary_.time_s = time_s_;
  summary_.wall_s += seconds_since(t0);
  const double n = static_cast<double>(summary_.particles);
  summary_.particle_steps_per_s = summary_.wall_s > 0 ? n * summary_.collision_steps / summary_.wall_s : 0.0;
  summary_.coupled_over_dem = summary_.dem_wall_s > 0 ? summary_.wall_s / summary_.dem_wall_s : 0.0;
}

const DpmSummary& DpmSimulation::run_until(double end_time_s, const DpmObserver& observer) {
  require(std::isfinite(end_time_s), "dpm run", "end_time_s", end_time_s, "finite");
  while (time_s_ < end_time_s - 0.5 * opt_.gas.dt_s) {
    step();
    if (observer) observer(*this);
  }
  return summary_;
}

namespace {
constexpr std::uint32_t kDpmStateVersion = 1;
constexpr char kDpmStateMagic[9] = "ECTDPM01";
}  // namespace

std::vector<std::uint8_t> DpmSimulation::save_state() const {
  const Impl& m = *impl_;
  state::ByteWriter w;
  w.put_string(kDpmStateMagic);
  w.put(kDpmStateVersion);
  w.put<std::uint64_t>(summary_.particles);
  w.put<std::uint64_t>(eps_.size());
  w.put(time_s_);
  w.put(summary_);  // plain numbers
  for (int a = 0; a < 3; ++a) w.put_array(gas_->velocity(a));
  w.put_array(gas_->pressure());
  w.put_array(eps_);
  w.put_array(eps_prev_);
  for (const auto* v : {&m.coef, &m.ux, &m.uy, &m.uz, &m.gx, &m.gy, &m.gz, &m.eps_p}) w.put_array(*v);
  w.put_array(dem_->save_state());
  return w.finish();
}

void DpmSimulation::restore_state(const std::vector<std::uint8_t>& bytes) {
  state::ByteReader r(bytes, "dpm state");
  if (r.get_string() != kDpmStateMagic) throw DataError("dpm state: not a DPM state (magic)");
  const auto version = r.get<std::uint32_t>();
  if (version != kDpmStateVersion)
    throw DataError("dpm state: format version " + std::to_string(version) + ", this library reads " +
                    std::to_string(kDpmStateVersion));
  const auto n = r.get<std::uint64_t>(), nc = r.get<std::uint64_t>();
  if (n != summary_.particles || nc != eps_.size())
    throw DataError("dpm state: " + std::to_string(n) + " particles and " + std::to_string(nc) +
                    " cells, this simulation has " + std::to_string(summary_.particles) + " and " +
                    std::to_string(eps_.size()));
  const double t = r.get<double>();
  const DpmSummary summary = r.get<DpmSummary>();
  std::array<std::vector<double>, 3> u;
  for (int a = 0; a < 3; ++a) u[a] = r.get_array<double>(gas_->velocity(a).size(), "gas velocity");
  std::vector<double> p = r.get_array<double>(nc, "pressure");
  std::vector<double> eps = r.get_array<double>(nc, "eps"), eps_prev = r.get_array<double>(nc, "eps_prev");
  Impl& m = *impl_;
  std::array<std::vector<double>, 8> per;
  for (auto& v : per) v = r.get_array<double>(n, "particle field");
  const std::vector<std::uint8_t> dem_bytes = r.get_array<std::uint8_t>();
  if (!r.at_end()) throw DataError("dpm state: trailing bytes");
  dem_->restore_state(dem_bytes);  // checks the DEM options and particle count
  for (int a = 0; a < 3; ++a) gas_->velocity(a) = std::move(u[a]);
  gas_->pressure() = std::move(p);
  eps_prev_ = std::move(eps_prev);
  std::vector<double>* dst[8] = {&m.coef, &m.ux, &m.uy, &m.uz, &m.gx, &m.gy, &m.gz, &m.eps_p};
  for (int k = 0; k < 8; ++k) *dst[k] = std::move(per[k]);
  time_s_ = t;
  summary_ = summary;
  map_particles();  // the stencils of the restored positions (eps_ as saved, bit for bit)
  for (std::size_t c = 0; c < nc; ++c)
    if (eps_[c] != eps[c]) throw DataError("dpm state: mapped gas fraction differs from the saved one (other options?)");
  build_sink();
}

double DpmSimulation::bottom_pressure_pa() const {
  const GasOptions& g = opt_.gas;
  const std::vector<double>& p = gas_->pressure();
  const std::size_t layer = static_cast<std::size_t>(g.cells[0]) * g.cells[1];
  double s = 0.0;
  for (std::size_t c = 0; c < layer; ++c) {
    const double p0 = p[c], p1 = g.cells[2] > 1 ? p[c + layer] : p0;
    s += p0 + 0.5 * (p0 - p1);
  }
  return s / static_cast<double>(layer);
}

double DpmSimulation::top_pressure_pa() const { return opt_.gas.outlet_pressure_pa; }

double DpmSimulation::bed_height_m() const {
  std::vector<double> z = dem_->particles().z;
  if (z.empty()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(std::floor(0.99 * static_cast<double>(z.size() - 1)));
  std::nth_element(z.begin(), z.begin() + static_cast<long>(k), z.end());
  return z[k] - opt_.gas.lo_m[2];
}

}  // namespace ect::sim::dpm
