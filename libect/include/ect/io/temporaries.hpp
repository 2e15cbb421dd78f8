#pragma once
// Temporaries of libect's writers, and how to find the ones a killed process left.
//
// Every output is written under a temporary name and renamed when complete
// (data-schema/README.md). The names carry the writer's process id:
//   "<name>.tmp-<pid>", "<name>.tmp-<pid>-<n>"   HDF5 files, tomograms, text files, figures,
//                                                the staging folder of `ect analyze`
//   ".tmp-<pid>-<name>"                          the files of `ect compare`
//   ".<name>.synth-<pid>..."                     the output set of `ect synth`
// A process ended by SIGINT/SIGTERM removes its own (cli/command.hpp); one ended by
// SIGKILL (or a crash) cannot. Its temporaries are then "stale": their process id is no
// longer running. `ect check --stale-temporaries DIR [--remove]` lists or removes them.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace ect::io {

// The process id in a temporary's file name, or nullopt if `file_name` is not one
// (the patterns above: ".tmp-<digits>" or ".synth-<digits>", followed by '-', '.' or the end).
std::optional<long> temporary_pid(const std::string& file_name);

// True if a process with this id runs (kill(pid, 0) does not fail with ESRCH).
bool process_running(long pid);

struct StaleTemporary {
  std::filesystem::path path;
  long pid = 0;
  std::uintmax_t bytes = 0;  // file size, or the total of a folder's files
  bool folder = false;
};

// Temporaries below `dir` (recursively; a temporary folder is reported, not entered) whose
// process is not running, sorted by path. Unreadable subfolders are skipped.
std::vector<StaleTemporary> find_stale_temporaries(const std::filesystem::path& dir);

// Removes the temporaries of process `pid` in `dir` (files and folders; in its subfolders
// too if `recursive`). For the interrupt handler of the CLI: returns the count removed,
// never throws.
int remove_temporaries_of(const std::filesystem::path& dir, long pid, bool recursive = false);

}  // namespace ect::io
