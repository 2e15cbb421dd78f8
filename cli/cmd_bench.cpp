// ect bench: the reconstruction method study (accuracy against speed, failure
// modes, concentration models, linear model against the FD solver) and its report.
// All logic is in ect::studies::run_method_study / write_study (studies/include/ect/studies/).
// How the study is built: docs/method-study.md.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "ect/studies/method_study.hpp"
#include "ect/studies/study_output.hpp"

namespace ect::cli {
namespace {

struct BenchArgs {
  bool quick = false;
  std::string out_dir = "bench-out";
  std::string report;  // "" = <out>/reconstruction.md only when out is docs/benchmarks
  std::string sensor_dir = "sensors";  // relative to the working directory (the repository root)
  int realisations = 0;
  std::vector<int> threads;
  double timing_seconds = -1;
  bool no_report = false;
  std::string command;
};

int run(const BenchArgs& a) {
  namespace fs = std::filesystem;
  auto opt = a.quick ? studies::quick_study_options(a.sensor_dir) : studies::full_study_options(a.sensor_dir);
  if (a.realisations > 0) opt.noise_realisations = a.realisations;
  if (!a.threads.empty()) opt.thread_counts = a.threads;
  if (a.timing_seconds >= 0) opt.timing_seconds = a.timing_seconds;
  const bool tty = stderr_is_terminal();
  std::string last_stage;
  const auto result = studies::run_method_study(opt, [&](double f, const std::string& stage) {
    if (stage == last_stage) return;
    last_stage = stage;
    if (tty) std::fprintf(stderr, "\r[%3.0f%%] %-70.70s", 100.0 * f, stage.c_str());
  });
  if (tty) std::fprintf(stderr, "\n");
  studies::StudyWriteOptions w;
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
  auto* sub = app.add_subcommand(
      "bench",
      "Reconstruction method study: accuracy vs frames/s of every method over its parameter on FD phantoms, "
      "semiconvergence, concentration models, linear model vs FD; CSV tables, charts and a markdown report");
  sub->add_flag("--quick", a->quick, "Quick form (coarse meshes, few phantoms and parameters; about a minute on one core)");
  sub->add_option("-o,--output-dir", a->out_dir, "Output directory (tables; charts in <dir>/figures)")
      ->capture_default_str();
  sub->add_option("--report", a->report, "Markdown report path (default <output-dir>/reconstruction.md)");
  sub->add_flag("--no-report", a->no_report, "Do not write the markdown report");
  sub->add_option("--sensor-dir", a->sensor_dir, "Directory with pvc300-12e.toml and lab100-8e-guarded.toml")
      ->capture_default_str();
  sub->add_option("--realisations", a->realisations, "Noise realisations per phantom (0 = the form's default)");
  sub->add_option("--threads", a->threads, "Thread counts timed (default 1 2)");
  sub->add_option("--timing-seconds", a->timing_seconds, "Minimum wall time per speed measurement [s]");
  return std::function<int()>([a] {
    // The command line (as parsed), quoted in the report.
    a->command = "ect bench";
    if (a->quick) a->command += " --quick";
    a->command += " -o " + a->out_dir;
    if (!a->report.empty()) a->command += " --report " + a->report;
    if (a->no_report) a->command += " --no-report";
    if (a->sensor_dir != "sensors") a->command += " --sensor-dir " + a->sensor_dir;
    if (a->realisations > 0) a->command += " --realisations " + std::to_string(a->realisations);
    if (!a->threads.empty()) {
      a->command += " --threads";
      for (int t : a->threads) a->command += " " + std::to_string(t);
    }
    if (a->timing_seconds >= 0) a->command += " --timing-seconds " + std::to_string(a->timing_seconds);
    return run(*a);
  });
});

}  // namespace
}  // namespace ect::cli
