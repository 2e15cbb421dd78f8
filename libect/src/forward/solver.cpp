#include "ect/forward/solver.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::forward {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Sub-samples per direction so that sub-cells are at most `target` long.
int subsamples(double dr, double arc, double target) {
  const double len = std::max(dr, arc);
  return std::clamp(static_cast<int>(std::ceil(len / target)), 1, 16);
}

// Calls f(x, y, weight) on q x q area-weighted sub-samples of cell (i, j); weights sum to 1.
template <class F>
void for_each_subsample(const PolarMesh& mesh, long c, double target, F&& f) {
  const int nt = mesh.angular_count();
  const int i = static_cast<int>(c / nt), j = static_cast<int>(c % nt);
  const double ra = mesh.radii()[i], rb = mesh.radii()[i + 1];
  const double t0 = mesh.angles()[j];
  double dt = mesh.angles()[(j + 1) % nt] - t0;
  if (dt <= 0) dt += 2.0 * std::numbers::pi;
  const int q = subsamples(rb - ra, rb * dt, target);
  double total = 0.0;
  for (int u = 0; u < q; ++u) total += ra + (u + 0.5) * (rb - ra) / q;
  total *= q;
  double cs[16], sn[16];  // q <= 16 (subsamples); the angles are shared by all radii
  for (int v = 0; v < q; ++v) {
    const double t = t0 + (v + 0.5) * dt / q;
    cs[v] = std::cos(t);
    sn[v] = std::sin(t);
  }
  for (int u = 0; u < q; ++u) {
    const double r = ra + (u + 0.5) * (rb - ra) / q;
    for (int v = 0; v < q; ++v) f(r * cs[v], r * sn[v], r / total);
  }
}

}  // namespace

ForwardSolver::ForwardSolver(const geometry::Sensor& sensor, const MeshOptions& options)
    : sensor_(sensor), mesh_(sensor, options), grid_(sensor) {
  // Free-unknown numbering.
  free_index_.assign(mesh_.node_count(), -1);
  for (long n = 0; n < mesh_.node_count(); ++n)
    if (mesh_.conductor()[n] < 0) free_index_[n] = free_count_++;

  // Lower-triangular CSC pattern of the free-node matrix and the value slot of every edge.
  {
    const auto& edges = mesh_.edges();
    std::vector<std::vector<int>> rows(free_count_);
    for (long f = 0; f < free_count_; ++f) rows[f].push_back(static_cast<int>(f));
    for (const auto& e : edges) {
      const long fa = free_index_[e.a], fb = free_index_[e.b];
      if (fa >= 0 && fb >= 0) rows[std::min(fa, fb)].push_back(static_cast<int>(std::max(fa, fb)));
    }
    outer_.assign(free_count_ + 1, 0);
    for (long f = 0; f < free_count_; ++f) {
      auto& r = rows[f];
      std::sort(r.begin(), r.end());
      r.erase(std::unique(r.begin(), r.end()), r.end());
      outer_[f + 1] = outer_[f] + static_cast<int>(r.size());
    }
    inner_.reserve(outer_.back());
    for (auto& r : rows) inner_.insert(inner_.end(), r.begin(), r.end());
    auto slot = [&](long col, long row) -> long {
      auto b = inner_.begin() + outer_[col], e = inner_.begin() + outer_[col + 1];
      return std::lower_bound(b, e, static_cast<int>(row)) - inner_.begin();
    };
    slots_.resize(edges.size());
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const long fa = free_index_[edges[k].a], fb = free_index_[edges[k].b];
      slots_[k].diag_a = fa >= 0 ? slot(fa, fa) : -1;
      slots_[k].diag_b = fb >= 0 ? slot(fb, fb) : -1;
      slots_[k].off = (fa >= 0 && fb >= 0) ? slot(std::min(fa, fb), std::max(fa, fb)) : -1;
    }
  }
  // Rotation symmetry: electrode k's conductor nodes are electrode 0's shifted by a fixed
  // angular index, and the angles repeat with the pitch.
  {
    const int nt = mesh_.angular_count(), ne = sensor.electrode_count;
    bool ok = nt % ne == 0;
    const double pitch = 2.0 * std::numbers::pi / ne;
    for (int j = 0; ok && j < nt; ++j) {
      double d = mesh_.angles()[(j + nt / ne) % nt] - mesh_.angles()[j];
      if (d < 0) d += 2.0 * std::numbers::pi;
      ok = std::abs(d - pitch) < 1e-9;
    }
    std::vector<int> shift(ne, 0);
    const int sign = sensor.numbering == geometry::Numbering::kCounterClockwise ? 1 : -1;
    for (int k = 0; ok && k < ne; ++k) {
      shift[k] = ((sign * k * (nt / ne)) % nt + nt) % nt;
      for (int i = 1; ok && i < mesh_.ring_count(); ++i)
        for (int j = 0; ok && j < nt; ++j) {
          const int c0 = mesh_.conductor()[mesh_.node(i, j)];
          const int ck = mesh_.conductor()[mesh_.node(i, (j + shift[k]) % nt)];
          const int expect = c0 < 0 ? -1 : (c0 == ne ? ne : (c0 + k) % ne);
          ok = (ck == expect);
        }
    }
    if (ok && !options.tie_electrodes) rotation_shift_ = shift;
  }

  // Cell -> pixel area fractions for interior cells (sub-samples ~ pixel/16).
  const long nc = mesh_.interior_cell_count();
  weights_.resize(nc);
  const double target = grid_.pixel_size() / 16.0;
  for (long c = 0; c < nc; ++c) {
    auto& w = weights_[c];
    for_each_subsample(mesh_, c, target, [&](double x, double y, double wt) {
      const int p = grid_.pixel_at(x, y);
      if (p < 0) return;
      for (auto& e : w)
        if (e.pixel == p) {
          e.fraction += static_cast<float>(wt);
          return;
        }
      w.push_back({p, static_cast<float>(wt)});
    });
  }
}

ForwardSolver::~ForwardSolver() = default;
ForwardSolver::ForwardSolver(ForwardSolver&&) noexcept = default;
ForwardSolver& ForwardSolver::operator=(ForwardSolver&&) noexcept = default;

Eigen::VectorXd ForwardSolver::cell_permittivity(const Medium& medium) const {
  const long nc = mesh_.cell_count(), ni = mesh_.interior_cell_count();
  Eigen::VectorXd eps(nc);
  for (long c = ni; c < nc; ++c)
    eps[c] = mesh_.cell_region()[c] == Region::kWall ? sensor_.wall_permittivity : sensor_.gap_permittivity;
  switch (medium.kind()) {
    case Medium::Kind::kUniform:
      eps.head(ni).setConstant(medium.uniform_value());
      break;
    case Medium::Kind::kPixelImage: {
      const auto* g = medium.grid();
      if (g->n() != grid_.n() || std::abs(g->radius() - grid_.radius()) > 1e-12)
        throw OptionError("Medium::pixel_image: grid " + std::to_string(g->n()) + "x" + std::to_string(g->n()) +
                          " does not match the sensor's image grid " + std::to_string(grid_.n()));
      for (long c = 0; c < ni; ++c) {
        double e = 0.0, wsum = 0.0;
        for (const auto& w : weights_[c]) {
          e += w.fraction * medium.pixels()[w.pixel];
          wsum += w.fraction;
        }
        eps[c] = e / wsum;
      }
      break;
    }
    case Medium::Kind::kFunction: {
      const double target = 0.5e-3;
      for (long c = 0; c < ni; ++c) {
        double e = 0.0;
        for_each_subsample(mesh_, c, target, [&](double x, double y, double wt) { e += wt * medium.func()(x, y); });
        eps[c] = e;
      }
      break;
    }
  }
  return eps;
}

ForwardSolution ForwardSolver::solve(const Medium& medium, bool keep_potential) const {
  return solve_cells(cell_permittivity(medium), keep_potential);
}

struct ForwardSolver::Factor {
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> llt;
  bool analysed = false;
};

ForwardSolution ForwardSolver::solve_cells(const Eigen::VectorXd& eps, bool keep_potential,
                                           bool use_symmetry) const {
  Factor factor;
  return solve_with(eps, keep_potential, use_symmetry, factor);
}

std::vector<ForwardSolution> ForwardSolver::solve_batch(const std::vector<Eigen::VectorXd>& cell_eps,
                                                        bool keep_potential, const MapDoneFn& map_done) const {
  std::vector<ForwardSolution> out(cell_eps.size());
  const long n = static_cast<long>(cell_eps.size());
  std::exception_ptr failure;
  long done = 0;
#pragma omp parallel
  {
    Factor factor;  // one symbolic analysis per thread, reused for all its maps
#pragma omp for schedule(dynamic)
    for (long k = 0; k < n; ++k) {
      try {
        out[k] = solve_with(cell_eps[k], keep_potential, true, factor);
        if (map_done) {
          std::exception_ptr callback_failure;  // no exception may leave the critical block
#pragma omp critical(ect_solve_batch_progress)
          {
            try {
              map_done(++done, n);
            } catch (...) {
              callback_failure = std::current_exception();
            }
          }
          if (callback_failure) std::rethrow_exception(callback_failure);
        }
      } catch (...) {
#pragma omp critical
        failure = std::current_exception();
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
  return out;
}

ForwardSolution ForwardSolver::solve_with(const Eigen::VectorXd& eps, bool keep_potential, bool use_symmetry,
                                          Factor& factor) const {
  require(eps.size() == mesh_.cell_count(), "ForwardSolver::solve_cells", "cell_eps.size()", eps.size(),
          "== mesh cell count " + std::to_string(mesh_.cell_count()));
  for (long c = 0; c < eps.size(); ++c)
    if (!(eps[c] > 0) || !std::isfinite(eps[c]))
      throw OptionError("ForwardSolver: cell permittivity " + detail::to_text(eps[c]) + " at cell " +
                        std::to_string(c) + " violates finite and > 0");
  const int ne = sensor_.electrode_count;
  const auto& cond = mesh_.conductor();
  const auto& edges = mesh_.edges();
  const long nc = mesh_.cell_count();

  // A uniform interior (and, by construction, uniform wall and gap) keeps the rotation
  // symmetry: solve for electrode 0 only and rotate.
  bool symmetric = use_symmetry && rotation_symmetric();
  for (long c = 1; symmetric && c < mesh_.interior_cell_count(); ++c) symmetric = eps[c] == eps[0];
  const int nrhs = symmetric ? 1 : ne;

  Eigen::VectorXd values = Eigen::VectorXd::Zero(inner_.size());
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(free_count_, nrhs);
  for (long c = 0; c < nc; ++c) {
    const double e = eps[c];
    for (long k = mesh_.edge_begin(c); k < mesh_.edge_begin(c + 1); ++k) {
      const auto& ed = edges[k];
      const auto& sl = slots_[k];
      const double w = e * ed.g;
      if (sl.diag_a >= 0) values[sl.diag_a] += w;
      if (sl.diag_b >= 0) values[sl.diag_b] += w;
      if (sl.off >= 0) {
        values[sl.off] -= w;
      } else if (sl.diag_a >= 0 && cond[ed.b] < nrhs) {
        rhs(free_index_[ed.a], cond[ed.b]) += w;
      } else if (sl.diag_b >= 0 && cond[ed.a] < nrhs) {
        rhs(free_index_[ed.b], cond[ed.a]) += w;
      }
    }
  }
  Eigen::Map<const Eigen::SparseMatrix<double>> a(free_count_, free_count_, static_cast<long>(inner_.size()),
                                                  outer_.data(), inner_.data(), values.data());

  ForwardSolution sol;
  auto t0 = Clock::now();
  if (!factor.analysed) {
    factor.llt.analyzePattern(a);
    factor.analysed = true;
  }
  factor.llt.factorize(a);
  if (factor.llt.info() != Eigen::Success)
    throw Error("forward solver: sparse Cholesky failed (is every free region connected to a conductor?)");
  sol.summary.factor_seconds = seconds_since(t0);
  t0 = Clock::now();
  Eigen::MatrixXd phi_free = factor.llt.solve(rhs);
  sol.summary.solve_seconds = seconds_since(t0);
  const Eigen::MatrixXd res = a.selfadjointView<Eigen::Lower>() * phi_free - rhs;
  for (int k = 0; k < nrhs; ++k)
    sol.summary.max_residual = std::max(sol.summary.max_residual, res.col(k).norm() / rhs.col(k).norm());
  sol.summary.nodes = mesh_.node_count();
  sol.summary.free_nodes = free_count_;
  sol.summary.nonzeros = static_cast<long>(a.nonZeros());

  Eigen::MatrixXd phi(mesh_.node_count(), ne);
  for (long n = 0; n < mesh_.node_count(); ++n) {
    if (free_index_[n] >= 0) {
      if (!symmetric) phi.row(n) = phi_free.row(free_index_[n]);
      else phi(n, 0) = phi_free(free_index_[n], 0);
    } else {
      phi.row(n).setZero();
      if (cond[n] < ne) phi(n, cond[n]) = 1.0;
    }
  }
  if (symmetric) {
    // phi_k(i, j + shift_k) = phi_0(i, j).
    const int nt = mesh_.angular_count();
    for (int k = 1; k < ne; ++k) {
      phi(0, k) = phi(0, 0);
      for (int i = 1; i < mesh_.ring_count(); ++i)
        for (int j = 0; j < nt; ++j) phi(mesh_.node(i, (j + rotation_shift_[k]) % nt), k) = phi(mesh_.node(i, j), 0);
    }
  }
  sol.capacitance_per_length = maxwell_matrix(phi, eps);
  sol.capacitance = sol.capacitance_per_length * sensor_.electrode_length_m;
  sol.pair_capacitance.resize(sensor_.pair_count());
  int m = 0;
  for (int i = 0; i < ne; ++i)
    for (int j = i + 1; j < ne; ++j) sol.pair_capacitance[m++] = -sol.capacitance(i, j);
  sol.cell_permittivity = eps;
  if (keep_potential) sol.potential = std::move(phi);
  return sol;
}

Eigen::MatrixXd ForwardSolver::maxwell_matrix(const Eigen::MatrixXd& phi, const Eigen::VectorXd& eps) const {
  const int ne = sensor_.electrode_count;
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(ne, ne);
  Eigen::VectorXd d(ne);
  const auto& edges = mesh_.edges();
  for (long c = 0; c < mesh_.cell_count(); ++c)
    for (long q = mesh_.edge_begin(c); q < mesh_.edge_begin(c + 1); ++q) {
      const auto& ed = edges[q];
      d = phi.row(ed.a) - phi.row(ed.b);
      k.selfadjointView<Eigen::Lower>().rankUpdate(d, eps[c] * ed.g);
    }
  k = k.selfadjointView<Eigen::Lower>();
  return kEpsilon0 * k;
}

Eigen::MatrixXd ForwardSolver::charge_matrix(const Eigen::MatrixXd& phi, const Eigen::VectorXd& eps) const {
  const int ne = sensor_.electrode_count;
  const auto& cond = mesh_.conductor();
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(ne, ne);
  const auto& edges = mesh_.edges();
  for (long c = 0; c < mesh_.cell_count(); ++c)
    for (long q = mesh_.edge_begin(c); q < mesh_.edge_begin(c + 1); ++q) {
      const auto& ed = edges[q];
      const double w = eps[c] * ed.g;
      // (A phi)_i = sum_edges w (phi_i - phi_j); accumulate at conductor nodes only.
      if (cond[ed.a] >= 0 && cond[ed.a] < ne) k.col(cond[ed.a]) += w * (phi.row(ed.a) - phi.row(ed.b)).transpose();
      if (cond[ed.b] >= 0 && cond[ed.b] < ne) k.col(cond[ed.b]) += w * (phi.row(ed.b) - phi.row(ed.a)).transpose();
    }
  return kEpsilon0 * k;  // k(a, b): charge on b for electrode a at 1 V
}

Eigen::MatrixXd ForwardSolver::cell_sensitivity(const Eigen::MatrixXd& phi, long count) const {
  require(phi.rows() == mesh_.node_count() && phi.cols() == sensor_.electrode_count,
          "ForwardSolver::cell_sensitivity", "potential rows", phi.rows(), "== node count (solve with keep_potential)");
  const int ne = sensor_.electrode_count, npair = sensor_.pair_count();
  const double scale = -kEpsilon0 * sensor_.electrode_length_m;
  Eigen::MatrixXd s(npair, count);
  const auto& edges = mesh_.edges();
#pragma omp parallel
  {
    Eigen::MatrixXd g(ne, ne);
    Eigen::VectorXd d(ne);
#pragma omp for schedule(static)
    for (long c = 0; c < count; ++c) {
      g.setZero();
      for (long q = mesh_.edge_begin(c); q < mesh_.edge_begin(c + 1); ++q) {
        const auto& ed = edges[q];
        d = phi.row(ed.a) - phi.row(ed.b);
        g.noalias() += ed.g * d * d.transpose();
      }
      int m = 0;
      for (int i = 0; i < ne; ++i)
        for (int j = i + 1; j < ne; ++j) s(m++, c) = scale * g(i, j);
    }
  }
  return s;
}

Eigen::MatrixXd ForwardSolver::rotated_cell_products(const Eigen::MatrixXd& phi, long count) const {
  require(rotation_symmetric(), "ForwardSolver::rotated_cell_products", "rotation_symmetric()", "false",
          "a mesh with the E-fold rotation symmetry");
  require(phi.rows() == mesh_.node_count() && phi.cols() == sensor_.electrode_count,
          "ForwardSolver::rotated_cell_products", "potential rows", phi.rows(),
          "== node count (solve with keep_potential)");
  const int ne = sensor_.electrode_count;
  Eigen::MatrixXd g(ne - 1, count);
  const auto& edges = mesh_.edges();
#pragma omp parallel for schedule(static)
  for (long c = 0; c < count; ++c) {
    double acc[64] = {};  // ne - 1 <= 63 (Sensor::validate: at most 64 electrodes)
    for (long q = mesh_.edge_begin(c); q < mesh_.edge_begin(c + 1); ++q) {
      const auto& ed = edges[q];
      const double d0 = ed.g * (phi(ed.a, 0) - phi(ed.b, 0));
      for (int d = 1; d < ne; ++d) acc[d - 1] += d0 * (phi(ed.a, d) - phi(ed.b, d));
    }
    for (int d = 1; d < ne; ++d) g(d - 1, c) = acc[d - 1];
  }
  return g;
}

}  // namespace ect::forward
