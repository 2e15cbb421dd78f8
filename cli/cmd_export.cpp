// ect export TOMOGRAM --format xdmf|vtkhdf [--plane NAME] [-o OUT] [--json]: a description of
// the tomogram for visualisation programs, beside the HDF5 file and referencing its
// datasets (no copy): XDMF for ParaView and VisIt (io::write_tomogram_xdmf, every plane in
// one file), or VTKHDF for ParaView >= 5.12 (io::write_tomogram_vtkhdf, one file per plane:
// a VTKHDF ImageData is one image).
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "ect/core/error.hpp"
#include "ect/io/tomogram_file.hpp"
#include "ect/io/tomogram_vtkhdf.hpp"
#include "ect/io/tomogram_xdmf.hpp"

namespace ect::cli {
namespace {

struct ExportArgs {
  std::string tomogram;
  std::string format;
  std::string plane;
  std::string output;
  bool json = false;
};

void refuse_input(const std::string& out, const std::string& tomogram) {
  if (std::filesystem::exists(out) && std::filesystem::equivalent(out, tomogram))
    throw OptionError("export: --output " + out + " is the input tomogram; give another name");
}

int run_xdmf(const ExportArgs& a) {
  if (!a.plane.empty())
    throw OptionError("--plane " + a.plane + " applies to --format vtkhdf; the XDMF file describes every plane");
  std::string out = a.output;
  if (out.empty()) out = std::filesystem::path(a.tomogram).replace_extension(".xdmf").string();
  refuse_input(out, a.tomogram);
  const io::XdmfSummary s = io::write_tomogram_xdmf(a.tomogram, out);
  if (a.json) {
    std::cout << nlohmann::json{{"output", s.path},     {"format", a.format}, {"data_file", s.data_file},
                                {"frames", s.frames},   {"planes", s.planes}, {"grid_size", s.grid_size}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << "wrote " << s.path << ": " << s.planes << " planes x " << s.frames << " frames of " << s.grid_size
              << "x" << s.grid_size << " images, referencing " << s.data_file << " (open it in ParaView or VisIt)\n";
  }
  return kExitOk;
}

// One file per plane: <tomogram without extension>_<plane>.vtkhdf, or --output for one plane.
int run_vtkhdf(const ExportArgs& a) {
  std::vector<std::string> planes;
  if (!a.plane.empty()) {
    planes.push_back(a.plane);  // an unknown name is refused by the writer, which lists the planes
  } else {
    for (const auto& p : io::read_tomogram_header(a.tomogram).planes) planes.push_back(p.name);
  }
  if (!a.output.empty() && planes.size() != 1) {
    std::string names;
    for (const auto& p : planes) names += (names.empty() ? "" : ", ") + p;
    throw OptionError("--output names one file, the tomogram has " + std::to_string(planes.size()) +
                      " planes (" + names + "); choose one with --plane, or omit --output for one file per plane");
  }
  std::vector<io::VtkhdfSummary> written;
  for (const auto& p : planes) {
    std::string out = a.output;
    if (out.empty()) {
      std::filesystem::path path(a.tomogram);
      out = (path.parent_path() / (path.stem().string() + "_" + p + ".vtkhdf")).string();
    }
    refuse_input(out, a.tomogram);
    written.push_back(io::write_tomogram_vtkhdf(a.tomogram, p, out));
  }
  if (a.json) {
    nlohmann::json files = nlohmann::json::array();
    for (const auto& s : written) files.push_back({{"output", s.path}, {"plane", s.plane}});
    std::cout << nlohmann::json{{"format", a.format},
                                {"files", files},
                                {"data_file", written.front().data_file},
                                {"frames", written.front().frames},
                                {"grid_size", written.front().grid_size}}
                     .dump(2)
              << "\n";
  } else {
    for (const auto& s : written)
      std::cout << "wrote " << s.path << ": plane " << s.plane << ", " << s.frames << " frames of " << s.grid_size
                << "x" << s.grid_size << " images, linking " << s.data_file << " (open it in ParaView >= 5.12)\n";
  }
  return kExitOk;
}

const CommandRegistrar kRegistrar("export", [](CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* sub = app.add_subcommand("export", "Describe a tomogram for ParaView/VisIt (XDMF or VTKHDF)");
  sub->footer("Describe a tomogram for ParaView/VisIt (XDMF or VTKHDF beside the HDF5 file, "
              "referencing its datasets)");
  sub->add_option("tomogram", args->tomogram, "Tomogram file (HDF5, data-schema/tomogram.md)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--format", args->format, "Output format: xdmf (every plane) | vtkhdf (one file per plane)")
      ->required()
      ->check(CLI::IsMember({"xdmf", "vtkhdf"}));
  sub->add_option("--plane", args->plane, "vtkhdf: only this plane (default: every plane, one file each)");
  sub->add_option("-o,--output", args->output,
                  "Output file (default: the tomogram's name with .xdmf, or _<plane>.vtkhdf per plane)");
  sub->add_flag("--json", args->json, "Print a machine-readable JSON summary");
  return std::function<int()>([args] { return args->format == "vtkhdf" ? run_vtkhdf(*args) : run_xdmf(*args); });
});

}  // namespace
}  // namespace ect::cli
