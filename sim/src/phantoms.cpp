#include "ect/sim/phantoms.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <numbers>
#include <random>

#include "ect/calibration/normalise.hpp"
#include "ect/core/error.hpp"
#include "ect/metrics/metrics.hpp"

namespace ect::sim {
namespace {

constexpr const char* kWhere = "PhantomParameters";

bool finite_in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

std::string fixed2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string text(double v) { return detail::to_text(v); }

// Packed-bed fraction of the disc kinds: 0 inside any gas disc, 1 elsewhere.
double disc_fraction(const std::vector<Disc>& discs, double xi, double eta) {
  for (const auto& d : discs) {
    const double dx = xi - d.x, dy = eta - d.y;
    if (dx * dx + dy * dy < d.radius * d.radius) return 0.0;
  }
  return 1.0;
}

void check_permittivities(double eps_low, double eps_high, const char* where) {
  require(std::isfinite(eps_low) && eps_low > 0, where, "eps_low", eps_low, "finite and > 0");
  require(std::isfinite(eps_high) && eps_high >= eps_low, where, "eps_high", eps_high,
          "finite and >= eps_low = " + text(eps_low));
}

}  // namespace

void PhantomParameters::validate(PhantomKind kind) const {
  const std::string where = std::string(kWhere) + " (" + to_string(kind) + ")";
  // "(x, y)" built by appending (GCC 12 warns falsely on "(" + std::string).
  auto point = [](double x, double y) {
    std::string v = "(";
    v += text(x);
    v += ", ";
    v += text(y);
    v += ")";
    return v;
  };
  auto check_centre_disc = [&](double cx, double cy, double r) {
    require(std::sqrt(cx * cx + cy * cy) + r < 1.0, where, "centre_x, centre_y", point(cx, cy),
            "disc of radius " + text(r) + " inside the pipe (|c| + r < 1)");
  };
  switch (kind) {
    case PhantomKind::kCentralBubble:
      require(std::isfinite(bubble_radius) && bubble_radius > 0 && bubble_radius < 1, where, "bubble_radius",
              bubble_radius, "0 < r < 1 (units of R)");
      break;
    case PhantomKind::kOffCentreBubble:
      require(std::isfinite(bubble_radius) && bubble_radius > 0 && bubble_radius < 1, where, "bubble_radius",
              bubble_radius, "0 < r < 1 (units of R)");
      require(std::isfinite(centre_x) && std::isfinite(centre_y), where, "centre_x", centre_x, "finite");
      check_centre_disc(centre_x, centre_y, bubble_radius);
      break;
    case PhantomKind::kTwoBubbles:
      require(std::isfinite(bubble_radius) && bubble_radius > 0 && bubble_radius < 0.5, where, "bubble_radius",
              bubble_radius, "0 < r < 0.5 (units of R)");
      require(std::isfinite(centre_x) && std::isfinite(centre_y), where, "centre_x", centre_x, "finite");
      check_centre_disc(centre_x, centre_y, bubble_radius);
      require(std::sqrt(centre_x * centre_x + centre_y * centre_y) > bubble_radius, where, "centre_x, centre_y",
              point(centre_x, centre_y),
              "discs at +-centre must not overlap (|c| > bubble_radius = " + text(bubble_radius) + ")");
      break;
    case PhantomKind::kCoreAnnulus:
      require(std::isfinite(core_radius) && core_radius > 0 && core_radius < 1, where, "core_radius", core_radius,
              "0 < r < 1 (units of R)");
      require(finite_in(core_fraction, 0.0, 1.0), where, "core_fraction", core_fraction, "0 <= X <= 1");
      break;
    case PhantomKind::kStratified:
      require(finite_in(fill_level, 0.0, 1.0), where, "fill_level", fill_level, "0 <= fill <= 1");
      break;
    case PhantomKind::kWallBubble:
      require(std::isfinite(bubble_radius) && bubble_radius > 0 && bubble_radius < 0.5, where, "bubble_radius",
              bubble_radius, "0 < r < 0.5 (units of R)");
      require(std::isfinite(wall_gap) && wall_gap >= 0 && wall_gap + 2 * bubble_radius < 1, where, "wall_gap",
              wall_gap, ">= 0 and wall_gap + 2 * bubble_radius < 1");
      require(std::isfinite(angle_deg), where, "angle_deg", angle_deg, "finite");
      break;
    case PhantomKind::kManyBubbles:
      require(std::isfinite(bubble_radius) && bubble_radius > 0 && bubble_radius < 0.3, where, "bubble_radius",
              bubble_radius, "0 < r < 0.3 (units of R)");
      require(count >= 1 && count <= 1000, where, "count", count, "1..1000");
      require(std::isfinite(wall_gap) && wall_gap >= 0 && wall_gap + bubble_radius < 1, where, "wall_gap", wall_gap,
              ">= 0 and wall_gap + bubble_radius < 1");
      require(std::isfinite(min_spacing) && min_spacing >= 0, where, "min_spacing", min_spacing, "finite and >= 0");
      // The discs (with clearance) must be able to fit: total area below ~half the pipe.
      require(count * std::pow(bubble_radius + 0.5 * min_spacing, 2) < 0.5, where, "count", count,
              "count * (bubble_radius + min_spacing/2)^2 < 0.5 (discs must fit in the pipe)");
      break;
    case PhantomKind::kRandomSmooth:
      require(modes >= 1 && modes <= 256, where, "modes", modes, "1..256");
      require(std::isfinite(max_wavenumber) && max_wavenumber > 0.5 && max_wavenumber <= 16, where, "max_wavenumber",
              max_wavenumber, "0.5 < k <= 16 (units of pi/R)");
      break;
  }
}

PhantomParameters default_parameters(PhantomKind kind) {
  PhantomParameters p;
  switch (kind) {
    case PhantomKind::kCentralBubble: p.bubble_radius = 0.4; break;
    case PhantomKind::kOffCentreBubble:
      p.bubble_radius = 0.3;
      p.centre_x = 0.4;
      p.centre_y = 0.2;
      break;
    case PhantomKind::kTwoBubbles:
      p.bubble_radius = 0.25;
      p.centre_x = 0.45;
      p.centre_y = 0.15;
      break;
    case PhantomKind::kCoreAnnulus:
      p.core_radius = 0.6;
      p.core_fraction = 0.3;
      break;
    case PhantomKind::kStratified: p.fill_level = 0.5; break;
    case PhantomKind::kWallBubble:
      p.bubble_radius = 0.15;
      p.angle_deg = 60.0;
      p.wall_gap = 0.03;
      break;
    case PhantomKind::kManyBubbles:
      p.bubble_radius = 0.07;
      p.count = 24;
      p.wall_gap = 0.03;
      p.min_spacing = 0.02;
      break;
    case PhantomKind::kRandomSmooth:
      p.modes = 12;
      p.max_wavenumber = 3.0;
      break;
  }
  return p;
}

const Phantom::RandomWaves& Phantom::RandomWaves::get(const PhantomParameters& p) {
  std::call_once(once, [&] {
    std::mt19937_64 rng(p.seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int j = 0; j < p.modes; ++j) {
      const double k = std::numbers::pi * (0.5 + (p.max_wavenumber - 0.5) * uni(rng));
      const double dir = 2.0 * std::numbers::pi * uni(rng);
      const double amp = 0.5 + 0.5 * uni(rng);
      waves.push_back({amp, k * std::cos(dir), k * std::sin(dir), 2.0 * std::numbers::pi * uni(rng)});
    }
    // Map the sampled range over the pipe cross-section onto [0, 1] (full contrast).
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    const int ns = 201;
    for (int a = 0; a < ns; ++a)
      for (int b = 0; b < ns; ++b) {
        const double xi = -1.0 + 2.0 * a / (ns - 1), eta = -1.0 + 2.0 * b / (ns - 1);
        if (xi * xi + eta * eta > 1.0) continue;
        double s = 0.0;
        for (const auto& w : waves) s += w.amplitude * std::cos(w.kx * xi + w.ky * eta + w.phase);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
    // Store the affine map in the amplitudes: X = clamp(sum a_j cos(.) / norm + offset).
    norm = hi - lo;
    waves.push_back({-lo, 0.0, 0.0, 0.0});  // constant term (cos 0 = 1)
  });
  return *this;
}

Phantom::Phantom(PhantomKind kind, const PhantomParameters& p) : kind_(kind), parameters_(p) {
  p.validate(kind);
  name_ = to_string(kind);
  switch (kind) {
    case PhantomKind::kCentralBubble: discs_ = {{0.0, 0.0, p.bubble_radius}}; break;
    case PhantomKind::kOffCentreBubble: discs_ = {{p.centre_x, p.centre_y, p.bubble_radius}}; break;
    case PhantomKind::kTwoBubbles:
      discs_ = {{p.centre_x, p.centre_y, p.bubble_radius}, {-p.centre_x, -p.centre_y, p.bubble_radius}};
      break;
    case PhantomKind::kWallBubble: {
      const double d = 1.0 - p.wall_gap - p.bubble_radius;
      const double a = p.angle_deg * std::numbers::pi / 180.0;
      discs_ = {{d * std::cos(a), d * std::sin(a), p.bubble_radius}};
      break;
    }
    case PhantomKind::kManyBubbles: {
      // Uniform positions over the allowed disc by rejection; a candidate is kept if it
      // clears every disc placed so far by min_spacing.
      std::mt19937_64 rng(p.seed);
      std::uniform_real_distribution<double> uni(-1.0, 1.0);
      const double reach = 1.0 - p.wall_gap - p.bubble_radius;
      const double dmin = 2.0 * p.bubble_radius + p.min_spacing;
      const long max_attempts = 200000;
      long attempts = 0;
      while (static_cast<int>(discs_.size()) < p.count && attempts < max_attempts) {
        ++attempts;
        const double x = reach * uni(rng), y = reach * uni(rng);
        if (x * x + y * y > reach * reach) continue;
        bool ok = true;
        for (const auto& d : discs_)
          if ((d.x - x) * (d.x - x) + (d.y - y) * (d.y - y) < dmin * dmin) {
            ok = false;
            break;
          }
        if (ok) discs_.push_back({x, y, p.bubble_radius});
      }
      require(static_cast<int>(discs_.size()) == p.count, std::string(kWhere) + " (many-bubbles)", "count", p.count,
              "placeable with bubble_radius " + text(p.bubble_radius) + " and min_spacing " + text(p.min_spacing) +
                  " (only " + std::to_string(discs_.size()) + " fitted in " + std::to_string(max_attempts) +
                  " attempts)");
      break;
    }
    case PhantomKind::kRandomSmooth:
      // Built at the first evaluation (RandomWaves::get): every command of the CLI makes the
      // method study's default phantoms when it starts, and the range scan costs ~40 k
      // cosines per mode.
      waves_ = std::make_shared<RandomWaves>();
      break;
    case PhantomKind::kStratified: name_ += "-" + fixed2(p.fill_level); break;
    case PhantomKind::kCoreAnnulus: break;
  }
}

bool Phantom::two_phase() const {
  switch (kind_) {
    case PhantomKind::kCoreAnnulus:
      return parameters_.core_fraction == 0.0 || parameters_.core_fraction == 1.0;
    case PhantomKind::kRandomSmooth: return false;
    default: return true;
  }
}

double Phantom::fraction(double xi, double eta) const {
  switch (kind_) {
    case PhantomKind::kCoreAnnulus:
      return xi * xi + eta * eta < parameters_.core_radius * parameters_.core_radius ? parameters_.core_fraction : 1.0;
    case PhantomKind::kStratified: return eta < -1.0 + 2.0 * parameters_.fill_level ? 1.0 : 0.0;
    case PhantomKind::kRandomSmooth: {
      const RandomWaves& rw = waves_->get(parameters_);
      double s = 0.0;
      for (const auto& w : rw.waves) s += w.amplitude * std::cos(w.kx * xi + w.ky * eta + w.phase);
      return std::clamp(s / rw.norm, 0.0, 1.0);
    }
    default: return disc_fraction(discs_, xi, eta);
  }
}

std::string Phantom::description() const {
  const auto& p = parameters_;
  switch (kind_) {
    case PhantomKind::kCentralBubble: return "bubble_radius=" + text(p.bubble_radius);
    case PhantomKind::kOffCentreBubble:
    case PhantomKind::kTwoBubbles:
      return "bubble_radius=" + text(p.bubble_radius) + " centre_x=" + text(p.centre_x) +
             " centre_y=" + text(p.centre_y);
    case PhantomKind::kCoreAnnulus:
      return "core_radius=" + text(p.core_radius) + " core_fraction=" + text(p.core_fraction);
    case PhantomKind::kStratified: return "fill_level=" + text(p.fill_level);
    case PhantomKind::kWallBubble:
      return "bubble_radius=" + text(p.bubble_radius) + " angle_deg=" + text(p.angle_deg) +
             " wall_gap=" + text(p.wall_gap);
    case PhantomKind::kManyBubbles:
      return "bubble_radius=" + text(p.bubble_radius) + " count=" + std::to_string(p.count) +
             " wall_gap=" + text(p.wall_gap) + " min_spacing=" + text(p.min_spacing) +
             " seed=" + std::to_string(p.seed);
    case PhantomKind::kRandomSmooth:
      return "modes=" + std::to_string(p.modes) + " max_wavenumber=" + text(p.max_wavenumber) +
             " seed=" + std::to_string(p.seed);
  }
  return {};
}

std::vector<Phantom> standard_suite(std::uint64_t seed) {
  std::vector<Phantom> out;
  out.emplace_back(PhantomKind::kCentralBubble);
  out.emplace_back(PhantomKind::kOffCentreBubble);
  out.emplace_back(PhantomKind::kTwoBubbles);
  out.emplace_back(PhantomKind::kCoreAnnulus);
  for (double fill : {0.25, 0.5, 0.75}) {
    auto p = default_parameters(PhantomKind::kStratified);
    p.fill_level = fill;
    out.emplace_back(PhantomKind::kStratified, p);
  }
  out.emplace_back(PhantomKind::kWallBubble);
  for (auto kind : {PhantomKind::kManyBubbles, PhantomKind::kRandomSmooth}) {
    auto p = default_parameters(kind);
    p.seed = seed;
    out.emplace_back(kind, p);
  }
  return out;
}

void TruthOptions::validate() const {
  require(subsamples >= 1 && subsamples <= 256, "TruthOptions", "subsamples", subsamples, "1..256");
}

Eigen::VectorXd truth_on_grid(const Phantom& phantom, const geometry::PixelGrid& grid, const TruthOptions& options) {
  options.validate();
  const int n = grid.n(), q = options.subsamples;
  const double h = grid.pixel_size(), r = grid.radius();
  Eigen::VectorXd out = Eigen::VectorXd::Constant(grid.pixel_count(), std::numeric_limits<double>::quiet_NaN());
  for (int p = 0; p < n * n; ++p) {
    if (!grid.in_mask(p)) continue;
    const double x0 = grid.centre_x(p) - 0.5 * h, y0 = grid.centre_y(p) - 0.5 * h;
    double sum = 0.0;
    long inside = 0;
    for (int a = 0; a < q; ++a)
      for (int b = 0; b < q; ++b) {
        const double xi = (x0 + (a + 0.5) * h / q) / r, eta = (y0 + (b + 0.5) * h / q) / r;
        if (xi * xi + eta * eta >= 1.0) continue;
        sum += phantom.fraction(xi, eta);
        ++inside;
      }
    // A masked pixel's centre is inside the pipe, so normally some samples are; if none
    // is (centre within h/(2q) of the wall), fall back to the centre value.
    out[p] = inside > 0 ? sum / inside : phantom.fraction(grid.centre_x(p) / r, grid.centre_y(p) / r);
  }
  return out;
}

Eigen::VectorXd masked_values(const Eigen::VectorXd& image, const geometry::PixelGrid& grid) {
  if (image.size() != grid.pixel_count())
    throw DataError("masked_values: image has " + std::to_string(image.size()) + " pixels, the grid " +
                    std::to_string(grid.pixel_count()));
  const auto& px = grid.masked_pixels();
  Eigen::VectorXd out(grid.mask_count());
  for (int k = 0; k < grid.mask_count(); ++k) out[k] = image[px[k]];
  return out;
}

Eigen::VectorXd truth_masked(const Phantom& phantom, const geometry::PixelGrid& grid, const TruthOptions& options) {
  return masked_values(truth_on_grid(phantom, grid, options), grid);
}

forward::Medium phantom_medium(const Phantom& phantom, double radius_m, double eps_low, double eps_high,
                               ConcentrationModel rule) {
  check_permittivities(eps_low, eps_high, "phantom_medium");
  require(std::isfinite(radius_m) && radius_m > 0, "phantom_medium", "radius_m", radius_m, "finite and > 0");
  // The phantom is copied into the closure: the medium stays valid on its own.
  return forward::Medium::function([phantom, radius_m, eps_low, eps_high, rule](double x, double y) {
    const double f = phantom.fraction(x / radius_m, y / radius_m);
    if (f == 0.0) return eps_low;
    if (f == 1.0) return eps_high;
    return concentration::mixture_permittivity(rule, f, eps_low, eps_high);
  });
}

Eigen::VectorXd fd_capacitances(const forward::ForwardSolver& solver, const Phantom& phantom, double eps_low,
                                double eps_high, ConcentrationModel rule) {
  const auto medium = phantom_medium(phantom, solver.sensor().pipe_inner_radius_m, eps_low, eps_high, rule);
  return solver.solve(medium, false).pair_capacitance;
}

Eigen::MatrixXd fd_capacitances_batch(const forward::ForwardSolver& solver, const std::vector<Phantom>& phantoms,
                                      double eps_low, double eps_high, ConcentrationModel rule) {
  const double r = solver.sensor().pipe_inner_radius_m;
  std::vector<Eigen::VectorXd> cells;
  cells.reserve(phantoms.size());
  for (const auto& ph : phantoms) cells.push_back(solver.cell_permittivity(phantom_medium(ph, r, eps_low, eps_high, rule)));
  const auto sols = solver.solve_batch(cells, false);
  Eigen::MatrixXd out(solver.sensor().pair_count(), static_cast<Eigen::Index>(phantoms.size()));
  for (std::size_t j = 0; j < sols.size(); ++j) out.col(static_cast<Eigen::Index>(j)) = sols[j].pair_capacitance;
  return out;
}

FdReference fd_reference(const forward::ForwardSolver& solver, double eps_low, double eps_high) {
  check_permittivities(eps_low, eps_high, "fd_reference");
  const auto sols = solver.solve_batch({solver.cell_permittivity(forward::Medium::uniform(eps_low)),
                                        solver.cell_permittivity(forward::Medium::uniform(eps_high))},
                                       false);
  return {sols[0].pair_capacitance, sols[1].pair_capacitance};
}

Eigen::MatrixXd normalised_capacitance(const Eigen::MatrixXd& c, const Eigen::VectorXd& c_low,
                                       const Eigen::VectorXd& c_high) {
  data::PlaneCalibration plane;
  plane.name = "FD reference";
  plane.c_low = c_low;
  plane.c_high = c_high;
  const calibration::Normaliser normaliser(plane);  // checks sizes, finiteness, C_H > C_L
  Eigen::MatrixXd cn(c.rows(), c.cols());
  normaliser.apply(c, cn);  // checks the pair count of c
  return cn;
}

Eigen::MatrixXd add_noise(const Eigen::MatrixXd& c, const Eigen::VectorXd& c_low, const Eigen::VectorXd& c_high,
                          double level, std::uint64_t seed) {
  require(std::isfinite(level) && level >= 0 && level < 1, "add_noise", "level", level, "0 <= level < 1");
  if (c_low.size() != c.rows() || c_high.size() != c.rows())
    throw DataError("add_noise: " + std::to_string(c.rows()) + " pairs in the block, " + std::to_string(c_low.size()) +
                    " C_L and " + std::to_string(c_high.size()) + " C_H values");
  Eigen::MatrixXd out = c;
  if (level == 0.0) return out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::VectorXd sd = level * (c_high - c_low);
  for (Eigen::Index f = 0; f < c.cols(); ++f)
    for (Eigen::Index m = 0; m < c.rows(); ++m) out(m, f) += sd[m] * normal(rng);
  return out;
}

ImageMetrics compare_images(const Eigen::VectorXd& k, const Eigen::VectorXd& t, const geometry::PixelGrid& grid) {
  const int nm = grid.mask_count();
  if (k.size() != nm || t.size() != nm)
    throw DataError("compare_images: image has " + std::to_string(k.size()) + " and truth " +
                    std::to_string(t.size()) + " values, the grid's mask " + std::to_string(nm));
  if (!k.allFinite() || !t.allFinite()) throw DataError("compare_images: non-finite pixel value");
  ImageMetrics out;
  out.relative_error = metrics::relative_image_error(k, t);
  out.error_vs_norm = (k - t).norm() / t.norm();
  out.correlation = metrics::correlation(k, t);
  const auto& px = grid.masked_pixels();
  const double r = grid.radius();
  auto centroid = [&](const Eigen::VectorXd& img, double& cx, double& cy) {
    const Eigen::ArrayXd g = (1.0 - img.array()).max(0.0).min(1.0);
    const double gmax = g.maxCoeff();
    cx = cy = std::numeric_limits<double>::quiet_NaN();
    if (!(gmax > 0)) return;
    double w = 0, sx = 0, sy = 0;
    for (int q = 0; q < nm; ++q)
      if (g[q] >= 0.5 * gmax) {
        w += g[q];
        sx += g[q] * grid.centre_x(px[q]) / r;
        sy += g[q] * grid.centre_y(px[q]) / r;
      }
    cx = sx / w;
    cy = sy / w;
  };
  centroid(k, out.gas_centroid_x, out.gas_centroid_y);
  centroid(t, out.truth_centroid_x, out.truth_centroid_y);
  out.centroid_distance = std::hypot(out.gas_centroid_x - out.truth_centroid_x, out.gas_centroid_y - out.truth_centroid_y);
  return out;
}

}  // namespace ect::sim
