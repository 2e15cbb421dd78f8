// ect analyze bubbles|pressure|granular|mixing (simulation files) and ect analyze pdf on
// simulation files. Thin: the analyses, their JSON and CSV tables are in
// ect::sim::analytics (simulation_analytics.hpp) and ect::comparison (simulation PDF);
// this file binds the options, checks the file kinds and writes the outputs.
#include "analyze_simulation.hpp"

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "ect/analysis/porosity_pdf.hpp"
#include "ect/comparison/simulation_pdf.hpp"
#include "ect/core/error.hpp"
#include "ect/io/formats.hpp"
#include "ect/plot/chart.hpp"
#include "ect/sim/analytics/simulation_analytics.hpp"
#include "options.hpp"

namespace ect::cli {
namespace {

namespace fs = std::filesystem;
namespace an = ect::sim::analytics;
using SK = an::SimulationAnalysisKind;

constexpr const char* kSimulationCommands = "pdf, bubbles, pressure, granular, mixing, all";
constexpr const char* kTomogramCommands = "pdf, radial, fluctuation, velocity, spectrum, all";

struct SimArgs {
  std::string file;
  std::string out_dir;
  bool json = false;
  an::SimulationAnalysisOptions opt;
};

// A chart of the library as an ect::plot line chart (PNG + SVG beside the CSV tables).
plot::LineChart line_chart(const an::ChartSpec& c) {
  plot::LineChart chart;
  chart.title = c.title;
  chart.x.label = c.x_label;
  chart.y.label = c.y_label;
  chart.x.log = c.log_x;
  chart.y.log = c.log_y;
  for (const auto& s : c.series) {
    plot::Series p;
    p.label = s.label;
    p.x = s.x;
    p.y = s.y;
    p.style = s.markers ? plot::SeriesStyle::kMarkers : plot::SeriesStyle::kLine;
    p.marker_size = 2.5;
    if (s.colour >= 0) p.colour = plot::palette(s.colour);
    chart.series.push_back(std::move(p));
  }
  return chart;
}

// Tables and charts (PNG + SVG) into `dir`; the files written.
std::vector<std::string> write_files(const fs::path& dir, const std::vector<std::pair<std::string, std::string>>& tables,
                                     const std::vector<an::ChartSpec>& charts) {
  // Charts are checked before anything is written (a chart without finite points is left out).
  std::vector<std::pair<std::string, plot::LineChart>> drawable;
  for (const auto& c : charts) {
    plot::LineChart chart = line_chart(c);
    try {
      chart.validate();
    } catch (const OptionError&) {
      continue;
    }
    drawable.emplace_back(c.name, std::move(chart));
  }
  fs::create_directories(dir);
  std::vector<std::string> files;
  for (const auto& [name, text] : tables) {
    write_text_file_atomic((dir / name).string(), text);
    files.push_back((dir / name).string());
  }
  for (const auto& [name, chart] : drawable) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path target = dir / (name + ext);
      const fs::path tmp = dir / (name + ".tmp-" + std::to_string(::getpid()) + ext);
      if (std::string(ext) == ".png")
        plot::write_png(chart, tmp.string());
      else
        plot::write_svg(chart, tmp.string());
      fs::rename(tmp, target);
      files.push_back(target.string());
    }
  }
  return files;
}

// The files, then analysis.json (summary + the list of files) in `dir`, and the summary or a
// one-line note on stdout.
void write_outputs(const fs::path& dir, const nlohmann::json& summary,
                   const std::vector<std::pair<std::string, std::string>>& tables, bool json,
                   const std::vector<an::ChartSpec>& charts = {}, std::vector<std::string> earlier_files = {}) {
  std::vector<std::string> files = write_files(dir, tables, charts);
  files.insert(files.begin(), earlier_files.begin(), earlier_files.end());
  nlohmann::json j = summary;
  j["files"] = files;
  write_text_file_atomic((dir / "analysis.json").string(), j.dump(2) + "\n");
  if (json)
    std::cout << j.dump(2) << "\n";
  else
    std::cout << "wrote " << files.size() + 1 << " files to " << dir.string() << " (summary: analysis.json)\n";
}

int run(SK kind, const SimArgs& a) {
  const io::FileKind k = io::detect_file_kind(a.file);
  if (k != io::FileKind::kSimulation)
    throw OptionError("ect analyze " + an::to_string(kind) + ": " + a.file + " is a " + io::to_string(k) +
                      " file; " + an::to_string(kind) + " analyses simulation files (tomograms: ect analyze " +
                      kTomogramCommands + ")");
  // SIGINT/SIGTERM or an error: a folder this run made is removed, else its temporaries in it.
  const InterruptScope interrupt_scope(std::vector<std::string>{folder_of(a.out_dir)}, a.out_dir);
  const an::SimulationAnalysis r = an::analyse_simulation(kind, a.file, a.opt);
  write_outputs(a.out_dir, r.summary, r.tables, a.json, r.charts);
  return kExitOk;
}

void add_options(CLI::App* sub, SK kind, SimArgs& a) {
  an::SimulationAnalysisOptions& o = a.opt;
  Binder b(sub, "sim::analytics::SimulationAnalysisOptions");
  sub->add_option("run", a.file, "Simulation file (HDF5) of a DPM or TFM run")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output-dir", a.out_dir, "Output directory (JSON, CSV)")->required();
  b.value("--window", o.window, "window",
          "Analysis window begin:end in seconds of the run (default: from the scene's start-up time to the end)");
  if (kind == SK::kBubbles) {
    b.value("--eps-min", o.bubbles.eps_min, "bubbles.eps_min", "Lower limit of the local threshold (eq. 4.6)");
    b.value("--eps-max", o.bubbles.eps_max, "bubbles.eps_max", "Upper limit of the local threshold (eq. 4.7)");
    b.value("--min-radius-m", o.bubbles.min_radius_m, "bubbles.min_radius_m",
            "Bubbles with a smaller equivalent radius are dropped [m]");
    b.choice("--shape", o.bubbles.equivalent_shape, ect::analysis::kEquivalentShapeNames,
             "bubbles.equivalent_shape", "Equivalent radius of a sphere or of a circle through the depth: sphere | circle");
    b.value("--passage-relative-height", o.passage_relative_height, "passage_relative_height",
            "Plane of the passage frequency, in units of the packed bed height");
  }
  if (kind == SK::kPressure) {
    b.value("--fft-points", o.pressure.fft_points, "pressure.fft_points", "Periodogram length [samples]");
    b.value("--segment-length", o.pressure.welch.segment_length, "pressure.welch.segment_length",
            "Welch segment length [samples]");
  }
  if (kind == SK::kMixing) {
    b.value("--windows", o.mixing_windows, "mixing_windows", "Overlapping windows for the t95 error margins");
    b.value("--neighbours", o.mixing.neighbours, "mixing.neighbours", "Nearest neighbours of eq. 5.26");
    b.choice("--axis", o.mixing.axis, an::kMixingAxisNames, "mixing.axis",
             "Direction of the colouring and the average height: x | y | z");
  }
  sub->add_flag("--json", a.json, "Print the JSON summary on stdout");
}

}  // namespace

std::function<std::optional<int>()> add_simulation_analyses(CLI::App* analyze) {
  static const std::array<std::pair<SK, const char*>, 4> kHelp{{
      {SK::kBubbles, "Bubbles of a simulation's porosity field (eq. 4.6-4.9): sizes, rise velocity, passage frequency"},
      {SK::kPressure, "Spectra of a simulation's bed pressure drop (2048-point and Welch), dominant frequency, std"},
      {SK::kGranular, "Granular temperature of a simulation's particles on sampling cells (eq. 4.10-4.14)"},
      {SK::kMixing, "Mixing indices of a simulation's particles (section 5.3), fits and t95 over windows"},
  }};
  struct Sub {
    SK kind;
    CLI::App* app;
    std::shared_ptr<SimArgs> args;
  };
  auto subs = std::make_shared<std::vector<Sub>>();
  for (const auto& [kind, help] : kHelp) {
    auto args = std::make_shared<SimArgs>();
    // One line of `ect analyze --help` (80 columns); the whole description below the options.
    static const std::map<SK, const char*> kSummary{
        {SK::kBubbles, "Bubbles of a simulation: sizes, rise velocity, frequency"},
        {SK::kPressure, "Spectra of a simulation's bed pressure drop"},
        {SK::kGranular, "Granular temperature of a simulation's particles"},
        {SK::kMixing, "Mixing indices of a simulation's particles, fits and t95"},
    };
    auto* sub = analyze->add_subcommand(an::to_string(kind), kSummary.at(kind));
    sub->footer(help);
    add_options(sub, kind, *args);
    subs->push_back({kind, sub, args});
  }
  return [subs]() -> std::optional<int> {
    for (const auto& s : *subs)
      if (s.app->parsed()) return run(s.kind, *s.args);
    return std::nullopt;
  };
}

bool simulation_inputs(const std::string& command, const std::vector<std::string>& files) {
  long sims = 0;
  for (const auto& f : files) {
    const io::FileKind k = io::detect_file_kind(f);
    if (k == io::FileKind::kSimulation) {
      if (command != "pdf" && command != "all")
        throw OptionError("ect analyze " + command + ": " + f + " is a simulation file; " + command +
                          " analyses tomograms (simulation files: ect analyze " + kSimulationCommands + ")");
      ++sims;
    } else if (k != io::FileKind::kTomogram) {
      throw OptionError("ect analyze " + command + ": " + f + " is a " + io::to_string(k) +
                        " file, not a tomogram or simulation file");
    }
  }
  if (sims > 0 && sims != static_cast<long>(files.size()))
    throw OptionError("ect analyze " + command +
                      ": the inputs mix tomogram and simulation files; analyse each kind on its own "
                      "(ect compare overlays them)");
  return sims > 0;
}

int analyze_simulation_pdf(const std::vector<std::string>& files, const std::vector<std::string>& labels,
                           const std::string& window, double bin_width, const std::string& out_dir, bool json) {
  if (!labels.empty() && labels.size() != files.size())
    throw OptionError("ect analyze pdf: " + std::to_string(labels.size()) + " labels for " +
                      std::to_string(files.size()) + " files");
  comparison::SimulationPdfOptions o;
  o.window = window;
  o.bin_width = bin_width;
  o.sensitivity = false;
  o.validate();
  std::vector<comparison::SimulationPdf> pdfs;
  for (const auto& f : files) pdfs.push_back(comparison::simulation_porosity_pdf(f, o));
  nlohmann::json runs = nlohmann::json::array();
  std::vector<std::pair<std::string, std::string>> tables;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string label = labels.empty() ? fs::path(files[i]).stem().string() : labels[i];
    const auto& p = pdfs[i];
    nlohmann::json r = {{"file", files[i]},
                        {"label", label},
                        {"pdf", analysis::to_json(p.pdf)},
                        {"bed_height_rule", p.bed_height_rule},
                        {"window_s", {p.selection.window_begin_s, std::isfinite(p.selection.window_end_s)
                                                                      ? nlohmann::json(p.selection.window_end_s)
                                                                      : nlohmann::json(nullptr)}},
                        {"frames", p.selection.frames()},
                        {"cells_per_frame", p.cells_per_frame}};
    runs.push_back(r);
    std::ostringstream csv;
    csv.precision(10);
    csv << "porosity_lo,porosity_hi,count,density\n";
    for (int k = 0; k < p.pdf.bin_count(); ++k)
      csv << p.pdf.lower_edge + k * p.pdf.bin_width << ',' << p.pdf.lower_edge + (k + 1) * p.pdf.bin_width << ','
          << p.pdf.counts[static_cast<std::size_t>(k)] << ',' << p.pdf.density[k] << '\n';
    tables.emplace_back("pdf_" + label + ".csv", csv.str());
  }
  write_outputs(out_dir, {{"command", "pdf"}, {"kind", "simulation"}, {"runs", runs}}, tables, json);
  return kExitOk;
}

int analyze_simulation_all(const std::vector<std::string>& files, const std::vector<std::string>& labels,
                           const std::string& window, const std::string& out_dir, bool json) {
  an::SimulationAnalysisOptions o;
  o.window = window;
  const an::SimulationSeries s = an::analyse_simulation_series(files, labels, o);
  const fs::path dir = out_dir;
  // Each run's outputs in its own folder (its summary in the top analysis.json), then the series.
  std::vector<std::string> written;
  for (std::size_t r = 0; r < s.runs.size(); ++r)
    for (const auto& [kind, result] : s.runs[r]) {
      const auto f = write_files(dir / s.labels[r] / an::to_string(kind), result.tables, result.charts);
      written.insert(written.end(), f.begin(), f.end());
    }
  const auto f = write_files(dir / "series", s.series.tables, s.series.charts);
  written.insert(written.end(), f.begin(), f.end());
  nlohmann::json summary = s.series.summary;
  summary["command"] = "all";
  summary["kind"] = "simulation";
  write_outputs(dir, summary, {}, json, {}, written);
  return kExitOk;
}

}  // namespace ect::cli
