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
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "command.hpp"
#include "ect/analysis/analyze.hpp"
#include "ect/figures/analysis_figures.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/io/tomogram_file.hpp"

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
};

int run(K kind, const AnalyzeArgs& a) {
  // Everything is checked and analysed before the output folder is made.
  a.opt.validate();
  a.fig.validate();
  std::optional<geometry::Sensor> sensor;
  if (!a.sensor.empty()) sensor = geometry::load_sensor(a.sensor);
  const ea::AnalysisReport report = ea::analyse(
      kind, a.opt, a.tomograms, [](const ea::RunSpec& s) { return io::read_tomogram(s.file); },
      sensor ? &*sensor : nullptr);
  const fs::path out_dir = a.out_dir;
  const std::vector<std::string> files = figures::write_analysis(report, out_dir, a.fig);
  nlohmann::json j = ea::to_json(report);
  j["files"] = files;
  write_text_file_atomic((out_dir / "analysis.json").string(), j.dump(2) + "\n");
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::cout << ea::summary_text(report) << "wrote " << files.size() + 1 << " files to " << out_dir.string()
            << " (summary: analysis.json)\n";
  return kExitOk;
}

// An enum option by its names (the library's to_string/from_string table): any
// other value is a usage error; --help shows the names and the library default.
template <class E, std::size_t N>
CLI::Option* add_enum(CLI::App* sub, const std::string& flag, E& field,
                      const std::array<std::pair<E, std::string_view>, N>& table, const std::string& help) {
  std::string names;
  for (const auto& [e, name] : table) names += (names.empty() ? "" : "|") + std::string(name);
  auto* o = sub->add_option(flag, field, help);
  o->transform(CLI::Validator(
      [table, names](std::string& s) -> std::string {
        for (const auto& [e, name] : table)
          if (s == name) {
            s = std::to_string(static_cast<int>(e));
            return {};
          }
        return "'" + s + "' is not one of " + names;
      },
      names, "enum name"));
  o->default_str(enum_to_string(table, field));
  return o;
}

// The options `kind` uses, each bound to its field of the library options.
void add_options(CLI::App* sub, K kind, AnalyzeArgs& a) {
  const bool pdf = ea::includes(kind, K::kPdf), radial = ea::includes(kind, K::kRadial);
  const bool velocity = ea::includes(kind, K::kVelocity), spectrum = ea::includes(kind, K::kSpectrum);
  const bool pictures = kind == K::kAll;
  ea::AnalyzeOptions& o = a.opt;
  sub->add_option("tomograms", a.tomograms, "Tomogram files (HDF5), one run each")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a.out_dir, "Output directory (JSON, CSV, PNG, SVG)")->required();
  sub->add_option("--plane", o.planes, "Planes to analyse (repeat or comma separated; default all)")->delimiter(',');
  sub->add_option("--window", o.window, "Analysis window begin:end in seconds of the tomogram's time axis (e.g. 30:90)")
      ->capture_default_str();
  if (pdf) sub->add_option("--bin-width", o.bin_width, "Porosity PDF bin width")->capture_default_str();
  if (radial)
    sub->add_option("--rings", o.rings, "Equal-area rings of the radial profile (and of --region ring)")
        ->capture_default_str();
  else if (velocity)
    sub->add_option("--rings", o.rings, "Equal-area rings for --region ring")->capture_default_str();
  if (velocity) {
    sub->add_option("--max-lag", o.max_lag, "Cross-correlation lag range +- [frames]")->capture_default_str();
    add_enum(sub, "--peak-fit", o.peak_fit, ea::kPeakFitNames, "Sub-frame peak fit");
    add_enum(sub, "--peak-on", o.peak_on, ea::kCcfKindNames, "CCF searched for the peak");
    sub->add_option("--min-strength", o.min_strength, "Flag peaks with CS (eq. 6.2) <= this")->capture_default_str();
    sub->add_option("--min-coefficient", o.min_coefficient, "Flag peaks whose normalised CCF is below this")
        ->capture_default_str();
    sub->add_option("--sliding-s", o.sliding_s, "Sliding-window length [s] (0 = whole window only)")
        ->capture_default_str();
    sub->add_option("--sliding-step-s", o.sliding_step_s, "Sliding-window step [s] (0 = half the length)")
        ->capture_default_str();
    add_enum(sub, "--region", o.region, ea::kCcfRegionNames, "Also correlate per");
    sub->add_option("--lower-plane", o.lower_plane, "Lower plane for the velocity (default: first plane)")
        ->capture_default_str();
    sub->add_option("--upper-plane", o.upper_plane, "Upper plane for the velocity (default: second plane)")
        ->capture_default_str();
    sub->add_option("--sensor", a.sensor,
                    pictures ? "Sensor file (TOML): plane spacing for the velocity, pipe radius for axes"
                             : "Sensor file (TOML): plane spacing for the velocity, pipe radius for the pixel map")
        ->check(CLI::ExistingFile);
    sub->add_option("--plane-spacing-m", o.plane_spacing_m, "Plane spacing [m] (instead of --sensor)");
  }
  if (spectrum) {
    sub->add_option("--segment-length", o.segment_length, "Welch segment length [frames]")->capture_default_str();
    add_enum(sub, "--quantity", o.quantity, ea::kQuantityNames, "Spectrum of the plane-averaged quantity");
  }
  sub->add_option("--label", o.labels, "Run label per tomogram (default: file stem)");
  sub->add_option("--pressure-bar", o.pressures_bar,
                  "Absolute pressure per tomogram [bar], repeat or comma separated (default: from the file)")
      ->delimiter(',');
  add_enum(sub, "--non-finite", o.non_finite, ea::kNonFinitePolicyNames, "Frames with NaN/inf pixels");
  if (pictures) {
    sub->add_option("--frame-s", o.frame_s, "Time of the frame picture [s] (default: highest plane porosity)");
    sub->add_option("--slice-s", o.slice_s, "Duration of the slice-versus-time picture [s]")->capture_default_str();
  }
  sub->add_option("--width", a.fig.size.width, "Picture width [px]")->capture_default_str();
  sub->add_option("--height", a.fig.size.height, "Picture height [px]")->capture_default_str();
  sub->add_flag("--json", a.json, "Print the JSON summary on stdout");
}

const CommandRegistrar kRegistrar("analyze", [](CLI::App& app) {
  auto* cmd = app.add_subcommand("analyze", "Porosity PDF, radial profiles, fluctuation, twin-plane velocity and "
                                            "spectra of tomograms (thesis section 6.3)");
  cmd->require_subcommand(1);
  static const std::array<std::pair<K, const char*>, 6> kHelp{{
      {K::kPdf, "Porosity PDF per plane (bin width 0.01, values above 1 kept) and series overlay"},
      {K::kRadial, "Time-averaged porosity on equal-area rings (14 x 58 pixels) and series overlay"},
      {K::kFluctuation, "Std over time of the plane-averaged porosity / permittivity, versus pressure"},
      {K::kVelocity, "Twin-plane cross-correlation (eqs. 6.1, 6.2): bubble velocity; needs --sensor or "
                     "--plane-spacing-m"},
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
    auto* sub = cmd->add_subcommand(ea::to_string(kind), help);
    add_options(sub, kind, *args);
    subs->push_back({kind, sub, args});
  }
  return std::function<int()>([subs] {
    for (const auto& s : *subs)
      if (s.app->parsed()) return run(s.kind, *s.args);
    return kExitUsage;
  });
});

}  // namespace
}  // namespace ect::cli
