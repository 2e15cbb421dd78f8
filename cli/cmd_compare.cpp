// ect compare: porosity PDFs of a tomogram against the simulation it images (or a
// measured tomogram next to a simulation), with features, distances and the
// fluctuation figures, written to OUTDIR as JSON + CSV + PNG/SVG (docs/compare.md).
// Thin: the comparison and its outputs live in ect::comparison (compare.hpp).
#include <optional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "figure_options.hpp"
#include "options.hpp"
#include "ect/comparison/compare.hpp"

namespace ect::cli {
namespace {

namespace cmp = ect::comparison;

struct CompareArgs {
  std::string tomogram, simulation, truth, out_dir;
  bool json = false;
  std::optional<double> length_scale;  // velocity_options.length_scale (NaN default: from the truth)
  cmp::CompareOptions opt;
  figures::FigureOptions fig;
};

template <class Table>
std::string names(const Table& table) {
  std::string out;
  for (const auto& [e, name] : table) out += (out.empty() ? "" : " | ") + std::string(name);
  return out;
}

int run(const CompareArgs& a) {
  cmp::CompareOptions opt = a.opt;
  if (a.length_scale) opt.velocity_options.length_scale = *a.length_scale;
  opt.validate();
  a.fig.validate();
  const cmp::ComparisonReport report = cmp::compare(a.tomogram, a.simulation, a.truth, opt);
  std::vector<std::string> inputs = {a.tomogram, a.simulation};
  if (!a.truth.empty()) inputs.push_back(a.truth);
  const std::vector<std::string> files = cmp::write_comparison(report, a.out_dir, a.fig, inputs);
  if (a.json) {
    nlohmann::json j = cmp::to_json(report);
    j["files"] = files;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << cmp::summary_text(report) << "wrote " << files.size() << " files to " << a.out_dir
            << " (summary: compare.json)\n";
  return kExitOk;
}

const CommandRegistrar kRegistrar("compare", [](CLI::App& app) {
  auto* sub = app.add_subcommand("compare", "Porosity PDFs of a tomogram against a simulation");
  sub->footer("Porosity PDFs of a tomogram against a simulation (cells in the slab and "
              "below the bed height), with features, distances and fluctuations");
  auto a = std::make_shared<CompareArgs>();
  cmp::CompareOptions& o = a->opt;
  sub->add_option("tomogram", a->tomogram, "Tomogram file (HDF5): reconstructed or measured")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--sim", a->simulation, "Simulation file (HDF5, libect-simulation)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--truth", a->truth, "Tomogram of the simulation's field at pixel resolution (ideal ECT)")
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a->out_dir, "Output directory (JSON, CSV, PNG, SVG)")->required();
  Binder b(sub, "comparison::CompareOptions");
  b.value("--window", o.simulation.window, "simulation.window",
          "Simulation window begin:end [s] (default: after the scene's start-up time)");
  b.value("--slab", o.simulation.slab, "simulation.slab", "Slab z0:z1 [m] above the grid bottom (default: whole bed)");
  b.value("--relative-slab", o.simulation.relative_slab, "simulation.relative_slab",
          "Slab a:b in units of the packed bed height H0 (instead of --slab)");
  b.flag_off("--no-bed-cut", o.simulation.bed_cut, "simulation.bed_cut",
             "Keep the cells above the bed height h(t) too");
  b.choice("--bed-height", o.simulation.bed_height, cmp::kBedHeightSourceNames, "simulation.bed_height",
           "Bed height h(t): " + names(cmp::kBedHeightSourceNames));
  b.value("--solids-quantile", o.simulation.solids_quantile, "simulation.solids_quantile",
          "Fraction of the solids volume below h(t) (--bed-height solids-volume)");
  b.flag_off("--no-sensitivity", o.simulation.sensitivity, "simulation.sensitivity",
             "Skip the PDFs with h(t) at 95 % and 99.5 % of the solids volume");
  b.value("--bin-width", o.simulation.bin_width, "simulation.bin_width", "Porosity PDF bin width");
  b.value("--packed-porosity", o.simulation.packed_porosity, "simulation.packed_porosity",
          "Packed-bed porosity for the fraction below it");
  b.value("--min-prominence", o.features.min_prominence, "features.min_prominence",
          "Bubble peak: prominence above this times the emulsion peak height");
  b.value("--plane", o.planes, "planes", "Planes to compare (repeat or comma separated; default all)")->delimiter(',');
  b.choice("--time-axis", o.time_axis, cmp::kTimeAxisNames, "time_axis",
           "Time axes of tomogram and simulation: " + names(cmp::kTimeAxisNames));
  b.value("--tomogram-window", o.tomogram_window, "tomogram_window",
          "Tomogram window begin:end [s] (--time-axis independent; default all)");
  b.choice("--non-finite", o.non_finite, analysis::kNonFinitePolicyNames, "non_finite",
           "Tomogram frames with NaN/inf pixels: " + names(analysis::kNonFinitePolicyNames));
  b.flag_off("--no-velocity", o.velocity, "velocity",
             "Skip the twin-plane velocity against the simulated bubbles' rise velocity");
  sub->add_option("--length-scale", a->length_scale,
                  "Sensor length per bed length s (H0_rig/H0_bed for synth --height-map relative; default: from the "
                  "truth's provenance)")
      ->check(CLI::PositiveNumber);
  Binder f(sub, "figures::FigureOptions");
  add_figure_options(f, a->fig, true, false);
  sub->add_flag("--json", a->json, "Print the JSON summary on stdout");
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
