#include "ect/forward/polar_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "ect/core/error.hpp"

namespace ect::forward {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

double wrap_angle(double a) {
  a = std::fmod(a, kTwoPi);
  if (a < 0) a += kTwoPi;
  if (a >= kTwoPi) a -= kTwoPi;
  return a;
}

// Sorted unique breakpoints (tolerance `tol`).
std::vector<double> unique_sorted(std::vector<double> v, double tol) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double x : v)
    if (out.empty() || x - out.back() > tol) out.push_back(x);
  return out;
}

int segment_cells(double length, double spacing, int refinement) {
  return refinement * std::max(1, static_cast<int>(std::ceil(length / spacing - 1e-9)));
}

// Position of node q of n on a segment graded towards its ends.
// ends: bit 0 = start singular, bit 1 = end singular.
double graded(int q, int n, int ends, double p) {
  const double s = static_cast<double>(q) / n;
  if (p == 1.0 || ends == 0) return s;
  if (ends == 3) {
    const double a = std::pow(s, p), b = std::pow(1.0 - s, p);
    return a / (a + b);
  }
  if (ends == 2) return 1.0 - std::pow(1.0 - s, p);  // clustered at the end
  return std::pow(s, p);                              // clustered at the start
}

// Cells needed on a graded segment so that its largest cell is about `spacing`.
int graded_cells(double length, double spacing, int refinement, int ends, double p) {
  if (ends == 0 || p == 1.0) return segment_cells(length, spacing, refinement);
  // Largest derivative of the map (at the centre for two-sided, at the far end for one-sided).
  const double slope = p;  // max of the map derivative: at the centre (two-sided) or the far end
  return segment_cells(length * slope, spacing, refinement);
}

}  // namespace

void MeshOptions::validate() const {
  require(spacing_m > 0 && spacing_m < 0.1, "MeshOptions", "spacing_m", spacing_m, "0 < spacing_m < 0.1 m");
  require(refinement >= 1 && refinement <= 64, "MeshOptions", "refinement", refinement, "1 <= refinement <= 64");
  require(edge_grading >= 1.0 && edge_grading <= 4.0, "MeshOptions", "edge_grading", edge_grading,
          "1 <= edge_grading <= 4");
  require(interior_spacing_factor >= 0.25 && interior_spacing_factor <= 8, "MeshOptions",
          "interior_spacing_factor", interior_spacing_factor, "0.25 <= factor <= 8");
  require(max_cells >= 1 && max_cells <= 1'000'000'000, "MeshOptions", "max_cells", max_cells,
          "1 <= max_cells <= 1e9 (node indices are int)");
}

PolarMesh::PolarMesh(const geometry::Sensor& s, const MeshOptions& options)
    : options_(options), electrode_count_(s.electrode_count) {
  options.validate();
  s.validate();
  const double h = options.spacing_m;
  const int ref = options.refinement;
  const double tol = 1e-12;

  // Mesh size bound, checked on the cell counts before any per-node or per-angle storage
  // is allocated (a spacing of 1 um on a 300 mm sensor would ask for terabytes).
  const auto refuse_if_too_large = [&](double cells) {
    if (cells <= static_cast<double>(options.max_cells)) return;
    char text[160];
    std::snprintf(text, sizeof text, "a mesh of at most max_cells = %ld cells (this sensor: about %.3g cells, "
                  "estimated memory %.3g GB; bound %.3g GB)", options.max_cells, cells,
                  cells * kMeshBytesPerCell / 1e9, static_cast<double>(options.max_cells) * kMeshBytesPerCell / 1e9);
    detail::fail_require("MeshOptions", "spacing_m", detail::to_text(h) + " m (x refinement " +
                         std::to_string(ref) + ")", text);
  };
  // A lower estimate first (uniform segments), so that the 1-D grids below stay small too.
  refuse_if_too_large(ref * std::ceil(s.screen_radius_m / h) * ref * std::ceil(kTwoPi * s.electrode_radius_m / h));

  // Radial grid: breakpoints at every interface and conductor radius.
  std::vector<double> rb = {0.0, s.pipe_inner_radius_m, s.pipe_outer_radius_m, s.electrode_radius_m,
                            s.screen_radius_m};
  if (s.radial_guards) {
    rb.push_back(s.guard_inner_radius_m);
    rb.push_back(s.guard_outer_radius_m);
  }
  rb = unique_sorted(rb, tol);
  r_.push_back(0.0);
  for (std::size_t k = 0; k + 1 < rb.size(); ++k) {
    const double len = rb[k + 1] - rb[k];
    const double hs = (rb[k + 1] <= s.pipe_inner_radius_m + tol) ? h * options.interior_spacing_factor : h;
    const int ends = (std::abs(rb[k] - s.electrode_radius_m) < tol ? 1 : 0) |
                     (std::abs(rb[k + 1] - s.electrode_radius_m) < tol ? 2 : 0);
    const double p = options.edge_grading;
    const int n = graded_cells(len, hs, ref, ends, p);
    for (int q = 1; q <= n; ++q) r_.push_back(q == n ? rb[k + 1] : rb[k] + len * graded(q, n, ends, p));
  }

  // Angular grid: breakpoints at electrode edges and guard angles; arcs measured at r_e.
  std::vector<double> tb;
  const double half = 0.5 * s.electrode_span_rad;
  for (int k = 0; k < s.electrode_count; ++k) {
    const double c = s.electrode_angle(k);
    tb.push_back(wrap_angle(c - half));
    tb.push_back(wrap_angle(c + half));
    if (s.radial_guards) tb.push_back(wrap_angle(c + std::numbers::pi / s.electrode_count));
  }
  tb = unique_sorted(tb, 1e-12);
  const double arc_h = h / s.electrode_radius_m;
  auto is_edge = [&](double a) {
    for (int k = 0; k < s.electrode_count; ++k) {
      const double c = s.electrode_angle(k);
      for (double e : {c - half, c + half}) {
        const double d = wrap_angle(a - e);
        if (d < 1e-9 || d > kTwoPi - 1e-9) return true;
      }
    }
    return false;
  };
  for (std::size_t k = 0; k < tb.size(); ++k) {
    const double a0 = tb[k];
    const double a1 = (k + 1 < tb.size()) ? tb[k + 1] : tb[0] + kTwoPi;
    const int ends = (is_edge(a0) ? 1 : 0) | (is_edge(a1) ? 2 : 0);
    const double p = options.edge_grading;
    const int n = graded_cells(a1 - a0, arc_h, ref, ends, p);
    for (int q = 0; q < n; ++q) theta_.push_back(a0 + (a1 - a0) * graded(q, n, ends, p));
  }
  for (double& t : theta_) t = wrap_angle(t);
  // theta_ is increasing except possibly for wrap at the end; rotate so it starts at its minimum.
  std::rotate(theta_.begin(), std::min_element(theta_.begin(), theta_.end()), theta_.end());

  refuse_if_too_large(static_cast<double>(ring_count() - 1) * angular_count());

  const int nr = ring_count(), nt = angular_count();
  auto ring_of = [&](double radius) {
    for (int i = 0; i < nr; ++i)
      if (std::abs(r_[i] - radius) < 1e-12) return i;
    throw Error("internal: radius not on grid");
  };
  auto angle_in = [&](double t, double a0, double a1) {  // t within [a0, a1] on the circle
    const double d = wrap_angle(t - a0), span = wrap_angle(a1 - a0);
    return d <= span + 1e-9 || d >= kTwoPi - 1e-9;
  };

  conductor_.assign(node_count(), -1);
  const int ie = ring_of(s.electrode_radius_m);
  for (int j = 0; j < nt; ++j) {
    for (int k = 0; k < s.electrode_count; ++k) {
      const double c = s.electrode_angle(k);
      if (angle_in(theta_[j], c - half, c + half)) conductor_[node(ie, j)] = k;
    }
    if (options.tie_electrodes) conductor_[node(ie, j)] = 0;
    conductor_[node(nr - 1, j)] = s.electrode_count;  // screen
  }
  if (s.radial_guards) {
    const int ig0 = ring_of(s.guard_inner_radius_m), ig1 = ring_of(s.guard_outer_radius_m);
    for (int k = 0; k < s.electrode_count; ++k) {
      const double g = wrap_angle(s.electrode_angle(k) + std::numbers::pi / s.electrode_count);
      int jg = -1;
      for (int j = 0; j < nt; ++j)
        if (std::abs(wrap_angle(theta_[j] - g + 1e-10) - 1e-10) < 1e-9) jg = j;
      if (jg < 0) throw Error("internal: guard angle not on grid");
      for (int i = ig0; i <= ig1; ++i) conductor_[node(i, jg)] = s.electrode_count;
    }
  }

  // Cells, regions, areas and edge geometric factors.
  interior_rings_ = ring_of(s.pipe_inner_radius_m);
  const int iw = ring_of(s.pipe_outer_radius_m);
  region_.resize(cell_count());
  area_.resize(cell_count());
  edge_offset_.reserve(cell_count() + 1);
  for (int i = 0; i + 1 < nr; ++i) {
    const double ra = r_[i], rbb = r_[i + 1], rm = 0.5 * (ra + rbb), dr = rbb - ra;
    const Region reg = i < interior_rings_ ? Region::kInterior : (i < iw ? Region::kWall : Region::kGap);
    for (int j = 0; j < nt; ++j) {
      const int j1 = (j + 1) % nt;
      double dt = theta_[j1] - theta_[j];
      if (dt <= 0) dt += kTwoPi;
      const long c = static_cast<long>(i) * nt + j;
      region_[c] = reg;
      area_[c] = 0.5 * (rbb * rbb - ra * ra) * dt;
      edge_offset_.push_back(static_cast<long>(edges_.size()));
      // Radial edges: flux through the arc faces of the two half control volumes.
      const double g_rad = rm * 0.5 * dt / dr;
      // Angular edges: flux through radial faces, integral of dr/r over half the cell (midpoint rule).
      const double g_ang_outer = ((rbb - rm) / (0.5 * (rm + rbb))) / dt;
      if (i == 0) {
        edges_.push_back({0, static_cast<int>(node(1, j)), g_rad});
        edges_.push_back({0, static_cast<int>(node(1, j1)), g_rad});
        edges_.push_back({static_cast<int>(node(1, j)), static_cast<int>(node(1, j1)), g_ang_outer});
      } else {
        const double g_ang_inner = ((rm - ra) / (0.5 * (ra + rm))) / dt;
        edges_.push_back({static_cast<int>(node(i, j)), static_cast<int>(node(i + 1, j)), g_rad});
        edges_.push_back({static_cast<int>(node(i, j1)), static_cast<int>(node(i + 1, j1)), g_rad});
        edges_.push_back({static_cast<int>(node(i, j)), static_cast<int>(node(i, j1)), g_ang_inner});
        edges_.push_back({static_cast<int>(node(i + 1, j)), static_cast<int>(node(i + 1, j1)), g_ang_outer});
      }
    }
  }
  edge_offset_.push_back(static_cast<long>(edges_.size()));
}

double PolarMesh::node_x(long n) const {
  if (n == 0) return 0.0;
  const long i = 1 + (n - 1) / angular_count(), j = (n - 1) % angular_count();
  return r_[i] * std::cos(theta_[j]);
}

double PolarMesh::node_y(long n) const {
  if (n == 0) return 0.0;
  const long i = 1 + (n - 1) / angular_count(), j = (n - 1) % angular_count();
  return r_[i] * std::sin(theta_[j]);
}

}  // namespace ect::forward
