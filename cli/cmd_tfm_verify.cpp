// ect tfm verify: runs the TFM's verification cases (ect/sim/tfm/verification.hpp; docs/tfm.md)
// and prints the table: expected (closed form), measured, tolerance. Exit code 3 if a case fails.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "ect/sim/tfm/verification.hpp"
#include "options.hpp"
#include "tfm_command.hpp"

namespace ect::cli {
namespace {

struct TfmVerifyArgs {
  sim::tfm::TfmVerificationOptions options;  // the library's defaults, bound below
  bool json = false;
};

int run_verify(const TfmVerifyArgs& a) {
  const auto rows = sim::tfm::run_tfm_verification(a.options);
  bool all = true;
  nlohmann::json j = nlohmann::json::array();
  if (!a.json)
    std::printf("%-20s %-58s %13s %13s %9s %5s\n", "case", "check", "expected", "measured", "tol", "pass");
  for (const auto& r : rows) {
    all = all && r.pass;
    if (!a.json)
      std::printf("%-20s %-58s %13.6g %13.6g %8.1e%s %5s\n    %s\n", r.name.c_str(), r.quantity.c_str(), r.expected,
                  r.measured, r.tolerance, r.relative ? "r" : "a", r.pass ? "yes" : "NO", r.note.c_str());
    j.push_back({{"case", r.name},
                 {"check", r.quantity},
                 {"expected", r.expected},
                 {"measured", r.measured},
                 {"tolerance", r.tolerance},
                 {"relative", r.relative},
                 {"passed", r.pass},
                 {"note", r.note}});
  }
  if (a.json) std::cout << nlohmann::json{{"passed", all}, {"rows", j}}.dump(2) << "\n";
  return all ? kExitOk : kExitValidationFailed;
}

const TfmCommandRegistrar kRegistrar("verify", [](CLI::App& tfm) {
  auto a = std::make_shared<TfmVerifyArgs>();
  auto* cmd = tfm.add_subcommand("verify", "Run the TFM verification cases and print expected vs measured");
  Binder bind(cmd, "sim::tfm::TfmVerificationOptions");
  bind.flag("--quick", a->options.quick, "quick", "Shorter fluidised-bed statistics (0.3 s instead of 1 s)");
  bind.value("--threads", a->options.threads, "threads", "Threads of the fluidised case (results do not depend on it)");
  cmd->add_flag("--json", a->json,
                "Print JSON: passed, rows (case, check, expected, measured, tolerance, relative, passed, note)");
  return [a] { return run_verify(*a); };
});

}  // namespace
}  // namespace ect::cli
