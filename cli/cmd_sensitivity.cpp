// ect sensitivity SENSOR.toml -o S.h5: standing capacitances and sensitivity matrix
// from the finite-difference solver (libect sensitivity module).
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "ect/core/error.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/sensitivity/sensitivity.hpp"

namespace ect::cli {
namespace {

struct SensitivityArgs {
  std::string sensor;
  std::string output;
  sensitivity::SensitivityOptions opt;      // library defaults, bound to the options below
  sensitivity::PerturbationOptions check_opt;
  std::vector<std::string> check;
  bool json = false;
  ProgressArgs progress;
};

int run(const SensitivityArgs& a) {
  namespace fs = std::filesystem;
  // SIGINT/SIGTERM: the temporary of the output is removed, exit 128 + signal.
  const InterruptScope interrupt_scope(std::vector<std::string>{folder_of(a.output)});
  if (!a.output.empty() && fs::exists(a.output) && fs::equivalent(a.output, a.sensor))
    throw ect::Error("output " + a.output + " is the input sensor file; refusing to overwrite an input");
  const auto sensor = geometry::load_sensor(a.sensor);
  const sensitivity::SensitivityOptions& opt = a.opt;
  opt.validate();
  // The library's stages fill 95 % of the bar; writing and the check follow, and
  // reporter.finish() reports "done".
  ProgressReporter reporter(a.progress);
  auto progress = [&reporter](double f, const char* stage) {
    if (std::string_view(stage) != "done") reporter.update(0.95 * f, stage);
  };
  // --check pixels parsed before anything is computed or written.
  geometry::PixelGrid grid(sensor);
  std::vector<int> pixels;
  for (const auto& rc : a.check) {
    const auto colon = rc.find(':');
    int row = -1, col = -1;
    const auto parse = [](const std::string& t, int& v) {
      const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
      return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
    };
    if (colon == std::string::npos || !parse(rc.substr(0, colon), row) || !parse(rc.substr(colon + 1), col))
      throw OptionError("--check = '" + rc + "' violates ROW:COL with two integers (e.g. 16:16)");
    require(row >= 0 && row < grid.n() && col >= 0 && col < grid.n(), "--check", "ROW:COL", rc,
            "0 <= row, col < " + std::to_string(grid.n()));
    pixels.push_back(grid.index(row, col));
  }
  sensitivity::SensitivitySummary summary;
  if (opt.extrapolation.enabled && !a.check.empty())
    throw OptionError("--check with --extrapolate: the perturbation check verifies one mesh; run it without "
                      "--extrapolate");
  std::optional<forward::ForwardSolver> solver;  // single-mesh mode only (kept for --check)
  data::SensitivityMatrix s;
  reporter.update(0.0, "mesh");
  if (opt.extrapolation.enabled) {
    s = sensitivity::build_sensitivity(sensor, opt, &summary, progress);
  } else {
    solver.emplace(sensor, opt.mesh);
    s = sensitivity::build_sensitivity(*solver, &summary, progress, opt.rim);
  }
  if (!a.output.empty()) {
    reporter.update(0.95, "writing");
    io::write_sensitivity(a.output, s);
  }

  nlohmann::json j;
  j["sensor"] = sensor.name;
  j["sensor_sha256"] = sensor.source_sha256;
  j["output"] = a.output;
  j["electrodes"] = sensor.electrode_count;
  j["pairs"] = sensor.pair_count();
  j["pixels_in_mask"] = grid.mask_count();
  j["mesh"] = {{"spacing_m", opt.mesh.spacing_m}, {"refinement", opt.mesh.refinement},
               {"nodes", s.resolution.nodes}, {"rings", s.resolution.radial_nodes},
               {"angles", s.resolution.angular_nodes}};
  const auto& xs = summary.extrapolation;
  if (xs.used) {
    j["mesh"]["spacing_m"] = xs.base_spacing_m / 4;
    j["extrapolation"] = {{"base_spacing_m", xs.base_spacing_m},   {"level_nodes", xs.level_nodes},
                          {"level_seconds", xs.level_seconds},     {"rounds", xs.rounds},
                          {"estimated_error", xs.estimated_error}, {"worst_pair", xs.worst_pair},
                          {"accuracy", xs.accuracy},               {"accuracy_met", xs.accuracy_met},
                          {"correction", xs.correction}};
  }
  j["seconds"] = {{"total", summary.total_seconds}, {"factor_empty", summary.empty_solve.factor_seconds},
                  {"factor_full", summary.full_solve.factor_seconds}, {"sensitivity", summary.sensitivity_seconds}};
  auto pair_json = [&](int a1, int b1) {
    const int m = sensor.pair_index(a1 - 1, b1 - 1);
    return nlohmann::json{{"pair", std::to_string(a1) + "-" + std::to_string(b1)},
                          {"empty_F", s.pair_empty[m]}, {"full_F", s.pair_full[m]}};
  };
  const int e = sensor.electrode_count;
  j["capacitance"] = {pair_json(1, 2), pair_json(1, 1 + e / 4), pair_json(1, 1 + e / 2)};
  j["capacitance_range_empty_F"] = {s.pair_empty.minCoeff(), s.pair_empty.maxCoeff()};
  j["linearity_ratio"] = {summary.min_linearity_ratio, summary.max_linearity_ratio};
  j["max_unmasked_fraction"] = summary.max_unmasked_fraction;
  j["solver_residual"] = std::max(summary.empty_solve.max_residual, summary.full_solve.max_residual);

  if (!a.check.empty()) {
    const sensitivity::PerturbationOptions& po = a.check_opt;
    reporter.update(0.97, "perturbation check");
    const auto res = sensitivity::check_perturbation(*solver, s, pixels, po);
    for (std::size_t k = 0; k < res.size(); ++k)
      j["check"].push_back({{"pixel", a.check[k]}, {"max_relative_error", res[k].max_relative_error}});
  }
  reporter.finish();
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("sensor %s: %d electrodes, %d pairs, %d of %d pixels in the mask\n", sensor.name.c_str(), e,
              sensor.pair_count(), grid.mask_count(), grid.pixel_count());
  if (xs.used) {
    std::printf("extrapolated: H = %.3g mm, meshes of %ld, %ld, %ld nodes (%.3f, %.3f, %.3f s), %d round(s)\n",
                xs.base_spacing_m * 1e3, xs.level_nodes[0], xs.level_nodes[1], xs.level_nodes[2], xs.level_seconds[0],
                xs.level_seconds[1], xs.level_seconds[2], xs.rounds);
    std::printf("estimated capacitance error %.4f%% (pair %d), target %.4f%%: %s; extrapolation moved C by %.3f%%\n",
                100 * xs.estimated_error, xs.worst_pair, 100 * xs.accuracy, xs.accuracy_met ? "met" : "NOT met",
                100 * xs.correction);
  } else {
    std::printf("mesh: spacing %.3g mm x refinement %d -> %ld nodes (%ld rings x %ld angles)\n",
                opt.mesh.spacing_m * 1e3, opt.mesh.refinement, s.resolution.nodes, s.resolution.radial_nodes,
                s.resolution.angular_nodes);
  }
  std::printf("time: %.3g s total (%sfactorisations %.3g + %.3g s, field products %.3g s)\n", summary.total_seconds,
              xs.used ? "finest mesh: " : "",
              summary.empty_solve.factor_seconds, summary.full_solve.factor_seconds, summary.sensitivity_seconds);
  for (const auto& p : j["capacitance"])
    std::printf("C(%s): empty %.4g fF, full %.4g fF\n", p["pair"].get<std::string>().c_str(),
                p["empty_F"].get<double>() * 1e15, p["full_F"].get<double>() * 1e15);
  std::printf("sum of normalised sensitivity per pair (linearity ratio): %.4g .. %.4g\n",
              summary.min_linearity_ratio, summary.max_linearity_ratio);
  std::printf("largest share of a pair's sensitivity in rim pixels outside the mask: %.3g%%\n",
              100 * summary.max_unmasked_fraction);
  if (j.contains("check"))
    for (const auto& c : j["check"])
      std::printf("perturbation check pixel %s: max relative error %.2e\n", c["pixel"].get<std::string>().c_str(),
                  c["max_relative_error"].get<double>());
  if (!a.output.empty()) std::printf("wrote %s\n", a.output.c_str());
  return kExitOk;
}

const CommandRegistrar kRegistrar("sensitivity", [](CLI::App& app) {
  auto args = std::make_shared<SensitivityArgs>();
  auto* sub = app.add_subcommand("sensitivity", "Sensitivity matrix and capacitances of a sensor (FD solver)");
  sub->footer("Compute standing capacitances and the sensitivity matrix of a sensor file "
              "with the finite-difference solver, and write them to HDF5");
  sub->add_option("sensor", args->sensor, "Sensor file (TOML, see data-schema/sensor.md)")->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output", args->output, "Output HDF5 file (data-schema/sensitivity.md); omit to only print");
  Binder bind(sub, "sensitivity::SensitivityOptions");
  positive(bind.scaled("--spacing-mm", args->opt.mesh.spacing_m, 1e-3, "mesh.spacing_m",
                       "Grid spacing at the electrode radius [mm]"), "mm");
  within(bind.value("--refinement", args->opt.mesh.refinement, "mesh.refinement",
                    "Integer refinement factor of every mesh segment"), 1, 64);
  bind.flag("--extrapolate", args->opt.extrapolation.enabled, "extrapolation.enabled",
            "Extrapolated mode: three meshes (H, H/2, H/4) and Richardson extrapolation with its error "
            "estimate; --spacing-mm and --refinement are then not used");
  above(bind.value("--accuracy", args->opt.extrapolation.accuracy, "extrapolation.accuracy",
                   "With --extrapolate: target of the estimated relative capacitance error (H shrinks until met)"), 0.0);
  positive(bind.scaled("--base-spacing-mm", args->opt.extrapolation.base_spacing_m, 1e-3, "extrapolation.base_spacing_m",
                       "With --extrapolate: spacing H of the coarsest mesh of the first round [mm]"), "mm");
  sub->add_option("--check", args->check,
                  "Pixels ROW:COL to verify against an explicit perturbation (re-solve and difference)");
  Binder bind_check(sub, "sensitivity::PerturbationOptions");
  within(bind_check.value("--check-delta", args->check_opt.delta, "delta", "Permittivity step of the perturbation check"), 0, 1);
  sub->add_flag("--json", args->json, "Print a machine-readable JSON summary");
  add_progress_options(sub, args->progress);
  return std::function<int()>([args] { return run(*args); });
});

}  // namespace
}  // namespace ect::cli
