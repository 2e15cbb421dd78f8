#include "ect/sensitivity/sensitivity.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <thread>

#include "ect/core/error.hpp"
#include "ect/version.hpp"

namespace ect::sensitivity {
namespace {
using Clock = std::chrono::steady_clock;
// Where each stage starts in the overall fraction passed to ProgressFn (from the measured
// shares of pvc300-12e at 2.3 mm: factorisations ~75 %, field products and pixels ~25 %).
constexpr double kFactorisationStart = 0.05, kFieldProductsStart = 0.75, kRimStart = 0.9, kPairsStart = 0.95;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Sums cell sensitivities into pixels with the solver's area weights.
Eigen::MatrixXd integrate_pixels(const forward::ForwardSolver& solver, const Eigen::MatrixXd& cell_s) {
  const auto& weights = solver.cell_pixel_weights();
  Eigen::MatrixXd raw = Eigen::MatrixXd::Zero(cell_s.rows(), solver.grid().pixel_count());
  for (long c = 0; c < static_cast<long>(weights.size()); ++c)
    for (const auto& w : weights[c]) raw.col(w.pixel) += static_cast<double>(w.fraction) * cell_s.col(c);
  return raw;
}

// raw and gas_derivative of a rotation-symmetric empty solve from the E-1 products of pairs (0, d)
// (ForwardSolver::rotated_cell_products): the M x cells matrix of all pairs is never formed.
void rotated_products(const forward::ForwardSolver& solver, const Eigen::MatrixXd& potential,
                      data::SensitivityMatrix& out) {
  const auto& mesh = solver.mesh();
  const auto& sensor = solver.sensor();
  const int ne = sensor.electrode_count, nm = sensor.pair_count(), nt = mesh.angular_count();
  const double scale = -forward::kEpsilon0 * sensor.electrode_length_m;
  const Eigen::MatrixXd g = solver.rotated_cell_products(potential, mesh.cell_count());
  const auto pairs = sensor.pairs();
  const auto& shift = solver.rotation_shift();
  // Gas cells are whole rings, so the sum over them is the same for every rotation.
  Eigen::VectorXd gas_d = Eigen::VectorXd::Zero(ne - 1);
  for (long c = 0; c < mesh.cell_count(); ++c) {
    const auto reg = mesh.cell_region()[c];
    if (reg == forward::Region::kInterior || reg == forward::Region::kGap) gas_d += g.col(c);
  }
  out.gas_derivative.resize(nm);
  for (int m = 0; m < nm; ++m) out.gas_derivative[m] = scale * gas_d[pairs[m].second - pairs[m].first - 1];
  // raw(m, p) = sum over interior cells (i, j) of w(c, p) * G(b-a-1, (i, j - shift_a)).
  const auto& weights = solver.cell_pixel_weights();
  out.raw = Eigen::MatrixXd::Zero(nm, solver.grid().pixel_count());
  std::vector<int> first(nm), diff(nm);
  for (int m = 0; m < nm; ++m) first[m] = pairs[m].first, diff[m] = pairs[m].second - pairs[m].first - 1;
  std::vector<double> v(nm);
  for (long c = 0; c < static_cast<long>(weights.size()); ++c) {
    if (weights[c].empty()) continue;
    const long i = c / nt, j = c % nt;
    for (int m = 0; m < nm; ++m) {
      const long jr = (j - shift[first[m]] + nt) % nt;
      v[m] = g(diff[m], i * nt + jr);
    }
    for (const auto& w : weights[c]) {
      double* col = out.raw.col(w.pixel).data();
      const double f = scale * static_cast<double>(w.fraction);
      for (int m = 0; m < nm; ++m) col[m] += f * v[m];
    }
  }
}

// `normalised`, the linearity ratios and the unmasked share from raw, pair_empty and pair_full.
void normalise(const geometry::PixelGrid& grid, RimAttribution rim, data::SensitivityMatrix& out,
               SensitivitySummary* summary, const ProgressFn& progress = {}) {
  const auto& sensor = out.sensor;
  const double eps_e = sensor.empty_permittivity, eps_f = sensor.full_permittivity();
  const int np = grid.pixel_count(), nm = sensor.pair_count();
  out.normalised = Eigen::MatrixXd::Zero(nm, np);
  out.rim_attribution = to_string(rim);
  // Masked pixel that receives each pixel's sensitivity (itself, its nearest masked
  // neighbour, or -1 to drop it).
  std::vector<int> target(np, -1);
  for (int p = 0; p < np; ++p) {
    if (grid.in_mask(p)) {
      target[p] = p;
    } else if (rim == RimAttribution::kNearest && grid.inside_fraction()[p] > 0) {
      double best = 1e300;
      for (int q : grid.masked_pixels()) {
        const double dx = grid.centre_x(p) - grid.centre_x(q), dy = grid.centre_y(p) - grid.centre_y(q);
        if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, target[p] = q;
      }
    }
  }
  double min_ratio = 1e300, max_ratio = -1e300, max_unmasked = 0.0;
  for (int m = 0; m < nm; ++m) {
    if (progress) progress(kPairsStart + (1 - kPairsStart) * m / nm, "pairs");
    const double dc = out.pair_full[m] - out.pair_empty[m];
    if (!(dc > 0))
      throw Error("sensitivity: pair " + std::to_string(m) + " has C_full <= C_empty; check the sensor's materials");
    const double scale = (eps_f - eps_e) / dc;
    double total = 0.0, unmasked = 0.0;
    for (int p = 0; p < np; ++p) {
      total += out.raw(m, p);
      if (target[p] >= 0) out.normalised(m, target[p]) += out.raw(m, p) * scale;
      if (!grid.in_mask(p)) unmasked += out.raw(m, p);
    }
    const double ratio = total * scale;
    min_ratio = std::min(min_ratio, ratio);
    max_ratio = std::max(max_ratio, ratio);
    max_unmasked = std::max(max_unmasked, std::abs(unmasked / total));
  }
  if (summary) {
    summary->min_linearity_ratio = min_ratio;
    summary->max_linearity_ratio = max_ratio;
    summary->max_unmasked_fraction = max_unmasked;
  }
}
}  // namespace

void ExtrapolationOptions::validate() const {
  require(base_spacing_m > 0 && base_spacing_m < 0.1, "ExtrapolationOptions", "base_spacing_m", base_spacing_m,
          "0 < base_spacing_m < 0.1 m");
  require(accuracy > 0 && accuracy < 0.1, "ExtrapolationOptions", "accuracy", accuracy, "0 < accuracy < 0.1");
  require(max_rounds >= 1 && max_rounds <= 10, "ExtrapolationOptions", "max_rounds", max_rounds,
          "1 <= max_rounds <= 10");
}

namespace {
// Weights of C* in C(h) = C* + a h^2 + b h^3 through h = H, H/2, H/4 (exact: 1/21, -12/21, 32/21).
constexpr std::array<double, 3> kRichardsonWeights{1.0 / 21.0, -12.0 / 21.0, 32.0 / 21.0};

data::SensitivityMatrix build_extrapolated(const geometry::Sensor& sensor, const SensitivityOptions& options,
                                           SensitivitySummary* summary, const ProgressFn& progress) {
  const auto t0 = Clock::now();
  const ExtrapolationOptions& xo = options.extrapolation;
  ExtrapolationSummary xs;
  xs.used = true;
  xs.accuracy = xo.accuracy;
  double base = xo.base_spacing_m;
  data::SensitivityMatrix out;
  SensitivitySummary finest;
  for (int round = 1; round <= xo.max_rounds; ++round) {
    std::array<data::SensitivityMatrix, 3> lv;
    constexpr std::array<int, 3> kRefinement{1, 2, 4};
    std::array<SensitivitySummary, 3> level_summary;
    const auto build_level = [&](int k) {
      const auto tl = Clock::now();
      forward::MeshOptions mesh = options.mesh;
      mesh.spacing_m = base;
      mesh.refinement = kRefinement[k];
      forward::ForwardSolver solver(sensor, mesh);
      lv[k] = build_sensitivity(solver, &level_summary[k], {}, options.rim);
      xs.level_nodes[k] = lv[k].resolution.nodes;
      xs.level_seconds[k] = seconds_since(tl);
    };
    // The finest level (about 3/4 of the work) on this thread, the two coarse ones on
    // another meanwhile: they fill the gaps of the finest level's serial stages (mesh,
    // pattern, pixel weights). Each level is computed as alone (thread count invariant),
    // so the result does not depend on the overlap.
    if (progress) progress((round - 1) / static_cast<double>(xo.max_rounds), "extrapolation levels");
    std::exception_ptr coarse_failure;
    std::thread coarse([&] {
      try {
        build_level(0);
        build_level(1);
      } catch (...) {
        coarse_failure = std::current_exception();
      }
    });
    try {
      build_level(2);
    } catch (...) {
      coarse.join();
      throw;
    }
    coarse.join();
    if (coarse_failure) std::rethrow_exception(coarse_failure);
    finest = level_summary[2];
    const auto& w = kRichardsonWeights;
    out = lv[2];
    out.c_empty = w[0] * lv[0].c_empty + w[1] * lv[1].c_empty + w[2] * lv[2].c_empty;
    out.c_full = w[0] * lv[0].c_full + w[1] * lv[1].c_full + w[2] * lv[2].c_full;
    out.pair_empty = w[0] * lv[0].pair_empty + w[1] * lv[1].pair_empty + w[2] * lv[2].pair_empty;
    out.pair_full = w[0] * lv[0].pair_full + w[1] * lv[1].pair_full + w[2] * lv[2].pair_full;
    out.gas_derivative = w[0] * lv[0].gas_derivative + w[1] * lv[1].gas_derivative + w[2] * lv[2].gas_derivative;
    out.raw = w[0] * lv[0].raw + w[1] * lv[1].raw + w[2] * lv[2].raw;
    // Error estimate: distance to the order-2 two-level value of the two finest levels.
    xs.estimated_error = 0.0;
    xs.correction = 0.0;
    xs.pair_error_empty.resize(out.pair_empty.size());
    xs.pair_error_full.resize(out.pair_full.size());
    for (int state = 0; state < 2; ++state) {
      const Eigen::VectorXd& star = state == 0 ? out.pair_empty : out.pair_full;
      Eigen::VectorXd& pair_error = state == 0 ? xs.pair_error_empty : xs.pair_error_full;
      const Eigen::VectorXd& c1 = state == 0 ? lv[1].pair_empty : lv[1].pair_full;
      const Eigen::VectorXd& c2 = state == 0 ? lv[2].pair_empty : lv[2].pair_full;
      for (int m = 0; m < star.size(); ++m) {
        const double two_level = c2[m] + (c2[m] - c1[m]) / 3.0;
        const double est = std::abs(star[m] - two_level) / std::abs(star[m]);
        pair_error[m] = est;
        if (est > xs.estimated_error) xs.estimated_error = est, xs.worst_pair = m;
        xs.correction = std::max(xs.correction, std::abs(star[m] - c2[m]) / std::abs(star[m]));
      }
    }
    xs.rounds = round;
    xs.base_spacing_m = base;
    xs.accuracy_met = xs.estimated_error <= xo.accuracy;
    if (xs.accuracy_met || round == xo.max_rounds) break;
    base *= std::clamp(0.9 * std::cbrt(xo.accuracy / xs.estimated_error), 0.5, 0.95);
  }
  out.resolution.extrapolated = true;
  out.resolution.base_spacing_m = xs.base_spacing_m;
  out.resolution.pair_error_empty = xs.pair_error_empty;
  out.resolution.pair_error_full = xs.pair_error_full;
  // The finest level's timings and solver figures, with the linearity figures of the extrapolated map.
  normalise(geometry::PixelGrid(sensor), options.rim, out, &finest);
  if (progress) progress(1.0, "done");
  if (summary) {
    *summary = finest;
    summary->extrapolation = xs;
    summary->total_seconds = seconds_since(t0);
  }
  return out;
}
}  // namespace

data::SensitivityMatrix build_sensitivity(const geometry::Sensor& sensor, const SensitivityOptions& options,
                                    SensitivitySummary* summary, const ProgressFn& progress) {
  options.validate();
  if (options.extrapolation.enabled) return build_extrapolated(sensor, options, summary, progress);
  const auto t0 = Clock::now();
  if (progress) progress(0.0, "mesh");
  forward::ForwardSolver solver(sensor, options.mesh);
  const double setup = seconds_since(t0);
  data::SensitivityMatrix s = build_sensitivity(solver, summary, progress, options.rim);
  if (summary) {
    summary->setup_seconds += setup;
    summary->total_seconds = seconds_since(t0);
  }
  return s;
}

data::SensitivityMatrix build_sensitivity(const forward::ForwardSolver& solver, SensitivitySummary* summary,
                                    const ProgressFn& progress, RimAttribution rim) {
  const auto t0 = Clock::now();
  const auto& sensor = solver.sensor();
  const auto& mesh = solver.mesh();
  data::SensitivityMatrix out;
  out.sensor = sensor;
  out.toolkit_version = kVersion;
  out.resolution.spacing_m = mesh.options().spacing_m;
  out.resolution.refinement = mesh.options().refinement;
  out.resolution.nodes = mesh.node_count();
  out.resolution.radial_nodes = mesh.ring_count();
  out.resolution.angular_nodes = mesh.angular_count();

  const double eps_e = sensor.empty_permittivity, eps_f = sensor.full_permittivity();
  Eigen::VectorXd cells_e = solver.cell_permittivity(forward::Medium::uniform(eps_e));
  Eigen::VectorXd cells_f = solver.cell_permittivity(forward::Medium::uniform(eps_f));
  // The two sparse Cholesky factorisations (empty, full; in parallel) take most of the
  // time; a factorisation reports no progress of its own, so this stage moves when a map is done.
  if (progress) progress(kFactorisationStart, "factorisation (empty + full)");
  auto sols = solver.solve_batch({cells_e, cells_f}, /*keep_potential=*/true, [&](long done, long total) {
    if (progress)
      progress(kFactorisationStart + (kFieldProductsStart - kFactorisationStart) * static_cast<double>(done) / total,
               "factorisation (empty + full)");
  });
  const auto& empty = sols[0];
  const auto& full = sols[1];
  if (progress) progress(kFieldProductsStart, "field products");
  const auto t1 = Clock::now();
  out.c_empty = empty.capacitance;
  out.c_full = full.capacitance;
  out.pair_empty = empty.pair_capacitance;
  out.pair_full = full.pair_capacitance;

  // Field products over all gas-filled cells (interior and gap) at the empty state.
  const long ni = mesh.interior_cell_count();
  if (solver.rotation_symmetric()) {
    rotated_products(solver, empty.potential, out);
  } else {
    const Eigen::MatrixXd cell_s = solver.cell_sensitivity(empty.potential, mesh.cell_count());
    out.gas_derivative = Eigen::VectorXd::Zero(sensor.pair_count());
    for (long c = 0; c < mesh.cell_count(); ++c) {
      const auto reg = mesh.cell_region()[c];
      if (reg == forward::Region::kInterior || reg == forward::Region::kGap) out.gas_derivative += cell_s.col(c);
    }
    out.raw = integrate_pixels(solver, cell_s.leftCols(ni));
  }
  if (progress) progress(kRimStart, "rim attribution");
  normalise(solver.grid(), rim, out, summary, progress);
  if (progress) progress(1.0, "done");
  if (summary) {
    summary->empty_solve = empty.summary;
    summary->full_solve = full.summary;
    summary->sensitivity_seconds = seconds_since(t1);
    summary->total_seconds = seconds_since(t0);
  }
  return out;
}

void PerturbationOptions::validate() const {
  require(delta > 0 && delta <= 1.0, "PerturbationOptions", "delta", delta, "0 < delta <= 1");
}

std::vector<PerturbationResult> check_perturbation(const forward::ForwardSolver& solver,
                                                   const data::SensitivityMatrix& s, const std::vector<int>& pixels,
                                                   const PerturbationOptions& options) {
  options.validate();
  const geometry::PixelGrid& grid = solver.grid();
  const double eps_e = solver.sensor().empty_permittivity;
  std::vector<Eigen::VectorXd> media;
  for (int p : pixels) {
    require(p >= 0 && p < grid.pixel_count(), "check_perturbation", "pixel", p,
            "0 <= pixel < " + std::to_string(grid.pixel_count()));
    for (double sgn : {1.0, -1.0}) {
      if (sgn < 0 && !options.central) continue;
      Eigen::VectorXd img = Eigen::VectorXd::Constant(grid.pixel_count(), eps_e);
      img[p] += sgn * options.delta;
      if (img[p] <= 0) throw OptionError("check_perturbation: delta larger than the empty permittivity");
      media.push_back(solver.cell_permittivity(forward::Medium::pixel_image(grid, img)));
    }
  }
  if (!options.central) media.push_back(solver.cell_permittivity(forward::Medium::uniform(eps_e)));
  const auto sols = solver.solve_batch(media, false);
  std::vector<PerturbationResult> out;
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    PerturbationResult r;
    r.pixel = pixels[k];
    r.field_product = s.raw.col(pixels[k]);
    if (options.central)
      r.perturbation = (sols[2 * k].pair_capacitance - sols[2 * k + 1].pair_capacitance) / (2.0 * options.delta);
    else
      r.perturbation = (sols[k].pair_capacitance - sols.back().pair_capacitance) / options.delta;
    const double scale = r.perturbation.cwiseAbs().maxCoeff();
    r.max_relative_error = scale > 0 ? (r.field_product - r.perturbation).cwiseAbs().maxCoeff() / scale : 0.0;
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace ect::sensitivity
