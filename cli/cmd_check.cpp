// ect check FILE [--json]: validate any libect HDF5 file against its schema
// (data-schema/*.md). Exit 0 if valid, 3 if the file has problems (or is damaged:
// HDF5's checksums failed), 1 if it cannot be read at all (missing, not HDF5).
// ect check --stale-temporaries DIR [--remove]: the temporaries below DIR that a killed
// process left (ect/io/temporaries.hpp); exit 0 if none are left, 3 if some are listed.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "ect/core/error.hpp"
#include "ect/io/check.hpp"
#include "ect/io/temporaries.hpp"

namespace ect::cli {
namespace {

struct CheckArgs {
  std::string file;
  std::string stale_dir;
  bool remove = false;
  bool json = false;
};

int run_stale(const CheckArgs& a) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(a.stale_dir, ec)) throw Error("--stale-temporaries: " + a.stale_dir + " is not a folder");
  const auto stale = io::find_stale_temporaries(a.stale_dir);
  nlohmann::json list = nlohmann::json::array();
  std::uintmax_t total = 0;
  bool left = false;
  for (const auto& t : stale) {
    bool removed = false;
    if (a.remove) removed = fs::remove_all(t.path, ec) > 0 && !ec;
    left = left || !removed;
    total += t.bytes;
    list.push_back({{"path", t.path.string()}, {"pid", t.pid}, {"bytes", t.bytes}, {"folder", t.folder},
                    {"removed", removed}});
    if (!a.json)
      std::printf("%s %s (%s of process %ld, %ju bytes)\n", removed ? "removed" : "stale", t.path.string().c_str(),
                  t.folder ? "folder" : "file", t.pid, t.bytes);
  }
  if (a.json)
    std::cout << nlohmann::json{{"folder", a.stale_dir}, {"temporaries", list}, {"bytes", total}}.dump(2) << "\n";
  else
    std::printf("%zu stale temporaries (%ju bytes) below %s%s\n", stale.size(), total, a.stale_dir.c_str(),
                stale.empty() || a.remove ? "" : "; remove them with --remove");
  return left ? kExitValidationFailed : kExitOk;
}

int run(const CheckArgs& a) {
  if (!a.stale_dir.empty()) return run_stale(a);
  if (a.file.empty()) throw OptionError("check: give a FILE to check, or --stale-temporaries DIR");
  if (a.remove) throw OptionError("check: --remove needs --stale-temporaries DIR");
  const io::CheckReport report = io::check_file(a.file);  // throws (exit 1) if unreadable
  if (a.json)
    std::cout << io::to_json(report).dump(2) << "\n";
  else
    std::cout << io::to_text(report);
  return report.ok ? kExitOk : kExitValidationFailed;
}

const CommandRegistrar kRegistrar("check", [](CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  auto* sub = app.add_subcommand("check", "Check a libect file against its schema; stale temporaries");
  sub->footer("Validate a libect file (sensitivity, recording, calibration, tomogram or simulation) "
              "against its schema; exit 0 if valid, 3 if not, 1 if unreadable. With "
              "--stale-temporaries: list (or --remove) the temporaries killed runs left");
  auto* file = sub->add_option("file", args->file, "HDF5 file to check");
  sub->add_option("--stale-temporaries", args->stale_dir,
                  "Instead of a file: list the temporaries below DIR whose process is gone (\"*.tmp-<pid>*\", "
                  "\".*.synth-<pid>*\"); exit 3 if any")
      ->excludes(file);
  sub->add_flag("--remove", args->remove, "With --stale-temporaries: remove them (exit 0 when all are gone)");
  sub->add_flag("--json", args->json, "Print the report as JSON");
  return std::function<int()>([args] { return run(*args); });
});

}  // namespace
}  // namespace ect::cli
