// The run environment quoted in the report: CPU, vector extensions, compiler, date.
#include <ctime>
#include <fstream>
#include <string>
#include <thread>

#include "ect/version.hpp"
#include "study_internal.hpp"

namespace ect::studies::internal {
namespace {

// First value of a "key : value" line of /proc/cpuinfo ("" if absent).
std::string cpuinfo_value(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const auto pos = line.find(':');
      if (pos == std::string::npos) continue;
      const auto start = line.find_first_not_of(" \t", pos + 1);
      return start == std::string::npos ? "" : line.substr(start);
    }
  return "";
}

std::string simd_flags() {
  // Appends rather than operator+ on temporaries (a -Wrestrict false positive of GCC 12).
  std::string flags = " ";
  flags += cpuinfo_value("flags");
  flags += ' ';
  std::string out;
  for (const char* f : {"sse4_2", "avx", "avx2", "fma", "avx512f"}) {
    std::string word = " ";
    word += f;
    word += ' ';
    if (flags.find(word) == std::string::npos) continue;
    if (!out.empty()) out += ' ';
    out += f;
  }
  return out.empty() ? "unknown" : out;
}

std::string compiler_description() {
  std::string s;
#if defined(__clang__)
  s = "clang " __clang_version__;
#elif defined(__GNUC__)
  s = "gcc " __VERSION__;
#else
  s = "unknown compiler";
#endif
#if defined(__AVX512F__)
  s += ", build targets AVX-512";
#elif defined(__AVX2__)
  s += ", build targets AVX2";
#elif defined(__AVX__)
  s += ", build targets AVX";
#else
  s += ", build targets SSE2 only (no -march)";
#endif
#if defined(NDEBUG)
  s += ", NDEBUG";
#endif
  return s;
}

}  // namespace

StudyEnvironment collect_environment() {
  StudyEnvironment e;
  e.cpu_model = cpuinfo_value("model name");
  if (e.cpu_model.empty()) e.cpu_model = "unknown";
  e.simd_flags = simd_flags();
  e.compiler = compiler_description();
  e.hardware_threads = static_cast<int>(std::thread::hardware_concurrency());
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  e.date_utc = buf;
  e.toolkit_version = kVersion;
  return e;
}

}  // namespace ect::studies::internal
