// ect bench: the reconstruction method study (accuracy against speed, failure
// modes, concentration models, linear model against the FD solver) and its report.
// All logic is in ect::studies::run_method_study / write_study (studies/include/ect/studies/).
// How the study is built: docs/method-study.md.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "figure_options.hpp"
#include "ect/core/error.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "ect/studies/method_study.hpp"
#include "ect/studies/study_output.hpp"

namespace ect::cli {
namespace {

// The study's numbers are bound to the fields of the full form, studies::full_study_options()
// (cli/options.hpp), so --help shows the library's values; --quick starts from
// studies::quick_study_options() instead, and only the options given replace its fields.
// The output directory is relative to the working directory; the bundled sensors are found
// wherever `ect bench` is run from (bundled_sensor_dir()).
constexpr const char* kDefaultOutputDir = "bench-out";
constexpr const char* kDefaultSensorDir = "sensors";
constexpr const char* kStudySensor = "pvc300-12e.toml";  // one of the two sensors the study needs

// The directory of the bundled sensors: ./sensors if the working directory is the repository
// root, else beside the installed program (<prefix>/share/libect/sensors for <prefix>/bin/ect),
// else the source tree this program was built from (build/cli/ect of a checkout).
std::string bundled_sensor_dir() {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates{fs::path(kDefaultSensorDir)};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "libect" / "sensors");
  candidates.push_back(fs::path(ECT_SOURCE_SENSOR_DIR));
  std::string looked;
  for (const auto& c : candidates) {
    if (fs::exists(c / kStudySensor, ec)) return c.lexically_normal().string();
    looked += (looked.empty() ? "" : ", ") + c.string();
  }
  throw Error(std::string("bench: no directory with the bundled sensors (") + kStudySensor + ") in " + looked +
              "; give --sensor-dir");
}

struct BenchArgs {
  bool quick = false;
  std::string out_dir = kDefaultOutputDir;
  std::string report;  // "" = <out>/reconstruction.md
  std::string sensor_dir;  // "" = bundled_sensor_dir()
  studies::StudyOptions given = studies::full_study_options(kDefaultSensorDir);
  const CLI::Option* realisations = nullptr;
  const CLI::Option* threads = nullptr;
  const CLI::Option* timing_seconds = nullptr;
  bool no_report = false;
  std::string command;
  studies::StudyWriteOptions write;  // colour_map bound to --colour-map
  ProgressArgs progress;
};

int run(BenchArgs a) {
  namespace fs = std::filesystem;
  if (a.sensor_dir.empty()) a.sensor_dir = bundled_sensor_dir();
  auto opt = a.quick ? studies::quick_study_options(a.sensor_dir) : studies::full_study_options(a.sensor_dir);
  if (a.realisations->count()) opt.noise_realisations = a.given.noise_realisations;
  if (a.threads->count()) opt.thread_counts = a.given.thread_counts;
  if (a.timing_seconds->count()) opt.timing_seconds = a.given.timing_seconds;
  ProgressReporter reporter(a.progress);
  // The study fills 95 % of the bar, the files (charts, report) the rest.
  const auto result = studies::run_method_study(
      opt, [&](double f, const std::string& stage) { reporter.update(0.95 * f, stage); });
  reporter.update(0.95, "writing the study");
  studies::StudyWriteOptions w = a.write;
  w.output_dir = a.out_dir;
  w.command = a.command;
  // The method description the report links: docs/ beside the sensor directory (both at
  // the repository root; "sensors" -> "docs/method-study.md").
  w.method_doc = ((fs::path(a.sensor_dir) / "..").lexically_normal() / "docs" / "method-study.md").string();
  if (!a.no_report) {
    if (!a.report.empty())
      w.report_path = a.report;
    else
      w.report_path = (fs::path(a.out_dir) / "reconstruction.md").string();
  }
  const auto files = studies::write_study(result, w);
  reporter.finish();
  std::cout << "method study: " << result.cases.size() << " cases, " << result.points.size() << " settings x noise, "
            << result.total_seconds << " s; wrote " << files.size() << " files under " << a.out_dir << "\n";
  if (!w.report_path.empty()) std::cout << "report: " << w.report_path << "\n";
  for (const auto& c : result.cases)
    for (double level : opt.noise_levels) {
      const long b = result.best_point(c.name, level);
      if (b < 0) continue;
      const auto& p = result.points[static_cast<std::size_t>(b)];
      std::cout << "  " << c.name << " noise " << 100 * level << "%: best " << p.setting.label()
                << " (relative error " << p.relative_error << ", " << p.frames_per_second.front() << " frames/s)\n";
    }
  return kExitOk;
}

const CommandRegistrar kRegistrar("bench", [](CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  auto* sub = app.add_subcommand("bench", "Reconstruction method study: accuracy vs speed of each method");
  sub->footer("Reconstruction method study: accuracy vs frames/s of every method over its parameter on FD phantoms, "
              "semiconvergence, concentration models, linear model vs FD; CSV tables, charts and a markdown report");
  const studies::StudyOptions quick = studies::quick_study_options(kDefaultSensorDir);
  sub->add_flag("--quick", a->quick,
                "Quick form, studies::quick_study_options() (coarse meshes, few phantoms and parameters; about a "
                "minute on one core); without it the full form, studies::full_study_options()");
  sub->add_option("-o,--output-dir", a->out_dir,
                  std::string("Output directory (tables; charts in <dir>/figures); default ") + kDefaultOutputDir);
  sub->add_option("--report", a->report, "Markdown report path (default <output-dir>/reconstruction.md)");
  sub->add_flag("--no-report", a->no_report, "Do not write the markdown report");
  sub->add_option("--sensor-dir", a->sensor_dir,
                  "Directory with pvc300-12e.toml and lab100-8e-guarded.toml (default: the bundled sensors: "
                  "./sensors, <prefix>/share/libect/sensors of the installed program, or the source tree's)");
  Binder b(sub, "studies::full_study_options()");
  a->realisations = b.value("--realisations", a->given.noise_realisations, "noise_realisations",
                            "Noise realisations per phantom and noise level > 0 (--quick: " +
                                std::to_string(quick.noise_realisations) + ")");
  std::vector<std::string> quick_threads;
  for (int t : quick.thread_counts) quick_threads.push_back(std::to_string(t));
  a->threads = b.value("--threads", a->given.thread_counts, "thread_counts",
                       "Thread counts timed, space or comma separated (--quick: " + list_text(quick_threads) + ")")
                   ->delimiter(',');
  a->timing_seconds = b.value("--timing-seconds", a->given.timing_seconds, "timing_seconds",
                              "Minimum wall time per speed measurement [s] (--quick: " +
                                  number_text(quick.timing_seconds) + ")");
  Binder wb(sub, "studies::StudyWriteOptions");
  const CLI::Option* colour_map =
      wb.choice("--colour-map", a->write.colour_map, plot::kColourMapNames, "colour_map",
                "Colour map of the image grids: " + colour_map_names() + " (grey: gas white, solids black)");
  add_progress_options(sub, a->progress);
  return std::function<int()>([a, colour_map] {
    // The command line (as parsed), quoted in the report.
    a->command = "ect bench";
    if (a->quick) a->command += " --quick";
    a->command += " -o " + a->out_dir;
    if (!a->report.empty()) a->command += " --report " + a->report;
    if (a->no_report) a->command += " --no-report";
    if (!a->sensor_dir.empty()) a->command += " --sensor-dir " + a->sensor_dir;
    if (a->realisations->count()) a->command += " --realisations " + std::to_string(a->given.noise_realisations);
    if (a->threads->count()) {
      a->command += " --threads";
      for (int t : a->given.thread_counts) a->command += " " + std::to_string(t);
    }
    if (a->timing_seconds->count()) a->command += " --timing-seconds " + number_text(a->given.timing_seconds);
    if (colour_map->count()) a->command += " --colour-map " + plot::to_string(a->write.colour_map);
    return run(*a);
  });
});

}  // namespace
}  // namespace ect::cli
