#include "ect/analysis/bubbles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "ect/core/error.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

namespace {
using detail_analysis::json_number;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool odd_positive(int w) { return w >= 1 && w % 2 == 1; }

// One 1D pass along `axis` of a centred window of half-width h: out = op over the window
// of `in`, clipped at the faces.
template <class Op>
void line_pass(const FieldGrid& g, int axis, int h, const std::vector<double>& in, std::vector<double>& out,
               double init, Op op) {
  const long nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
  const long n_axis = g.cells[axis];
  const long stride = axis == 0 ? 1 : axis == 1 ? nx : nx * ny;
  for (long iz = 0; iz < nz; ++iz)
    for (long iy = 0; iy < ny; ++iy)
      for (long ix = 0; ix < nx; ++ix) {
        const long c = (iz * ny + iy) * nx + ix;
        const long i = axis == 0 ? ix : axis == 1 ? iy : iz;
        const long base = c - i * stride;
        double acc = init;
        for (long j = std::max(0L, i - h); j <= std::min(n_axis - 1, i + h); ++j)
          acc = op(acc, in[static_cast<std::size_t>(base + j * stride)]);
        out[static_cast<std::size_t>(c)] = acc;
      }
}

// Box sums of `v` over a w^3 window (separable).
std::vector<double> box_sum(const FieldGrid& g, std::vector<double> v, int w) {
  std::vector<double> tmp(v.size());
  for (int axis = 0; axis < 3; ++axis) {
    line_pass(g, axis, w / 2, v, tmp, 0.0, [](double a, double b) { return a + b; });
    std::swap(v, tmp);
  }
  return v;
}

// Box maxima of `v` over a w^3 window (separable); -inf where the window is empty.
std::vector<double> box_max(const FieldGrid& g, std::vector<double> v, int w) {
  std::vector<double> tmp(v.size());
  for (int axis = 0; axis < 3; ++axis) {
    line_pass(g, axis, w / 2, v, tmp, -std::numeric_limits<double>::infinity(),
              [](double a, double b) { return std::max(a, b); });
    std::swap(v, tmp);
  }
  return v;
}

std::array<double, 3> cell_centre(const FieldGrid& g, long c) {
  const long nx = g.cells[0], ny = g.cells[1];
  const long ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
  return {g.lo_m[0] + (static_cast<double>(ix) + 0.5) * g.cell_size_m[0],
          g.lo_m[1] + (static_cast<double>(iy) + 0.5) * g.cell_size_m[1],
          g.lo_m[2] + (static_cast<double>(iz) + 0.5) * g.cell_size_m[2]};
}

double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

// Bins [k w, (k+1) w) covering [0, max_value].
std::vector<HistogramBin> empty_bins(double w, double max_value) {
  std::vector<HistogramBin> bins;
  const long n = std::max(1L, static_cast<long>(std::floor(max_value / w)) + 1);
  for (long k = 0; k < n; ++k) bins.push_back({k * w, (k + 1) * w, 0, kNaN, kNaN});
  return bins;
}

long bin_of(double v, double w) { return std::max(0L, static_cast<long>(std::floor(v / w))); }

nlohmann::json bins_json(const std::vector<HistogramBin>& bins) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& b : bins)
    j.push_back({{"lo", b.lo}, {"hi", b.hi}, {"count", b.count}, {"value", json_number(b.value)},
                 {"value2", json_number(b.value2)}});
  return j;
}
}  // namespace

void FieldGrid::validate(const std::string& where) const {
  for (int a = 0; a < 3; ++a) {
    require(cells[static_cast<std::size_t>(a)] >= 1, where, "cells[" + std::to_string(a) + "]",
            cells[static_cast<std::size_t>(a)], ">= 1");
    require(cell_size_m[static_cast<std::size_t>(a)] > 0.0 && std::isfinite(cell_size_m[static_cast<std::size_t>(a)]),
            where, "cell_size_m[" + std::to_string(a) + "]", cell_size_m[static_cast<std::size_t>(a)],
            "finite and > 0");
  }
  require(mask.empty() || static_cast<long>(mask.size()) == cell_count(), where, "mask size",
          static_cast<long>(mask.size()), "0 or nx*ny*nz = " + std::to_string(cell_count()));
}

void BubbleOptions::validate() const {
  const std::string at = "bubble options";
  require(odd_positive(smoothing_cells), at, "smoothing_cells", smoothing_cells, "odd and >= 1");
  require(odd_positive(threshold_window_cells), at, "threshold_window_cells", threshold_window_cells, "odd and >= 1");
  require(odd_positive(threshold_smoothing_cells), at, "threshold_smoothing_cells", threshold_smoothing_cells,
          "odd and >= 1");
  require(eps_min > 0.0 && eps_min <= 1.0, at, "eps_min", eps_min, "in (0, 1]");
  require(eps_max >= eps_min && eps_max <= 1.0, at, "eps_max", eps_max, "in [eps_min, 1]");
  require(min_radius_m >= 0.0 && std::isfinite(min_radius_m), at, "min_radius_m", min_radius_m, ">= 0");
  require(gravity_m_s2 > 0.0 && std::isfinite(gravity_m_s2), at, "gravity_m_s2", gravity_m_s2, "> 0");
  require(radius_bin_m > 0.0 && std::isfinite(radius_bin_m), at, "radius_bin_m", radius_bin_m, "> 0");
  require(height_bin_m > 0.0 && std::isfinite(height_bin_m), at, "height_bin_m", height_bin_m, "> 0");
  require(std::isnan(passage_height_m) || std::isfinite(passage_height_m), at, "passage_height_m", passage_height_m,
          "finite or NaN (not counted)");
}

double davidson_harrison_velocity(double radius_m, double gravity_m_s2) {
  return 0.711 * std::sqrt(gravity_m_s2 * 2.0 * radius_m);
}

Eigen::VectorXd moving_average(const FieldGrid& g, std::span<const double> values, int width) {
  g.validate("moving average grid");
  require(odd_positive(width), "moving average", "width", width, "odd and >= 1");
  const long n = g.cell_count();
  if (static_cast<long>(values.size()) != n)
    throw DataError("moving average: " + std::to_string(values.size()) + " values for a grid of " +
                    std::to_string(n) + " cells");
  std::vector<double> num(static_cast<std::size_t>(n)), den(static_cast<std::size_t>(n));
  for (long c = 0; c < n; ++c) {
    const bool in = g.inside(c);
    num[static_cast<std::size_t>(c)] = in ? values[static_cast<std::size_t>(c)] : 0.0;
    den[static_cast<std::size_t>(c)] = in ? 1.0 : 0.0;
  }
  Eigen::VectorXd out(n);
  if (width == 1) {
    for (long c = 0; c < n; ++c) out[c] = values[static_cast<std::size_t>(c)];
    return out;
  }
  num = box_sum(g, std::move(num), width);
  den = box_sum(g, std::move(den), width);
  for (long c = 0; c < n; ++c)
    out[c] = g.inside(c) ? num[static_cast<std::size_t>(c)] / den[static_cast<std::size_t>(c)]
                         : values[static_cast<std::size_t>(c)];
  return out;
}

std::vector<Bubble> detect_bubbles(const FieldGrid& g, std::span<const double> eps, const BubbleOptions& o,
                                   BubbleFields* fields, double bed_height_m) {
  g.validate("bubble grid");
  o.validate();
  const long n = g.cell_count();
  if (static_cast<long>(eps.size()) != n)
    throw DataError("bubble detection: " + std::to_string(eps.size()) + " gas fractions for a grid of " +
                    std::to_string(n) + " cells");
  for (long c = 0; c < n; ++c)
    if (!std::isfinite(eps[static_cast<std::size_t>(c)]))
      throw DataError("bubble detection: gas fraction of cell " + std::to_string(c) + " is not finite");

  const Eigen::VectorXd smoothed = moving_average(g, eps, o.smoothing_cells);
  // Eq. 4.7: the maximum over Omega of the smoothed field (cells inside the domain only).
  std::vector<double> inside_values(static_cast<std::size_t>(n));
  for (long c = 0; c < n; ++c)
    inside_values[static_cast<std::size_t>(c)] = g.inside(c) ? smoothed[c] : -std::numeric_limits<double>::infinity();
  const std::vector<double> local_max = box_max(g, std::move(inside_values), o.threshold_window_cells);
  Eigen::VectorXd threshold(n);
  for (long c = 0; c < n; ++c)
    threshold[c] = std::max(o.eps_min, local_max[static_cast<std::size_t>(c)] + (o.eps_max - 1.0));  // eq. 4.6
  const Eigen::VectorXd smoothed_threshold =
      moving_average(g, std::span<const double>(threshold.data(), static_cast<std::size_t>(n)),
                     o.threshold_smoothing_cells);

  if (std::isnan(bed_height_m)) throw DataError("bubble detection: the bed height is NaN");
  std::vector<std::uint8_t> is_bubble(static_cast<std::size_t>(n), 0);
  const long layer = g.cells[0] * g.cells[1];
  for (long c = 0; c < n; ++c) {
    const double zc = (static_cast<double>(c / layer) + 0.5) * g.cell_size_m[2];
    is_bubble[static_cast<std::size_t>(c)] =
        g.inside(c) && zc < bed_height_m && smoothed[c] > smoothed_threshold[c] ? 1 : 0;
  }

  // Face-connected components, scanned in cell order (deterministic).
  const long nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
  std::vector<long> label(static_cast<std::size_t>(n), -1);
  std::vector<Bubble> bubbles;
  std::vector<long> stack;
  const double vcell = g.cell_volume_m3();
  const double depth = g.cell_size_m[1] * static_cast<double>(ny);
  for (long seed = 0; seed < n; ++seed) {
    if (!is_bubble[static_cast<std::size_t>(seed)] || label[static_cast<std::size_t>(seed)] >= 0) continue;
    Bubble b;
    stack.assign(1, seed);
    label[static_cast<std::size_t>(seed)] = 1;
    while (!stack.empty()) {
      const long c = stack.back();
      stack.pop_back();
      b.cell_indices.push_back(c);
      const long ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
      const long nb[6][3] = {{ix - 1, iy, iz}, {ix + 1, iy, iz}, {ix, iy - 1, iz},
                             {ix, iy + 1, iz}, {ix, iy, iz - 1}, {ix, iy, iz + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[0] >= nx || q[1] < 0 || q[1] >= ny || q[2] < 0 || q[2] >= nz) continue;
        const long d = (q[2] * ny + q[1]) * nx + q[0];
        if (is_bubble[static_cast<std::size_t>(d)] && label[static_cast<std::size_t>(d)] < 0) {
          label[static_cast<std::size_t>(d)] = 1;
          stack.push_back(d);
        }
      }
    }
    std::sort(b.cell_indices.begin(), b.cell_indices.end());
    b.cells = static_cast<long>(b.cell_indices.size());
    b.volume_m3 = static_cast<double>(b.cells) * vcell;
    b.radius_m = o.equivalent_shape == EquivalentShape::kSphere
                     ? std::cbrt(3.0 * b.volume_m3 / (4.0 * std::numbers::pi))
                     : std::sqrt(b.volume_m3 / (std::numbers::pi * depth));
    std::array<double, 3> sum{0.0, 0.0, 0.0};
    for (long c : b.cell_indices) {
      const auto x = cell_centre(g, c);
      for (int a = 0; a < 3; ++a) sum[static_cast<std::size_t>(a)] += x[static_cast<std::size_t>(a)];
    }
    for (int a = 0; a < 3; ++a)
      b.centroid_m[static_cast<std::size_t>(a)] = sum[static_cast<std::size_t>(a)] / static_cast<double>(b.cells);
    if (b.radius_m >= o.min_radius_m) bubbles.push_back(std::move(b));
  }
  std::sort(bubbles.begin(), bubbles.end(), [](const Bubble& a, const Bubble& b) {
    if (a.centroid_m[2] != b.centroid_m[2]) return a.centroid_m[2] < b.centroid_m[2];
    if (a.centroid_m[0] != b.centroid_m[0]) return a.centroid_m[0] < b.centroid_m[0];
    return a.centroid_m[1] < b.centroid_m[1];
  });
  if (fields) {
    fields->smoothed = smoothed;
    fields->threshold = threshold;
    fields->smoothed_threshold = smoothed_threshold;
    fields->bubble = std::move(is_bubble);
  }
  return bubbles;
}

void emulsion_velocities(const FieldGrid& g, std::vector<Bubble>& bubbles, const FrameParticles& p) {
  const std::size_t n = p.x.size();
  for (const auto* a : {&p.y, &p.z, &p.vx, &p.vy, &p.vz})
    if (a->size() != n)
      throw DataError("emulsion velocity: particle arrays of " + std::to_string(n) + " and " +
                      std::to_string(a->size()) + " values");
  const long nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
  const long ncell = g.cell_count();
  std::vector<int> owner(static_cast<std::size_t>(ncell), -1);  // bubble of a cell
  for (std::size_t b = 0; b < bubbles.size(); ++b)
    for (long c : bubbles[b].cell_indices) owner[static_cast<std::size_t>(c)] = static_cast<int>(b);
  // Layer cells of each bubble: within one cell of one of its cells, in no bubble.
  std::vector<std::vector<int>> layer_of(static_cast<std::size_t>(ncell));
  for (std::size_t b = 0; b < bubbles.size(); ++b) {
    for (long c : bubbles[b].cell_indices) {
      const long ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
      for (long dz = -1; dz <= 1; ++dz)
        for (long dy = -1; dy <= 1; ++dy)
          for (long dx = -1; dx <= 1; ++dx) {
            const long qx = ix + dx, qy = iy + dy, qz = iz + dz;
            if (qx < 0 || qy < 0 || qz < 0 || qx >= nx || qy >= ny || qz >= nz) continue;
            const long d = (qz * ny + qy) * nx + qx;
            auto& l = layer_of[static_cast<std::size_t>(d)];
            if (owner[static_cast<std::size_t>(d)] < 0 && g.inside(d) &&
                (l.empty() || l.back() != static_cast<int>(b)))
              l.push_back(static_cast<int>(b));
          }
    }
  }
  std::vector<std::array<double, 3>> sum(bubbles.size(), {0.0, 0.0, 0.0});
  std::vector<long> count(bubbles.size(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double pos[3] = {p.x[i], p.y[i], p.z[i]};
    const double vel[3] = {p.vx[i], p.vy[i], p.vz[i]};
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(pos[a]) || !std::isfinite(vel[a]))
        throw DataError("emulsion velocity: particle " + std::to_string(i) + " is not finite");
    long idx[3];
    bool in = true;
    for (std::size_t a = 0; a < 3; ++a) {
      const double f = (pos[a] - g.lo_m[a]) / g.cell_size_m[a];
      if (!(f >= 0.0) || f >= static_cast<double>(g.cells[a])) in = false;
      idx[a] = in ? std::min(g.cells[a] - 1, static_cast<long>(f)) : 0;
    }
    if (!in) continue;
    for (int b : layer_of[static_cast<std::size_t>((idx[2] * ny + idx[1]) * nx + idx[0])]) {
      const auto u = static_cast<std::size_t>(b);
      for (std::size_t a = 0; a < 3; ++a) sum[u][a] += vel[a];
      ++count[u];
    }
  }
  for (std::size_t b = 0; b < bubbles.size(); ++b) {
    bubbles[b].emulsion_particles = count[b];
    for (std::size_t a = 0; a < 3; ++a)
      bubbles[b].emulsion_velocity_m_s[a] = count[b] > 0 ? sum[b][a] / static_cast<double>(count[b]) : 0.0;
  }
}

std::vector<std::pair<long, long>> match_bubbles(const std::vector<Bubble>& a, const std::vector<Bubble>& b) {
  std::vector<std::pair<long, long>> pairs;
  if (a.empty() || b.empty()) return pairs;
  auto nearest = [](const Bubble& x, const std::vector<Bubble>& set) {
    long best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < set.size(); ++i) {
      const double d = distance(x.centroid_m, set[i].centroid_m);
      if (d < best_d) best_d = d, best = static_cast<long>(i);
    }
    return std::pair<long, double>(best, best_d);
  };
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto [j, d] = nearest(a[i], b);
    if (d >= a[i].radius_m) continue;
    if (nearest(b[static_cast<std::size_t>(j)], a).first != static_cast<long>(i)) continue;
    pairs.emplace_back(static_cast<long>(i), j);
  }
  return pairs;
}

BubbleAnalysis::BubbleAnalysis(FieldGrid grid, BubbleOptions options)
    : grid_(std::move(grid)), options_(std::move(options)) {
  grid_.validate("bubble grid");
  options_.validate();
}

void BubbleAnalysis::add_frame(double time_s, std::span<const double> gas_fraction, double bed_height_m,
                               const FrameParticles* particles) {
  if (!std::isfinite(time_s) || (frames_ > 0 && !(time_s > last_time_)))
    throw DataError("bubble analysis: frame time " + detail::to_text(time_s) +
                    " s is not finite or not after the previous frame (" + detail::to_text(last_time_) + " s)");
  std::vector<Bubble> now = detect_bubbles(grid_, gas_fraction, options_, nullptr, bed_height_m);
  if (particles) emulsion_velocities(grid_, now, *particles);
  for (const Bubble& b : now) rows_.push_back({frames_, time_s, b.centroid_m, b.radius_m, b.cells});
  per_frame_.push_back(static_cast<long>(now.size()));
  if (frames_ > 0) {
    const double dt = time_s - last_time_;
    const double z0 = grid_.lo_m[2];
    for (const auto& [i, j] : match_bubbles(previous_, now)) {
      const Bubble& p = previous_[static_cast<std::size_t>(i)];
      const Bubble& q = now[static_cast<std::size_t>(j)];
      BubbleVelocity v;
      v.time_s = 0.5 * (last_time_ + time_s);
      v.height_m = 0.5 * (p.centroid_m[2] + q.centroid_m[2]) - z0;
      v.radius_m = 0.5 * (p.radius_m + q.radius_m);
      for (int a = 0; a < 3; ++a)
        v.velocity_m_s[static_cast<std::size_t>(a)] =
            (q.centroid_m[static_cast<std::size_t>(a)] - p.centroid_m[static_cast<std::size_t>(a)]) / dt;
      v.davidson_harrison_m_s = davidson_harrison_velocity(v.radius_m, options_.gravity_m_s2);
      const Bubble* e = p.emulsion_particles > 0 ? &p : q.emulsion_particles > 0 ? &q : nullptr;
      if (e) {
        v.has_slip = true;
        v.emulsion_velocity_m_s = e->emulsion_velocity_m_s;
        for (std::size_t a = 0; a < 3; ++a) v.slip_velocity_m_s[a] = v.velocity_m_s[a] - e->emulsion_velocity_m_s[a];
      }
      velocities_.push_back(v);
      if (std::isfinite(options_.passage_height_m)) {
        const double za = p.centroid_m[2] - z0, zb = q.centroid_m[2] - z0;
        if (za < options_.passage_height_m && zb >= options_.passage_height_m) ++passages_;
      }
    }
  } else {
    first_time_ = time_s;
  }
  previous_ = std::move(now);
  last_time_ = time_s;
  ++frames_;
}

BubbleSummary BubbleAnalysis::summary() const {
  BubbleSummary s;
  s.frames = frames_;
  s.duration_s = frames_ > 0 ? last_time_ - first_time_ : 0.0;
  s.bubbles = static_cast<long>(rows_.size());
  s.mean_bubbles_per_frame = frames_ > 0 ? static_cast<double>(s.bubbles) / static_cast<double>(frames_) : kNaN;
  s.rows = rows_;
  s.velocities = velocities_;
  s.bubbles_per_frame = per_frame_;
  s.matched_pairs = static_cast<long>(velocities_.size());
  double rsum = 0.0, rmax = 0.0;
  for (const auto& r : rows_) rsum += r.radius_m, rmax = std::max(rmax, r.radius_m);
  s.mean_radius_m = rows_.empty() ? kNaN : rsum / static_cast<double>(rows_.size());
  double vsum = 0.0, dhsum = 0.0, vrmax = 0.0;
  for (const auto& v : velocities_) vsum += v.velocity_m_s[2], dhsum += v.davidson_harrison_m_s,
                                    vrmax = std::max(vrmax, v.radius_m);
  s.mean_rise_velocity_m_s = velocities_.empty() ? kNaN : vsum / static_cast<double>(velocities_.size());
  s.mean_davidson_harrison_m_s = velocities_.empty() ? kNaN : dhsum / static_cast<double>(velocities_.size());
  double slipsum = 0.0;
  for (const auto& v : velocities_)
    if (v.has_slip) slipsum += v.slip_velocity_m_s[2], ++s.slip_pairs;
  s.mean_slip_velocity_m_s = s.slip_pairs > 0 ? slipsum / static_cast<double>(s.slip_pairs) : kNaN;
  s.passage_height_m = options_.passage_height_m;
  s.passages = std::isfinite(options_.passage_height_m) ? passages_ : 0;
  s.passage_frequency_hz =
      std::isfinite(options_.passage_height_m) && s.duration_s > 0.0 ? static_cast<double>(passages_) / s.duration_s
                                                                      : kNaN;
  // Size PDF: density of the radius, sum_k density_k w = 1.
  const double wr = options_.radius_bin_m;
  s.size_pdf = empty_bins(wr, rmax);
  for (const auto& r : rows_) ++s.size_pdf[static_cast<std::size_t>(std::min<long>(
                                  bin_of(r.radius_m, wr), static_cast<long>(s.size_pdf.size()) - 1))].count;
  for (auto& b : s.size_pdf)
    b.value = rows_.empty() ? kNaN : static_cast<double>(b.count) / (static_cast<double>(rows_.size()) * wr);
  // Mean radius per height bin.
  double zmax = 0.0;
  for (const auto& r : rows_) zmax = std::max(zmax, r.centroid_m[2] - grid_.lo_m[2]);
  const double wz = options_.height_bin_m;
  s.radius_vs_height = empty_bins(wz, zmax);
  std::vector<double> sums(s.radius_vs_height.size(), 0.0);
  for (const auto& r : rows_) {
    const auto k = static_cast<std::size_t>(
        std::min<long>(bin_of(r.centroid_m[2] - grid_.lo_m[2], wz), static_cast<long>(sums.size()) - 1));
    ++s.radius_vs_height[k].count;
    sums[k] += r.radius_m;
  }
  for (std::size_t k = 0; k < sums.size(); ++k)
    if (s.radius_vs_height[k].count > 0) s.radius_vs_height[k].value = sums[k] / static_cast<double>(s.radius_vs_height[k].count);
  // Mean rise velocity per radius bin, with eq. 4.9 at the bin centre.
  s.velocity_vs_radius = empty_bins(wr, vrmax);
  std::vector<double> vs(s.velocity_vs_radius.size(), 0.0);
  for (const auto& v : velocities_) {
    const auto k = static_cast<std::size_t>(
        std::min<long>(bin_of(v.radius_m, wr), static_cast<long>(vs.size()) - 1));
    ++s.velocity_vs_radius[k].count;
    vs[k] += v.velocity_m_s[2];
  }
  for (std::size_t k = 0; k < vs.size(); ++k) {
    auto& b = s.velocity_vs_radius[k];
    if (b.count > 0) {
      b.value = vs[k] / static_cast<double>(b.count);
      b.value2 = davidson_harrison_velocity(0.5 * (b.lo + b.hi), options_.gravity_m_s2);
    }
  }
  // Mean slip velocity per radius bin.
  s.slip_vs_radius = empty_bins(wr, vrmax);
  std::vector<double> ss(s.slip_vs_radius.size(), 0.0);
  for (const auto& v : velocities_) {
    if (!v.has_slip) continue;
    const auto k = static_cast<std::size_t>(std::min<long>(bin_of(v.radius_m, wr), static_cast<long>(ss.size()) - 1));
    ++s.slip_vs_radius[k].count;
    ss[k] += v.slip_velocity_m_s[2];
  }
  for (std::size_t k = 0; k < ss.size(); ++k) {
    auto& b = s.slip_vs_radius[k];
    if (b.count > 0) {
      b.value = ss[k] / static_cast<double>(b.count);
      b.value2 = davidson_harrison_velocity(0.5 * (b.lo + b.hi), options_.gravity_m_s2);
    }
  }
  return s;
}

nlohmann::json to_json(const BubbleSummary& s) {
  return {{"frames", s.frames},
          {"duration_s", s.duration_s},
          {"bubbles", s.bubbles},
          {"mean_bubbles_per_frame", json_number(s.mean_bubbles_per_frame)},
          {"mean_radius_m", json_number(s.mean_radius_m)},
          {"matched_pairs", s.matched_pairs},
          {"mean_rise_velocity_m_s", json_number(s.mean_rise_velocity_m_s)},
          {"mean_davidson_harrison_m_s", json_number(s.mean_davidson_harrison_m_s)},
          {"slip_pairs", s.slip_pairs},
          {"mean_slip_velocity_m_s", json_number(s.mean_slip_velocity_m_s)},
          {"passage_height_m", json_number(s.passage_height_m)},
          {"passages", s.passages},
          {"passage_frequency_hz", json_number(s.passage_frequency_hz)},
          {"size_pdf", bins_json(s.size_pdf)},
          {"radius_vs_height", bins_json(s.radius_vs_height)},
          {"velocity_vs_radius", bins_json(s.velocity_vs_radius)},
          {"slip_vs_radius", bins_json(s.slip_vs_radius)}};
}

}  // namespace ect::analysis
