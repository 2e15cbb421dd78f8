#include "ect/sim/analytics/mixing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "ect/core/error.hpp"

namespace ect::sim::analytics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

double coord(const Positions& p, int axis, std::size_t i) { return axis == 0 ? p.x[i] : axis == 1 ? p.y[i] : p.z[i]; }

double dist(const Positions& p, std::size_t i, std::size_t j) {
  const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

void check_positions(const Positions& p, const std::string& where) {
  const std::size_t n = p.x.size();
  if (p.y.size() != n || p.z.size() != n)
    throw DataError(where + ": x, y, z have " + std::to_string(n) + ", " + std::to_string(p.y.size()) + ", " +
                    std::to_string(p.z.size()) + " values");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i]))
      throw DataError(where + ": position of particle " + std::to_string(i) + " is not finite");
}
}  // namespace

FitModel table_5_1_fit(MixingIndex index) {
  switch (index) {
    case MixingIndex::kAverageHeight:
      return FitModel::kDampedOscillator;
    case MixingIndex::kNeighbourDistance:
      return FitModel::kGompertz;
    default:
      return FitModel::kDampedExponential;
  }
}

double MixingValues::value(MixingIndex index) const {
  switch (index) {
    case MixingIndex::kAverageHeight:
      return average_height;
    case MixingIndex::kLacey:
      return lacey;
    case MixingIndex::kNearestNeighbours:
      return nearest_neighbours;
    case MixingIndex::kNeighbourDistance:
      return neighbour_distance;
    case MixingIndex::kSphereSpreading:
      return sphere_spreading;
  }
  return kNaN;
}

void MixingOptions::validate() const {
  const std::string at = "mixing options";
  require(neighbours >= 1, at, "neighbours", neighbours, ">= 1");
  for (int a = 0; a < 3; ++a)
    require(lacey_cell_size_m[static_cast<std::size_t>(a)] > 0.0 &&
                std::isfinite(lacey_cell_size_m[static_cast<std::size_t>(a)]),
            at, "lacey_cell_size_m[" + std::to_string(a) + "]", lacey_cell_size_m[static_cast<std::size_t>(a)], "> 0");
  require(particle_diameter_m > 0.0 && std::isfinite(particle_diameter_m), at, "particle_diameter_m",
          particle_diameter_m, "> 0");
  require(axis_contact_fraction >= 0.0 && axis_contact_fraction < 1.0, at, "axis_contact_fraction",
          axis_contact_fraction, "in [0, 1)");
  require(sphere_radius_m >= 0.0 && std::isfinite(sphere_radius_m), at, "sphere_radius_m", sphere_radius_m,
          ">= 0 (0 = half the box width)");
}

void MixingWindowOptions::validate() const {
  const std::string at = "mixing windows";
  require(std::isfinite(begin_s), at, "begin_s", begin_s, "finite");
  require(std::isfinite(end_s) && end_s > begin_s, at, "end_s", end_s, "finite and > begin_s");
  require(windows >= 1, at, "windows", windows, ">= 1");
}

std::vector<std::vector<long>> nearest_neighbours(const Positions& p, int k) {
  check_positions(p, "nearest neighbours");
  const long n = p.size();
  require(k >= 1 && k < n, "nearest neighbours", "k", k, "in [1, particles - 1 = " + std::to_string(n - 1) + "]");
  std::array<double, 3> lo{}, hi{};
  for (std::size_t a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -std::numeric_limits<double>::infinity();
    for (long i = 0; i < n; ++i) {
      const double v = coord(p, static_cast<int>(a), static_cast<std::size_t>(i));
      lo[a] = std::min(lo[a], v), hi[a] = std::max(hi[a], v);
    }
  }
  // Bins of about 4 points (the 12 nearest then lie within the 27 bins around a point in
  // most cases); an axis thinner than a bin gets one bin.
  double vol = 1.0;
  int dims = 0;
  for (std::size_t a = 0; a < 3; ++a)
    if (hi[a] > lo[a]) vol *= hi[a] - lo[a], ++dims;
  const double edge = dims == 0 ? 1.0 : std::pow(vol * 4.0 / static_cast<double>(n), 1.0 / dims);
  std::array<long, 3> nb{};
  for (std::size_t a = 0; a < 3; ++a) nb[a] = std::max(1L, std::min(1024L, static_cast<long>((hi[a] - lo[a]) / edge)));
  std::array<double, 3> h{};
  for (std::size_t a = 0; a < 3; ++a) h[a] = hi[a] > lo[a] ? (hi[a] - lo[a]) / static_cast<double>(nb[a]) : 1.0;
  auto bin_of = [&](std::size_t i, std::size_t a) {
    return std::clamp(static_cast<long>((coord(p, static_cast<int>(a), i) - lo[a]) / h[a]), 0L, nb[a] - 1);
  };
  const long nbins = nb[0] * nb[1] * nb[2];
  std::vector<long> start(static_cast<std::size_t>(nbins + 1), 0), order(static_cast<std::size_t>(n));
  std::vector<std::array<long, 3>> b(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    b[u] = {bin_of(u, 0), bin_of(u, 1), bin_of(u, 2)};
    ++start[static_cast<std::size_t>((b[u][2] * nb[1] + b[u][1]) * nb[0] + b[u][0] + 1)];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<long> fill(start.begin(), start.end() - 1);
    for (long i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      order[static_cast<std::size_t>(fill[static_cast<std::size_t>((b[u][2] * nb[1] + b[u][1]) * nb[0] + b[u][0])]++)] = i;
    }
  }
  const long rmax = std::max({nb[0], nb[1], nb[2]});
  std::vector<std::vector<long>> out(static_cast<std::size_t>(n));
  // Each point is independent: the result does not depend on the thread count.
#pragma omp parallel
  {
    // The k best so far, ascending by (distance^2, index).
    std::vector<std::pair<double, long>> best;
    best.reserve(static_cast<std::size_t>(k) + 1);
#pragma omp for schedule(static)
    for (long i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      const double pi[3] = {p.x[u], p.y[u], p.z[u]};
      best.clear();
      auto offer = [&](double d2, long j) {
        const std::pair<double, long> c(d2, j);
        if (static_cast<long>(best.size()) == k && !(c < best.back())) return;
        best.insert(std::upper_bound(best.begin(), best.end(), c), c);
        if (static_cast<long>(best.size()) > k) best.pop_back();
      };
      for (long r = 0; r <= rmax; ++r) {
        for (long dz = -r; dz <= r; ++dz)
          for (long dy = -r; dy <= r; ++dy)
            for (long dx = -r; dx <= r; ++dx) {
              if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
              const long bx = b[u][0] + dx, by = b[u][1] + dy, bz = b[u][2] + dz;
              if (bx < 0 || by < 0 || bz < 0 || bx >= nb[0] || by >= nb[1] || bz >= nb[2]) continue;
              const long bin = (bz * nb[1] + by) * nb[0] + bx;
              for (long q = start[static_cast<std::size_t>(bin)]; q < start[static_cast<std::size_t>(bin + 1)]; ++q) {
                const long j = order[static_cast<std::size_t>(q)];
                if (j == i) continue;
                const auto v = static_cast<std::size_t>(j);
                const double ddx = p.x[v] - pi[0], ddy = p.y[v] - pi[1], ddz = p.z[v] - pi[2];
                offer(ddx * ddx + ddy * ddy + ddz * ddz, j);
              }
            }
        if (static_cast<long>(best.size()) < k) continue;
        // Every point not yet seen lies outside the cube of bins [b - r, b + r]: at least the
        // distance from the point to that cube's nearest face (axes with one bin have none).
        double gap = std::numeric_limits<double>::infinity();
        for (std::size_t a = 0; a < 3; ++a) {
          if (nb[a] == 1) continue;
          const double cube_lo = lo[a] + static_cast<double>(b[u][a] - r) * h[a];
          const double cube_hi = lo[a] + static_cast<double>(b[u][a] + r + 1) * h[a];
          if (b[u][a] - r > 0) gap = std::min(gap, pi[a] - cube_lo);
          if (b[u][a] + r + 1 < nb[a]) gap = std::min(gap, cube_hi - pi[a]);
        }
        if (!(gap < std::numeric_limits<double>::infinity()) || best.back().first <= gap * gap) break;
      }
      auto& o = out[u];
      o.reserve(static_cast<std::size_t>(k));
      for (const auto& c : best) o.push_back(c.second);
    }
  }
  return out;
}

MixingReference::MixingReference(Box box, const Positions& p, MixingOptions options)
    : box_(box), options_(std::move(options)) {
  box_.validate("mixing box");
  options_.validate();
  check_positions(p, "mixing reference");
  n_ = p.size();
  if (n_ < options_.neighbours + 1 || n_ < 2)
    throw DataError("mixing reference: " + std::to_string(n_) + " particles, needs >= neighbours + 1 = " +
                    std::to_string(options_.neighbours + 1));
  const auto un = static_cast<std::size_t>(n_);
  // Colouring: lower half white.
  std::vector<long> idx(un);
  std::iota(idx.begin(), idx.end(), 0L);
  std::stable_sort(idx.begin(), idx.end(), [&](long a, long b) {
    const int ax = static_cast<int>(options_.axis);
    return coord(p, ax, static_cast<std::size_t>(a)) < coord(p, ax, static_cast<std::size_t>(b));
  });
  black_.assign(un, 1);
  for (long q = 0; q < n_ / 2; ++q) black_[static_cast<std::size_t>(idx[static_cast<std::size_t>(q)])] = 0;
  // Initial partners and random partners.
  const auto nn = nearest_neighbours(p, 1);
  partner_.resize(un);
  random_.resize(un);
  std::mt19937_64 rng(options_.seed);
  for (std::size_t i = 0; i < un; ++i) {
    partner_[i] = nn[i][0];
    long k = static_cast<long>(rng() % static_cast<std::uint64_t>(n_ - 1));
    if (k >= static_cast<long>(i)) ++k;
    random_[i] = k;
  }
  // Sphere colouring around the centre of mass.
  std::array<double, 3> cm{0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < un; ++i) cm[0] += p.x[i], cm[1] += p.y[i], cm[2] += p.z[i];
  for (auto& c : cm) c /= static_cast<double>(n_);
  const double rs = options_.sphere_radius_m > 0.0 ? options_.sphere_radius_m : 0.5 * (box_.hi_m[0] - box_.lo_m[0]);
  sphere_.assign(un, 0);
  long nblack = 0;
  for (std::size_t i = 0; i < un; ++i) {
    const double dx = p.x[i] - cm[0], dy = p.y[i] - cm[1], dz = p.z[i] - cm[2];
    if (dx * dx + dy * dy + dz * dz <= rs * rs) sphere_[i] = 1, ++nblack;
  }
  if (nblack == 0 || nblack == n_)
    throw DataError("mixing reference: the sphere of radius " + detail::to_text(rs) + " m holds " +
                    std::to_string(nblack) + " of " + std::to_string(n_) +
                    " particles (needs some inside and some outside; set sphere_radius_m)");
  // R0: mean distance of the black particles to their centre of mass.
  std::array<double, 3> cb{0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < un; ++i)
    if (sphere_[i]) cb[0] += p.x[i], cb[1] += p.y[i], cb[2] += p.z[i];
  for (auto& c : cb) c /= static_cast<double>(nblack);
  double r = 0.0;
  for (std::size_t i = 0; i < un; ++i)
    if (sphere_[i])
      r += std::sqrt((p.x[i] - cb[0]) * (p.x[i] - cb[0]) + (p.y[i] - cb[1]) * (p.y[i] - cb[1]) +
                     (p.z[i] - cb[2]) * (p.z[i] - cb[2]));
  r0_ = r / static_cast<double>(nblack);
}

MixingValues MixingReference::indices(const Positions& p) const {
  check_positions(p, "mixing indices");
  if (p.size() != n_)
    throw DataError("mixing indices: " + std::to_string(p.size()) + " particles, the reference has " +
                    std::to_string(n_));
  const auto un = static_cast<std::size_t>(n_);
  MixingValues v;
  const int ax = static_cast<int>(options_.axis);
  const double lo = box_.lo_m[static_cast<std::size_t>(ax)];
  // Average height (eq. 5.20-5.21).
  {
    double sw = 0.0, sa = 0.0;
    long nw = 0;
    for (std::size_t i = 0; i < un; ++i) {
      const double z = coord(p, ax, i) - lo;
      sa += z;
      if (!black_[i]) sw += z, ++nw;
    }
    const double zw = (sw / static_cast<double>(nw)) / (sa / static_cast<double>(n_));
    v.average_height = 2.0 * (zw - 0.5);
  }
  // Lacey (eq. 5.22-5.25).
  {
    std::array<long, 3> nc{};
    for (std::size_t a = 0; a < 3; ++a)
      nc[a] = std::max(1L, std::lround((box_.hi_m[a] - box_.lo_m[a]) / options_.lacey_cell_size_m[a]));
    std::vector<long> total(static_cast<std::size_t>(nc[0] * nc[1] * nc[2]), 0), black(total.size(), 0);
    long inside = 0, inside_black = 0;
    for (std::size_t i = 0; i < un; ++i) {
      const double pos[3] = {p.x[i], p.y[i], p.z[i]};
      long c[3];
      bool in = true;
      for (std::size_t a = 0; a < 3; ++a) {
        const double f = (pos[a] - box_.lo_m[a]) / (box_.hi_m[a] - box_.lo_m[a]) * static_cast<double>(nc[a]);
        if (!(f >= 0.0) || f >= static_cast<double>(nc[a])) in = false;
        c[a] = in ? std::min(nc[a] - 1, static_cast<long>(f)) : 0;
      }
      if (!in) continue;
      const auto cell = static_cast<std::size_t>((c[2] * nc[1] + c[1]) * nc[0] + c[0]);
      ++total[cell], ++inside;
      if (black_[i]) ++black[cell], ++inside_black;
    }
    long occupied = 0;
    for (long t : total) occupied += t > 0;
    const double phim = inside > 0 ? static_cast<double>(inside_black) / static_cast<double>(inside) : kNaN;
    double s2 = 0.0;
    for (std::size_t c = 0; c < total.size(); ++c)
      if (total[c] > 0) {
        const double d = static_cast<double>(black[c]) / static_cast<double>(total[c]) - phim;
        s2 += d * d;
      }
    const double s0 = phim * (1.0 - phim);
    const double nper = occupied > 0 ? static_cast<double>(inside) / static_cast<double>(occupied) : kNaN;
    const double sr = s0 / nper;
    v.lacey = occupied >= 2 && sr != s0 ? (s2 / static_cast<double>(occupied - 1) - s0) / (sr - s0) : kNaN;
  }
  // Nearest neighbours (eq. 5.26).
  {
    const auto nn = nearest_neighbours(p, options_.neighbours);
    double sum = 0.0;
    for (std::size_t i = 0; i < un; ++i) {
      long diff = 0;
      for (long j : nn[i]) diff += black_[static_cast<std::size_t>(j)] != black_[i];
      sum += 2.0 * static_cast<double>(diff) / options_.neighbours;
    }
    v.nearest_neighbours = sum / static_cast<double>(n_);
  }
  // Neighbour distance (eq. 5.27-5.28).
  {
    double sj = 0.0, sk = 0.0;
    std::array<double, 3> aj{0.0, 0.0, 0.0}, ak{0.0, 0.0, 0.0};
    for (std::size_t i = 0; i < un; ++i) {
      const auto j = static_cast<std::size_t>(partner_[i]), k = static_cast<std::size_t>(random_[i]);
      sj += dist(p, i, j);
      sk += dist(p, i, k);
      for (int a = 0; a < 3; ++a) {
        aj[static_cast<std::size_t>(a)] += std::abs(coord(p, a, i) - coord(p, a, j));
        ak[static_cast<std::size_t>(a)] += std::abs(coord(p, a, i) - coord(p, a, k));
      }
    }
    const double nd = static_cast<double>(n_), dp = options_.particle_diameter_m;
    v.neighbour_distance = (sj / nd - dp) / (sk / nd - dp);
    const double d0 = options_.axis_contact_fraction * dp;
    for (std::size_t a = 0; a < 3; ++a) v.neighbour_distance_axis[a] = (aj[a] / nd - d0) / (ak[a] / nd - d0);
  }
  // Sphere spreading (eq. 5.29-5.31).
  {
    std::array<double, 3> cb{0.0, 0.0, 0.0};
    long nb = 0;
    for (std::size_t i = 0; i < un; ++i)
      if (sphere_[i]) cb[0] += p.x[i], cb[1] += p.y[i], cb[2] += p.z[i], ++nb;
    for (auto& c : cb) c /= static_cast<double>(nb);
    double rb = 0.0, ra = 0.0;
    for (std::size_t i = 0; i < un; ++i) {
      const double r = std::sqrt((p.x[i] - cb[0]) * (p.x[i] - cb[0]) + (p.y[i] - cb[1]) * (p.y[i] - cb[1]) +
                                 (p.z[i] - cb[2]) * (p.z[i] - cb[2]));
      ra += r;
      if (sphere_[i]) rb += r;
    }
    const double r_black = rb / static_cast<double>(nb), r_all = ra / static_cast<double>(n_);
    v.sphere_spreading = (r_black - r0_) / (r_all - r0_);
  }
  return v;
}

void summarise_windows(MixingSummary& s) {
  for (std::size_t m = 0; m < 5; ++m) {
    std::vector<double> t;
    for (const auto& w : s.windows)
      if (w.fitted[m] && std::isfinite(w.fits[m].t95_s)) t.push_back(w.fits[m].t95_s);
    s.windows_fitted[m] = static_cast<long>(t.size());
    const double n = static_cast<double>(t.size());
    const double mean = t.empty() ? kNaN : std::accumulate(t.begin(), t.end(), 0.0) / n;
    s.mean_t95_s[m] = mean;
    if (t.size() >= 2) {
      double ss = 0.0;
      for (double x : t) ss += (x - mean) * (x - mean);
      s.t95_margin_2sigma_s[m] = 2.0 * std::sqrt(ss / (n - 1.0));
    } else {
      s.t95_margin_2sigma_s[m] = kNaN;
    }
  }
}

nlohmann::json to_json(const MixingSummary& s) {
  nlohmann::json idx = nlohmann::json::object();
  for (std::size_t m = 0; m < 5; ++m) {
    const auto index = static_cast<MixingIndex>(m);
    nlohmann::json wins = nlohmann::json::array();
    for (const auto& w : s.windows) {
      nlohmann::json f = {{"begin_s", w.begin_s}, {"end_s", w.end_s}, {"snapshots", w.time_s.size()},
                          {"fitted", w.fitted[m]}};
      if (w.fitted[m]) {
        const MixingFit& x = w.fits[m];
        f["t95_s"] = num(x.t95_s);
        f["rms"] = num(x.rms);
        if (x.model == FitModel::kGompertz) {
          f["b"] = num(x.b), f["c"] = num(x.c);
        } else {
          f["amplitude"] = num(x.amplitude), f["gamma"] = num(x.gamma);
          if (x.model == FitModel::kDampedOscillator) f["omega"] = num(x.omega);
        }
      }
      wins.push_back(f);
    }
    idx[to_string(index)] = {{"fit", to_string(table_5_1_fit(index))},
                             {"mean_t95_s", num(s.mean_t95_s[m])},
                             {"t95_margin_2sigma_s", num(s.t95_margin_2sigma_s[m])},
                             {"windows_fitted", s.windows_fitted[m]},
                             {"windows", wins}};
  }
  return {{"windows", s.windows.size()}, {"indices", idx}};
}

}  // namespace ect::sim::analytics
