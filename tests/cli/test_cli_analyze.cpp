// `ect analyze` by running the real binary: each subcommand's JSON equals the
// library call with the same options (CLI = library), --help lists only the
// subcommand's own options with the library defaults, bad values leave no
// output folder, and `all` writes the documented files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "../analysis/twin_plane.hpp"
#include "ect/analysis/analyze.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/plot/heatmap.hpp"
#include "ect/io/tomogram_file.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
namespace ea = ect::analysis;
using nlohmann::json;

namespace {

const std::string kEct = ect::test::ect_program();
const std::string kSensor = ect::test::sensor_path("pvc300-12e.toml");

using Result = ect::test::CommandResult;
using ect::test::read_text;
std::string slurp(const fs::path& p) { return read_text(p); }

// Shared by the tests of this process (tomograms, outputs); removed when the process exits,
// whichever tests ran (tests/cli/test_cli_leftovers.cpp checks it).
fs::path scratch() {
  struct RemovedAtExit {
    fs::path dir;
    ~RemovedAtExit() {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
  };
  static const RemovedAtExit scratch{[] {
    fs::path d = fs::temp_directory_path() / ("ect-cli-analyze-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }()};
  return scratch.dir;
}

Result run(const std::string& args) { return ect::test::run_ect(args); }

// Two small twin-plane tomograms (10 s and 8 s at 100 Hz) at 1 and 20 bar.
const std::vector<std::string>& tomograms() {
  static const std::vector<std::string> files = [] {
    std::vector<std::string> f = {(scratch() / "low.h5").string(), (scratch() / "high.h5").string()};
    auto a = ect::test::twin_plane_tomogram(1000, 21);
    auto b = ect::test::twin_plane_tomogram(800, 22, 3.6);
    b.pressure_pa = 20e5;
    ect::io::write_tomogram(f[0], a);
    ect::io::write_tomogram(f[1], b);
    return f;
  }();
  return files;
}

std::string inputs() { return tomograms()[0] + " " + tomograms()[1]; }

json library_json(ea::AnalysisKind kind, const ea::AnalyzeOptions& o, const ect::geometry::Sensor* sensor = nullptr) {
  const auto report = ea::analyse(
      kind, o, tomograms(), [](const ea::RunSpec& s) { return ect::io::read_tomogram(s.file); }, sensor);
  return json::parse(ea::to_json(report).dump());
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

struct Case {
  ea::AnalysisKind kind;
  std::string args;                          // non-default options on the command line...
  std::function<void(ea::AnalyzeOptions&)> set;  // ...and the same in the library
};

}  // namespace

TEST(CliAnalyze, EachSubcommandsJsonEqualsTheLibraryCall) {
  using K = ea::AnalysisKind;
  const std::vector<Case> cases = {
      {K::kPdf, "--bin-width 0.02 --plane P2", [](auto& o) { o.bin_width = 0.02, o.planes = {"P2"}; }},
      {K::kRadial, "--rings 7 --window 1:7", [](auto& o) { o.rings = 7, o.window = "1:7"; }},
      {K::kFluctuation, "--label a --label b --pressure-bar 2,3",
       [](auto& o) { o.labels = {"a", "b"}, o.pressures_bar = {2, 3}; }},
      {K::kVelocity, "--plane-spacing-m 0.05 --max-lag 30 --peak-fit gaussian --sliding-s 4 --region ring --rings 5",
       [](auto& o) {
         o.plane_spacing_m = 0.05, o.max_lag = 30, o.peak_fit = ea::PeakFit::kGaussian, o.sliding_s = 4;
         o.region = ea::CcfRegion::kRing, o.rings = 5;
       }},
      {K::kSpectrum, "--segment-length 128 --quantity porosity",
       [](auto& o) { o.segment_length = 128, o.quantity = ea::Quantity::kPorosity; }},
      {K::kAll, "--plane-spacing-m 0.05 --window 0.5: --frame-s 2 --slice-s 3 --non-finite error",
       [](auto& o) {
         o.plane_spacing_m = 0.05, o.window = "0.5:", o.frame_s = 2.0, o.slice_s = 3.0;
         o.non_finite = ea::NonFinitePolicy::kError;
       }},
  };
  for (const auto& c : cases) {
    const std::string name = ea::to_string(c.kind);
    const fs::path out = scratch() / ("out-" + name);
    const auto r = run("analyze " + name + " " + inputs() + " " + c.args + " --json -o " + out.string());
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    json file = json::parse(slurp(out / "analysis.json"));
    json printed = json::parse(r.out);
    EXPECT_EQ(printed["ok"], true) << name;  // the CLI's status on stdout (docs/cli.md), not in the file
    printed.erase("ok");
    EXPECT_EQ(printed, file) << name;
    ASSERT_TRUE(file.contains("files"));
    for (const auto& f : file["files"]) EXPECT_TRUE(fs::exists(f.get<std::string>())) << f;
    file.erase("files");
    ea::AnalyzeOptions o;
    c.set(o);
    EXPECT_EQ(file, library_json(c.kind, o)) << name;
  }
}

TEST(CliAnalyze, HelpOfEachSubcommandListsOnlyItsOwnOptions) {
  const std::vector<std::string> common = {"--output-dir", "--plane", "--window", "--label", "--pressure-bar",
                                           "--non-finite", "--width-cm", "--height-cm", "--dpi", "--json"};
  const std::vector<std::string> pdf = {"--bin-width", "--log-pdf"};
  const std::vector<std::string> radial = {"--rings"};
  const std::vector<std::string> velocity = {"--rings", "--max-lag", "--peak-fit", "--peak-on", "--min-strength",
                                             "--min-coefficient", "--sliding-s", "--sliding-step-s", "--region",
                                             "--lower-plane", "--upper-plane", "--sensor", "--plane-spacing-m",
                                             "--colour-map"};  // the velocity-per-pixel map
  const std::vector<std::string> spectrum = {"--segment-length", "--quantity"};
  const std::vector<std::string> pictures = {"--frame-s", "--slice-s"};
  std::vector<std::string> every;
  for (const auto* g : {&pdf, &radial, &velocity, &spectrum, &pictures}) every.insert(every.end(), g->begin(), g->end());
  auto own = [&](const std::string& kind) {
    std::vector<std::string> v = common;
    auto add = [&](const std::vector<std::string>& g) { v.insert(v.end(), g.begin(), g.end()); };
    if (kind == "pdf" || kind == "all") add(pdf);
    if (kind == "radial" || kind == "all") add(radial);
    if (kind == "velocity" || kind == "all") add(velocity);
    if (kind == "spectrum" || kind == "all") add(spectrum);
    if (kind == "all") add(pictures);
    return v;
  };
  for (const std::string kind : {"pdf", "radial", "fluctuation", "velocity", "spectrum", "all"}) {
    const auto r = run("analyze " + kind + " --help");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto mine = own(kind);
    for (const auto& o : every) {
      const bool listed = r.out.find("\n  " + o + " ") != std::string::npos;  // at the start of a line
      const bool expected = std::find(mine.begin(), mine.end(), o) != mine.end();
      EXPECT_EQ(listed, expected) << kind << " " << o << "\n" << r.out;
    }
    for (const auto& o : common) EXPECT_NE(r.out.find(o), std::string::npos) << kind << " " << o;
  }
  // Library defaults, including enum names.
  const ea::AnalyzeOptions d;
  const auto all = run("analyze all --help").out;
  // Each shown with its check: the bound or the list of names (cli/options.hpp).
  auto choices = [](const auto& table) {
    std::string out;
    for (const auto& [e, name] : table) out += (out.empty() ? "" : "|") + std::string(name);
    return "TEXT:{" + out + "}";
  };
  for (const std::string s : {std::string("--bin-width FLOAT:> 0=0.01"), std::string("--rings INT:>= 1=14"),
                              std::string("--max-lag INT:>= 1 frames=50"),
                              "--peak-fit " + choices(ea::kPeakFitNames) + "=parabolic",
                              "--peak-on " + choices(ea::kCcfKindNames) + "=normalised",
                              "--region " + choices(ea::kCcfRegionNames) + "=plane",
                              std::string("--segment-length INT:>= 8 frames=512"),
                              "--quantity " + choices(ea::kQuantityNames) + "=permittivity",
                              "--non-finite " + choices(ea::kNonFinitePolicyNames) + "=skip",
                              std::string("--slice-s FLOAT=10"), std::string("--width-cm FLOAT=8.5"),
                              std::string("--height-cm FLOAT=6.5"), std::string("--dpi FLOAT=300"),
                              "--colour-map " + choices(ect::plot::kColourMapNames) + "=grey",
                              std::string("--min-coefficient FLOAT=0.1")})
    EXPECT_NE(all.find(s), std::string::npos) << s << "\n" << all;
  EXPECT_EQ(ea::to_string(d.peak_fit), "parabolic");
  EXPECT_EQ(d.bin_width, 0.01);
}

TEST(BadInputCliAnalyze, BadValuesLeaveNoOutputFolder) {
  const fs::path out = scratch() / "bad";
  const std::string o = " -o " + out.string();
  // Checked by the library: exit 1, one line naming the field.
  const std::vector<std::pair<std::string, std::string>> library_checks = {
      {"all " + inputs() + " --slice-s 0", "slice_s = 0"},
      {"all " + inputs() + " --window 30-90", "window = '30-90'"},
      {"all " + inputs() + " --window 30:90", "contains no frame"},
      {"all " + inputs() + " --frame-s 99", "frame_s = 99"},
      {"all " + inputs() + " --width-cm 1", "width [cm] = 1 violates in [2, 100] cm"},
      {"all " + inputs() + " --dpi 10", "dpi = 10 violates in [72, 1200]"},
      {"fluctuation " + inputs() + " --label one", "labels count = 1"},
      {"velocity " + inputs(), "plane spacing"},
      {"velocity " + inputs() + " --plane-spacing-m 0.05 --sliding-s 0.5", "sliding_length = 50"},
      {"velocity " + inputs() + " --plane-spacing-m 0.05 --lower-plane P2 --upper-plane P2", "upper_plane = P2"},
  };
  for (const auto& [args, text] : library_checks) {
    const auto r = run("analyze " + args + o);
    EXPECT_EQ(r.code, 1) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(text), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // Parse errors: usage error, exit 2. An option of another subcommand is not one of
  // this one's, a number option needs a number.
  const std::vector<std::pair<std::string, std::string>> usage = {
      {"all " + inputs() + " --frame-s soon", "--frame-s"},
      // Bounds and enum names are checked while parsing (cli/options.hpp), in the option's
      // own name: the message names the option, the value and the bound or the allowed names.
      {"pdf " + inputs() + " --bin-width 0", "--bin-width 0 must be > 0"},
      {"radial " + inputs() + " --rings 0", "--rings 0 must be >= 1"},
      {"spectrum " + inputs() + " --segment-length 4", "--segment-length 4 must be >= 8 frames"},
      {"velocity " + inputs() + " --peak-fit cubic", "--peak-fit 'cubic' is not one of parabolic|gaussian"},
      {"velocity " + inputs() + " --peak-fit 0", "--peak-fit '0' is not one of"},
      {"velocity " + inputs() + " --region ring2", "--region 'ring2' is not one of plane|ring|pixel"},
      {"spectrum " + inputs() + " --quantity density", "--quantity 'density'"},
      {"pdf " + inputs() + " --non-finite ignore", "--non-finite 'ignore'"},
      {"pdf " + inputs() + " --max-lag 3", ""},
      {"fluctuation " + inputs() + " --bin-width 0.02", ""},
      {"spectrum " + inputs() + " --frame-s 1", ""},
  };
  for (const auto& [args, text] : usage) {
    const auto r = run("analyze " + args + o);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(text), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

TEST(CliAnalyze, AllWritesTheDocumentedFiles) {
  const fs::path out = scratch() / "all";
  const auto r = run("analyze all " + inputs() + " --sensor " + kSensor + " --sliding-s 4 -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(out / "analysis.json"));
  const auto& files = j.at("files");
  EXPECT_NE(r.out.find("wrote " + std::to_string(files.size() + 1) + " files to " + out.string()), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("low (1 bar)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  velocity P1->P2: "), std::string::npos) << r.out;
  std::set<std::string> listed;
  for (const auto& f : files) listed.insert(fs::relative(f.get<std::string>(), out).string());
  for (const std::string run : {"low", "high"}) {
    for (const std::string stem : {"pdf", "radial", "spectrum", "ccf", "ccf_raw", "velocity_sliding", "frame_P1",
                                   "frame_P2", "slice_P1", "slice_P2"})
      for (const std::string ext : {".png", ".svg", ".csv"}) EXPECT_EQ(listed.count(run + "/" + stem + ext), 1u) << run << "/" << stem << ext;
    EXPECT_EQ(listed.count(run + "/fluctuation.csv"), 1u);
  }
  for (const std::string stem : {"pdf_P1", "pdf_P2", "radial_P1", "radial_P2", "fluctuation_P1", "fluctuation_P2",
                                 "gas_fraction_P1", "gas_fraction_P2", "velocity_P1", "strength_P1"})
    EXPECT_EQ(listed.count("series/" + stem + ".png"), 1u) << stem;
  EXPECT_EQ(listed.count("series/table_P1.csv"), 1u);
  EXPECT_EQ(listed.count("series/table_P2.csv"), 1u);
  EXPECT_EQ(listed.size(), 2u * (10 * 3 + 1) + 10 * 3 + 2);
  std::size_t on_disk = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) on_disk += e.is_regular_file();
  EXPECT_EQ(on_disk, listed.size() + 1);  // + analysis.json
  // With --sensor the picture axes are in metres and the plane spacing comes from the sensor.
  const auto sensor = ect::geometry::load_sensor(kSensor);
  const std::string frame_csv = slurp(out / "low" / "frame_P1.csv");
  const std::size_t comma = frame_csv.find(',');
  ASSERT_EQ(frame_csv.substr(0, comma), "y [m] \\ x [m]");
  const double x0 = std::stod(frame_csv.substr(comma + 1, frame_csv.find(',', comma + 1) - comma - 1));
  const double radius = sensor.pipe_inner_radius_m;
  EXPECT_NEAR(x0, -radius + radius / 32, 1e-6);
  const auto& v = j["runs"][0]["velocity"];
  EXPECT_NEAR(v.at("plane_spacing_m").get<double>(), 0.05, 1e-12);
  ea::AnalyzeOptions lo;
  lo.sliding_s = 4;
  json lib = library_json(ea::AnalysisKind::kAll, lo, &sensor);
  json file = j;
  file.erase("files");
  EXPECT_EQ(file, lib);
}
