#include "ect/sim/dpm/mapping.hpp"

#include <cmath>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {
namespace {

// Cumulative distribution of the hat of semi-width n: integral of D from -n to s.
inline double hat_cdf(double s, double n) {
  if (s <= -n) return 0.0;
  if (s >= n) return 1.0;
  const double inv = 1.0 / (2.0 * n * n);
  if (s <= 0.0) return (s + n) * (s + n) * inv;
  return 1.0 - (n - s) * (n - s) * inv;
}

}  // namespace

void MappingGrid::validate() const {
  const std::string w = "mapping grid";
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::string(1, "xyz"[a]);
    require(cells[a] >= 1, w, "cells[" + ax + "]", cells[a], ">= 1");
    require(std::isfinite(lo_m[a]) && std::isfinite(hi_m[a]) && hi_m[a] > lo_m[a], w, "hi_m[" + ax + "]", hi_m[a],
            "finite and > lo_m[" + ax + "] = " + detail::to_text(lo_m[a]));
  }
}

MappingWindow::MappingWindow(MappingGrid grid, double semi_width_m) : grid_(grid), n_(semi_width_m) {
  grid_.validate();
  require(std::isfinite(n_) && n_ > 0.0, "mapping window", "semi_width_m", n_, "finite and > 0");
  for (int a = 0; a < 3; ++a)
    require(2.0 * n_ / grid_.spacing(a) + 2.0 <= kMaxCellsPerAxis, "mapping window", "semi_width_m", n_,
            "2 * semi_width / cell spacing + 2 <= " + std::to_string(kMaxCellsPerAxis) + " along " +
                std::string(1, "xyz"[a]));
}

int MappingWindow::weights_1d(int axis, double x, int* cells, double* weights) const {
  const double lo = grid_.lo_m[axis], h = grid_.spacing(axis);
  const int nc = grid_.cells[axis];
  const int k0 = static_cast<int>(std::floor((x - n_ - lo) / h));
  const int k1 = static_cast<int>(std::floor((x + n_ - lo) / h));
  int count = 0;
  double c_prev = hat_cdf(lo + k0 * h - x, n_);
  for (int k = k0; k <= k1; ++k) {
    const double c_next = hat_cdf(lo + (k + 1) * h - x, n_);
    const double w = c_next - c_prev;
    c_prev = c_next;
    if (w == 0.0) continue;
    int f = k;
    if (grid_.boundary[axis] == GridBoundary::kPeriodic) {
      f = ((k % nc) + nc) % nc;
    } else {
      // Mirror at the walls (repeated for windows wider than the domain).
      while (f < 0 || f >= nc) f = f < 0 ? -1 - f : 2 * nc - 1 - f;
    }
    cells[count] = f;
    weights[count] = w;
    ++count;
  }
  return count;
}

void MappingWindow::stencil(double x, double y, double z, std::vector<std::pair<std::size_t, double>>& out) const {
  int cx[kMaxCellsPerAxis], cy[kMaxCellsPerAxis], cz[kMaxCellsPerAxis];
  double wx[kMaxCellsPerAxis], wy[kMaxCellsPerAxis], wz[kMaxCellsPerAxis];
  const int nx = weights_1d(0, x, cx, wx), ny = weights_1d(1, y, cy, wy), nz = weights_1d(2, z, cz, wz);
  out.clear();
  for (int c = 0; c < nz; ++c)
    for (int b = 0; b < ny; ++b) {
      const double wyz = wy[b] * wz[c];
      for (int a = 0; a < nx; ++a) out.emplace_back(grid_.index(cx[a], cy[b], cz[c]), wx[a] * wyz);
    }
}

void MappingWindow::deposit(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<double>& q, std::vector<double>& field) const {
  require(y.size() == x.size() && z.size() == x.size() && q.size() == x.size(), "mapping deposit", "array sizes",
          q.size(), "x, y, z and q of equal length");
  if (field.empty()) field.assign(grid_.cell_count(), 0.0);
  require(field.size() == grid_.cell_count(), "mapping deposit", "field size", field.size(),
          "equal to the cell count " + std::to_string(grid_.cell_count()));
  std::vector<std::pair<std::size_t, double>> st;
  for (std::size_t i = 0; i < x.size(); ++i) {
    stencil(x[i], y[i], z[i], st);
    for (const auto& [c, w] : st) field[c] += q[i] * w;
  }
}

void MappingWindow::interpolate(const std::vector<double>& field, const std::vector<double>& x,
                                const std::vector<double>& y, const std::vector<double>& z,
                                std::vector<double>& out) const {
  require(field.size() == grid_.cell_count(), "mapping interpolate", "field size", field.size(),
          "equal to the cell count " + std::to_string(grid_.cell_count()));
  require(y.size() == x.size() && z.size() == x.size(), "mapping interpolate", "array sizes", y.size(),
          "x, y and z of equal length");
  out.assign(x.size(), 0.0);
  const long n = static_cast<long>(x.size());
#pragma omp parallel for schedule(static) if (n > 4096)
  for (long i = 0; i < n; ++i) {
    std::vector<std::pair<std::size_t, double>> st;
    stencil(x[i], y[i], z[i], st);
    double s = 0.0;
    for (const auto& [c, w] : st) s += w * field[c];
    out[i] = s;
  }
}

std::vector<double> MappingWindow::solids_fraction(const std::vector<double>& x, const std::vector<double>& y,
                                                   const std::vector<double>& z,
                                                   const std::vector<double>& volume_m3) const {
  std::vector<double> field;
  deposit(x, y, z, volume_m3, field);
  const double inv = 1.0 / grid_.cell_volume();
  for (double& v : field) v *= inv;
  return field;
}

}  // namespace ect::sim::dpm
