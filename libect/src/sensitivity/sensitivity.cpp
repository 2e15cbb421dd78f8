#include "ect/sensitivity/sensitivity.hpp"

#include <chrono>
#include <cmath>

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
}  // namespace

data::SensitivityMatrix build_sensitivity(const geometry::Sensor& sensor, const SensitivityOptions& options,
                                    SensitivitySummary* summary, const ProgressFn& progress) {
  options.validate();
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
  const Eigen::MatrixXd cell_s = solver.cell_sensitivity(empty.potential, mesh.cell_count());
  out.gas_derivative = Eigen::VectorXd::Zero(sensor.pair_count());
  for (long c = 0; c < mesh.cell_count(); ++c) {
    const auto reg = mesh.cell_region()[c];
    if (reg == forward::Region::kInterior || reg == forward::Region::kGap) out.gas_derivative += cell_s.col(c);
  }
  out.raw = integrate_pixels(solver, cell_s.leftCols(ni));
  if (progress) progress(kRimStart, "rim attribution");

  const geometry::PixelGrid& grid = solver.grid();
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
  if (progress) progress(1.0, "done");
  if (summary) {
    summary->empty_solve = empty.summary;
    summary->full_solve = full.summary;
    summary->sensitivity_seconds = seconds_since(t1);
    summary->total_seconds = seconds_since(t0);
    summary->min_linearity_ratio = min_ratio;
    summary->max_linearity_ratio = max_ratio;
    summary->max_unmasked_fraction = max_unmasked;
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
