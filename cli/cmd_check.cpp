// ect check FILE [--json]: validate any libect HDF5 file against its schema
// (data-schema/*.md). Exit 0 if valid, 3 if the file has problems (or is damaged:
// HDF5's checksums failed), 1 if it cannot be read at all (missing, not HDF5).
#include <iostream>
#include <memory>

#include "command.hpp"
#include "ect/io/check.hpp"

namespace ect::cli {
namespace {

struct CheckArgs {
  std::string file;
  bool json = false;
};

int run(const CheckArgs& a) {
  const io::CheckReport report = io::check_file(a.file);  // throws (exit 1) if unreadable
  if (a.json)
    std::cout << io::to_json(report).dump(2) << "\n";
  else
    std::cout << io::to_text(report);
  return report.ok ? kExitOk : kExitValidationFailed;
}

const CommandRegistrar kRegistrar("check", [](CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  auto* sub = app.add_subcommand("check",
                                 "Validate a libect file (sensitivity, recording, calibration, tomogram or simulation) "
                                 "against its schema; exit 0 if valid, 3 if not, 1 if unreadable");
  sub->add_option("file", args->file, "HDF5 file to check")->required();
  sub->add_flag("--json", args->json, "Print the report as JSON");
  return std::function<int()>([args] { return run(*args); });
});

}  // namespace
}  // namespace ect::cli
