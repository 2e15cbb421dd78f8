#pragma once
// The simulation-file side of `ect analyze` (cli/analyze_simulation.cpp): the subcommands
// bubbles, pressure, granular and mixing, the porosity PDF of simulation files for
// `ect analyze pdf`, and the file-kind checks that keep tomogram and simulation analyses
// apart.
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace ect::cli {

// Adds the simulation subcommands to `analyze`; the returned function runs the one that
// was parsed (its exit code) or returns nullopt when none was.
std::function<std::optional<int>()> add_simulation_analyses(CLI::App* analyze);

// For a tomogram analysis `command` ("pdf", "radial", ...) of `files`: true when every file
// is a simulation file and the command is "pdf" or "all" (the caller then runs
// analyze_simulation_pdf or analyze_simulation_all); false when every file is a tomogram. Anything else throws
// OptionError with one line naming the file and the subcommands that take it.
bool simulation_inputs(const std::string& command, const std::vector<std::string>& files);

// `ect analyze pdf` on simulation files: the bed-cell PDF of comparison/simulation_pdf.hpp
// (bin_width, window "begin:end"), analysis.json and one CSV per run in out_dir.
int analyze_simulation_pdf(const std::vector<std::string>& files, const std::vector<std::string>& labels,
                           const std::string& window, double bin_width, const std::string& out_dir, bool json);

// `ect analyze all` on simulation files: each run's four analyses in out_dir/<label>/ and
// the series against pressure in out_dir/series/, analysis.json in out_dir.
int analyze_simulation_all(const std::vector<std::string>& files, const std::vector<std::string>& labels,
                           const std::string& window, const std::string& out_dir, bool json);

}  // namespace ect::cli
