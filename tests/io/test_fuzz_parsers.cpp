// Bounded, seeded mutation fuzzing of the text parsers (issue 15): the CSV importer, the
// sensor TOML and the DPM and TFM scene TOML. (HDF5 files: the mutation corpus of
// test_damaged_files.cpp.) Each test mutates one valid input a fixed number of times with
// a fixed seed (deterministic): byte flips, inserted and deleted bytes, duplicated and
// deleted lines, numbers replaced by edge values (nan, inf, -1, 0, 1e308, 4294967308, ...),
// truncation. Every mutated input must parse (then its canonical text parses again to the
// same text, for the scenes) or throw ect::Error; any other exception fails the test, and
// a crash ends it. ECT_FUZZ_MUTATIONS=N runs N mutations per parser instead of 300; the
// sanitizer build (scripts/test.sh, docs/reliability.md) runs these tests under ASan + UBSan.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "ect/core/error.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/io/importer.hpp"
#include "ect/sim/dpm/scene.hpp"
#include "ect/sim/tfm/scene.hpp"
#include "io_test_util.hpp"
#include "support/support.hpp"

using namespace ect;
using namespace ect::io::test;

namespace {

int mutations() {
  const char* n = std::getenv("ECT_FUZZ_MUTATIONS");
  return n ? std::max(1, std::atoi(n)) : 300;
}

// The input with C-style escapes, for the failure message.
std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s.substr(0, 2000)) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}
  std::string operator()(std::string s) {
    const int steps = 1 + static_cast<int>(pick(3));  // 1..3 changes
    for (int k = 0; k < steps && !s.empty(); ++k) s = once(std::move(s));
    return s;
  }

 private:
  std::size_t pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  std::string once(std::string s) {
    static const std::vector<std::string> kValues = {"nan", "inf", "-inf", "-1", "0", "1e308", "-1e308", "1e-320",
                                                     "4294967308", "-2147483649", "9223372036854775808", "",
                                                     "\"", "[", "]", "=", ",", "\n", "#", "\x1b[2J", "0x10", "1_0"};
    const std::size_t at = pick(s.size());
    switch (pick(8)) {
      case 0:  // flip one byte
        s[at] = static_cast<char>(pick(256));
        break;
      case 1:  // insert random bytes
        s.insert(at, std::string(1 + pick(4), static_cast<char>(pick(256))));
        break;
      case 2:  // delete a range
        s.erase(at, 1 + pick(16));
        break;
      case 3: {  // duplicate or delete a line
        const std::size_t b = s.rfind('\n', at), e = s.find('\n', at);
        const std::size_t lb = b == std::string::npos ? 0 : b + 1, le = e == std::string::npos ? s.size() : e + 1;
        if (pick(2))
          s.insert(lb, s.substr(lb, le - lb));
        else
          s.erase(lb, le - lb);
        break;
      }
      case 4:
      case 5: {  // a number (or a token) replaced by an edge value
        std::size_t b = at;
        while (b > 0 && std::string("0123456789.eE+-").find(s[b - 1]) != std::string::npos) --b;
        std::size_t e = at;
        while (e < s.size() && std::string("0123456789.eE+-").find(s[e]) != std::string::npos) ++e;
        s.replace(b, std::max<std::size_t>(e - b, 1), kValues[pick(kValues.size())]);
        break;
      }
      case 6:  // truncate
        s.resize(at);
        break;
      default:  // swap two bytes
        std::swap(s[at], s[pick(s.size())]);
        break;
    }
    return s;
  }
  std::mt19937_64 rng_;
};

// Runs `parse` on `mutations()` mutants of `valid`; counts outcomes, fails on anything but
// success or ect::Error.
template <class Parse>
void fuzz(const std::string& valid, std::uint64_t seed, Parse parse, long* accepted_out = nullptr) {
  ASSERT_NO_THROW(parse(valid)) << "the unmutated input must parse";
  Mutator mutate(seed);
  long accepted = 0, refused = 0;
  for (int i = 0; i < mutations(); ++i) {
    const std::string input = mutate(valid);
    try {
      parse(input);
      ++accepted;
    } catch (const Error& e) {
      ++refused;
      const std::string msg = e.what();
      EXPECT_FALSE(msg.empty()) << "mutation " << i << ": empty message";
    } catch (const std::exception& e) {
      ADD_FAILURE() << "mutation " << i << ": " << typeid(e).name() << " (not an ect::Error): " << e.what()
                    << "\ninput: " << printable(input);
    }
  }
  EXPECT_EQ(accepted + refused, mutations());
  EXPECT_GT(refused, 0) << "no mutation was refused: the mutations do not reach the parser";
  if (accepted_out) *accepted_out = accepted;
}

}  // namespace

TEST(BadInputFuzz, CsvImporterRefusesOrReadsEveryMutation) {
  ScratchDir dir;
  const auto& sensor = thesis_sensor();
  std::string csv = "time";
  for (const auto& [a, b] : sensor.pairs()) csv += ",c" + std::to_string(a + 1) + "_" + std::to_string(b + 1);
  csv += "\n";
  std::mt19937 rng(5);
  for (int f = 0; f < 6; ++f) {
    csv += std::to_string(0.01 * f);
    for (int m = 0; m < sensor.pair_count(); ++m) csv += "," + std::to_string(100.0 + (rng() % 1000) / 10.0);
    csv += "\n";
  }
  const std::string path = dir.path("p1.csv");
  long accepted = 0;
  fuzz(
      csv, 20260101,
      [&](const std::string& text) {
        write_text(path, text);
        io::ImportOptions o;
        o.unit = io::CapacitanceUnit::kFemtofarad;
        o.segments = {{data::kSegmentAnalysis, 1, 4}};
        try {
          (void)io::import_recording({path}, {"P1"}, sensor, o);
        } catch (const Error& e) {
          // Quoted file content never carries raw control characters (terminal escapes).
          for (unsigned char c : std::string(e.what())) ASSERT_FALSE(c < 0x20 || c == 0x7f) << e.what();
          throw;
        }
      },
      &accepted);
  EXPECT_GT(accepted, 0);
}

TEST(BadInputFuzz, SensorTomlRefusesOrReadsEveryMutation) {
  const std::string text = ect::test::read_text(ect::test::sensor_path("pvc300-12e.toml"));
  fuzz(text, 20260102, [](const std::string& t) { (void)geometry::parse_sensor(t, "<fuzz>"); });
  const std::string guarded = ect::test::read_text(ect::test::sensor_path("lab100-8e-guarded.toml"));
  fuzz(guarded, 20260103, [](const std::string& t) { (void)geometry::parse_sensor(t, "<fuzz>"); });
}

TEST(BadInputFuzz, SceneTomlRefusesOrReadsEveryMutation) {
  namespace dpm = sim::dpm;
  const std::string d = dpm::scene_to_toml(dpm::preset_scene(dpm::ScenePreset::kCi, 1.0));
  fuzz(d, 20260104, [](const std::string& t) {
    const auto scene = dpm::scene_from_toml(t, "<fuzz>");
    const std::string canonical = dpm::scene_to_toml(scene);
    if (dpm::scene_to_toml(dpm::scene_from_toml(canonical, "<canonical>")) != canonical)
      throw std::logic_error("DPM scene: canonical text does not read back to itself");
  });
  sim::tfm::TfmSceneOptions to;
  to.preset = sim::tfm::TfmPreset::kCi;
  const std::string t = sim::tfm::tfm_scene_to_toml(sim::tfm::make_tfm_scene(to));
  fuzz(t, 20260105, [](const std::string& text) {
    const auto scene = sim::tfm::tfm_scene_from_toml(text, "<fuzz>");
    const std::string canonical = sim::tfm::tfm_scene_to_toml(scene);
    if (sim::tfm::tfm_scene_to_toml(sim::tfm::tfm_scene_from_toml(canonical, "<canonical>")) != canonical)
      throw std::logic_error("TFM scene: canonical text does not read back to itself");
  });
}
