#include "ect/sim/analytics/granular.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::sim::analytics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

void ParticleView::validate(const std::string& where, bool need_velocity) const {
  const std::size_t n = x.size();
  auto check = [&](std::span<const double> a, const char* name, bool required) {
    if (a.empty() && !required) return;
    if (a.size() != n)
      throw DataError(where + ": " + name + " has " + std::to_string(a.size()) + " values for " + std::to_string(n) +
                      " particles");
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(a[i]))
        throw DataError(where + ": " + name + " of particle " + std::to_string(i) + " is not finite");
  };
  check(y, "y", true);
  check(z, "z", true);
  check(vx, "vx", need_velocity);
  check(vy, "vy", need_velocity);
  check(vz, "vz", need_velocity);
  check(diameter, "diameter", false);
}

void Box::validate(const std::string& where) const {
  for (int a = 0; a < 3; ++a) {
    const auto i = static_cast<std::size_t>(a);
    require(std::isfinite(lo_m[i]) && std::isfinite(hi_m[i]) && hi_m[i] > lo_m[i], where,
            "hi_m[" + std::to_string(a) + "]", hi_m[i], "finite and > lo_m = " + detail::to_text(lo_m[i]));
  }
}

std::array<long, 3> sampling_cells(const Box& box, double v) {
  box.validate("sampling box");
  require(v > 0.0 && std::isfinite(v), "sampling grid", "cell_volume_m3", v, "> 0");
  const double a = std::cbrt(v);
  std::array<double, 3> len{};
  std::array<bool, 3> thin{};
  double thin_product = 1.0;
  int thin_count = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    len[i] = box.hi_m[i] - box.lo_m[i];
    thin[i] = len[i] < 2.0 * a;
    if (thin[i]) thin_product *= len[i], ++thin_count;
  }
  double s = a;
  if (thin_count == 1) s = std::sqrt(v / thin_product);
  if (thin_count == 2) s = v / thin_product;
  std::array<long, 3> n{};
  for (std::size_t i = 0; i < 3; ++i)
    n[i] = thin_count == 3 || thin[i] ? 1 : std::max(1L, std::lround(len[i] / s));
  return n;
}

void GranularOptions::validate() const {
  const std::string at = "granular options";
  const bool explicit_cells = cells[0] != 0 || cells[1] != 0 || cells[2] != 0;
  if (explicit_cells)
    for (int a = 0; a < 3; ++a)
      require(cells[static_cast<std::size_t>(a)] >= 1, at, "cells[" + std::to_string(a) + "]",
              cells[static_cast<std::size_t>(a)], ">= 1 (or all three 0: by cell_volume_m3)");
  require(cell_volume_m3 > 0.0 && std::isfinite(cell_volume_m3), at, "cell_volume_m3", cell_volume_m3, "> 0");
  require(theta_class_min > 0.0 && std::isfinite(theta_class_min), at, "theta_class_min", theta_class_min, "> 0");
  require(theta_class_log_width > 0.0 && std::isfinite(theta_class_log_width), at, "theta_class_log_width",
          theta_class_log_width, "> 0");
  require(theta_classes >= 1, at, "theta_classes", theta_classes, ">= 1");
  require(porosity_class_width > 0.0 && porosity_class_width <= 1.0, at, "porosity_class_width", porosity_class_width,
          "in (0, 1]");
  require(default_diameter_m >= 0.0 && std::isfinite(default_diameter_m), at, "default_diameter_m",
          default_diameter_m, ">= 0");
}

GranularTemperature::GranularTemperature(Box box, GranularOptions options)
    : box_(box), options_(std::move(options)) {
  box_.validate("granular box");
  options_.validate();
  const bool explicit_cells = options_.cells[0] != 0 || options_.cells[1] != 0 || options_.cells[2] != 0;
  cells_ = explicit_cells ? options_.cells : sampling_cells(box_, options_.cell_volume_m3);
  acc_.cells = cells_;
  for (int k = 0; k <= options_.theta_classes; ++k)
    acc_.theta_class_edges.push_back(options_.theta_class_min *
                                     std::pow(10.0, k * options_.theta_class_log_width));
  acc_.theta_class_counts.assign(static_cast<std::size_t>(options_.theta_classes), 0);
  acc_.velocity_distribution.assign(static_cast<std::size_t>(options_.theta_classes), {});
  const long np = std::lround(std::ceil(1.0 / options_.porosity_class_width - 1e-9));
  for (long k = 0; k <= np; ++k) acc_.porosity_class_edges.push_back(std::min(1.0, k * options_.porosity_class_width));
  acc_.porosity_class_counts.assign(static_cast<std::size_t>(np), 0);
  porosity_sum_.assign(static_cast<std::size_t>(np), 0.0);
}

void GranularTemperature::add_snapshot(const ParticleView& p) {
  p.validate("granular temperature snapshot " + std::to_string(acc_.snapshots), true);
  if (p.diameter.empty() && !(options_.default_diameter_m > 0.0))
    throw OptionError("granular options: default_diameter_m = 0 violates > 0 (the snapshot has no diameters)");
  const long nx = cells_[0], ny = cells_[1], nz = cells_[2];
  const long ncell = nx * ny * nz;
  std::array<double, 3> h{};
  for (std::size_t a = 0; a < 3; ++a) h[a] = (box_.hi_m[a] - box_.lo_m[a]) / static_cast<double>(cells_[a]);
  const double vcell = h[0] * h[1] * h[2];
  // Cell of each particle (-1 outside the box).
  const long n = p.size();
  std::vector<long> cell(static_cast<std::size_t>(n), -1);
  std::vector<long> count(static_cast<std::size_t>(ncell), 0);
  std::vector<double> solid(static_cast<std::size_t>(ncell), 0.0);
  std::vector<std::array<double, 3>> vsum(static_cast<std::size_t>(ncell), {0.0, 0.0, 0.0});
  for (long i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double pos[3] = {p.x[u], p.y[u], p.z[u]};
    long idx[3];
    bool in = true;
    for (std::size_t a = 0; a < 3; ++a) {
      const double f = (pos[a] - box_.lo_m[a]) / h[a];
      if (!(f >= 0.0) || f >= static_cast<double>(cells_[a])) in = false;
      idx[a] = in ? std::min(cells_[a] - 1, static_cast<long>(f)) : 0;
    }
    if (!in) continue;
    const long c = (idx[2] * ny + idx[1]) * nx + idx[0];
    cell[u] = c;
    const auto cu = static_cast<std::size_t>(c);
    ++count[cu];
    const double d = p.diameter.empty() ? options_.default_diameter_m : p.diameter[u];
    solid[cu] += std::numbers::pi / 6.0 * d * d * d;
    vsum[cu][0] += p.vx[u], vsum[cu][1] += p.vy[u], vsum[cu][2] += p.vz[u];
  }
  std::vector<std::array<double, 3>> csq(static_cast<std::size_t>(ncell), {0.0, 0.0, 0.0});
  for (long i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (cell[u] < 0) continue;
    const auto cu = static_cast<std::size_t>(cell[u]);
    const double nk = static_cast<double>(count[cu]);
    const double v[3] = {p.vx[u], p.vy[u], p.vz[u]};
    for (std::size_t a = 0; a < 3; ++a) {
      const double c = v[a] - vsum[cu][a] / nk;
      csq[cu][a] += c * c;
    }
  }
  last_.theta.assign(static_cast<std::size_t>(ncell), kNaN);
  last_.theta_x = last_.theta_y = last_.theta_z = last_.theta;
  last_.porosity.assign(static_cast<std::size_t>(ncell), kNaN);
  last_.count = count;
  std::vector<long> theta_class(static_cast<std::size_t>(ncell), -1);
  const double lmin = std::log10(options_.theta_class_min);
  for (long c = 0; c < ncell; ++c) {
    const auto cu = static_cast<std::size_t>(c);
    last_.porosity[cu] = 1.0 - solid[cu] / vcell;
    if (count[cu] < 2) continue;
    const double nk = static_cast<double>(count[cu]);
    const double tx = csq[cu][0] / nk, ty = csq[cu][1] / nk, tz = csq[cu][2] / nk;
    const double t = (tx + ty + tz) / 3.0;
    last_.theta_x[cu] = tx, last_.theta_y[cu] = ty, last_.theta_z[cu] = tz, last_.theta[cu] = t;
    ++acc_.cell_samples;
    acc_.particle_samples += count[cu];
    sum_theta_ += t;
    sum_axis_[0] += tx, sum_axis_[1] += ty, sum_axis_[2] += tz;
    // Theta class by log10 (t = 0 falls below).
    const double k = t > 0.0 ? std::floor((std::log10(t) - lmin) / options_.theta_class_log_width) : -1.0;
    if (k < 0.0) {
      ++acc_.theta_below;
    } else if (k >= options_.theta_classes) {
      ++acc_.theta_above;
    } else {
      theta_class[cu] = static_cast<long>(k);
      ++acc_.theta_class_counts[static_cast<std::size_t>(k)];
    }
    const double eps = last_.porosity[cu];
    const long np = static_cast<long>(porosity_sum_.size());
    const long pk = std::clamp(static_cast<long>(std::floor(eps / options_.porosity_class_width)), 0L, np - 1);
    ++acc_.porosity_class_counts[static_cast<std::size_t>(pk)];
    porosity_sum_[static_cast<std::size_t>(pk)] += t;
  }
  // Velocity distributions of C / sqrt(theta_k) per theta class (Fig. 4.11).
  for (long i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (cell[u] < 0) continue;
    const auto cu = static_cast<std::size_t>(cell[u]);
    const long k = theta_class[cu];
    if (k < 0 || !(last_.theta[cu] > 0.0)) continue;
    const double nk = static_cast<double>(count[cu]);
    const double s = std::sqrt(last_.theta[cu]);
    const double v[3] = {p.vx[u], p.vy[u], p.vz[u]};
    double c2 = 0.0;
    auto& dist = acc_.velocity_distribution[static_cast<std::size_t>(k)];
    for (std::size_t a = 0; a < 3; ++a) {
      const double c = (v[a] - vsum[cu][a] / nk) / s;
      c2 += c * c;
      const long b = c < -2.875 ? 0 : c >= 2.875 ? 24 : 1 + static_cast<long>(std::floor((c + 2.875) / 0.25));
      ++dist[a][static_cast<std::size_t>(std::clamp(b, 0L, 24L))];
    }
    const long b = std::min(24L, static_cast<long>(std::floor(std::sqrt(c2) / 0.25)));
    ++dist[3][static_cast<std::size_t>(b)];
  }
  ++acc_.snapshots;
}

GranularSummary GranularTemperature::summary() const {
  GranularSummary s = acc_;
  const double ns = static_cast<double>(s.cell_samples);
  s.mean_theta = s.cell_samples > 0 ? sum_theta_ / ns : kNaN;
  for (std::size_t a = 0; a < 3; ++a) {
    s.mean_theta_axis[a] = s.cell_samples > 0 ? sum_axis_[a] / ns : kNaN;
    s.anisotropy[a] = s.mean_theta > 0.0 ? s.mean_theta_axis[a] / s.mean_theta : kNaN;
  }
  s.porosity_class_mean_theta.resize(porosity_sum_.size());
  for (std::size_t k = 0; k < porosity_sum_.size(); ++k)
    s.porosity_class_mean_theta[k] =
        s.porosity_class_counts[k] > 0 ? porosity_sum_[k] / static_cast<double>(s.porosity_class_counts[k]) : kNaN;
  return s;
}

nlohmann::json to_json(const GranularSummary& s) {
  nlohmann::json pc = nlohmann::json::array();
  for (std::size_t k = 0; k < s.porosity_class_counts.size(); ++k)
    pc.push_back({{"lo", s.porosity_class_edges[k]},
                  {"hi", s.porosity_class_edges[k + 1]},
                  {"cell_samples", s.porosity_class_counts[k]},
                  {"mean_theta", num(s.porosity_class_mean_theta[k])}});
  nlohmann::json tc = nlohmann::json::array();
  for (std::size_t k = 0; k < s.theta_class_counts.size(); ++k)
    tc.push_back({{"lo", s.theta_class_edges[k]}, {"hi", s.theta_class_edges[k + 1]},
                  {"cell_samples", s.theta_class_counts[k]}});
  return {{"sampling_cells", s.cells},
          {"snapshots", s.snapshots},
          {"cell_samples", s.cell_samples},
          {"particle_samples", s.particle_samples},
          {"mean_theta_m2_s2", num(s.mean_theta)},
          {"mean_theta_x_m2_s2", num(s.mean_theta_axis[0])},
          {"mean_theta_y_m2_s2", num(s.mean_theta_axis[1])},
          {"mean_theta_z_m2_s2", num(s.mean_theta_axis[2])},
          {"anisotropy_x", num(s.anisotropy[0])},
          {"anisotropy_y", num(s.anisotropy[1])},
          {"anisotropy_z", num(s.anisotropy[2])},
          {"theta_below_classes", s.theta_below},
          {"theta_above_classes", s.theta_above},
          {"theta_classes", tc},
          {"porosity_classes", pc}};
}

}  // namespace ect::sim::analytics
