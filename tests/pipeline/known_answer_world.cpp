#include "known_answer_world.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "ect/core/error.hpp"
#include "ect/pipeline/reconstruct_run.hpp"

namespace ect::known_answer {
namespace {

forward::MeshOptions coarse_mesh() {
  forward::MeshOptions m;
  m.spacing_m = kKnownAnswerSpacing;
  return m;
}

// Normalised sensitivity of the masked pixels for another packed-bed permittivity.
// S_m(p) = s_m(p) (eps_high - eps_low) / (C_m,high - C_m,low) (sensitivity_matrix.hpp):
// only the per-row factor depends on the contrast, so the library's matrix (with
// whatever rim attribution it applies) is rescaled row by row.
Eigen::MatrixXd normalised_for(const data::SensitivityMatrix& s, double eps_low, double eps_high,
                               const Eigen::VectorXd& c_low, const Eigen::VectorXd& c_high) {
  Eigen::MatrixXd out = pipeline::masked_sensitivity(s);
  const double d_file = s.sensor.full_permittivity() - s.sensor.empty_permittivity;
  for (int m = 0; m < out.rows(); ++m) {
    const double scale_file = d_file / (s.pair_full[m] - s.pair_empty[m]);
    const double scale = (eps_high - eps_low) / (c_high[m] - c_low[m]);
    out.row(m) *= scale / scale_file;
  }
  return out;
}

// Markdown tables of every case, written when ECT_PHANTOM_TABLE names a file: one
// compact table (phantom x method, "error / correlation") per contrast and noise level,
// then the full list with residual and centroid distance.
void write_table(const World& w, const std::string& path) {
  std::ofstream os(path);
  if (!os) throw Error("cannot write " + path);
  char buf[256];
  for (const auto& c : w.contrasts)
    for (double noise : w.noise_levels) {
      std::snprintf(buf, sizeof buf, "%s contrast (eps %.2f -> %.2f), noise %.0f %%: relative error / correlation\n\n",
                    c.name.c_str(), c.eps_low, c.eps_high, 100 * noise);
      os << buf << "| phantom |";
      for (auto m : w.methods) os << " " << reconstruct::to_string(m) << " |";
      os << "\n|---|";
      for (std::size_t k = 0; k < w.methods.size(); ++k) os << "---|";
      os << "\n";
      for (int j : c.phantoms) {
        os << "| " << w.suite[j].name() << " |";
        for (auto m : w.methods) {
          const auto& r = w.result(c.name, noise, w.suite[j].name(), m);
          std::snprintf(buf, sizeof buf, " %.3f / %.3f |", r.metrics.relative_error, r.metrics.correlation);
          os << buf;
        }
        os << "\n";
      }
      os << "\n";
    }
  os << "| contrast | noise | phantom | method | error | correlation | residual | centroid dist. [R] |\n";
  os << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : w.results) {
    std::snprintf(buf, sizeof buf, "| %s | %.2f | %s | %s | %.4f | %.4f | %.4f | %.4f |\n", r.contrast.c_str(),
                  r.noise, r.phantom.c_str(), reconstruct::to_string(r.method).c_str(), r.metrics.relative_error,
                  r.metrics.correlation, r.residual, r.metrics.centroid_distance);
    os << buf;
  }
}

}  // namespace

reconstruct::ReconstructionOptions known_answer_options(reconstruct::Method method) {
  reconstruct::ReconstructionOptions o;
  o.method = method;
  // The default absolute ilbp gain 1 is at or above the stability limit
  // 2/lambda_max(D^-1 S^T S) of these matrices (measured 0.994 for the LLDPE S), which
  // the Reconstructor refuses; 0.9 of the limit is used instead (docs/phantoms.md).
  if (method == reconstruct::Method::kIlbp) {
    o.ilbp_gain_mode = reconstruct::ParameterMode::kRelative;
    o.ilbp_gain = 0.9;
  }
  return o;
}

World::World()
    : sensor(geometry::load_sensor(source_path("sensors/pvc300-12e.toml"))),
      solver(sensor, coarse_mesh()),
      s(sensitivity::build_sensitivity(solver)),
      grid(sensor),
      suite(sim::standard_suite()) {
  for (const auto& ph : suite) truth.push_back(sim::truth_masked(ph, grid));
  noise_levels = {0.0, 0.01};
  methods = {reconstruct::Method::kLbp, reconstruct::Method::kIlbp, reconstruct::Method::kTikhonov,
             reconstruct::Method::kLandweber, reconstruct::Method::kProjectedLandweber};

  Contrast lldpe;
  lldpe.name = "lldpe";
  lldpe.eps_low = sensor.empty_permittivity;
  lldpe.eps_high = sensor.full_permittivity();
  lldpe.s = pipeline::masked_sensitivity(s);
  lldpe.c_low = s.pair_empty;
  lldpe.c_high = s.pair_full;
  for (int j = 0; j < static_cast<int>(suite.size()); ++j) lldpe.phantoms.push_back(j);

  Contrast glass;
  glass.name = "glass";
  glass.eps_low = sensor.empty_permittivity;
  glass.eps_high = kGlassPackedBed;
  const auto ref = sim::fd_reference(solver, glass.eps_low, glass.eps_high);
  glass.c_low = ref.c_low;
  glass.c_high = ref.c_high;
  glass.s = normalised_for(s, glass.eps_low, glass.eps_high, glass.c_low, glass.c_high);
  for (const char* name : {"central-bubble", "off-centre-bubble", "core-annulus", "stratified-0.50"})
    glass.phantoms.push_back(phantom_index(name));
  contrasts = {lldpe, glass};

  for (auto& c : contrasts) {
    std::vector<sim::Phantom> ph;
    for (int j : c.phantoms) ph.push_back(suite[j]);
    c.c_clean = sim::fd_capacitances_batch(solver, ph, c.eps_low, c.eps_high);
    std::vector<Eigen::MatrixXd> per_noise;
    for (double noise : noise_levels) {
      const Eigen::MatrixXd c_noisy = sim::add_noise(c.c_clean, c.c_low, c.c_high, noise, kNoiseSeed);
      per_noise.push_back(sim::normalised_capacitance(c_noisy, c.c_low, c.c_high));
    }
    for (auto method : methods) {
      const reconstruct::Reconstructor rec(c.s, known_answer_options(method));
      for (std::size_t n = 0; n < noise_levels.size(); ++n) {
        const Eigen::MatrixXd& cn_block = per_noise[n];
        Eigen::MatrixXd k;
        rec.reconstruct(cn_block, k);
        for (std::size_t q = 0; q < c.phantoms.size(); ++q) {
          CaseResult r;
          r.contrast = c.name;
          r.noise = noise_levels[n];
          r.phantom = suite[c.phantoms[q]].name();
          r.method = method;
          r.metrics = sim::compare_images(k.col(q), truth[c.phantoms[q]], grid);
          r.residual = (c.s * k.col(q) - cn_block.col(q)).norm() / cn_block.col(q).norm();
          results.push_back(r);
        }
      }
    }
    cn.push_back(per_noise);
  }
  if (const char* path = std::getenv("ECT_PHANTOM_TABLE")) write_table(*this, path);
}

int World::phantom_index(const std::string& name) const {
  for (int j = 0; j < static_cast<int>(suite.size()); ++j)
    if (suite[j].name() == name) return j;
  throw Error("known-answer tests: no phantom '" + name + "' in the suite");
}

const CaseResult& World::result(const std::string& contrast, double noise, const std::string& phantom,
                                reconstruct::Method method) const {
  for (const auto& r : results)
    if (r.contrast == contrast && std::abs(r.noise - noise) < 1e-12 && r.phantom == phantom && r.method == method)
      return r;
  throw Error("known-answer tests: no case " + contrast + "/" + phantom + "/" + reconstruct::to_string(method));
}

const World& world() {
  static const World w;
  return w;
}

}  // namespace ect::known_answer
