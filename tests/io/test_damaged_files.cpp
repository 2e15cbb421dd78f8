// Damaged files: a changed byte anywhere in a libect file gives "file X is damaged"
// (ect::io::DamagedFileError), never a crash, a hang or a silently different result.
//
// The corpus: fresh small files of every kind, each mutated in a deterministic set of
// ways (byte changes at pseudo-random offsets, zeroed blocks, truncations). Every mutated
// file is read in a process of its own (ect_damage_probe, tests/io/probe/), with a time
// limit, and also checked with io::check_file. To keep the corpus on disk (for `ect check`
// by hand or another reader), or to run a larger one:
//   ECT_DAMAGE_CORPUS_DIR=/tmp/corpus ECT_DAMAGE_MUTATIONS=2000 \
//     build/tests/test_io --gtest_filter='BadInputDamagedFile.*'
// (docs/reliability.md).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "ect/io/calibration_file.hpp"
#include "ect/io/check.hpp"
#include "ect/io/recording_file.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/io/tomogram_file.hpp"
#include "io_test_util.hpp"

extern char** environ;

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

enum class Outcome { kRead, kDamaged, kDataError, kOther, kCrash, kHang, kUsage };

struct ProbeResult {
  Outcome outcome = Outcome::kUsage;
  std::string line;  // the probe's output (or what happened to it)
};

// Runs ect_damage_probe KIND FILE with a time limit; a hang is killed.
ProbeResult probe(const std::string& kind, const std::string& file, double timeout_s = 20.0) {
  const std::string exe = std::string(ECT_BINARY_DIR) + "/tests/ect_damage_probe";
  int fds[2];
  if (pipe(fds) != 0) return {Outcome::kUsage, "pipe failed"};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<std::string> args = {exe, kind, file};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return {Outcome::kUsage, "cannot start " + exe + ": " + std::strerror(rc)};
  }
  int status = 0;
  const auto start = std::chrono::steady_clock::now();
  bool hung = false;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > timeout_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      hung = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  while (!out.empty() && out.back() == '\n') out.pop_back();
  if (hung) return {Outcome::kHang, "no answer within " + std::to_string(timeout_s) + " s"};
  if (WIFSIGNALED(status)) return {Outcome::kCrash, "killed by signal " + std::to_string(WTERMSIG(status))};
  switch (WEXITSTATUS(status)) {
    case 0: return {Outcome::kRead, out};
    case 10: return {Outcome::kDamaged, out};
    case 11: return {Outcome::kDataError, out};
    case 12: return {Outcome::kOther, out};
    default: return {Outcome::kUsage, "exit " + std::to_string(WEXITSTATUS(status)) + ": " + out};
  }
}

struct Mutation {
  std::string name;
  std::string bytes;
};

// Deterministic mutations of `original`: `count` single-byte changes at pseudo-random
// offsets (xor with 1..255), a tenth as many zeroed 16-byte blocks, and truncations.
std::vector<Mutation> mutations(const std::string& original, int count, std::uint64_t seed) {
  std::vector<Mutation> out;
  std::uint64_t x = seed;
  auto next = [&] {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    return x >> 33;
  };
  const std::size_t size = original.size();
  for (int i = 0; i < count; ++i) {
    const std::size_t pos = next() % size;
    const unsigned char flip = static_cast<unsigned char>(1 + next() % 255);
    Mutation m{"byte " + std::to_string(pos) + " ^ " + std::to_string(flip), original};
    m.bytes[pos] = static_cast<char>(static_cast<unsigned char>(m.bytes[pos]) ^ flip);
    out.push_back(std::move(m));
  }
  for (int i = 0; i < std::max(1, count / 10); ++i) {
    const std::size_t pos = next() % size;
    Mutation m{"zero 16 bytes at " + std::to_string(pos), original};
    for (std::size_t k = pos; k < std::min(size, pos + 16); ++k) m.bytes[k] = 0;
    if (m.bytes != original) out.push_back(std::move(m));
  }
  for (std::size_t cut : {size / 8, size / 4, size / 2, 3 * size / 4, size - 1})
    out.push_back({"truncated to " + std::to_string(cut) + " bytes", original.substr(0, cut)});
  return out;
}

int mutation_count() {
  const char* env = std::getenv("ECT_DAMAGE_MUTATIONS");
  return env ? std::max(1, std::atoi(env)) : 100;
}

// Small files: metadata is a large part of them.
geometry::Sensor small_sensor() {
  geometry::Sensor s = thesis_sensor();
  s.grid_size = 8;
  return s;
}

void write_fresh(const std::string& kind, const std::string& path) {
  const auto s = small_sensor();
  if (kind == "recording") write_recording(path, make_recording(s, 16, 2));
  if (kind == "calibration") write_calibration(path, make_calibration(s, 2));
  if (kind == "sensitivity") write_sensitivity(path, make_sensitivity(s));
  if (kind == "tomogram") write_tomogram(path, make_tomogram(s, 70, 1));  // two chunks of 64 frames
}

// Runs the corpus of one kind; every mutated file must be read identically or be
// reported damaged, by the reader and by io::check_file.
void run_corpus(const std::string& kind, std::uint64_t seed) {
  ScratchDir scratch;
  const char* keep = std::getenv("ECT_DAMAGE_CORPUS_DIR");
  const std::filesystem::path dir = keep ? std::filesystem::path(keep) / kind : scratch.dir();
  std::filesystem::create_directories(dir);
  const std::string fresh = (dir / ("fresh-" + kind + ".h5")).string();
  write_fresh(kind, fresh);
  const ProbeResult ref = probe(kind, fresh);
  ASSERT_EQ(ref.outcome, Outcome::kRead) << ref.line;
  const ProbeResult ref_check = probe("check", fresh);
  ASSERT_EQ(ref_check.line, "ok valid");
  const std::string original = read_bytes(fresh);
  std::map<std::string, int> tally;
  int index = 0;
  for (const auto& m : mutations(original, mutation_count(), seed)) {
    const std::string file = (dir / (kind + "-" + std::to_string(index++) + ".h5")).string();
    write_bytes(file, m.bytes);
    const ProbeResult r = probe(kind, file);
    const std::string what = kind + " " + m.name + " (" + file + "): " + r.line;
    switch (r.outcome) {
      case Outcome::kRead:
        // Bytes HDF5 never reads (free space, padding) may change; the result may not.
        EXPECT_EQ(r.line, ref.line) << "changed result accepted: " << what;
        ++tally[r.line == ref.line ? "read, unchanged" : "read, CHANGED"];
        break;
      case Outcome::kDamaged:
        EXPECT_NE(r.line.find("file " + file + " is damaged"), std::string::npos) << what;
        ++tally["damaged"];
        break;
      default:
        ADD_FAILURE() << "neither the same result nor 'damaged': " << what;
        ++tally["other"];
    }
    // The checker on every sixth file: never a crash or hang; damage reported as such.
    if (index % 6 == 0) {
      const ProbeResult c = probe("check", file);
      EXPECT_TRUE(c.outcome == Outcome::kRead || c.outcome == Outcome::kDamaged) << "check: " << what << " -> " << c.line;
      if (r.outcome == Outcome::kDamaged)
        EXPECT_TRUE(c.line == "ok damaged" || c.outcome == Outcome::kDamaged) << "check: " << what << " -> " << c.line;
      if (r.outcome == Outcome::kRead && c.outcome == Outcome::kRead)
        EXPECT_NE(c.line, "ok invalid") << "check: " << what;
    }
    if (!keep) std::filesystem::remove(file);
  }
  std::string summary;
  for (const auto& [k, n] : tally) summary += " " + k + ": " + std::to_string(n) + ";";
  std::cout << "[ corpus   ] " << kind << " (" << original.size() << " bytes):" << summary << "\n";
}

}  // namespace

TEST(BadInputDamagedFile, RecordingCorpusNeverCrashesHangsOrChangesTheResult) { run_corpus("recording", 1); }
TEST(BadInputDamagedFile, CalibrationCorpusNeverCrashesHangsOrChangesTheResult) { run_corpus("calibration", 2); }
TEST(BadInputDamagedFile, SensitivityCorpusNeverCrashesHangsOrChangesTheResult) { run_corpus("sensitivity", 3); }
TEST(BadInputDamagedFile, TomogramCorpusNeverCrashesHangsOrChangesTheResult) { run_corpus("tomogram", 4); }

namespace {

// Offset of the only occurrence of the 8 bytes of `v` in `bytes` (npos if not once).
std::size_t find_unique(const std::string& bytes, double v) {
  const std::string pattern(reinterpret_cast<const char*>(&v), sizeof v);
  const std::size_t first = bytes.find(pattern);
  if (first == std::string::npos || bytes.find(pattern, first + 1) != std::string::npos) return std::string::npos;
  return first;
}

// Flips the lowest mantissa bit of the one stored copy of `v` in `path`.
void flip_value(const std::string& path, double v) {
  std::string bytes = read_bytes(path);
  const std::size_t at = find_unique(bytes, v);
  ASSERT_NE(at, std::string::npos) << "value " << v << " not stored exactly once in " << path;
  bytes[at] = static_cast<char>(bytes[at] ^ 1);
  write_bytes(path, bytes);
}

template <class F>
void expect_damaged(const std::string& path, F read) {
  try {
    read();
    ADD_FAILURE() << "a damaged file was accepted: " << path;
  } catch (const DamagedFileError& e) {
    EXPECT_NE(std::string(e.what()).find("file " + path + " is damaged"), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not reported as damaged: " << e.what();
  }
  const CheckReport r = check_file(path);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.damaged);
  EXPECT_NE(to_text(r).find("DAMAGED"), std::string::npos) << to_text(r);
  EXPECT_TRUE(to_json(r).at("damaged").get<bool>());
}

}  // namespace

// The cases of issue 15: one flipped bit in a dataset's data or in a numeric attribute
// used to be accepted with a changed value (and `ect check` said "valid").
TEST(BadInputDamagedFile, FlippedBitInSensitivityDataIsDamaged) {
  ScratchDir dir;
  const std::string path = dir.path("s.h5");
  auto s = make_sensitivity(thesis_sensor());
  const geometry::PixelGrid grid(thesis_sensor());
  int p = 0;
  while (!grid.in_mask(p)) ++p;
  write_sensitivity(path, s);
  flip_value(path, s.normalised(3, p));
  expect_damaged(path, [&] { (void)read_sensitivity(path); });
}

TEST(BadInputDamagedFile, FlippedBitInFrameRateAttributeIsDamaged) {
  ScratchDir dir;
  const std::string path = dir.path("r.h5");
  auto r = make_recording(thesis_sensor(), 40, 2);
  r.frame_rate_hz = 100.123456789;  // a value stored once
  write_recording(path, r);
  flip_value(path, r.frame_rate_hz);
  expect_damaged(path, [&] { (void)read_recording(path); });
}

TEST(BadInputDamagedFile, FlippedBitInCalibrationDataOrPressureIsDamaged) {
  ScratchDir dir;
  const auto c = make_calibration(thesis_sensor(), 2);
  const std::string a = dir.path("a.h5"), b = dir.path("b.h5");
  write_calibration(a, c);
  write_calibration(b, c);
  flip_value(a, c.planes[1].c_low[7]);
  expect_damaged(a, [&] { (void)read_calibration(a); });
  flip_value(b, c.low_pressure_pa);
  expect_damaged(b, [&] { (void)read_calibration(b); });
}

TEST(BadInputDamagedFile, FlippedBitInTomogramImageIsDamaged) {
  ScratchDir dir;
  const std::string path = dir.path("t.h5");
  const auto t = make_tomogram(thesis_sensor(), 70, 1);
  TomogramWriteOptions o;
  o.compression = Compression::kNone;  // the float is stored as is
  write_tomogram(path, t, o);
  std::string bytes = read_bytes(path);
  int p = 0;
  while (!t.mask[static_cast<std::size_t>(p)]) ++p;
  const float v = t.planes[0].porosity(p, 5);
  const std::string pattern(reinterpret_cast<const char*>(&v), sizeof v);
  const std::size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  bytes[at] = static_cast<char>(bytes[at] ^ 1);
  write_bytes(path, bytes);
  expect_damaged(path, [&] { (void)read_tomogram(path); });
}

// Files written before checksums (variable-length strings, contiguous datasets,
// superblock 0): still read, and `ect check` says that damage to them can go unnoticed.
TEST(BadInputDamagedFile, LegacyFileWithoutChecksumsIsReadAndFlagged) {
  const std::string path = source_path("tests/data/legacy/recording-vlen-libect-0.1.0.h5");
  const auto r = read_recording(path);
  EXPECT_EQ(r.frame_count(), 12);
  ASSERT_EQ(r.planes.size(), 2u);
  EXPECT_EQ(r.sensor_name, "pvc300-12e");
  EXPECT_NEAR(r.planes[0].capacitance(0, 0), 1.186871e-12, 1e-24);   // first value of P1.csv [pF]
  EXPECT_NEAR(r.planes[1].capacitance(65, 11), 1.006248e-12, 1e-24);  // last value of P2.csv
  EXPECT_EQ(r.segments.size(), 2u);
  const CheckReport c = check_file(path);
  EXPECT_TRUE(c.ok);
  EXPECT_FALSE(c.damaged);
  std::string warnings;
  for (const auto& w : c.warnings) warnings += w + "\n";
  EXPECT_NE(warnings.find("no Fletcher32 checksum"), std::string::npos) << warnings;
  EXPECT_NE(warnings.find("superblock version 0"), std::string::npos) << warnings;
}

// A fresh file carries checksums everywhere: no such warning.
TEST(BadInputDamagedFile, FreshFileHasNoChecksumWarning) {
  ScratchDir dir;
  write_recording(dir.path("r.h5"), make_recording(thesis_sensor(), 40, 2));
  const CheckReport c = check_file(dir.path("r.h5"));
  EXPECT_TRUE(c.ok);
  for (const auto& w : c.warnings) {
    EXPECT_EQ(w.find("checksum"), std::string::npos) << w;
    EXPECT_EQ(w.find("superblock"), std::string::npos) << w;
  }
}

// A changed byte of the 8-byte HDF5 signature used to be reported as "cannot open as
// HDF5", as for a file of another kind (seen once in CI, where the corpus drew byte 3).
TEST(BadInputDamagedFile, ChangedSignatureByteIsDamagedForeignFileIsNot) {
  ScratchDir dir;
  const std::string path = dir.path("r.h5");
  write_recording(path, make_recording(small_sensor(), 16, 2));
  const std::string original = read_bytes(path);
  for (int pos = 0; pos < 8; ++pos) {
    std::string bytes = original;
    bytes[static_cast<std::size_t>(pos)] ^= 0x40;
    write_bytes(path, bytes);
    SCOPED_TRACE("signature byte " + std::to_string(pos));
    try {
      (void)read_recording(path);
      ADD_FAILURE() << "a changed signature was accepted";
    } catch (const DamagedFileError& e) {
      EXPECT_NE(std::string(e.what()).find("file " + path + " is damaged: the HDF5 signature"), std::string::npos)
          << e.what();
    }
    // HDF5 cannot open it: the checker throws the same error (check.hpp).
    EXPECT_THROW((void)check_file(path), DamagedFileError);
  }
  write_bytes(path, "time,c1\n0,1\n");
  try {
    (void)read_recording(path);
    ADD_FAILURE() << "a text file was read as a recording";
  } catch (const DamagedFileError& e) {
    ADD_FAILURE() << "a foreign file reported as damaged: " << e.what();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open as HDF5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      {
        try {
          (void)check_file(path);
        } catch (const DamagedFileError&) {
          ADD_FAILURE() << "the checker calls a foreign file damaged";
        }
      },
      DataError);
}
