// ect dpm verify: runs the DPM's verification cases (ect/sim/dpm/verification.hpp; docs/dpm.md)
// and prints the table: expected (closed form), measured, error, tolerance. Exit code 3 if a case
// fails its tolerance.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "dpm_command.hpp"
#include "ect/sim/dpm/verification.hpp"
#include "options.hpp"

namespace ect::cli {
namespace {

struct DpmVerifyArgs {
  sim::dpm::VerificationOptions options;  // the library's defaults, bound below
  bool json = false;
};

int run_verify(const DpmVerifyArgs& a) {
  if (!a.json)
    std::printf("%-8s %-72s %13s %13s %9s %9s %6s %7s\n", "case", "check", "expected", "measured", "error", "tol",
                "pass", "wall s");
  const auto rows = sim::dpm::run_verification(a.options, [&](const sim::dpm::VerificationRow& r) {
    if (a.json) return;
    std::printf("%-8s %-72s %13.4g %13.4g %9.2e %9.2e %6s %7.1f\n", r.id.c_str(), r.name.c_str(), r.expected,
                r.measured, r.error(), r.tolerance, r.passed() ? "yes" : "NO", r.wall_s);
    std::fflush(stdout);
  });
  bool all = true;
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : rows) {
    all = all && r.passed();
    j.push_back({{"case", r.id},
                 {"check", r.name},
                 {"expected", r.expected},
                 {"measured", r.measured},
                 {"error", r.error()},
                 {"tolerance", r.tolerance},
                 {"absolute", r.absolute},
                 {"unit", r.unit},
                 {"passed", r.passed()},
                 {"wall_s", r.wall_s}});
  }
  if (a.json) std::cout << nlohmann::json{{"passed", all}, {"rows", j}}.dump(2) << "\n";
  return all ? kExitOk : kExitValidationFailed;
}

const DpmCommandRegistrar kRegistrar("verify", [](CLI::App& dpm) {
  auto a = std::make_shared<DpmVerifyArgs>();
  auto* cmd = dpm.add_subcommand("verify", "Run the DPM verification cases and print expected vs measured");
  Binder bind(cmd, "sim::dpm::VerificationOptions");
  bind.flag("--quick", a->options.quick, "quick",
            "The cheaper half (no u_mf ramp, two terminal-velocity pressures, 0.15 s fluidised mean)");
  bind.value("--threads", a->options.threads, "threads", "Threads of the coupled cases (results do not depend on it)");
  cmd->add_flag("--json", a->json, "Print JSON: passed, rows (case, check, expected, measured, error, tolerance, "
                                   "absolute, unit, passed, wall_s)");
  return [a] { return run_verify(*a); };
});

}  // namespace
}  // namespace ect::cli
