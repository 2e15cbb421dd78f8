// ect analyze: thesis section 6.3 analyses of one or more tomograms (porosity
// PDF, radial profile, plane fluctuation, twin-plane velocity, spectra), written
// to OUTDIR as JSON + CSV + PNG/SVG, plus series overlays across the runs.
// Thin: the decisions and the JSON live in ect::analysis (analyze.hpp), the
// charts and the output layout in ect::figures; this file parses the options of
// each subcommand (only those it uses, bound to the library's option fields),
// calls the library and prints.
#include <array>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "analyze_simulation.hpp"
#include "command.hpp"
#include "figure_options.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "ect/analysis/analyze.hpp"
#include "ect/core/error.hpp"
#include "ect/figures/analysis_figures.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/io/tomogram_reader.hpp"

namespace ect::cli {
namespace {

namespace fs = std::filesystem;
namespace ea = ect::analysis;
using K = ea::AnalysisKind;

struct AnalyzeArgs {
  std::vector<std::string> tomograms;
  std::string out_dir;
  std::string sensor;
  bool json = false;
  ea::AnalyzeOptions opt;
  figures::FigureOptions fig;
  ProgressArgs progress;
};

int run(K kind, const AnalyzeArgs& a) {
  // SIGINT/SIGTERM or an error: a folder this run made is removed, else its temporaries in it.
  const InterruptScope interrupt_scope(std::vector<std::string>{folder_of(a.out_dir)}, a.out_dir);
  // Everything is checked and analysed before the output folder is made.
  a.opt.validate();
  a.fig.validate();
  // Simulation files go to the simulation PDF (pdf) or are refused with the subcommands that take them.
  const bool simulation = simulation_inputs(ea::to_string(kind), a.tomograms);
  if (simulation && !a.opt.segment.empty())
    throw OptionError("analyze: --segment " + a.opt.segment + " names a segment of a tomogram; simulation files have "
                      "none (use --window)");
  ProgressReporter reporter(a.progress);
  if (simulation) {
    reporter.update(0.0, "simulation analyses");  // no finer progress there
    const int code = kind == K::kAll
                         ? analyze_simulation_all(a.tomograms, a.opt.labels, a.opt.window, a.out_dir, a.json)
                         : analyze_simulation_pdf(a.tomograms, a.opt.labels, a.opt.window, a.opt.bin_width,
                                                  a.out_dir, a.json);
    if (code == kExitOk) reporter.finish();
    return code;
  }
  std::optional<geometry::Sensor> sensor;
  if (!a.sensor.empty()) sensor = geometry::load_sensor(a.sensor);
  // Progress per run: the library opens each run just before analysing it; the runs share
  // 90 % of the bar equally, the charts and tables the rest. Each run is streamed from its
  // file block by block (memory independent of the run's length).
  const double runs = static_cast<double>(a.tomograms.size());
  long loaded = 0;
  const ea::AnalysisReport report = ea::analyse_sources(
      kind, a.opt, a.tomograms,
      [&](const ea::RunSpec& s) -> std::unique_ptr<data::TomogramSource> {
        reporter.update(0.9 * static_cast<double>(loaded) / runs, "run " + std::to_string(loaded + 1) + " of " +
                                                                      std::to_string(a.tomograms.size()) + ": " +
                                                                      s.label);
        ++loaded;
        return std::make_unique<io::TomogramReader>(s.file);
      },
      sensor ? &*sensor : nullptr);
  reporter.update(0.9, "charts and tables");
  const fs::path out_dir = a.out_dir;
  const std::vector<std::string> files = figures::write_analysis(report, out_dir, a.fig);
  nlohmann::json j = ea::to_json(report);
  j["files"] = files;
  write_text_file_atomic((out_dir / "analysis.json").string(), j.dump(2) + "\n");
  reporter.finish();
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << ea::summary_text(report) << "wrote " << files.size() + 1 << " files to " << out_dir.string()
            << " (summary: analysis.json)\n";
  return kExitOk;
}

// The names of an enum's to_string/from_string table, for --help: "a | b | c".
template <class Table>
std::string names(const Table& table) {
  std::string out;
  for (const auto& [e, name] : table) out += (out.empty() ? "" : " | ") + std::string(name);
  return out;
}

// The options `kind` uses, each bound to its field of the library options
// (cli/options.hpp): the defaults shown are the library's.
void add_options(CLI::App* sub, K kind, AnalyzeArgs& a) {
  const bool pdf = ea::includes(kind, K::kPdf), radial = ea::includes(kind, K::kRadial);
  const bool velocity = ea::includes(kind, K::kVelocity), spectrum = ea::includes(kind, K::kSpectrum);
  const bool pictures = kind == K::kAll;
  ea::AnalyzeOptions& o = a.opt;
  Binder b(sub, "analysis::AnalyzeOptions");
  sub->add_option("tomograms", a.tomograms,
                  pictures ? "Tomogram files (HDF5), one run each, or simulation files (every simulation analysis "
                             "and the series against pressure)"
                  : pdf    ? "Tomogram files (HDF5), one run each, or simulation files (bed-cell PDF)"
                           : "Tomogram files (HDF5), one run each")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a.out_dir, "Output directory (JSON, CSV, PNG, SVG)")->required();
  b.value("--plane", o.planes, "planes", "Planes to analyse (repeat or comma separated; default all)")->delimiter(',');
  b.value("--window", o.window, "window",
          "Analysis window begin:end in seconds of the tomogram's time axis (e.g. 30:90; default all)");
  b.value("--segment", o.segment, "segment",
          "Named segment of the tomogram as the window (e.g. analysis; instead of --window)");
  if (pdf) positive(b.value("--bin-width", o.bin_width, "bin_width", "Porosity PDF bin width"));
  if (radial)
    at_least(b.value("--rings", o.rings, "rings", "Equal-area rings of the radial profile (and of --region ring)"), 1);
  else if (velocity)
    at_least(b.value("--rings", o.rings, "rings", "Equal-area rings for --region ring"), 1);
  if (velocity) {
    at_least(b.value("--max-lag", o.max_lag, "max_lag", "Cross-correlation lag range +- [frames]"), 1, "frames");
    b.choice("--peak-fit", o.peak_fit, ea::kPeakFitNames, "peak_fit", "Sub-frame peak fit: " + names(ea::kPeakFitNames));
    b.choice("--peak-on", o.peak_on, ea::kCcfKindNames, "peak_on", "CCF searched for the peak: " + names(ea::kCcfKindNames));
    b.value("--min-strength", o.min_strength, "min_strength", "Flag peaks with CS (eq. 6.2) <= this");
    b.value("--min-coefficient", o.min_coefficient, "min_coefficient", "Flag peaks whose normalised CCF is below this");
    at_least(b.value("--sliding-s", o.sliding_s, "sliding_s", "Sliding-window length [s] (0 = whole window only)"), 0, "s");
    at_least(b.value("--sliding-step-s", o.sliding_step_s, "sliding_step_s",
                     "Sliding-window step [s] (0 = half the length)"),
             0, "s");
    b.choice("--region", o.region, ea::kCcfRegionNames, "region", "Also correlate per: " + names(ea::kCcfRegionNames));
    b.value("--lower-plane", o.lower_plane, "lower_plane", "Lower plane for the velocity (default: first plane)");
    b.value("--upper-plane", o.upper_plane, "upper_plane", "Upper plane for the velocity (default: second plane)");
    sub->add_option("--sensor", a.sensor,
                    pictures ? "Sensor file (TOML): plane spacing for the velocity, pipe radius for axes"
                             : "Sensor file (TOML): plane spacing for the velocity, pipe radius for the pixel map")
        ->check(CLI::ExistingFile);
    b.optional("--plane-spacing-m", o.plane_spacing_m, "plane_spacing_m",
               "Plane spacing [m] (instead of --sensor; default: from --sensor, else the tomogram's sensor)");
  }
  if (spectrum) {
    at_least(b.value("--segment-length", o.segment_length, "segment_length", "Welch segment length [frames]"), 8,
             "frames");
    b.choice("--quantity", o.quantity, ea::kQuantityNames, "quantity",
             "Spectrum of the plane-averaged quantity: " + names(ea::kQuantityNames));
  }
  b.value("--label", o.labels, "labels", "Run label per tomogram (default: file stem)");
  positive(b.value("--pressure-bar", o.pressures_bar, "pressures_bar",
                   "Absolute pressure per tomogram [bar], repeat or comma separated (default: from the file)")
               ->delimiter(','),
           "bar");
  b.choice("--non-finite", o.non_finite, ea::kNonFinitePolicyNames, "non_finite",
           "Frames with NaN/inf pixels: " + names(ea::kNonFinitePolicyNames));
  if (pictures) {
    b.optional("--frame-s", o.frame_s, "frame_s", "Time of the frame picture [s] (default: highest plane porosity)");
    b.value("--slice-s", o.slice_s, "slice_s", "Duration of the slice-versus-time picture [s]");
  }
  Binder f(sub, "figures::FigureOptions");
  add_figure_options(f, a.fig, pdf, pictures || velocity);
  sub->add_flag("--json", a.json, "Print the JSON summary on stdout");
  add_progress_options(sub, a.progress);
}

const CommandRegistrar kRegistrar("analyze", [](CLI::App& app) {
  auto* cmd = app.add_subcommand("analyze", "Statistics of tomograms (thesis 6.3) and of simulation files");
  cmd->footer("Porosity PDF, radial profiles, fluctuation, twin-plane velocity and "
              "spectra of tomograms (thesis section 6.3); bubbles, pressure spectra, "
              "granular temperature and mixing of simulations (chapters 4, 5)");
  cmd->require_subcommand(1);
  static const std::array<std::pair<K, const char*>, 6> kHelp{{
      {K::kPdf, "Porosity PDF per plane (bin width 0.01, values above 1 kept) and series overlay"},
      {K::kRadial, "Time-averaged porosity on equal-area rings (14 x 58 pixels) and series overlay"},
      {K::kFluctuation, "Std over time of the plane-averaged porosity / permittivity, versus pressure"},
      {K::kVelocity, "Twin-plane cross-correlation (eqs. 6.1, 6.2): bubble velocity; plane spacing from the "
                     "tomogram's sensor, --sensor or --plane-spacing-m"},
      {K::kSpectrum, "Welch power spectrum of the plane-averaged signal"},
      {K::kAll, "All of the above plus frame and slice-versus-time pictures"},
  }};
  struct Sub {
    K kind;
    CLI::App* app;
    std::shared_ptr<AnalyzeArgs> args;
  };
  auto subs = std::make_shared<std::vector<Sub>>();
  for (const auto& [kind, help] : kHelp) {
    auto args = std::make_shared<AnalyzeArgs>();
    // One line of `ect analyze --help` (80 columns); the whole description below the options.
    static const std::map<K, const char*> kSummary{
        {K::kPdf, "Porosity PDF per plane and series overlay"},
        {K::kRadial, "Time-averaged porosity on equal-area rings and series overlay"},
        {K::kFluctuation, "Std over time of the plane-averaged porosity, versus pressure"},
        {K::kVelocity, "Twin-plane cross-correlation (eqs. 6.1, 6.2): bubble velocity"},
        {K::kSpectrum, "Welch power spectrum of the plane-averaged signal"},
        {K::kAll, "All of the above plus frame and slice-versus-time pictures"},
    };
    auto* sub = cmd->add_subcommand(ea::to_string(kind), kSummary.at(kind));
    sub->footer(help);
    add_options(sub, kind, *args);
    subs->push_back({kind, sub, args});
  }
  auto simulation = add_simulation_analyses(cmd);
  return std::function<int()>([subs, simulation] {
    if (const auto code = simulation()) return *code;
    for (const auto& s : *subs)
      if (s.app->parsed()) return run(s.kind, *s.args);
    return kExitUsage;
  });
});

}  // namespace
}  // namespace ect::cli
