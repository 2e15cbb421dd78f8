// ect calibrate --empty REC.h5 --full REC.h5 -o CAL.h5: two-point calibration
// (mean over frames, per-pair noise), thesis eq. 3.3.
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "options.hpp"
#include "ect/core/error.hpp"
#include "ect/calibration/build.hpp"
#include "ect/calibration/normalise.hpp"
#include "ect/io/calibration_file.hpp"
#include "ect/io/recording_file.hpp"

namespace ect::cli {
namespace {

struct CalibrateArgs {
  std::string empty, full, output;
  calibration::CalibrationBuildOptions opt;  // library defaults, bound to the options below
  bool json = false;
};

int run(const CalibrateArgs& a) {
  namespace fs = std::filesystem;
  // SIGINT/SIGTERM: the temporary of the output is removed, exit 128 + signal.
  const InterruptScope interrupt_scope(std::vector<std::string>{folder_of(a.output)});
  for (const auto& in : {a.empty, a.full})
    if (fs::exists(a.output) && fs::equivalent(a.output, in))
      throw ect::Error("output " + a.output + " is an input file; refusing to overwrite an input");
  const auto empty = io::read_recording(a.empty);
  const auto full = io::read_recording(a.full);
  const calibration::CalibrationBuildOptions& opt = a.opt;
  auto cal = calibration::calibration_from_recordings(empty, full, opt);
  cal.provenance = "ect calibrate --empty " + a.empty + " --full " + a.full;
  io::write_calibration(a.output, cal);
  nlohmann::json j;
  j["output"] = a.output;
  j["sensor"] = cal.sensor_name;
  j["frames_empty"] = empty.frame_count();
  j["frames_full"] = full.frame_count();
  for (const auto& p : cal.planes) {
    const Eigen::VectorXd span = p.c_high - p.c_low;
    // Noise relative to the span: what one frame's normalised value scatters by.
    const Eigen::VectorXd rel = p.noise_high.cwiseQuotient(span);
    Eigen::Index worst = 0;
    rel.maxCoeff(&worst);
    j["planes"].push_back({{"name", p.name},
                           {"span_min_F", span.minCoeff()},
                           {"span_max_F", span.maxCoeff()},
                           {"noise_rel_mean", rel.mean()},
                           {"noise_rel_max", rel.maxCoeff()},
                           {"noisiest_pair", calibration::pair_label(cal.electrode_count, static_cast<int>(worst))}});
  }
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "calibration of " << cal.sensor_name << " from " << empty.frame_count() << " empty and "
              << full.frame_count() << " full frames\n";
    for (const auto& p : j["planes"])
      std::printf("  plane %s: C_H - C_L from %.4g to %.4g fF; noise/span mean %.3g%%, max %.3g%% on pair %s\n",
                  p["name"].get<std::string>().c_str(), p["span_min_F"].get<double>() * 1e15,
                  p["span_max_F"].get<double>() * 1e15, 100 * p["noise_rel_mean"].get<double>(),
                  100 * p["noise_rel_max"].get<double>(), p["noisiest_pair"].get<std::string>().c_str());
    std::cout << "wrote " << a.output << "\n";
  }
  return kExitOk;
}

const CommandRegistrar kRegistrar("calibrate", [](CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  auto* sub = app.add_subcommand("calibrate", "Two-point calibration (C_L, C_H) from empty and packed runs");
  sub->footer("Two-point calibration (C_L, C_H per pair and plane) from an empty-vessel "
              "and a packed-bed recording");
  sub->add_option("--empty", a->empty, "Recording of the empty vessel (HDF5)")->required()->check(CLI::ExistingFile);
  sub->add_option("--full", a->full, "Recording of the packed bed (HDF5)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output", a->output, "Calibration file to write (HDF5)")->required();
  Binder bind(sub, "calibration::CalibrationBuildOptions");
  bind.value("--segment", a->opt.segment, "segment", "Average only this named segment of each recording; default: all "
             "frames");
  sub->add_flag("--json", a->json, "Print a machine-readable JSON summary");
  return std::function<int()>([a] { return run(*a); });
});

}  // namespace
}  // namespace ect::cli
