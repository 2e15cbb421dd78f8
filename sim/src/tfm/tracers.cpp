#include "ect/sim/tfm/tracers.hpp"

#include <algorithm>
#include <cmath>

#include "ect/core/error.hpp"

namespace ect::sim::tfm {

std::array<double, 3> interpolate_velocity(const FaceVelocityField& f, const std::array<double, 3>& x) {
  std::array<double, 3> out{0.0, 0.0, 0.0};
  double h[3];
  for (int b = 0; b < 3; ++b) h[b] = f.size_m[b] / f.cells[b];
  for (int a = 0; a < 3; ++a) {
    if (f.cells[a] == 1 || f.u[a] == nullptr) continue;
    int d[3] = {f.cells[0], f.cells[1], f.cells[2]};
    d[a] += 1;
    // Face-grid coordinates: along a the faces sit at i h_a, across at (j + 1/2) h_b.
    int i0[3];
    double w[3];
    for (int b = 0; b < 3; ++b) {
      double s = b == a ? x[b] / h[b] : x[b] / h[b] - 0.5;
      const int hi_index = d[b] - 1;
      if (hi_index == 0) {
        i0[b] = 0;
        w[b] = 0.0;
        continue;
      }
      s = std::clamp(s, 0.0, static_cast<double>(hi_index));
      int i = static_cast<int>(std::floor(s));
      if (i >= hi_index) i = hi_index - 1;
      i0[b] = i;
      w[b] = s - i;
    }
    const auto& u = *f.u[a];
    double v = 0.0;
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
          const int q[3] = {i0[0] + di, i0[1] + dj, i0[2] + dk};
          if (q[0] >= d[0] || q[1] >= d[1] || q[2] >= d[2]) continue;  // weight 0 on a one-face axis
          const double wt = (di ? w[0] : 1.0 - w[0]) * (dj ? w[1] : 1.0 - w[1]) * (dk ? w[2] : 1.0 - w[2]);
          if (wt == 0.0) continue;
          v += wt * u[(static_cast<long>(q[2]) * d[1] + q[1]) * d[0] + q[0]];
        }
    out[a] = v;
  }
  return out;
}

TfmTracers::TfmTracers(std::vector<double> x, std::vector<double> y, std::vector<double> z) {
  set_positions(std::move(x), std::move(y), std::move(z));
}

void TfmTracers::set_positions(std::vector<double> x, std::vector<double> y, std::vector<double> z) {
  if (x.size() != y.size() || x.size() != z.size())
    throw OptionError("tfm tracers: x, y and z have different sizes (" + std::to_string(x.size()) + ", " +
                      std::to_string(y.size()) + ", " + std::to_string(z.size()) + ")");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i]))
      throw OptionError("tfm tracers: position " + std::to_string(i) + " is not finite");
  x_ = std::move(x);
  y_ = std::move(y);
  z_ = std::move(z);
}

namespace {

// Reflects coordinate s into [0, L]; returns true if it reflected.
bool reflect(double& s, double len) {
  bool r = false;
  for (int k = 0; k < 4 && (s < 0.0 || s > len); ++k) {
    s = s < 0.0 ? -s : 2.0 * len - s;
    r = true;
  }
  s = std::clamp(s, 0.0, len);
  return r;
}

bool in_mask(const FaceVelocityField& f, const std::array<double, 3>& x) {
  if (f.mask == nullptr) return true;
  long idx[3];
  for (int b = 0; b < 3; ++b) {
    const double h = f.size_m[b] / f.cells[b];
    idx[b] = std::clamp(static_cast<long>(std::floor(x[b] / h)), 0L, static_cast<long>(f.cells[b]) - 1);
  }
  return (*f.mask)[(idx[2] * f.cells[1] + idx[1]) * f.cells[0] + idx[0]] != 0;
}

}  // namespace

void TfmTracers::advance(const FaceVelocityField& u0, const FaceVelocityField& u1, double dt, int threads) {
  require(std::isfinite(dt) && dt > 0.0, "tfm tracers", "dt_s", dt, "finite and > 0");
  const long n = size();
  long refl = 0, held = 0;
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(static) reduction(+ : refl, held)
  for (long i = 0; i < n; ++i) {
    const std::array<double, 3> x0{x_[i], y_[i], z_[i]};
    const auto v0 = interpolate_velocity(u0, x0);
    std::array<double, 3> xs{};
    for (int b = 0; b < 3; ++b) {
      xs[b] = x0[b] + dt * v0[b];
      reflect(xs[b], u0.size_m[b]);
    }
    const auto v1 = interpolate_velocity(u1, xs);
    std::array<double, 3> x1{};
    bool r = false;
    for (int b = 0; b < 3; ++b) {
      x1[b] = x0[b] + 0.5 * dt * (v0[b] + v1[b]);
      r = reflect(x1[b], u0.size_m[b]) || r;
    }
    if (r) ++refl;
    if (!in_mask(u0, x1)) {
      ++held;
      continue;
    }
    x_[i] = x1[0];
    y_[i] = x1[1];
    z_[i] = x1[2];
  }
  summary_.steps += 1;
  summary_.reflections += refl;
  summary_.held_in_mask += held;
}

std::array<std::vector<double>, 3> TfmTracers::velocities(const FaceVelocityField& field) const {
  std::array<std::vector<double>, 3> v;
  for (auto& c : v) c.resize(x_.size());
  for (std::size_t i = 0; i < x_.size(); ++i) {
    const auto u = interpolate_velocity(field, {x_[i], y_[i], z_[i]});
    for (int b = 0; b < 3; ++b) v[b][i] = u[b];
  }
  return v;
}

}  // namespace ect::sim::tfm
