#include "ect/io/temporaries.hpp"

#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <string>

namespace ect::io {
namespace fs = std::filesystem;

std::optional<long> temporary_pid(const std::string& name) {
  for (const std::string marker : {".tmp-", ".synth-"}) {
    for (std::size_t at = name.find(marker); at != std::string::npos; at = name.find(marker, at + 1)) {
      std::size_t i = at + marker.size(), j = i;
      while (j < name.size() && j - i < 10 && name[j] >= '0' && name[j] <= '9') ++j;
      if (j == i || (j < name.size() && name[j] != '-' && name[j] != '.')) continue;
      return std::stol(name.substr(i, j - i));
    }
  }
  return std::nullopt;
}

bool process_running(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;
}

namespace {
std::uintmax_t size_of(const fs::path& p, bool folder) {
  std::error_code ec;
  if (!folder) {
    const auto n = fs::file_size(p, ec);
    return ec ? 0 : n;
  }
  std::uintmax_t total = 0;
  for (fs::recursive_directory_iterator it(p, fs::directory_options::skip_permission_denied, ec), end;
       !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec)) total += size_of(it->path(), false);
  return total;
}
}  // namespace

std::vector<StaleTemporary> find_stale_temporaries(const fs::path& dir) {
  std::vector<StaleTemporary> out;
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const auto pid = temporary_pid(it->path().filename().string());
    if (!pid) continue;
    const bool folder = it->is_directory(ec);
    if (folder) it.disable_recursion_pending();
    if (process_running(*pid)) continue;
    out.push_back({it->path(), *pid, size_of(it->path(), folder), folder});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.path < b.path; });
  return out;
}

int remove_temporaries_of(const fs::path& dir, long pid, bool recursive) {
  int removed = 0;
  try {
    std::error_code ec;
    std::vector<fs::path> mine;
    const fs::path d = dir.empty() ? fs::path(".") : dir;
    if (recursive) {
      for (fs::recursive_directory_iterator it(d, fs::directory_options::skip_permission_denied, ec), end;
           !ec && it != end; it.increment(ec))
        if (temporary_pid(it->path().filename().string()) == pid) {
          mine.push_back(it->path());
          if (it->is_directory(ec)) it.disable_recursion_pending();
        }
    } else {
      for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec))
        if (temporary_pid(it->path().filename().string()) == pid) mine.push_back(it->path());
    }
    for (const auto& p : mine)
      if (fs::remove_all(p, ec) > 0 && !ec) ++removed;
  } catch (...) {
  }
  return removed;
}

}  // namespace ect::io
