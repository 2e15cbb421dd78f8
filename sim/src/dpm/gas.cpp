#include "ect/sim/dpm/gas.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {

namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Idx = std::array<int, 3>;
const char* const kAxis[3] = {"x", "y", "z"};

// One SPD system whose sparsity pattern never changes: symbolic analysis once, numeric
// factorisation whenever the coefficients change.
struct LinearSystem {
  GasLinearSolver kind = GasLinearSolver::kDirect;
  double tolerance = 1e-12;
  SpMat a;
  Eigen::SimplicialLDLT<SpMat> ldlt;
  Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::IncompleteCholesky<double>> cg;
  bool analysed = false;

  void set(std::vector<Eigen::Triplet<double>>& t, int n) {
    a.resize(n, n);
    a.setFromTriplets(t.begin(), t.end());
    if (kind == GasLinearSolver::kDirect) {
      if (!analysed) ldlt.analyzePattern(a);
      ldlt.factorize(a);
      if (ldlt.info() != Eigen::Success) throw Error("gas solver: LDLT factorisation failed (matrix not SPD)");
    } else {
      cg.setTolerance(tolerance);
      cg.setMaxIterations(std::max(1000, 4 * n));
      if (!analysed) cg.analyzePattern(a);
      cg.factorize(a);
      if (cg.info() != Eigen::Success) throw Error("gas solver: incomplete Cholesky failed");
    }
    analysed = true;
  }
  Eigen::VectorXd solve(const Eigen::VectorXd& b, const Eigen::VectorXd& x0, long& iterations) {
    if (kind == GasLinearSolver::kDirect) return ldlt.solve(b);
    Eigen::VectorXd x = cg.solveWithGuess(b, x0);
    iterations += cg.iterations();
    if (cg.info() != Eigen::Success)
      throw Error("gas solver: ICCG did not reach iccg_tolerance = " + detail::to_text(tolerance) + " (error " +
                  detail::to_text(cg.error()) + ")");
    return x;
  }
};

}  // namespace

void GasOptions::validate() const {
  const std::string w = "gas options";
  for (int a = 0; a < 3; ++a) {
    const std::string ax = kAxis[a];
    require(cells[a] >= 1, w, "cells[" + ax + "]", cells[a], ">= 1");
    require(std::isfinite(lo_m[a]) && std::isfinite(hi_m[a]) && hi_m[a] > lo_m[a], w, "hi_m[" + ax + "]", hi_m[a],
            "finite and > lo_m[" + ax + "] = " + detail::to_text(lo_m[a]));
    const bool pl = lower[a] == GasBoundary::kPeriodic, pu = upper[a] == GasBoundary::kPeriodic;
    require(pl == pu, w, "lower[" + ax + "]", to_string(lower[a]),
            "periodic on both sides or on neither (upper[" + ax + "] = " + to_string(upper[a]) + ")");
    require(lower[a] != GasBoundary::kPressure, w, "lower[" + ax + "]", to_string(lower[a]),
            "wall|inflow|periodic (pressure boundaries are upper sides)");
    require(upper[a] != GasBoundary::kInflow, w, "upper[" + ax + "]", to_string(upper[a]),
            "wall|pressure|periodic (inflow boundaries are lower sides)");
    require(cells[a] > 1 || pl, w, "cells[" + ax + "]", cells[a], "> 1 unless axis " + ax + " is periodic (2D)");
    require(std::isfinite(gravity_m_s2[a]), w, "gravity_m_s2[" + ax + "]", gravity_m_s2[a], "finite");
    require(std::isfinite(body_force_n_m3[a]), w, "body_force_n_m3[" + ax + "]", body_force_n_m3[a], "finite");
  }
  bool inflow = false, outlet = false;
  for (int a = 0; a < 3; ++a) {
    inflow = inflow || lower[a] == GasBoundary::kInflow;
    outlet = outlet || upper[a] == GasBoundary::kPressure;
  }
  require(!inflow || outlet, w, "upper", std::string("no pressure boundary"),
          "a pressure boundary when an inflow exists (mass must leave)");
  require(std::isfinite(density_kg_m3) && density_kg_m3 > 0, w, "density_kg_m3", density_kg_m3, "finite and > 0");
  require(std::isfinite(viscosity_pa_s) && viscosity_pa_s > 0, w, "viscosity_pa_s", viscosity_pa_s, "finite and > 0");
  require(std::isfinite(dt_s) && dt_s > 0, w, "dt_s", dt_s, "finite and > 0");
  require(std::isfinite(inflow_superficial_m_s), w, "inflow_superficial_m_s", inflow_superficial_m_s, "finite");
  require(std::isfinite(outlet_pressure_pa), w, "outlet_pressure_pa", outlet_pressure_pa, "finite");
  require(std::isfinite(iccg_tolerance) && iccg_tolerance > 0 && iccg_tolerance < 1, w, "iccg_tolerance",
          iccg_tolerance, "in (0, 1)");
  require(outer_iterations >= 1, w, "outer_iterations", outer_iterations, ">= 1");
}

struct GasSolver::Impl {
  const GasOptions& o;
  Idx n{};
  std::array<double, 3> h{};
  std::array<bool, 3> per{};
  std::array<bool, 3> active{};  // component a is solved (an axis with one periodic cell is not)
  std::array<Idx, 3> fd{};       // face dims per component
  std::vector<double> eps, deps, k;
  std::array<std::vector<double>, 3> vs;
  std::array<std::vector<int>, 3> row;        // face -> unknown row or -1 (prescribed)
  std::array<std::vector<int>, 3> unknown;    // row -> face
  std::array<std::vector<double>, 3> rhs_fixed;  // diffusion of prescribed neighbours, per row
  std::array<LinearSystem, 3> mom;
  LinearSystem pres;
  bool dirty = true;
  bool has_outlet = false;

  explicit Impl(const GasOptions& opt) : o(opt) {
    for (int d = 0; d < 3; ++d) {
      n[d] = o.cells[d];
      h[d] = o.spacing(d);
      per[d] = o.lower[d] == GasBoundary::kPeriodic;
      active[d] = !(n[d] == 1 && per[d]);
      has_outlet = has_outlet || o.upper[d] == GasBoundary::kPressure;
    }
    for (int a = 0; a < 3; ++a)
      for (int d = 0; d < 3; ++d) fd[a][d] = (d == a && !per[a]) ? n[a] + 1 : n[d];
    const std::size_t nc = o.cell_count();
    eps.assign(nc, 1.0);
    deps.assign(nc, 0.0);
    k.assign(nc, 0.0);
    for (auto& v : vs) v.assign(nc, 0.0);
    for (auto& s : mom) s.kind = o.linear_solver, s.tolerance = o.iccg_tolerance;
    pres.kind = o.linear_solver;
    pres.tolerance = o.iccg_tolerance;
    for (int a = 0; a < 3; ++a) {
      const std::size_t nf = static_cast<std::size_t>(fd[a][0]) * fd[a][1] * fd[a][2];
      row[a].assign(nf, -1);
      if (!active[a]) continue;
      for (int kk = 0; kk < fd[a][2]; ++kk)
        for (int j = 0; j < fd[a][1]; ++j)
          for (int i = 0; i < fd[a][0]; ++i) {
            const Idx q{i, j, kk};
            if (fixed(a, q[a])) continue;
            const std::size_t f = fidx(a, q);
            row[a][f] = static_cast<int>(unknown[a].size());
            unknown[a].push_back(static_cast<int>(f));
          }
    }
  }

  std::size_t fidx(int a, const Idx& q) const {
    return (static_cast<std::size_t>(q[2]) * fd[a][1] + q[1]) * fd[a][0] + q[0];
  }
  Idx fcoord(int a, std::size_t f) const {
    const int i = static_cast<int>(f % fd[a][0]);
    const int j = static_cast<int>((f / fd[a][0]) % fd[a][1]);
    const int kk = static_cast<int>(f / (static_cast<std::size_t>(fd[a][0]) * fd[a][1]));
    return {i, j, kk};
  }
  int cell1(int d, int i) const {
    if (per[d]) return ((i % n[d]) + n[d]) % n[d];
    return std::clamp(i, 0, n[d] - 1);
  }
  std::size_t cidx(const Idx& c) const {
    return (static_cast<std::size_t>(cell1(2, c[2])) * n[1] + cell1(1, c[1])) * n[0] + cell1(0, c[0]);
  }
  // Prescribed normal faces: walls and inflow (pressure faces are solved for).
  bool fixed(int a, int i) const {
    if (per[a]) return false;
    return i == 0 || (i == n[a] && o.upper[a] == GasBoundary::kWall);
  }
  double fixed_value(int a, const Idx& q) const {
    if (q[a] == 0 && o.lower[a] == GasBoundary::kInflow) return o.inflow_superficial_m_s / eps[cidx(q)];
    return 0.0;
  }
  // Mean of a cell field over the two cells sharing face q of component a (clamped/wrapped).
  double face_mean(const std::vector<double>& field, int a, const Idx& q) const {
    Idx lo = q;
    lo[a] -= 1;
    return 0.5 * (field[cidx(lo)] + field[cidx(q)]);
  }
  // Wrap a face index; false if it lies beyond a non-periodic boundary.
  bool wrap(int a, Idx& q) const {
    for (int d = 0; d < 3; ++d) {
      if (q[d] >= 0 && q[d] < fd[a][d]) continue;
      if (!per[d]) return false;
      q[d] = ((q[d] % fd[a][d]) + fd[a][d]) % fd[a][d];
    }
    return true;
  }
  // Velocity component b at face index q, with ghost values beyond boundaries: periodic wrap;
  // along b, zero gradient; across b, mirrored with opposite sign at walls and inflow (tangential
  // velocity 0 at the boundary), zero gradient at pressure boundaries.
  double vel(const std::array<std::vector<double>, 3>& u, int b, Idx q) const {
    double sign = 1.0;
    for (int d = 0; d < 3; ++d) {
      const int nf = fd[b][d];
      if (q[d] >= 0 && q[d] < nf) continue;
      if (per[d]) {
        q[d] = ((q[d] % nf) + nf) % nf;
      } else {
        const GasBoundary side = q[d] < 0 ? o.lower[d] : o.upper[d];
        q[d] = std::clamp(q[d], 0, nf - 1);
        if (d != b && side != GasBoundary::kPressure) sign = -sign;
      }
    }
    return sign * u[b][fidx(b, q)];
  }

  void assemble() {
    const double rho = o.density_kg_m3, mu = o.viscosity_pa_s, dt = o.dt_s;
    for (int a = 0; a < 3; ++a) {
      if (!active[a]) continue;
      const int nu = static_cast<int>(unknown[a].size());
      std::vector<Eigen::Triplet<double>> t;
      t.reserve(static_cast<std::size_t>(nu) * 7);
      rhs_fixed[a].assign(nu, 0.0);
      for (int r = 0; r < nu; ++r) {
        const Idx q = fcoord(a, unknown[a][r]);
        const double ef = face_mean(eps, a, q);
        double diag = rho * ef / dt + face_mean(k, a, q);
        for (int d = 0; d < 3; ++d) {
          if (!active[d]) continue;
          const double c0 = mu / (h[d] * h[d]);
          for (int s = -1; s <= 1; s += 2) {
            Idx g = q;
            g[d] += s;
            if (wrap(a, g)) {
              const double c = c0 * 0.5 * (ef + face_mean(eps, a, g));
              diag += c;
              const int rg = row[a][fidx(a, g)];
              if (rg < 0)
                rhs_fixed[a][r] += c * fixed_value(a, g);
              else
                t.emplace_back(r, rg, -c);
            } else if (d != a) {
              const GasBoundary side = s < 0 ? o.lower[d] : o.upper[d];
              if (side != GasBoundary::kPressure) diag += 2.0 * c0 * ef;  // ghost = -u (no-slip)
            }
          }
        }
        t.emplace_back(r, r, diag);
      }
      mom[a].set(t, nu);
    }
    // Pressure correction: A dp = s - div(eps u*), A_LR = -eps_f^2 / (a_f h^2), a_f = rho eps_f/dt + K_f.
    const int nc = static_cast<int>(o.cell_count());
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<std::size_t>(nc) * 7);
    double diag_sum = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (!active[a]) continue;
      for (int r = 0; r < static_cast<int>(unknown[a].size()); ++r) {
        const Idx q = fcoord(a, unknown[a][r]);
        const double ef = face_mean(eps, a, q);
        const double cf = ef * ef / ((rho * ef / dt + face_mean(k, a, q)) * h[a] * h[a]);
        Idx lo = q;
        lo[a] -= 1;
        const int cr = static_cast<int>(cidx(q)), cl = static_cast<int>(cidx(lo));
        if (!per[a] && q[a] == n[a]) {  // pressure face: dp = 0 at half a cell
          t.emplace_back(cl, cl, 2.0 * cf);
          diag_sum += 2.0 * cf;
        } else {
          t.emplace_back(cl, cl, cf);
          t.emplace_back(cr, cr, cf);
          t.emplace_back(cl, cr, -cf);
          t.emplace_back(cr, cl, -cf);
          diag_sum += 2.0 * cf;
        }
      }
    }
    // Without a pressure boundary the level is free: a compatible right-hand side (sum zero)
    // gives dp_0 = 0 exactly with this extra diagonal, and the system becomes SPD.
    t.emplace_back(0, 0, has_outlet ? 0.0 : diag_sum / nc);
    pres.set(t, nc);
    dirty = false;
  }

  double divergence_cell(const std::array<std::vector<double>, 3>& u, const Idx& c) const {
    double div = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (!active[a]) continue;
      Idx hi = c;
      hi[a] += 1;
      if (per[a] && hi[a] == n[a]) hi[a] = 0;
      div += (face_mean(eps, a, hi) * u[a][fidx(a, hi)] - face_mean(eps, a, c) * u[a][fidx(a, c)]) / h[a];
    }
    return div + deps[cidx(c)];  // continuity (2.1): d eps/dt + div(eps u) = 0
  }

  // Value of the transported component at an interface between points c (lower) and dn (upper)
  // along d, from the stencil um, c, dn, dd. Central: the mean. van-leer: upwind by the sign of
  // the advecting velocity, phi_f = phi_C + psi(r)/2 (phi_D - phi_C), r = (phi_C - phi_U)/(phi_D - phi_C),
  // psi(r) = (r + |r|)/(1 + |r|) (TVD; second order where smooth, first order at extrema).
  double face_value(double adv, double um, double c, double dn, double dd) const {
    if (o.convection == GasConvection::kCentral) return 0.5 * (c + dn);
    auto limited = [](double up, double cen, double down) {
      const double den = down - cen;
      if (den == 0.0) return cen;
      const double r = (cen - up) / den;
      return cen + 0.5 * (r + std::abs(r)) / (1.0 + std::abs(r)) * den;
    };
    return adv >= 0.0 ? limited(um, c, dn) : limited(dd, dn, c);
  }

  double convection(const std::array<std::vector<double>, 3>& u, int a, const Idx& q) const {
    double conv = 0.0;
    for (int d = 0; d < 3; ++d) {
      if (!active[d]) continue;
      double pt[5];  // component a at q + m e_d, m = -2..2
      for (int m = -2; m <= 2; ++m) {
        Idx r = q;
        r[d] += m;
        pt[m + 2] = vel(u, a, r);
      }
      double adv_h, adv_l, eh, el;
      if (d == a) {
        Idx cl = q;
        cl[a] -= 1;
        adv_h = 0.5 * (pt[3] + pt[2]);
        adv_l = 0.5 * (pt[2] + pt[1]);
        eh = eps[cidx(q)];
        el = eps[cidx(cl)];
      } else {
        // u_d at the edges between q and q +- e_d: mean of the two d-faces on the cells along a.
        Idx r1 = q, r2 = q, qp = q, qm = q;
        r1[a] -= 1;
        qp[d] += 1;
        qm[d] -= 1;
        adv_h = 0.5 * (vel(u, d, Idx{r1[0] + (d == 0), r1[1] + (d == 1), r1[2] + (d == 2)}) +
                       vel(u, d, Idx{r2[0] + (d == 0), r2[1] + (d == 1), r2[2] + (d == 2)}));
        adv_l = 0.5 * (vel(u, d, r1) + vel(u, d, r2));
        const double ef = face_mean(eps, a, q);
        eh = 0.5 * (ef + face_mean(eps, a, qp));
        el = 0.5 * (ef + face_mean(eps, a, qm));
      }
      const double vh = face_value(adv_h, pt[1], pt[2], pt[3], pt[4]);
      const double vl = face_value(adv_l, pt[0], pt[1], pt[2], pt[3]);
      conv += (eh * adv_h * vh - el * adv_l * vl) / h[d];
    }
    return conv;
  }
};

GasSolver::GasSolver(GasOptions options) : opt_(std::move(options)) {
  opt_.validate();
  impl_ = std::make_unique<Impl>(opt_);
  for (int a = 0; a < 3; ++a) u_[a].assign(impl_->row[a].size(), 0.0);
  p_.assign(opt_.cell_count(), 0.0);
}
GasSolver::~GasSolver() = default;
std::array<int, 3> GasSolver::face_dims(int a) const { return impl_->fd.at(a); }
std::size_t GasSolver::face_index(int a, int i, int j, int k) const { return impl_->fidx(a, Idx{i, j, k}); }
std::array<double, 3> GasSolver::face_position(int a, int i, int j, int k) const {
  std::array<double, 3> x{};
  const Idx q{i, j, k};
  for (int d = 0; d < 3; ++d) x[d] = opt_.lo_m[d] + (q[d] + (d == a ? 0.0 : 0.5)) * impl_->h[d];
  return x;
}
std::array<double, 3> GasSolver::cell_centre(int i, int j, int k) const {
  const Idx q{i, j, k};
  std::array<double, 3> x{};
  for (int d = 0; d < 3; ++d) x[d] = opt_.lo_m[d] + (q[d] + 0.5) * impl_->h[d];
  return x;
}

void GasSolver::set_porosity(const std::vector<double>& eps_f) {
  require(eps_f.size() == opt_.cell_count(), "gas solver", "porosity size", eps_f.size(),
          "== cell count " + std::to_string(opt_.cell_count()));
  for (std::size_t c = 0; c < eps_f.size(); ++c)
    require(std::isfinite(eps_f[c]) && eps_f[c] > 0.0 && eps_f[c] <= 1.0, "gas solver",
            "porosity[" + std::to_string(c) + "]", eps_f[c], "in (0, 1]");
  impl_->eps = eps_f;
  impl_->dirty = true;
}
void GasSolver::set_porosity_rate(const std::vector<double>& deps_dt_per_s) {
  require(deps_dt_per_s.size() == opt_.cell_count(), "gas solver", "porosity rate size", deps_dt_per_s.size(),
          "== cell count " + std::to_string(opt_.cell_count()));
  for (std::size_t c = 0; c < deps_dt_per_s.size(); ++c)
    require(std::isfinite(deps_dt_per_s[c]), "gas solver", "porosity rate[" + std::to_string(c) + "]",
            deps_dt_per_s[c], "finite");
  impl_->deps = deps_dt_per_s;
}
void GasSolver::set_sink(const std::vector<double>& k_kg_m3_s, const std::array<std::vector<double>, 3>& vs) {
  require(k_kg_m3_s.size() == opt_.cell_count(), "gas solver", "sink size", k_kg_m3_s.size(),
          "== cell count " + std::to_string(opt_.cell_count()));
  for (int a = 0; a < 3; ++a)
    require(vs[a].size() == opt_.cell_count(), "gas solver", std::string("solids velocity[") + kAxis[a] + "] size",
            vs[a].size(), "== cell count " + std::to_string(opt_.cell_count()));
  for (std::size_t c = 0; c < k_kg_m3_s.size(); ++c)
    require(std::isfinite(k_kg_m3_s[c]) && k_kg_m3_s[c] >= 0.0, "gas solver", "sink[" + std::to_string(c) + "]",
            k_kg_m3_s[c], "finite and >= 0");
  impl_->k = k_kg_m3_s;
  impl_->vs = vs;
  impl_->dirty = true;
}

void GasSolver::set_inflow_superficial(double u_m_s) {
  require(std::isfinite(u_m_s), "gas solver", "inflow_superficial_m_s", u_m_s, "finite");
  opt_.inflow_superficial_m_s = u_m_s;
  impl_->dirty = true;  // the prescribed faces enter the momentum right-hand side
}

std::vector<double> GasSolver::divergence() const {
  const Impl& m = *impl_;
  std::vector<double> div(opt_.cell_count());
  for (int kk = 0; kk < m.n[2]; ++kk)
    for (int j = 0; j < m.n[1]; ++j)
      for (int i = 0; i < m.n[0]; ++i) div[m.cidx(Idx{i, j, kk})] = m.divergence_cell(u_, Idx{i, j, kk});
  return div;
}

void GasSolver::step() {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  if (m.dirty) m.assemble();
  const double rho = opt_.density_kg_m3, dt = opt_.dt_s;
  // Prescribed faces.
  for (int a = 0; a < 3; ++a) {
    if (!m.active[a]) continue;
    for (std::size_t f = 0; f < u_[a].size(); ++f)
      if (m.row[a][f] < 0) u_[a][f] = m.fixed_value(a, m.fcoord(a, f));
  }
  // Explicit part of the momentum right-hand side (old velocity, convection, sources).
  std::array<Eigen::VectorXd, 3> b0;
  for (int a = 0; a < 3; ++a) {
    if (!m.active[a]) continue;
    const int nu = static_cast<int>(m.unknown[a].size());
    b0[a].resize(nu);
    for (int r = 0; r < nu; ++r) {
      const std::size_t f = m.unknown[a][r];
      const Idx q = m.fcoord(a, f);
      const double ef = m.face_mean(m.eps, a, q);
      b0[a][r] = rho * ef * u_[a][f] / dt - rho * m.convection(u_, a, q) + m.face_mean(m.k, a, q) * m.face_mean(m.vs[a], a, q) +
                 ef * rho * opt_.gravity_m_s2[a] + opt_.body_force_n_m3[a] + m.rhs_fixed[a][r];
    }
  }
  const int nc = static_cast<int>(opt_.cell_count());
  Eigen::VectorXd dp0 = Eigen::VectorXd::Zero(nc);
  for (int it = 0; it < opt_.outer_iterations; ++it) {
    // Momentum predictor with the current pressure.
    for (int a = 0; a < 3; ++a) {
      if (!m.active[a]) continue;
      const int nu = static_cast<int>(m.unknown[a].size());
      Eigen::VectorXd b = b0[a], x0(nu);
      for (int r = 0; r < nu; ++r) {
        const std::size_t f = m.unknown[a][r];
        const Idx q = m.fcoord(a, f);
        Idx lo = q;
        lo[a] -= 1;
        const double ef = m.face_mean(m.eps, a, q);
        const double grad = (!m.per[a] && q[a] == m.n[a]) ? (opt_.outlet_pressure_pa - p_[m.cidx(lo)]) / (0.5 * m.h[a])
                                                          : (p_[m.cidx(q)] - p_[m.cidx(lo)]) / m.h[a];
        b[r] -= ef * grad;
        x0[r] = u_[a][f];
      }
      const Eigen::VectorXd x = m.mom[a].solve(b, x0, summary_.linear_iterations);
      for (int r = 0; r < nu; ++r) u_[a][m.unknown[a][r]] = x[r];
    }
    // Pressure correction.
    Eigen::VectorXd rhs(nc);
    for (int kk = 0; kk < m.n[2]; ++kk)
      for (int j = 0; j < m.n[1]; ++j)
        for (int i = 0; i < m.n[0]; ++i) {
          const Idx c{i, j, kk};
          rhs[static_cast<int>(m.cidx(c))] = -m.divergence_cell(u_, c);
        }
    const Eigen::VectorXd dp = m.pres.solve(rhs, dp0, summary_.linear_iterations);
    for (int a = 0; a < 3; ++a) {
      if (!m.active[a]) continue;
      for (std::size_t r = 0; r < m.unknown[a].size(); ++r) {
        const std::size_t f = m.unknown[a][r];
        const Idx q = m.fcoord(a, f);
        Idx lo = q;
        lo[a] -= 1;
        const double ef = m.face_mean(m.eps, a, q);
        const double af = rho * ef / dt + m.face_mean(m.k, a, q);
        const double grad = (!m.per[a] && q[a] == m.n[a]) ? (0.0 - dp[static_cast<int>(m.cidx(lo))]) / (0.5 * m.h[a])
                                                          : (dp[static_cast<int>(m.cidx(q))] - dp[static_cast<int>(m.cidx(lo))]) / m.h[a];
        u_[a][f] -= ef / af * grad;
      }
    }
    for (int c = 0; c < nc; ++c) p_[c] += dp[c];
    ++summary_.outer_iterations;
  }
  // Mass defect after the step.
  double max_div = 0.0, max_flux = 0.0, hmin = 1e300;
  for (const double d : divergence()) max_div = std::max(max_div, std::abs(d));
  for (int a = 0; a < 3; ++a) {
    if (!m.active[a]) continue;
    hmin = std::min(hmin, m.h[a]);
    for (std::size_t f = 0; f < u_[a].size(); ++f) {
      max_flux = std::max(max_flux, std::abs(m.face_mean(m.eps, a, m.fcoord(a, f)) * u_[a][f]));
      summary_.max_courant = std::max(summary_.max_courant, std::abs(u_[a][f]) * dt / m.h[a]);
    }
  }
  summary_.max_divergence_per_s = max_div;
  summary_.relative_mass_defect = max_flux > 0 ? max_div * hmin / max_flux : 0.0;
  ++summary_.steps;
  summary_.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void GasSolver::advance(int steps) {
  require(steps >= 0, "gas solver", "steps", steps, ">= 0");
  for (int s = 0; s < steps; ++s) step();
}

}  // namespace ect::sim::dpm
