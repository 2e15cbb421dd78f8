// ect export TOMOGRAM --format xdmf [-o OUT.xdmf] [--json]: a description of the
// tomogram for visualisation programs, beside the HDF5 file and referencing its
// datasets (no copy): XDMF for ParaView and VisIt (io::write_tomogram_xdmf).
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "ect/core/error.hpp"
#include "ect/io/tomogram_xdmf.hpp"

namespace ect::cli {
namespace {

struct ExportArgs {
  std::string tomogram;
  std::string format;
  std::string output;
  bool json = false;
};

int run(const ExportArgs& a) {
  std::string out = a.output;
  if (out.empty()) out = std::filesystem::path(a.tomogram).replace_extension(".xdmf").string();
  if (std::filesystem::exists(out) && std::filesystem::equivalent(out, a.tomogram))
    throw OptionError("export: --output " + out + " is the input tomogram; give another name");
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

const CommandRegistrar kRegistrar("export", [](CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* sub = app.add_subcommand("export", "Describe a tomogram for ParaView/VisIt (XDMF beside the HDF5)");
  sub->footer("Describe a tomogram for ParaView/VisIt (XDMF beside the HDF5 file, "
              "referencing its datasets)");
  sub->add_option("tomogram", args->tomogram, "Tomogram file (HDF5, data-schema/tomogram.md)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--format", args->format, "Output format: xdmf")->required()->check(CLI::IsMember({"xdmf"}));
  sub->add_option("-o,--output", args->output, "Output file (default: the tomogram's name with .xdmf)");
  sub->add_flag("--json", args->json, "Print a machine-readable JSON summary");
  return std::function<int()>([args] { return run(*args); });
});

}  // namespace
}  // namespace ect::cli
