#pragma once
// Synthetic but realistic normalised sensitivity matrix for reconstruction tests
// (until the FD-computed S is available).
//
// 12 point electrodes at radius 1.15 R around a pipe of radius R = 1; the
// field of electrode e at pixel centre r is modelled as a 2-D line source,
// E_e(r) = (r - r_e) / (|r - r_e|^2 + delta^2). Pair (a, b) senses pixel p with
// the field product s_ab(p) = -E_a(r_p) . E_b(r_p) * h^2 (positive between the
// electrodes, negative behind them, weak in the centre, like figure 3.8), and
// each row is normalised to sum 1 so that a full bed (K = 1) gives Cn = 1.
// Rows: pairs (0,1),(0,2)..(10,11); columns: masked pixels (centre inside the
// pipe) in ascending flat order p = row*n + col, row 0 at the top.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

namespace ect::reconstruct::testing {

struct SyntheticSensor {
  int n = 32;
  std::vector<int> masked;  // flat pixel index of each column
  std::vector<double> x, y;  // pixel centres of the masked pixels (R = 1)
  Eigen::MatrixXd s;         // 66 x masked.size()
};

inline SyntheticSensor make_synthetic_sensor(int n = 32, int electrodes = 12) {
  SyntheticSensor out;
  out.n = n;
  const double h = 2.0 / n;
  for (int row = 0; row < n; ++row)
    for (int col = 0; col < n; ++col) {
      const double x = -1.0 + (col + 0.5) * h;
      const double y = 1.0 - (row + 0.5) * h;
      if (x * x + y * y < 1.0) {
        out.masked.push_back(row * n + col);
        out.x.push_back(x);
        out.y.push_back(y);
      }
    }
  const int np = static_cast<int>(out.masked.size());
  const int pairs = electrodes * (electrodes - 1) / 2;
  out.s.resize(pairs, np);
  constexpr double kElectrodeRadius = 1.15;
  constexpr double kDelta = 0.08;
  std::vector<double> ex(electrodes), ey(electrodes);
  for (int e = 0; e < electrodes; ++e) {
    const double th = 2.0 * std::numbers::pi * e / electrodes;
    ex[e] = kElectrodeRadius * std::cos(th);
    ey[e] = kElectrodeRadius * std::sin(th);
  }
  int m = 0;
  for (int a = 0; a < electrodes; ++a)
    for (int b = a + 1; b < electrodes; ++b, ++m) {
      for (int p = 0; p < np; ++p) {
        const double ax = out.x[p] - ex[a], ay = out.y[p] - ey[a];
        const double bx = out.x[p] - ex[b], by = out.y[p] - ey[b];
        const double da = ax * ax + ay * ay + kDelta * kDelta;
        const double db = bx * bx + by * by + kDelta * kDelta;
        out.s(m, p) = -(ax * bx + ay * by) / (da * db) * h * h;
      }
      out.s.row(m) /= out.s.row(m).sum();
    }
  return out;
}

// Phantom: 1 (packed bed) everywhere except circular bubbles (0) of the given
// centres/radii (in units of R).
inline Eigen::VectorXd bubble_phantom(const SyntheticSensor& g, const std::vector<std::array<double, 3>>& bubbles) {
  Eigen::VectorXd k = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(g.masked.size()));
  for (std::size_t p = 0; p < g.masked.size(); ++p)
    for (const auto& b : bubbles) {
      const double dx = g.x[p] - b[0], dy = g.y[p] - b[1];
      if (dx * dx + dy * dy < b[2] * b[2]) k(static_cast<Eigen::Index>(p)) = 0.0;
    }
  return k;
}

}  // namespace ect::reconstruct::testing
