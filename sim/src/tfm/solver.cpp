#include "ect/sim/tfm/solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <cstdio>
#include <cstdlib>

#include "../dpm/state_bytes.hpp"

namespace ect::sim::tfm {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
constexpr double kPi = std::numbers::pi;
constexpr double kMassFloor = 1e-6;     // floor of eps_k in the inertia of a face or cell (empty cells)
constexpr double kEpsGuard = 1e-6;      // eps_s stays below the radial limit by this much
constexpr double kNegativeTolerance = 1e-9;  // eps_s below -this after the update = a failed step
constexpr std::uint64_t kStateMagic = 0x31766d66742d6365ULL;  // "ect-tfm1"

// Face kinds.
enum : std::uint8_t { kClosed = 0, kInterior = 1, kInflow = 2, kOutlet = 3 };

// TVD limiter psi(r) of the face value phi_U + 0.5 psi(r) (phi_D - phi_U).
inline double limiter(TfmConvection c, double r) {
  switch (c) {
    case TfmConvection::kUpwind:
      return 0.0;
    case TfmConvection::kVanLeer:
      return (r + std::fabs(r)) / (1.0 + std::fabs(r));
    case TfmConvection::kSuperbee:
      return std::max({0.0, std::min(2.0 * r, 1.0), std::min(r, 2.0)});
  }
  return 0.0;
}

// One SPD system on the domain cells whose pattern (a graph Laplacian plus a diagonal) never changes.
struct CellSystem {
  TfmLinearSolver kind = TfmLinearSolver::kDirect;
  double tolerance = 1e-10;
  SpMat a;
  std::vector<double*> diag;                 // per unknown
  std::vector<std::array<double*, 4>> face;  // per interior face: (L,L), (R,R), (L,R), (R,L)
  Eigen::SimplicialLDLT<SpMat> ldlt;
  Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::IncompleteCholesky<double>> cg;
  // Jacobi-preconditioned CG for the theta system (the mass term 1.5 eps_s rho_s / dt dominates the
  // conduction), started from a guess that is part of the state, so a restart repeats it exactly.
  bool jacobi = false;
  Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> jcg;
  bool analysed = false;
  Eigen::VectorXd x;

  // Sets the matrix to diag(d) + sum over faces w_f (e_L - e_R)(e_L - e_R)^T and factorises it.
  void assemble(const std::vector<double>& d, const std::vector<double>& w) {
    for (std::size_t i = 0; i < diag.size(); ++i) *diag[i] = d[i];
    for (std::size_t f = 0; f < face.size(); ++f) {
      *face[f][0] += w[f];
      *face[f][1] += w[f];
      *face[f][2] = -w[f];
      *face[f][3] = -w[f];
    }
    if (jacobi) {
      jcg.setTolerance(tolerance);
      jcg.setMaxIterations(std::max<long>(1000, 4 * a.rows()));
      jcg.compute(a);
    } else if (kind == TfmLinearSolver::kDirect) {
      if (!analysed) ldlt.analyzePattern(a);
      ldlt.factorize(a);
      if (ldlt.info() != Eigen::Success) throw Error("tfm solver: LDLT factorisation failed (matrix not SPD)");
    } else {
      cg.setTolerance(tolerance);
      cg.setMaxIterations(std::max<long>(1000, 4 * a.rows()));
      if (!analysed) cg.analyzePattern(a);
      cg.factorize(a);
      if (cg.info() != Eigen::Success) throw Error("tfm solver: incomplete Cholesky failed");
    }
    analysed = true;
  }
  // Solves in place (b in, x out); returns false if ICCG failed.
  bool solve(Eigen::VectorXd& b, long& iterations) {
    if (jacobi) {
      x = jcg.solveWithGuess(b, x);  // x: the caller's guess
      iterations += jcg.iterations();
      b = x;
      return jcg.info() == Eigen::Success;
    }
    if (kind == TfmLinearSolver::kDirect) {
      b = ldlt.solve(b);
      return ldlt.info() == Eigen::Success;
    }
    if (x.size() != b.size()) x = Eigen::VectorXd::Zero(b.size());
    x = cg.solveWithGuess(b, x);
    iterations += cg.iterations();
    b = x;
    return cg.info() == Eigen::Success;
  }
};

}  // namespace

void TfmOptions::validate() const {
  const std::string w = "tfm options";
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::string("xyz").substr(static_cast<std::size_t>(a), 1);
    require(cells[a] >= 1 && cells[a] <= 4096, w, "cells." + ax, cells[a], "in [1, 4096]");
    require(std::isfinite(size_m[a]) && size_m[a] > 0.0, w, "size_m." + ax, size_m[a], "finite and > 0");
  }
  require(cells[2] >= 2, w, "cells.z", cells[2], ">= 2 (a vertical bed)");
  require(cell_count() <= 50'000'000L, w, "cells (total)", cell_count(), "<= 5e7");
  require(mask.empty() || static_cast<long>(mask.size()) == cell_count(), w, "mask (entries)", mask.size(),
          "empty or nx*ny*nz = " + std::to_string(cell_count()));
  closures.validate();
  require(std::isfinite(gas_density_kg_m3) && gas_density_kg_m3 > 0.0, w, "gas_density_kg_m3", gas_density_kg_m3,
          "finite and > 0");
  require(std::isfinite(gas_viscosity_pa_s) && gas_viscosity_pa_s > 0.0, w, "gas_viscosity_pa_s",
          gas_viscosity_pa_s, "finite and > 0");
  require(std::isfinite(gravity_m_s2) && gravity_m_s2 >= 0.0, w, "gravity_m_s2", gravity_m_s2, "finite and >= 0");
  require(std::isfinite(superficial_velocity_m_s) && superficial_velocity_m_s >= 0.0, w, "superficial_velocity_m_s",
          superficial_velocity_m_s, "finite and >= 0");
  require(std::isfinite(specularity) && specularity >= 0.0 && specularity <= 1.0, w, "specularity", specularity,
          "in [0, 1]");
  require(std::isfinite(iccg_tolerance) && iccg_tolerance > 0.0 && iccg_tolerance < 1e-3, w, "iccg_tolerance",
          iccg_tolerance, "in (0, 1e-3)");
  require(std::isfinite(dt_s) && dt_s > 0.0 && dt_s <= 1.0, w, "dt_s", dt_s, "in (0, 1] s");
  require(std::isfinite(dt_min_s) && dt_min_s > 0.0 && dt_min_s <= dt_s, w, "dt_min_s", dt_min_s,
          "in (0, dt_s = " + detail::to_text(dt_s) + "]");
  require(std::isfinite(dt_max_s) && dt_max_s >= dt_s && dt_max_s <= 1.0, w, "dt_max_s", dt_max_s,
          "in [dt_s = " + detail::to_text(dt_s) + ", 1] s");
  require(std::isfinite(max_courant) && max_courant > 0.0 && max_courant <= 1.0, w, "max_courant", max_courant,
          "in (0, 1]");
  require(std::isfinite(theta_max_m2_s2) && theta_max_m2_s2 > kThetaMin, w, "theta_max_m2_s2", theta_max_m2_s2,
          "finite and > 1e-12");
  require(std::isfinite(theta_initial_m2_s2) && theta_initial_m2_s2 >= kThetaMin &&
              theta_initial_m2_s2 <= theta_max_m2_s2,
          w, "theta_initial_m2_s2", theta_initial_m2_s2, "in [1e-12, theta_max_m2_s2]");
  require(threads >= 1 && threads <= 256, w, "threads", threads, "in [1, 256]");
  require(parallel_min_cells >= 0, w, "parallel_min_cells", parallel_min_cells, ">= 0");
  require(!(frozen_solids && !solve_gas), w, "frozen_solids", "true", "needs solve_gas = true");
}

struct TfmSolver::Impl {
  const TfmOptions& o;
  int n[3];
  double h[3], area[3], vol;
  bool active[3];  // axis with more than one cell: has a velocity component
  std::vector<std::uint8_t> dom;   // per cell
  std::vector<long> unknown;       // per cell: index of the unknown or -1
  std::vector<long> cell_of;       // per unknown
  std::array<std::vector<std::uint8_t>, 3> kind;  // per face
  std::array<std::vector<long>, 3> face_l, face_r;  // neighbour cells (-1 outside)
  std::array<std::vector<long>, 3> interior_id;     // per face: index in the interior-face list or -1
  struct IFace {
    int axis;
    long f, l, r;
  };
  std::vector<IFace> ifaces;
  std::vector<long> outlet_cells;  // cells with an outlet face above
  std::vector<long> inflow_cells;
  CellSystem sys;        // pressure
  CellSystem theta_sys;  // theta (Jacobi CG)
  std::string solver_name;

  // Work arrays.
  std::vector<double> g0, ps, dps, emu_s, elam_s, ekap, gcoef, beta, psf;
  std::array<std::vector<double>, 3> ucg, ucs;  // cell-centred velocities
  std::array<std::vector<double>, 3> ug0, us0, dg, ds, asf, phi0, dm;  // per face
  std::vector<double> sig_g[3], sig_s[3];  // normal stresses per cell
  std::vector<double> divs;                // div u_s per cell (new velocities)
  std::vector<double> diag, wface;  // system assembly
  Eigen::VectorXd rhs;
  long cap_hits = 0;
  std::vector<double> w_as, w_th, w_p;  // step work copies of the state
  std::array<std::vector<double>, 3> w_ug, w_us, w_phi;

  explicit Impl(const TfmOptions& opt) : o(opt) {
    for (int a = 0; a < 3; ++a) {
      n[a] = opt.cells[a];
      h[a] = opt.spacing(a);
      active[a] = n[a] > 1;
    }
    area[0] = h[1] * h[2];
    area[1] = h[0] * h[2];
    area[2] = h[0] * h[1];
    vol = h[0] * h[1] * h[2];
    const long nc = opt.cell_count();
    dom.assign(static_cast<std::size_t>(nc), 1);
    if (!opt.mask.empty()) dom = opt.mask;
    unknown.assign(static_cast<std::size_t>(nc), -1);
    for (long c = 0; c < nc; ++c)
      if (dom[c]) {
        unknown[c] = static_cast<long>(cell_of.size());
        cell_of.push_back(c);
      }
    if (cell_of.empty()) throw OptionError("tfm options: mask has no domain cell");
    build_tables();
    for (int a = 0; a < 3; ++a) {
      const auto fd = dims(a);
      const long nf = static_cast<long>(fd[0]) * fd[1] * fd[2];
      kind[a].assign(nf, kClosed);
      face_l[a].assign(nf, -1);
      face_r[a].assign(nf, -1);
      interior_id[a].assign(nf, -1);
      for (int k = 0; k < fd[2]; ++k)
        for (int j = 0; j < fd[1]; ++j)
          for (int i = 0; i < fd[0]; ++i) {
            const long f = (static_cast<long>(k) * fd[1] + j) * fd[0] + i;
            int idx[3] = {i, j, k};
            const int ia = idx[a];
            long l = -1, r = -1;
            if (ia < n[a]) r = cell(idx);
            if (ia > 0) {
              idx[a] = ia - 1;
              l = cell(idx);
            }
            if (l >= 0 && !dom[l]) l = -1;
            if (r >= 0 && !dom[r]) r = -1;
            face_l[a][f] = l;
            face_r[a][f] = r;
            if (l >= 0 && r >= 0) {
              kind[a][f] = kInterior;
              interior_id[a][f] = static_cast<long>(ifaces.size());
              ifaces.push_back({a, f, l, r});
            } else if (a == 2 && ia == 0 && r >= 0) {
              kind[a][f] = kInflow;
              inflow_cells.push_back(r);
            } else if (a == 2 && ia == n[2] && l >= 0) {
              kind[a][f] = kOutlet;
              outlet_cells.push_back(l);
            }
          }
    }
    if (outlet_cells.empty()) throw OptionError("tfm options: no domain cell touches the top (no gas outlet)");
    // Linear system pattern.
    const long nu = static_cast<long>(cell_of.size());
    TfmLinearSolver kindsel = opt.linear_solver;
    if (kindsel == TfmLinearSolver::kAuto) kindsel = nu <= 20000 ? TfmLinearSolver::kDirect : TfmLinearSolver::kIccg;
    solver_name = kindsel == TfmLinearSolver::kDirect ? "direct" : "iccg";
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<std::size_t>(nu + 4 * static_cast<long>(ifaces.size())));
    for (long u = 0; u < nu; ++u) t.emplace_back(u, u, 1.0);
    for (const auto& fc : ifaces) {
      t.emplace_back(unknown[fc.l], unknown[fc.r], 0.0);
      t.emplace_back(unknown[fc.r], unknown[fc.l], 0.0);
    }
    theta_sys.jacobi = true;
    for (CellSystem* sy : {&sys, &theta_sys}) {
      sy->kind = kindsel;
      sy->tolerance = opt.iccg_tolerance;
      sy->a.resize(nu, nu);
      sy->a.setFromTriplets(t.begin(), t.end());
      sy->a.makeCompressed();
      sy->diag.resize(static_cast<std::size_t>(nu));
      for (long u = 0; u < nu; ++u) sy->diag[u] = &sy->a.coeffRef(u, u);
      sy->face.resize(ifaces.size());
      for (std::size_t q = 0; q < ifaces.size(); ++q) {
        const long ul = unknown[ifaces[q].l], ur = unknown[ifaces[q].r];
        sy->face[q] = {&sy->a.coeffRef(ul, ul), &sy->a.coeffRef(ur, ur), &sy->a.coeffRef(ul, ur),
                       &sy->a.coeffRef(ur, ul)};
      }
    }
    for (auto* v : {&g0, &ps, &dps, &emu_s, &elam_s, &ekap, &gcoef, &beta, &psf, &divs})
      v->assign(static_cast<std::size_t>(nc), 0.0);
    for (int a = 0; a < 3; ++a) {
      ucg[a].assign(nc, 0.0);
      ucs[a].assign(nc, 0.0);
      sig_g[a].assign(nc, 0.0);
      sig_s[a].assign(nc, 0.0);
      const long nf = static_cast<long>(kind[a].size());
      for (auto* v : {&ug0[a], &us0[a], &dg[a], &ds[a], &asf[a], &phi0[a], &dm[a]}) v->assign(nf, 0.0);
    }
    diag.assign(static_cast<std::size_t>(nu), 0.0);
    wface.assign(ifaces.size(), 0.0);
    rhs.resize(nu);
  }

  std::array<int, 3> dims(int a) const {
    std::array<int, 3> d{n[0], n[1], n[2]};
    d[a] += 1;
    return d;
  }
  long cell(const int idx[3]) const { return (static_cast<long>(idx[2]) * n[1] + idx[1]) * n[0] + idx[0]; }
  // Stride of face index along axis b for faces of component a.
  long fstride(int a, int b) const {
    const auto d = dims(a);
    return b == 0 ? 1L : (b == 1 ? static_cast<long>(d[0]) : static_cast<long>(d[0]) * d[1]);
  }
  long cstride(int b) const { return b == 0 ? 1L : (b == 1 ? static_cast<long>(n[0]) : static_cast<long>(n[0]) * n[1]); }
  // Face of component a at the lower (upper = false) or upper side of cell c (tables: these sit in the
  // innermost loops, where integer divisions would dominate).
  long cell_face(int a, long c, bool upper) const { return upper ? cf_hi[a][c] : cf_lo[a][c]; }
  // Index of cell c along axis b.
  long coord(long c, int b) const { return idx[b][c]; }
  // Neighbour of cell c along b (side s = -1 or +1), or -1 (box side or masked).
  long neighbour(long c, int b, int s) const { return nbr[b][s > 0 ? 1 : 0][c]; }

  std::array<std::vector<long>, 3> cf_lo, cf_hi;
  std::array<std::vector<int>, 3> idx;
  std::array<std::array<std::vector<long>, 2>, 3> nbr;

  void build_tables() {
    const long nc = o.cell_count();
    for (int a = 0; a < 3; ++a) {
      cf_lo[a].resize(nc);
      cf_hi[a].resize(nc);
      idx[a].resize(nc);
      nbr[a][0].resize(nc);
      nbr[a][1].resize(nc);
    }
    for (long c = 0; c < nc; ++c) {
      const long i3[3] = {c % n[0], (c / n[0]) % n[1], c / (static_cast<long>(n[0]) * n[1])};
      for (int a = 0; a < 3; ++a) {
        idx[a][c] = static_cast<int>(i3[a]);
        const auto d = dims(a);
        long q[3] = {i3[0], i3[1], i3[2]};
        cf_lo[a][c] = (q[2] * d[1] + q[1]) * d[0] + q[0];
        q[a] += 1;
        cf_hi[a][c] = (q[2] * d[1] + q[1]) * d[0] + q[0];
        for (int side = 0; side < 2; ++side) {
          const long qq = i3[a] + (side ? 1 : -1);
          long nb = -1;
          if (qq >= 0 && qq < n[a]) {
            nb = c + (side ? 1 : -1) * cstride(a);
            if (!dom[nb]) nb = -1;
          }
          nbr[a][side][c] = nb;
        }
      }
    }
  }
};

TfmSolver::TfmSolver(TfmOptions options) : opt_(std::move(options)) {
  opt_.validate();
  impl_ = std::make_unique<Impl>(opt_);
  const long nc = opt_.cell_count();
  eps_s_.assign(nc, 0.0);
  theta_.assign(nc, opt_.theta_initial_m2_s2);
  p_.assign(nc, 0.0);
  for (int a = 0; a < 3; ++a) {
    ug_[a].assign(impl_->kind[a].size(), 0.0);
    us_[a].assign(impl_->kind[a].size(), 0.0);
    phi_[a].assign(impl_->kind[a].size(), 0.0);
  }
  dt_ = opt_.dt_s;
  summary_.linear_solver = impl_->solver_name;
  summary_.dt_s = dt_;
}

TfmSolver::~TfmSolver() = default;

long TfmSolver::domain_cell_count() const { return static_cast<long>(impl_->cell_of.size()); }
bool TfmSolver::in_domain(long c) const { return c >= 0 && c < cell_count() && impl_->dom[c] != 0; }
std::array<double, 3> TfmSolver::cell_centre(long c) const {
  std::array<double, 3> x{};
  for (int b = 0; b < 3; ++b) x[b] = (static_cast<double>(impl_->coord(c, b)) + 0.5) * impl_->h[b];
  return x;
}
std::array<int, 3> TfmSolver::face_dims(int a) const { return impl_->dims(a); }
long TfmSolver::face_index(int a, int i, int j, int k) const {
  const auto d = impl_->dims(a);
  return (static_cast<long>(k) * d[1] + j) * d[0] + i;
}

std::vector<double> TfmSolver::cell_velocity(bool solids, int a) const {
  const auto& u = solids ? us_[a] : ug_[a];
  std::vector<double> out(static_cast<std::size_t>(cell_count()), 0.0);
  for (long c = 0; c < cell_count(); ++c)
    if (impl_->dom[c]) out[c] = 0.5 * (u[impl_->cell_face(a, c, false)] + u[impl_->cell_face(a, c, true)]);
  return out;
}

void TfmSolver::set_superficial_velocity(double u_m_s) {
  require(std::isfinite(u_m_s) && u_m_s >= 0.0, "tfm solver", "superficial_velocity_m_s", u_m_s, "finite and >= 0");
  opt_.superficial_velocity_m_s = u_m_s;
}

double TfmSolver::solids_volume_m3() const {
  double s = 0.0;
  for (long c : impl_->cell_of) s += eps_s_[c];
  return s * impl_->vol;
}

void TfmSolver::start() {
  if (started_) return;
  const double lim = radial_limit(opt_.closures.ktgf.radial, opt_.closures.ktgf.eps_s_max) - kEpsGuard;
  for (long c : impl_->cell_of) {
    require(std::isfinite(eps_s_[c]) && eps_s_[c] >= 0.0 && eps_s_[c] <= lim, "tfm initial state",
            "eps_s of cell " + std::to_string(c), eps_s_[c], "finite and in [0, " + detail::to_text(lim) + "]");
    require(std::isfinite(theta_[c]) && theta_[c] >= 0.0, "tfm initial state", "theta of cell " + std::to_string(c),
            theta_[c], "finite and >= 0");
    theta_[c] = std::clamp(theta_[c], kThetaMin, opt_.theta_max_m2_s2);
  }
  for (int a = 0; a < 3; ++a)
    for (std::size_t f = 0; f < ug_[a].size(); ++f) {
      require(std::isfinite(ug_[a][f]) && std::isfinite(us_[a][f]), "tfm initial state", "velocity face",
              static_cast<long>(f), "finite");
      if (impl_->kind[a][f] == kClosed || (a == 1 && !impl_->active[1]) || (a == 0 && !impl_->active[0])) {
        ug_[a][f] = 0.0;
        us_[a][f] = 0.0;
      }
    }
  // The mixture flux of the initial velocities (face fractions: means of the neighbours; the first
  // pressure solve makes it divergence-free).
  for (int a = 0; a < 3; ++a)
    for (std::size_t f = 0; f < phi_[a].size(); ++f) {
      const long l = impl_->face_l[a][f], r = impl_->face_r[a][f];
      const double es = l >= 0 && r >= 0 ? 0.5 * (eps_s_[l] + eps_s_[r]) : (l >= 0 ? eps_s_[l] : (r >= 0 ? eps_s_[r] : 0.0));
      phi_[a][f] = impl_->kind[a][f] == kClosed ? 0.0 : (1.0 - es) * ug_[a][f] + es * us_[a][f];
      if (impl_->kind[a][f] == kInflow) phi_[a][f] = opt_.superficial_velocity_m_s;
    }
  summary_.solids_volume_initial_m3 = solids_volume_m3();
  summary_.solids_volume_m3 = summary_.solids_volume_initial_m3;
  summary_.dt_min_used_s = std::numeric_limits<double>::infinity();
  started_ = true;
}

// The step proper. Reads the state at time n from the solver's vectors and overwrites them.
// Returns "" or a description of the failure.
static std::string tfm_step_impl(TfmSolver::Impl& m, const TfmOptions& o, double dt, std::vector<double>& as,
                                 std::vector<double>& th, std::vector<double>& p, std::array<std::vector<double>, 3>& ug,
                                 std::array<std::vector<double>, 3>& us, std::array<std::vector<double>, 3>& phi,
                                 const std::array<std::vector<double>, 3>& usn_old, TfmSummary& sum,
                                 double& max_courant_step, double& solids_pressure_dt) {
  const auto& ko = o.closures.ktgf;
  const double rho_s = ko.rho_s_kg_m3, rho_g = o.gas_density_kg_m3, mu_g = o.gas_viscosity_pa_s;
  const double e = ko.restitution, d = ko.d_m;
  const double lim = radial_limit(ko.radial, ko.eps_s_max) - kEpsGuard;
  const long nu = static_cast<long>(m.cell_of.size());
  // Threads only pay on large grids (a parallel region costs microseconds; 2-D beds have ~1e3 cells).
  const int nt = nu >= o.parallel_min_cells ? o.threads : 1;
  const bool gas = o.solve_gas, frozen = o.frozen_solids;
  const JohnsonJacksonFriction* fric = nullptr;
  std::unique_ptr<JohnsonJacksonFriction> fric_holder;
  if (o.closures.friction == FrictionModel::kJohnsonJackson) {
    fric_holder = std::make_unique<JohnsonJacksonFriction>(o.closures.johnson_jackson);
    fric = fric_holder.get();
  }
  const bool plastic = o.closures.friction == FrictionModel::kPlastic;
  const double hmin = std::min({m.active[0] ? m.h[0] : 1e30, m.active[1] ? m.h[1] : 1e30, m.h[2]});
  // Cap of the solids kinematic viscosity (explicit stresses; binds in nearly empty cells only).
  const double nu_cap = 0.05 * hmin * hmin / o.dt_max_s;

  // 1. Closures and cell velocities at time n.
  long caps = 0;
  double dps_max = 0.0;
#pragma omp parallel for num_threads(nt) schedule(static) reduction(+ : caps) reduction(max : dps_max)
  for (long u = 0; u < nu; ++u) {
    const long c = m.cell_of[u];
    for (int a = 0; a < 3; ++a) {
      m.ucg[a][c] = 0.5 * (ug[a][m.cell_face(a, c, false)] + ug[a][m.cell_face(a, c, true)]);
      m.ucs[a][c] = 0.5 * (us[a][m.cell_face(a, c, false)] + us[a][m.cell_face(a, c, true)]);
    }
    const double a_s = std::clamp(as[c], 0.0, lim), t = std::max(th[c], kThetaMin);
    const KtgfPoint kp = ktgf_point(ko, a_s, t);
    m.g0[c] = kp.g0;
    m.ps[c] = kp.p_s;
    double emu = kp.eps_mu_s, elam = a_s * kp.lambda_s;
    m.dps[c] = kp.dp_s_deps;
    m.psf[c] = 0.0;
    if (fric) {
      m.psf[c] = fric->pressure(a_s);
      // Johnson-Jackson: central difference inside [0, lim] (its floor makes it piecewise).
      const double hd = 1e-7, lo = std::max(0.0, a_s - hd), hi = std::min(lim, a_s + hd);
      const double dfp = (fric->pressure(hi) - fric->pressure(lo)) / (hi - lo);
      m.dps[c] += dfp;
      emu += a_s * fric->viscosity(a_s);
    } else if (plastic) {
      m.psf[c] = o.closures.plastic.pressure(a_s);
      m.dps[c] += o.closures.plastic.derivative(a_s);
    }
    // The wave limit counts cells that hold solids (in a nearly empty cell the wave carries nothing;
    // Sinclair-Jackson's dg0/deps is infinite at eps_s -> 0).
    if (a_s > kMassFloor && std::isfinite(m.dps[c])) dps_max = std::max(dps_max, m.dps[c]);
    const double mass_s = rho_s * std::max(a_s, kMassFloor);
    if ((emu + std::max(elam, 0.0)) > nu_cap * mass_s) {
      const double f = nu_cap * mass_s / (emu + std::max(elam, 0.0));
      emu *= f;
      elam *= f;
      ++caps;
    }
    m.emu_s[c] = emu;
    m.elam_s[c] = elam;
    m.ekap[c] = kp.eps_kappa_s;
    m.gcoef[c] = kp.gamma_coef;
    if (gas) {
      double slip2 = 0.0;
      for (int a = 0; a < 3; ++a) slip2 += (m.ucg[a][c] - m.ucs[a][c]) * (m.ucg[a][c] - m.ucs[a][c]);
      const double re = (1.0 - a_s) * rho_g * std::sqrt(slip2) * d / mu_g;
      m.beta[c] = a_s > 0.0 ? tfm_drag_beta(o.closures.drag, a_s, re, mu_g, d) : 0.0;
    } else {
      m.beta[c] = 0.0;
    }
  }
  m.cap_hits += caps;
  // The explicit solids pressure carries compaction waves at c = sqrt((dp_s/deps_s) / rho_s): the next
  // step stays below half a cell per wave transit.
  solids_pressure_dt = dps_max > 0.0 && !frozen ? 0.5 * hmin / std::sqrt(dps_max / rho_s)
                                                : std::numeric_limits<double>::infinity();

  // Velocity gradients at cell centres and normal stresses sigma_aa = 2 mu du_a/dx_a + (lambda - 2/3 mu) div u.
  auto cell_normal_stress = [&](bool solids) {
    const auto& uf = solids ? us : ug;
    auto* sig = solids ? m.sig_s : m.sig_g;
#pragma omp parallel for num_threads(nt) schedule(static)
    for (long u = 0; u < nu; ++u) {
      const long c = m.cell_of[u];
      double dd[3], div = 0.0;
      for (int a = 0; a < 3; ++a) {
        dd[a] = (uf[a][m.cell_face(a, c, true)] - uf[a][m.cell_face(a, c, false)]) / m.h[a];
        div += dd[a];
      }
      const double emu = solids ? m.emu_s[c] : (1.0 - std::clamp(as[c], 0.0, 1.0)) * mu_g;
      const double elam = solids ? m.elam_s[c] : 0.0;
      for (int a = 0; a < 3; ++a) sig[a][c] = 2.0 * emu * dd[a] + (elam - 2.0 / 3.0 * emu) * div;
    }
  };
  cell_normal_stress(false);
  if (!frozen) cell_normal_stress(true);

  // Effective viscosity of a phase in a cell.
  auto emu_of = [&](bool solids, long c) {
    return solids ? m.emu_s[c] : (1.0 - std::clamp(as[c], 0.0, 1.0)) * mu_g;
  };

  // Explicit force per unit volume on face f of component a for one phase: convection + stresses.
  // Also returns in `diag` the coefficient D of -D u_f in the stress part, which the predictor treats
  // point-implicitly ((m + dt D) u1 = m u0 + dt (F + D u0)): stable where a nearly empty face sees the
  // viscosity of dense neighbours.
  auto explicit_force = [&](bool solids, int a, long f, long l, long r, double mass, double& diag) {
    const auto& uf = solids ? us : ug;
    const auto* sig = solids ? m.sig_s : m.sig_g;
    const double ua = uf[a][f];
    // Convection, first-order upwind, driven by the phase's volume fluxes (eps_sF u_s, or
    // phi - eps_sF u_s for the gas): rho sum_in |F| (u_nb - u_f) / h over the face's control volume. It
    // is the conservative form minus the continuity equation, with the transport's own face fractions,
    // so the momentum carried equals the mass carried. Point-implicit like the stresses (the inflow
    // coefficients join `diag`), hence stable at any Courant number.
    (void)mass;
    auto vflux = [&](int b, long face) {
      return solids ? m.asf[b][face] * us[b][face] : phi[b][face] - m.asf[b][face] * us[b][face];
    };
    const double rho = solids ? rho_s : rho_g;
    double force = 0.0;
    double cdiag = 0.0;
    {
      const long sa = m.fstride(a, a);
      const double fr = 0.5 * (vflux(a, f) + vflux(a, f + sa)), fl = 0.5 * (vflux(a, f - sa) + vflux(a, f));
      if (fr < 0.0) {
        force += -fr * (uf[a][f + sa] - ua) / m.h[a];
        cdiag += -fr / m.h[a];
      }
      if (fl > 0.0) {
        force += fl * (uf[a][f - sa] - ua) / m.h[a];
        cdiag += fl / m.h[a];
      }
      for (int b = 0; b < 3; ++b) {
        if (b == a || !m.active[b]) continue;
        const long sb = m.fstride(a, b);
        const double fu = 0.5 * (vflux(b, m.cell_face(b, l, true)) + vflux(b, m.cell_face(b, r, true)));
        const double fd = 0.5 * (vflux(b, m.cell_face(b, l, false)) + vflux(b, m.cell_face(b, r, false)));
        if (fu < 0.0 && m.neighbour(l, b, 1) >= 0 && m.neighbour(r, b, 1) >= 0) {
          force += -fu * (uf[a][f + sb] - ua) / m.h[b];
          cdiag += -fu / m.h[b];
        }
        if (fd > 0.0 && m.neighbour(l, b, -1) >= 0 && m.neighbour(r, b, -1) >= 0) {
          force += fd * (uf[a][f - sb] - ua) / m.h[b];
          cdiag += fd / m.h[b];
        }
      }
    }
    force *= rho;
    // Stress divergence.
    force += (sig[a][r] - sig[a][l]) / m.h[a];
    {
      auto nd = [&](long c) {
        const double mu = emu_of(solids, c), la = solids ? m.elam_s[c] : 0.0;
        return std::max(4.0 / 3.0 * mu + la, 0.0);
      };
      diag = (nd(l) + nd(r)) / (m.h[a] * m.h[a]) + rho * cdiag;
    }
    for (int b = 0; b < 3; ++b) {
      if (b == a || !m.active[b]) continue;
      const long sb = m.fstride(a, b);
      double edge[2] = {0.0, 0.0};  // lower, upper
      for (int side = 0; side < 2; ++side) {
        const int s = side == 0 ? -1 : 1;
        const long ln = m.neighbour(l, b, s), rn = m.neighbour(r, b, s);
        const bool box_side = (s < 0 && m.coord(r, b) == 0) || (s > 0 && m.coord(r, b) + 1 == m.n[b]);
        if (ln >= 0 && rn >= 0) {
          const long fn = f + s * sb;
          const double dub = s > 0 ? (uf[a][fn] - ua) / m.h[b] : (ua - uf[a][fn]) / m.h[b];
          // du_b/dx_a at the edge: b-faces on the edge's side of l and r.
          const double dba = (uf[b][m.cell_face(b, r, s > 0)] - uf[b][m.cell_face(b, l, s > 0)]) / m.h[a];
          const double mu_e = 0.25 * (emu_of(solids, l) + emu_of(solids, r) + emu_of(solids, ln) + emu_of(solids, rn));
          edge[side] = mu_e * (dub + dba);
          diag += mu_e / (m.h[b] * m.h[b]);
          continue;
        }
        // A wall (box side or masked cell) or the bottom / top of the bed.
        double uw;
        bool slip;
        if (b == 2 && box_side && s > 0) {
          slip = true;  // top outlet: zero gradient
          uw = ua;
        } else if (b == 2 && box_side && s < 0) {
          slip = false;  // distributor: no-slip for both phases
          uw = 0.0;
        } else if (o.wall == TfmWall::kSlip) {
          slip = true;
          uw = ua;
        } else if (!solids) {
          slip = false;
          uw = 0.0;
        } else {
          // Johnson-Jackson partial slip: u_w = u_P / (1 + c h/2).
          const double a_s = 0.5 * (std::clamp(as[l], 0.0, lim) + std::clamp(as[r], 0.0, lim));
          const double g0f = 0.5 * (m.g0[l] + m.g0[r]), tf = std::max(0.5 * (th[l] + th[r]), kThetaMin);
          const double emu_f = 0.5 * (m.emu_s[l] + m.emu_s[r]);
          const double cjj = emu_f > 0.0 ? kPi * a_s * a_s * g0f * o.specularity * std::sqrt(3.0 * tf) * rho_s /
                                               (6.0 * ko.eps_s_max * emu_f)
                                         : 0.0;
          uw = ua / (1.0 + cjj * 0.5 * m.h[b]);
          slip = false;
        }
        if (slip) continue;
        const double mu_e = 0.5 * (emu_of(solids, l) + emu_of(solids, r));
        edge[side] = s > 0 ? mu_e * (uw - ua) / (0.5 * m.h[b]) : mu_e * (ua - uw) / (0.5 * m.h[b]);
        if (ua != 0.0) diag += std::max(mu_e * (1.0 - uw / ua), 0.0) / (0.5 * m.h[b] * m.h[b]);
      }
      force += (edge[1] - edge[0]) / m.h[b];
    }
    return force;
  };

  // TVD face value of eps_s for a solids flux in +a (positive) or -a direction.
  auto tvd_face = [&](int a, long l, long r, bool positive) {
    const long up = positive ? l : r, dn = positive ? r : l;
    const int s = positive ? -1 : 1;  // direction of the far-upwind neighbour
    const double au = std::clamp(as[up], 0.0, lim), ad = std::clamp(as[dn], 0.0, lim);
    const long far = m.neighbour(up, a, s);
    const double aff = far >= 0 ? std::clamp(as[far], 0.0, lim) : au;
    const double den = ad - au;
    const double rr = std::fabs(den) > 1e-14 ? (au - aff) / den : 0.0;
    return au + 0.5 * limiter(o.convection, rr) * den;
  };
  // Face fractions of the fluxes, upwind along the solids velocity at time n: the momentum predictor,
  // the pressure equation and the transport use the same ones.
  for (const auto& fc : m.ifaces) {
    const double dir = us[fc.axis][fc.f];
    m.asf[fc.axis][fc.f] = tvd_face(fc.axis, fc.l, fc.r, dir >= 0.0);
  }


  // 2. Momentum predictor per face: u_k = u_k0 - D_k dp/dx_a.
  const double g = o.gravity_m_s2;
  for (int a = 0; a < 3; ++a) {
    if (!m.active[a]) continue;
    const long nf = static_cast<long>(m.kind[a].size());
    const double grav = a == 2 ? -g : 0.0;
#pragma omp parallel for num_threads(nt) schedule(static)
    for (long f = 0; f < nf; ++f) {
      const std::uint8_t k = m.kind[a][f];
      m.ug0[a][f] = m.us0[a][f] = m.dg[a][f] = m.ds[a][f] = 0.0;
      if (k == kClosed || k == kInflow) continue;
      if (k == kOutlet) {
        // Gas only, solids held: the top cell's drag with u_s = 0, gravity, no convection or stress.
        const long c = m.face_l[a][f];
        const double ag = 1.0 - std::clamp(as[c], 0.0, lim);
        const double mg = rho_g * ag, b = dt * m.beta[c];
        if (!gas) continue;
        m.ug0[a][f] = (mg * ug[a][f] + dt * ag * rho_g * grav) / (mg + b);
        m.dg[a][f] = dt * ag / (mg + b);
        continue;
      }
      const long l = m.face_l[a][f], r = m.face_r[a][f];
      const double asl = std::clamp(as[l], 0.0, lim), asr = std::clamp(as[r], 0.0, lim);
      // The face's solids fraction is the transport's (upwind along u_s^n): the mass the momentum
      // equation moves is the mass the continuity equation moves.
      const double a_s = m.asf[a][f], a_g = 1.0 - a_s;
      (void)asl;
      (void)asr;
      const double mg = rho_g * std::max(a_g, kMassFloor), ms = rho_s * std::max(a_s, kMassFloor);
      const double b = dt * 0.5 * (m.beta[l] + m.beta[r]);
      const double gps = (m.ps[r] + m.psf[r] - m.ps[l] - m.psf[l]) / m.h[a];
      if (!gas) {
        double ds_ = 0.0;
        const double fs = explicit_force(true, a, f, l, r, ms, ds_);
        const double ms1 = ms + dt * ds_;
        const double rs = ms1 * us[a][f] + dt * (fs + a_s * rho_s * grav - gps);
        m.us0[a][f] = rs / ms1;
        continue;
      }
      double dg_ = 0.0;
      const double fg = explicit_force(false, a, f, l, r, mg, dg_);
      const double mg1 = mg + dt * dg_;
      const double rg = mg1 * ug[a][f] + dt * (fg + a_g * rho_g * grav);
      if (frozen) {
        m.ug0[a][f] = rg / (mg1 + b);
        m.dg[a][f] = dt * a_g / (mg1 + b);
        continue;
      }
      double ds_ = 0.0;
      const double fs = explicit_force(true, a, f, l, r, ms, ds_);
      const double ms1 = ms + dt * ds_;
      const double rs = ms1 * us[a][f] + dt * (fs + a_s * rho_s * grav - gps);
      const double det = mg1 * ms1 + b * (mg1 + ms1);
      m.ug0[a][f] = ((ms1 + b) * rg + b * rs) / det;
      m.us0[a][f] = (b * rg + (mg1 + b) * rs) / det;
      m.dg[a][f] = dt * ((ms1 + b) * a_g + b * a_s) / det;
      m.ds[a][f] = dt * (b * a_g + (mg1 + b) * a_s) / det;
    }
  }

  // 3. Pressure from the mixture continuity div(eps_gF u_g + eps_sF u_s) = 0.
  const double U = o.superficial_velocity_m_s;
  if (gas) {
    std::fill(m.diag.begin(), m.diag.end(), 0.0);
    m.rhs.setZero();
    for (std::size_t q = 0; q < m.ifaces.size(); ++q) {
      const auto& fc = m.ifaces[q];
      const int a = fc.axis;
      const double a_s = m.asf[a][fc.f];
      const double dm = (1.0 - a_s) * m.dg[a][fc.f] + a_s * m.ds[a][fc.f];
      // The mixture flux of time n plus the predictor's change: its divergence is O(dt) (the flux of
      // time n is divergence-free), so p does not scale with 1/dt.
      const double phi0 = phi[a][fc.f] + (1.0 - a_s) * (m.ug0[a][fc.f] - ug[a][fc.f]) +
                          a_s * (m.us0[a][fc.f] - us[a][fc.f]);
      m.phi0[a][fc.f] = phi0;
      m.dm[a][fc.f] = dm;
      m.wface[q] = m.area[a] * dm / m.h[a];
      // Net outflow of phi0: + at l (upper face of l), - at r.
      m.rhs[m.unknown[fc.l]] -= m.area[a] * phi0;
      m.rhs[m.unknown[fc.r]] += m.area[a] * phi0;
    }
    {
      const long nf = static_cast<long>(m.kind[2].size());
      for (long f = 0; f < nf; ++f) {
        if (m.kind[2][f] == kInflow) {
          m.rhs[m.unknown[m.face_r[2][f]]] += m.area[2] * U;
        } else if (m.kind[2][f] == kOutlet) {
          const long c = m.face_l[2][f];
          const double ag = 1.0 - std::clamp(as[c], 0.0, lim);
          const double phi0 = phi[2][f] + ag * (m.ug0[2][f] - ug[2][f]);
          m.phi0[2][f] = phi0;
          m.dm[2][f] = ag * m.dg[2][f];
          m.diag[m.unknown[c]] += m.area[2] * ag * m.dg[2][f] / (0.5 * m.h[2]);
          m.rhs[m.unknown[c]] -= m.area[2] * phi0;
        }
      }
    }
    m.sys.assemble(m.diag, m.wface);
    if (!m.sys.solve(m.rhs, sum.linear_iterations)) return "pressure solve did not converge";
    for (long u = 0; u < nu; ++u) p[m.cell_of[u]] = m.rhs[u];
  } else {
    std::fill(p.begin(), p.end(), 0.0);
  }

  // 4. Velocities and the solids fluxes.
  for (int a = 0; a < 3; ++a) {
    if (!m.active[a]) continue;
    const long nf = static_cast<long>(m.kind[a].size());
#pragma omp parallel for num_threads(nt) schedule(static)
    for (long f = 0; f < nf; ++f) {
      const std::uint8_t k = m.kind[a][f];
      if (k == kClosed) {
        m.asf[a][f] = 0.0;
        ug[a][f] = us[a][f] = phi[a][f] = 0.0;
        continue;
      }
      if (k == kInflow) {
        const long c = m.face_r[a][f];
        const double ag = 1.0 - std::clamp(as[c], 0.0, lim);
        ug[a][f] = gas ? U / ag : 0.0;
        us[a][f] = 0.0;
        phi[a][f] = gas ? U : 0.0;
        m.asf[a][f] = 1.0 - ag;  // no solids flux (u_s = 0); eps_g u_g = U
        continue;
      }
      if (k == kOutlet) {
        const long c = m.face_l[a][f];
        const double ag = 1.0 - std::clamp(as[c], 0.0, lim);
        const double grad = (0.0 - p[c]) / (0.5 * m.h[a]);
        phi[a][f] = gas ? m.phi0[a][f] - m.dm[a][f] * grad : 0.0;
        ug[a][f] = gas ? phi[a][f] / ag : 0.0;
        us[a][f] = 0.0;
        m.asf[a][f] = 1.0 - ag;
        continue;
      }
      const long l = m.face_l[a][f], r = m.face_r[a][f];
      const double usn = frozen ? 0.0 : m.us0[a][f] - m.ds[a][f] * (gas ? (p[r] - p[l]) / m.h[a] : 0.0);
      us[a][f] = usn;
      if (!gas) {
        ug[a][f] = phi[a][f] = 0.0;
        continue;
      }
      const double grad = (p[r] - p[l]) / m.h[a];
      const double phin = m.phi0[a][f] - m.dm[a][f] * grad;
      phi[a][f] = phin;
      // Transport fraction upwind along the new solids velocity; the gas carries the rest of the
      // mixture flux (u_g from the flux, as the mixture-flux formulation of OpenFOAM's twoPhaseEulerFoam).
      const double dir = usn_old[a][f];
      if ((usn >= 0.0) != (dir >= 0.0)) m.asf[a][f] = tvd_face(a, l, r, usn >= 0.0);
      const double af = m.asf[a][f];
      ug[a][f] = 1.0 - af > 1e-12 ? (phin - af * usn) / (1.0 - af) : m.ug0[a][f] - m.dg[a][f] * grad;
    }
  }

  // Solids continuity, explicit, flux form: eps_s^{n+1} = eps_s^n - dt/V sum_out A eps_sF u_s (conserves
  // the solids volume to round-off). The solids pressure acts explicitly in the momentum predictor; the
  // time-step control keeps dt below the compaction-wave limit (solids_pressure_dt).
  double cmax = 0.0;
  if (!frozen) {
    m.rhs.setZero();
    for (const auto& fc : m.ifaces) {
      const double flux = dt / m.vol * m.area[fc.axis] * m.asf[fc.axis][fc.f] * us[fc.axis][fc.f];
      m.rhs[m.unknown[fc.l]] -= flux;
      m.rhs[m.unknown[fc.r]] += flux;
    }
    for (long u = 0; u < nu; ++u) {
      const long c = m.cell_of[u];
      const double v = as[c] + m.rhs[u];
      if (!std::isfinite(v)) return "eps_s = " + detail::to_text(v) + " in cell " + std::to_string(c);
      if (v < -kNegativeTolerance)
        return "eps_s = " + detail::to_text(v) + " < 0 in cell " + std::to_string(c) + " (Courant too large)";
      double vc = v;
      if (vc < 0.0 || vc > lim) {
        vc = std::clamp(vc, 0.0, lim);
        ++sum.eps_s_clamped;
      }
      // Keep the old value for theta below: store the new one in divs temporarily.
      m.divs[c] = vc;
    }
  }

  // Courant number of the next step.
  for (int a = 0; a < 3; ++a) {
    if (!m.active[a]) continue;
    for (std::size_t f = 0; f < ug[a].size(); ++f) {
      const double um = std::max(std::fabs(ug[a][f]), std::fabs(us[a][f]));
      if (!std::isfinite(um)) return std::string("velocity not finite on a ") + "xyz"[a] + " face";
      cmax = std::max(cmax, um * dt / m.h[a]);
    }
  }
  max_courant_step = cmax;

  // 5. Granular temperature.
  if (o.solve_theta && !frozen) {
    const double c3 = 3.0 * (1.0 - e * e) * rho_s;
    // Explicit conservative upwind convection with the final solids fluxes -> eps theta at n+1.
    std::vector<double>& anew = m.divs;  // new eps_s (set above)
    m.rhs.setZero();
    std::fill(m.diag.begin(), m.diag.end(), 0.0);
    // rhs accumulates eps_s^{n+1} theta* V / dt (as eps theta transported).
    Eigen::VectorXd et(nu);
    for (long u = 0; u < nu; ++u) et[u] = std::clamp(as[m.cell_of[u]], 0.0, lim) * th[m.cell_of[u]];
    for (const auto& fc : m.ifaces) {
      const int a = fc.axis;
      const double flux = dt / m.vol * m.area[a] * m.asf[a][fc.f] * us[a][fc.f];
      const double tf = flux >= 0.0 ? th[fc.l] : th[fc.r];
      et[m.unknown[fc.l]] -= flux * tf;
      et[m.unknown[fc.r]] += flux * tf;
    }
    // Cell terms.
#pragma omp parallel for num_threads(nt) schedule(static)
    for (long u = 0; u < nu; ++u) {
      const long c = m.cell_of[u];
      const double a1 = anew[c];
      const double mth = 1.5 * rho_s * std::max(a1, kMassFloor);
      const double theta_star = a1 > kMassFloor ? std::max(et[u] / a1, 0.0) : th[c];
      double dd[3], div = 0.0;
      for (int a = 0; a < 3; ++a) {
        dd[a] = (us[a][m.cell_face(a, c, true)] - us[a][m.cell_face(a, c, false)]) / m.h[a];
        div += dd[a];
      }
      // Shear: (du_a/dx_b + du_b/dx_a)^2 over a < b from cell-centred velocities (central differences).
      double shear = 0.0;
      for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b) {
          if (!m.active[a] || !m.active[b]) continue;
          auto cd = [&](int comp, int dir) {
            const long lo = m.neighbour(c, dir, -1), hi = m.neighbour(c, dir, 1);
            auto uc = [&](long q) {
              return 0.5 * (us[comp][m.cell_face(comp, q, false)] + us[comp][m.cell_face(comp, q, true)]);
            };
            const double uhi = hi >= 0 ? uc(hi) : 0.0, ulo = lo >= 0 ? uc(lo) : 0.0;
            const double span = (hi >= 0 ? 1.0 : 0.5) + (lo >= 0 ? 1.0 : 0.5);
            return (uhi - ulo) / (span * m.h[dir]);
          };
          const double sab = cd(a, b) + cd(b, a);
          shear += sab * sab;
        }
      double normal = 0.0;
      for (int a = 0; a < 3; ++a) normal += dd[a] * dd[a];
      const double emu = m.emu_s[c], elam = m.elam_s[c];
      double su = 2.0 * emu * normal + emu * shear + (elam - 2.0 / 3.0 * emu) * div * div;
      double sp = m.gcoef[c] + 3.0 * m.beta[c];
      const double t0 = std::max(th[c], kThetaMin);
      // -p_s div u: source under compression, implicit sink under expansion.
      if (div < 0.0) su += -m.ps[c] * div;
      else sp += m.ps[c] / t0 * div;
      // gamma's -div u part: 3 (1 - e^2) eps^2 rho_s g0 theta (-div u).
      const double a0 = std::clamp(as[c], 0.0, lim);
      const double cdiv = c3 * a0 * a0 * m.g0[c] * div;
      if (cdiv > 0.0) su += cdiv * t0;
      else sp += -cdiv;
      if (su < 0.0) {
        sp += -su / t0;
        su = 0.0;
      }
      m.diag[u] = (mth / dt + sp) * m.vol;
      m.rhs[u] = (mth / dt * theta_star + su) * m.vol;
    }
    for (std::size_t q = 0; q < m.ifaces.size(); ++q) {
      const auto& fc = m.ifaces[q];
      m.wface[q] = m.area[fc.axis] / m.h[fc.axis] * 0.5 * (m.ekap[fc.l] + m.ekap[fc.r]);
    }
    m.theta_sys.assemble(m.diag, m.wface);
    m.theta_sys.x.resize(nu);
    for (long u = 0; u < nu; ++u) m.theta_sys.x[u] = std::max(th[m.cell_of[u]], kThetaMin);
    if (!m.theta_sys.solve(m.rhs, sum.linear_iterations)) return "granular temperature solve did not converge";
    for (long u = 0; u < nu; ++u) {
      const long c = m.cell_of[u];
      double t = m.rhs[u];
      if (!std::isfinite(t)) return "theta = " + detail::to_text(t) + " in cell " + std::to_string(c);
      if (t > o.theta_max_m2_s2) {
        t = o.theta_max_m2_s2;
        ++sum.theta_clamped_high;
      }
      th[c] = std::max(t, kThetaMin);
    }
  }
  if (!frozen) {
    for (long u = 0; u < nu; ++u) as[m.cell_of[u]] = m.divs[m.cell_of[u]];
  }
  for (long u = 0; u < nu; ++u)
    if (!std::isfinite(p[m.cell_of[u]])) return "pressure not finite in cell " + std::to_string(m.cell_of[u]);
  return "";
}

void TfmSolver::step() {
  start();
  // Eigen's sparse matrix-vector products inside CG run on Eigen's own OpenMP team (all cores, not our
  // thread count): on a shared machine the team's spinning made the ICCG pressure solve 3.6x slower
  // (rig30, measured). Our loops are threaded by `threads`; Eigen runs serial during a step.
  struct EigenSerial {
    int saved = Eigen::nbThreads();
    EigenSerial() { Eigen::setNbThreads(1); }
    ~EigenSerial() { Eigen::setNbThreads(saved); }
  } eigen_serial;
  const auto t0 = std::chrono::steady_clock::now();
  auto& m = *impl_;
  for (;;) {
    // Work on copies (kept between steps, no allocation): a failed step leaves the state untouched.
    auto& as = m.w_as;
    auto& th = m.w_th;
    auto& p = m.w_p;
    auto& ug = m.w_ug;
    auto& us = m.w_us;
    auto& phi = m.w_phi;
    as = eps_s_;
    th = theta_;
    p = p_;
    for (int a = 0; a < 3; ++a) {
      ug[a] = ug_[a];
      us[a] = us_[a];
      phi[a] = phi_[a];
    }
    double cmax = 0.0, psdt = std::numeric_limits<double>::infinity();
    std::string fail;
    try {
      fail = tfm_step_impl(m, opt_, dt_, as, th, p, ug, us, phi, us_, summary_, cmax, psdt);
    } catch (const Error& ex) {
      fail = ex.what();
    }
    if (fail.empty() && cmax > 1.0) fail = "Courant number " + detail::to_text(cmax) + " > 1";
    if (!fail.empty()) {
      ++summary_.rejected_steps;
      summary_.last_rejection = "t = " + detail::to_text(time_s_) + " s, dt = " + detail::to_text(dt_) + " s: " + fail;
      if (!opt_.adaptive_dt || dt_ * 0.5 < opt_.dt_min_s)
        throw TfmDivergence("tfm run stopped at " + summary_.last_rejection +
                            (opt_.adaptive_dt ? " (dt would fall below dt_min_s)" : " (fixed time step)"));
      dt_ *= 0.5;
      summary_.dt_reason = DtReason::kHalvedAfterFailure;
      continue;
    }
    eps_s_.swap(as);
    theta_.swap(th);
    p_.swap(p);
    ug_.swap(ug);
    us_.swap(us);
    phi_.swap(phi);
    time_s_ += dt_;
    ++summary_.steps;
    summary_.cell_steps += domain_cell_count();
    summary_.dt_s = dt_;
    summary_.dt_min_used_s = std::min(summary_.dt_min_used_s, dt_);
    summary_.dt_max_used_s = std::max(summary_.dt_max_used_s, dt_);
    summary_.max_courant = std::max(summary_.max_courant, cmax);
    // Next dt.
    if (opt_.adaptive_dt) {
      const double by_courant = cmax > 0.0 ? dt_ * opt_.max_courant / cmax : std::numeric_limits<double>::infinity();
      double next = std::min(1.2 * dt_, opt_.dt_max_s);
      DtReason why = next == opt_.dt_max_s ? DtReason::kMaximum : DtReason::kGrowth;
      if (by_courant < next) {
        next = by_courant;
        why = DtReason::kCourant;
      }
      if (psdt < next) {
        next = psdt;
        why = DtReason::kSolidsPressure;
      }
      next = std::max(next, opt_.dt_min_s);
      if (next != dt_ || summary_.dt_reason == DtReason::kInitial) summary_.dt_reason = why;
      dt_ = next;
    } else {
      summary_.dt_reason = DtReason::kFixed;
    }
    break;
  }
  // Accuracy figures of the accepted step.
  summary_.time_s = time_s_;
  summary_.solids_volume_m3 = solids_volume_m3();
  summary_.solids_volume_relative_error =
      summary_.solids_volume_initial_m3 > 0.0
          ? std::fabs(summary_.solids_volume_m3 - summary_.solids_volume_initial_m3) / summary_.solids_volume_initial_m3
          : 0.0;
  double mx = 0.0;
  for (long c : m.cell_of) mx = std::max(mx, eps_s_[c]);
  summary_.max_eps_s = mx;
  {
    // Mixture divergence per cell, relative to the largest face flux.
    double dmax = 0.0, ref = opt_.superficial_velocity_m_s;
    for (int a = 0; a < 3; ++a)
      for (std::size_t f = 0; f < ug_[a].size(); ++f) ref = std::max(ref, std::fabs(ug_[a][f]));
    if (opt_.solve_gas && ref > 0.0) {
      for (long c : m.cell_of) {
        double net = 0.0;
        for (int a = 0; a < 3; ++a) {
          if (!m.active[a]) continue;
          const long fu = m.cell_face(a, c, true), fl = m.cell_face(a, c, false);
          auto flux = [&](long f) { return m.area[a] * phi_[a][f]; };
          net += flux(fu) - flux(fl);
        }
        dmax = std::max(dmax, std::fabs(net) / (m.area[2] * ref));
      }
    }
    summary_.max_mixture_divergence = dmax;
  }
  summary_.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary_.cell_steps_per_s = summary_.wall_time_s > 0.0 ? summary_.cell_steps / summary_.wall_time_s : 0.0;
}

void TfmSolver::advance_to(double t_s) {
  require(std::isfinite(t_s), "tfm advance_to", "t_s", t_s, "finite");
  // Stop within 1e-12 s of t_s: a last step of a few ulps would make p ~ 1/dt meaningless.
  while (t_s - time_s_ > 1e-12) {
    const double remaining = t_s - time_s_;
    if (dt_ > remaining) {
      const double keep = dt_;
      const DtReason why = summary_.dt_reason;
      dt_ = remaining;
      step();
      // A shortened last step does not shrink the control's dt.
      if (summary_.dt_reason != DtReason::kHalvedAfterFailure) {
        dt_ = std::max(dt_, keep);
        summary_.dt_reason = why;
      }
    } else {
      step();
    }
  }
}

double TfmSolver::bottom_pressure_pa() const {
  double s = 0.0;
  for (long c : impl_->inflow_cells) s += p_[c];
  return impl_->inflow_cells.empty() ? 0.0 : s / static_cast<double>(impl_->inflow_cells.size());
}

double TfmSolver::pressure_drop_pa() const {
  // Bottom cells sit h/2 above the inflow plane: extrapolate with the gradient of the two lowest rows.
  const auto& m = *impl_;
  double s = 0.0;
  long cnt = 0;
  for (long c : m.inflow_cells) {
    const long up = m.neighbour(c, 2, 1);
    s += up >= 0 ? 1.5 * p_[c] - 0.5 * p_[up] : p_[c];
    ++cnt;
  }
  return cnt ? s / static_cast<double>(cnt) : 0.0;
}

double TfmSolver::bed_height_m() const {
  const auto& m = *impl_;
  std::vector<double> layer(static_cast<std::size_t>(m.n[2]), 0.0);
  double tot = 0.0;
  for (long c : m.cell_of) {
    layer[m.coord(c, 2)] += eps_s_[c];
    tot += eps_s_[c];
  }
  if (tot <= 0.0) return 0.0;
  double acc = 0.0;
  for (int k = 0; k < m.n[2]; ++k) {
    if (acc + layer[k] >= 0.99 * tot) {
      const double frac = layer[k] > 0.0 ? (0.99 * tot - acc) / layer[k] : 0.0;
      return (k + frac) * m.h[2];
    }
    acc += layer[k];
  }
  return m.n[2] * m.h[2];
}

std::vector<std::uint8_t> TfmSolver::save_state() const {
  state::ByteWriter w;
  w.put(kStateMagic);
  w.put<std::int64_t>(cell_count());
  w.put(time_s_);
  w.put(dt_);
  w.put<std::uint8_t>(started_ ? 1 : 0);
  w.put(opt_.superficial_velocity_m_s);
  w.put_array(eps_s_);
  w.put_array(theta_);
  w.put_array(p_);
  for (int a = 0; a < 3; ++a) {
    w.put_array(ug_[a]);
    w.put_array(us_[a]);
    w.put_array(phi_[a]);
  }
  const auto& s = summary_;
  w.put(s.steps);
  w.put(s.rejected_steps);
  w.put_string(s.last_rejection);
  w.put(s.dt_min_used_s);
  w.put(s.dt_max_used_s);
  w.put(static_cast<std::int32_t>(s.dt_reason));
  w.put(s.solids_volume_initial_m3);
  w.put(s.max_courant);
  w.put(s.eps_s_clamped);
  w.put(s.theta_clamped_high);
  w.put(s.linear_iterations);
  w.put(s.cell_steps);
  w.put(impl_->cap_hits);
  return w.finish();
}

void TfmSolver::restore_state(const std::vector<std::uint8_t>& bytes) {
  state::ByteReader r(bytes, "tfm state");
  if (r.get<std::uint64_t>() != kStateMagic) throw DataError("tfm state: not a TFM solver state");
  const auto nc = r.get<std::int64_t>();
  if (nc != cell_count())
    throw DataError("tfm state: " + std::to_string(nc) + " cells, the solver has " + std::to_string(cell_count()));
  time_s_ = r.get<double>();
  dt_ = r.get<double>();
  started_ = r.get<std::uint8_t>() != 0;
  opt_.superficial_velocity_m_s = r.get<double>();
  auto arr = [&](std::vector<double>& v, const char* what) {
    auto x = r.get_array<double>();
    if (x.size() != v.size()) throw DataError(std::string("tfm state: ") + what + " has the wrong size");
    v = std::move(x);
  };
  arr(eps_s_, "eps_s");
  arr(theta_, "theta");
  arr(p_, "pressure");
  for (int a = 0; a < 3; ++a) {
    arr(ug_[a], "gas velocity");
    arr(us_[a], "solids velocity");
    arr(phi_[a], "mixture flux");
  }
  auto& s = summary_;
  s.steps = r.get<long>();
  s.rejected_steps = r.get<long>();
  s.last_rejection = r.get_string();
  s.dt_min_used_s = r.get<double>();
  s.dt_max_used_s = r.get<double>();
  s.dt_reason = static_cast<DtReason>(r.get<std::int32_t>());
  s.solids_volume_initial_m3 = r.get<double>();
  s.max_courant = r.get<double>();
  s.eps_s_clamped = r.get<long>();
  s.theta_clamped_high = r.get<long>();
  s.linear_iterations = r.get<long>();
  s.cell_steps = r.get<long>();
  impl_->cap_hits = r.get<long>();
  s.time_s = time_s_;
  s.dt_s = dt_;
  s.solids_volume_m3 = solids_volume_m3();
}

}  // namespace ect::sim::tfm
