// Simulation files (libect-simulation): round trips, streaming, atomic writing, bad input,
// and check_file on good and damaged files.
#include <gtest/gtest.h>

#include <hdf5_hl.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>

#include "ect/io/check.hpp"
#include "ect/io/formats.hpp"
#include "ect/io/simulation_file.hpp"
#include "io_test_util.hpp"

using namespace ect;
using namespace ect::io;
using namespace ect::io::test;

namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();

// A 5 x 3 x 7 grid (105 cells) whose two corner columns lie outside the domain.
SimulationHeader make_header() {
  SimulationHeader h;
  h.model = SimulationModel::kDpm;
  h.scene_text = "[bed]\nwidth_m = 0.05\nheight_m = 0.14\n# µ-scene ü\n";
  h.grid.cells = {5, 3, 7};
  h.grid.lo_m = {-0.025, 0.0, 0.0};
  h.grid.hi_m = {0.025, 0.006, 0.14};
  h.grid.mask.assign(105, 1);
  for (long iz = 0; iz < 7; ++iz) {
    h.grid.mask[static_cast<std::size_t>(h.grid.cell_index(0, 0, iz))] = 0;
    h.grid.mask[static_cast<std::size_t>(h.grid.cell_index(4, 2, iz))] = 0;
  }
  h.pressure_pa = 8.0e5;
  h.temperature_k = 293.15;
  h.gas_density_kg_m3 = 9.5837;
  h.gas_viscosity_pa_s = 1.7953e-5;
  h.superficial_velocity_m_s = 0.3123;
  h.particle_diameter_m = 1.0e-3;
  h.particle_density_kg_m3 = 925.0;
  h.particle_count = 40;
  h.frame_interval_s = 0.01;
  h.pressure_interval_s = 0.004;
  h.provenance = "io test";
  return h;
}

// Random gas fractions in (0.35, 1), exactly 1 outside the mask.
Eigen::MatrixXd random_frames(const SimulationHeader& h, long frames, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.35, 1.0);
  Eigen::MatrixXd m(h.grid.cell_count(), frames);
  for (long f = 0; f < frames; ++f)
    for (long c = 0; c < m.rows(); ++c) m(c, f) = h.grid.mask[static_cast<std::size_t>(c)] ? u(rng) : 1.0;
  return m;
}

ParticleSnapshot random_snapshot(double t, long n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ParticleSnapshot p;
  p.time_s = t;
  for (long i = 0; i < n; ++i) {
    p.id.push_back(n - 1 - i);  // reversed: ids are stored, not implied
    p.x.push_back(0.02 * u(rng));
    p.y.push_back(0.003 + 0.002 * u(rng));
    p.z.push_back(0.07 + 0.05 * u(rng));
    p.vx.push_back(0.1 * u(rng));
    p.vy.push_back(0.01 * u(rng));
    p.vz.push_back(0.3 * u(rng));
    p.diameter.push_back(1.0e-3 * (1.0 + 0.05 * u(rng)));
  }
  return p;
}

nlohmann::json make_summary() {
  return {{"speed", {{"particle_steps_per_s", 1.234e7}, {"wall_time_s", 12.5}, {"threads", 2}}},
          {"accuracy",
           {{"mass_conservation_error", 3.1e-13},
            {"max_overlap", 0.0087},
            {"simplifications", nlohmann::json::array({{{"name", "no rolling friction"}, {"effect", "bed height +0.4%"}}})}}}};
}

// A simulation in memory: `frames` field frames at 100 Hz, pressure every 4 ms and bed height
// every 10 ms over the same span, snapshots of 40, 0 and 40 particles.
SimulationFile make_simulation(long frames, long snapshot_size = 40) {
  SimulationFile s;
  s.header = make_header();
  s.frame_time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) * 0.01).array() + 0.123;
  s.porosity = random_frames(s.header, frames, 7);
  const long samples = std::max(1L, frames * 10 / 4);
  s.pressure_time_s = Eigen::VectorXd::LinSpaced(samples, 0.0, (samples - 1) * 0.004);
  s.p_bottom_pa = Eigen::VectorXd::LinSpaced(samples, 8.01234e5, 8.0345e5);
  s.p_top_pa = Eigen::VectorXd::Constant(samples, 8.0e5) + Eigen::VectorXd::LinSpaced(samples, 0.0, 1.7);
  s.bed_height_time_s = s.frame_time_s;
  s.bed_height_m = Eigen::VectorXd::LinSpaced(frames, 0.0712, 0.0801);
  s.snapshots = {random_snapshot(0.04, snapshot_size, 1), random_snapshot(0.08, 0, 2),
                 random_snapshot(0.12, snapshot_size, 3)};
  s.summary = make_summary();
  return s;
}

// Streams `s` through a SimulationWriter: frames, pressures, heights and snapshots interleaved
// in time as a run would.
void stream(const std::string& path, const SimulationFile& s, const SimulationWriteOptions& o = {}) {
  SimulationWriter w(path, s.header, o);
  Eigen::Index ip = 0, ih = 0;
  std::size_t is = 0;
  for (long f = 0; f < s.frame_count(); ++f) {
    const double t = s.frame_time_s[f];
    for (; ip < s.pressure_time_s.size() && s.pressure_time_s[ip] <= t; ++ip)
      w.append_pressure(s.pressure_time_s[ip], s.p_bottom_pa[ip], s.p_top_pa[ip]);
    for (; ih < s.bed_height_time_s.size() && s.bed_height_time_s[ih] <= t; ++ih)
      w.append_bed_height(s.bed_height_time_s[ih], s.bed_height_m[ih]);
    for (; is < s.snapshots.size() && s.snapshots[is].time_s <= t; ++is) {
      const auto& p = s.snapshots[is];
      w.append_particle_snapshot(p.time_s, p.x, p.y, p.z, p.vx, p.vy, p.vz, p.diameter, p.id);
    }
    w.append_porosity_frame(t, std::span<const double>(s.porosity.col(f).data(), s.porosity.rows()));
  }
  for (; ip < s.pressure_time_s.size(); ++ip) w.append_pressure(s.pressure_time_s[ip], s.p_bottom_pa[ip], s.p_top_pa[ip]);
  for (; ih < s.bed_height_time_s.size(); ++ih) w.append_bed_height(s.bed_height_time_s[ih], s.bed_height_m[ih]);
  for (; is < s.snapshots.size(); ++is) {
    const auto& p = s.snapshots[is];
    w.append_particle_snapshot(p.time_s, p.x, p.y, p.z, p.vx, p.vy, p.vz, p.diameter, p.id);
  }
  EXPECT_EQ(w.frame_count(), s.frame_count());
  w.finish(s.summary);
}

// (Empty data may have a null pointer, which memcmp must not get: UBSan found it.)
bool bits_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0);
}
bool bits_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0);
}

// Positions, velocities and diameters bit-identical.
bool same_particles(const ParticleSnapshot& p, const ParticleSnapshot& q) {
  return bits_equal(p.x, q.x) && bits_equal(p.y, q.y) && bits_equal(p.z, q.z) && bits_equal(p.vx, q.vx) &&
         bits_equal(p.vy, q.vy) && bits_equal(p.vz, q.vz) && bits_equal(p.diameter, q.diameter);
}

void expect_same_header(const SimulationHeader& a, const SimulationHeader& b) {
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.scene_text, b.scene_text);
  EXPECT_EQ(a.scene_hash, scene_text_hash(b.scene_text));
  EXPECT_EQ(a.grid.cells, b.grid.cells);
  EXPECT_EQ(a.grid.lo_m, b.grid.lo_m);
  EXPECT_EQ(a.grid.hi_m, b.grid.hi_m);
  EXPECT_EQ(a.grid.mask, b.grid.mask);
  EXPECT_EQ(a.pressure_pa, b.pressure_pa);
  EXPECT_EQ(a.temperature_k, b.temperature_k);
  EXPECT_EQ(a.gas_density_kg_m3, b.gas_density_kg_m3);
  EXPECT_EQ(a.gas_viscosity_pa_s, b.gas_viscosity_pa_s);
  EXPECT_EQ(a.superficial_velocity_m_s, b.superficial_velocity_m_s);
  EXPECT_EQ(a.particle_diameter_m, b.particle_diameter_m);
  EXPECT_EQ(a.particle_density_kg_m3, b.particle_density_kg_m3);
  EXPECT_EQ(a.particle_count, b.particle_count);
  EXPECT_EQ(a.frame_interval_s, b.frame_interval_s);
  EXPECT_EQ(a.pressure_interval_s, b.pressure_interval_s);
  EXPECT_EQ(a.provenance, b.provenance);
}

// Everything read from two files is bit-identical.
void expect_same_file(const SimulationFile& a, const SimulationFile& b) {
  expect_same_header(a.header, b.header);
  EXPECT_EQ(a.precision, b.precision);
  EXPECT_TRUE(bits_equal(a.frame_time_s, b.frame_time_s));
  EXPECT_TRUE(bit_equal(a.porosity, b.porosity));
  EXPECT_TRUE(bits_equal(a.pressure_time_s, b.pressure_time_s));
  EXPECT_TRUE(bits_equal(a.p_bottom_pa, b.p_bottom_pa));
  EXPECT_TRUE(bits_equal(a.p_top_pa, b.p_top_pa));
  EXPECT_TRUE(bits_equal(a.bed_height_time_s, b.bed_height_time_s));
  EXPECT_TRUE(bits_equal(a.bed_height_m, b.bed_height_m));
  EXPECT_TRUE(bits_equal(a.snapshot_time_s, b.snapshot_time_s));
  EXPECT_EQ(a.snapshot_sizes, b.snapshot_sizes);
  ASSERT_EQ(a.snapshots.size(), b.snapshots.size());
  for (std::size_t k = 0; k < a.snapshots.size(); ++k) {
    const auto &p = a.snapshots[k], &q = b.snapshots[k];
    EXPECT_EQ(p.id, q.id);
    EXPECT_TRUE(same_particles(p, q)) << "snapshot " << k;
  }
  EXPECT_EQ(a.summary, b.summary);
}

// Runs `f`, expecting an exception of type E whose message contains every needle.
template <class E = DataError>
void expect_error(const std::function<void()>& f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

// Replaces a scalar string dataset (scene, summary) by `text`.
void rewrite_string(const std::string& path, const std::string& name, const std::string& text) {
  h5::Id f = open_rw(path);
  ASSERT_TRUE(f.valid());
  ASSERT_GE(H5Ldelete(f.get(), name.c_str(), H5P_DEFAULT), 0);
  h5::Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  h5::Id space(H5Screate(H5S_SCALAR));
  h5::Id ds(H5Dcreate2(f.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const char* p = text.c_str();
  ASSERT_GE(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), 0);
}

// Reads dataset `name` as doubles, lets `edit` change them, writes them back.
void edit_doubles(const std::string& path, const std::string& name, const std::function<void(std::vector<double>&)>& edit) {
  h5::Node root(open_rw(path), path, "/");
  const h5::Node ds = root.open_dataset(name);
  std::vector<double> v = ds.read_all<double>();
  edit(v);
  ASSERT_GE(H5Dwrite(ds.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
}

}  // namespace

// ---- hash --------------------------------------------------------------------

TEST(KnownAnswerSceneHash, Fnv1a64TestVectors) {
  // Published FNV-1a 64 test vectors (Fowler, Noll, Vo: "FNV hash" test suite).
  EXPECT_EQ(scene_text_hash(""), "cbf29ce484222325");
  EXPECT_EQ(scene_text_hash("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(scene_text_hash("foobar"), "85944171f73967e8");
  EXPECT_NE(scene_text_hash("[bed]\nx = 1\n"), scene_text_hash("[bed]\nx = 2\n"));
}

// ---- round trips ---------------------------------------------------------------

TEST(InvariantSimulationFile, Float64RoundTripIsBitExact) {
  ScratchDir dir;
  const SimulationFile s = make_simulation(30);
  SimulationWriteOptions o;
  o.precision = FieldPrecision::kFloat64;
  stream(dir.path("run.h5"), s, o);
  const SimulationFile r = read_simulation_file(dir.path("run.h5"));
  expect_same_header(r.header, s.header);
  EXPECT_EQ(r.precision, FieldPrecision::kFloat64);
  EXPECT_TRUE(bits_equal(r.frame_time_s, s.frame_time_s));
  EXPECT_TRUE(bit_equal(r.porosity, s.porosity));
  EXPECT_TRUE(bits_equal(r.pressure_time_s, s.pressure_time_s));
  EXPECT_TRUE(bits_equal(r.p_bottom_pa, s.p_bottom_pa));
  EXPECT_TRUE(bits_equal(r.p_top_pa, s.p_top_pa));
  EXPECT_TRUE(bits_equal(r.bed_height_time_s, s.bed_height_time_s));
  EXPECT_TRUE(bits_equal(r.bed_height_m, s.bed_height_m));
  ASSERT_EQ(r.snapshots.size(), 3u);
  EXPECT_EQ(r.snapshot_sizes, (std::vector<long>{40, 0, 40}));
  for (std::size_t k = 0; k < 3; ++k) {
    const auto &p = r.snapshots[k], &q = s.snapshots[k];
    EXPECT_EQ(p.time_s, q.time_s);
    EXPECT_EQ(r.snapshot_time_s[static_cast<Eigen::Index>(k)], q.time_s);
    EXPECT_EQ(p.id, q.id);
    EXPECT_TRUE(same_particles(p, q)) << "snapshot " << k;
  }
  EXPECT_EQ(r.summary, s.summary);
  EXPECT_EQ(r.summary.at("speed").at("threads"), 2);
  EXPECT_EQ(detect_file_kind(dir.path("run.h5")), FileKind::kSimulation);
}

TEST(UnitSimulationFile, Float32StoresTheRoundedValues) {
  ScratchDir dir;
  const SimulationFile s = make_simulation(12);
  write_simulation_file(dir.path("run.h5"), s);  // default precision: float32
  const SimulationFile r = read_simulation_file(dir.path("run.h5"));
  EXPECT_EQ(r.precision, FieldPrecision::kFloat32);
  const Eigen::MatrixXd rounded = s.porosity.cast<float>().cast<double>();
  EXPECT_TRUE(bit_equal(r.porosity, rounded));
  EXPECT_GT((r.porosity - s.porosity).cwiseAbs().maxCoeff(), 0.0);  // really stored as float32
  for (std::size_t i = 0; i < s.snapshots[0].x.size(); ++i) {
    EXPECT_EQ(r.snapshots[0].x[i], static_cast<double>(static_cast<float>(s.snapshots[0].x[i])));
    EXPECT_EQ(r.snapshots[0].diameter[i], static_cast<double>(static_cast<float>(s.snapshots[0].diameter[i])));
  }
  // Times and series stay f64 whatever the field precision.
  EXPECT_TRUE(bits_equal(r.frame_time_s, s.frame_time_s));
  EXPECT_TRUE(bits_equal(r.p_bottom_pa, s.p_bottom_pa));
  {
    h5::Node root = h5::open_file(dir.path("run.h5"));
    h5::Id type(H5Dget_type(root.open_dataset("fields/porosity").id()));
    EXPECT_GT(H5Tequal(type.get(), H5T_IEEE_F32LE), 0);
    h5::Id ttype(H5Dget_type(root.open_dataset("time").id()));
    EXPECT_GT(H5Tequal(ttype.get(), H5T_IEEE_F64LE), 0);
    EXPECT_EQ(root.open_group("grid").attr_string("cell_order").substr(0, 25), "c = (iz*ny + iy)*nx + ix ");
    EXPECT_EQ(root.open_dataset("fields/porosity").shape(), (std::vector<hsize_t>{12, 7, 3, 5}));
  }
}

TEST(InvariantSimulationFile, StreamingManyFramesEqualsWritingAtOnce) {
  // 1500 frames cross the 624-frame chunks of this 105-cell float32 grid; snapshots of 20 000
  // particles cross the 32 768-row particle chunks.
  const SimulationFile s = make_simulation(1500, 20000);
  for (const auto precision : {FieldPrecision::kFloat32, FieldPrecision::kFloat64})
    for (const int level : {0, 1}) {
      SCOPED_TRACE(to_string(precision) + ", deflate " + std::to_string(level));
      ScratchDir dir;
      SimulationWriteOptions o;
      o.precision = precision;
      o.deflate_level = level;
      stream(dir.path("streamed.h5"), s, o);
      write_simulation_file(dir.path("once.h5"), s, o);
      const SimulationFile a = read_simulation_file(dir.path("streamed.h5"));
      const SimulationFile b = read_simulation_file(dir.path("once.h5"));
      expect_same_file(a, b);
      EXPECT_EQ(a.frame_count(), 1500);
      EXPECT_EQ(a.pressure_time_s.size(), 3750);
      // Partial reads give the same values as the whole file.
      EXPECT_TRUE(bit_equal(read_porosity_frames(dir.path("streamed.h5"), 620, 700), a.porosity.middleCols(620, 80)));
      const ParticleSnapshot p = read_particle_snapshot(dir.path("streamed.h5"), 2);
      EXPECT_TRUE(bits_equal(p.z, a.snapshots[2].z));
      EXPECT_EQ(p.id, a.snapshots[2].id);
      const SimulationFile h = read_simulation_header(dir.path("streamed.h5"));
      EXPECT_EQ(h.porosity.cols(), 0);
      EXPECT_TRUE(h.snapshots.empty());
      EXPECT_EQ(h.snapshot_sizes, (std::vector<long>{20000, 0, 20000}));
      EXPECT_EQ(h.frame_count(), 1500);
      if (precision == FieldPrecision::kFloat64) EXPECT_TRUE(bit_equal(a.porosity, s.porosity));
    }
}

TEST(UnitSimulationFile, EmptyRunAndDefaultIds) {
  ScratchDir dir;
  SimulationHeader h = make_header();
  h.grid.mask.clear();  // every cell inside
  h.model = SimulationModel::kTfm;
  {
    SimulationWriter w(dir.path("run.h5"), h);
    const std::vector<double> a{0.1, 0.2}, d{1e-3, 2e-3};
    w.append_particle_snapshot(0.5, a, a, a, a, a, a, d);
    w.finish(nlohmann::json::object());
  }
  const SimulationFile r = read_simulation_file(dir.path("run.h5"));
  EXPECT_EQ(r.header.model, SimulationModel::kTfm);
  EXPECT_EQ(r.header.grid.mask, std::vector<std::uint8_t>(105, 1));
  EXPECT_EQ(r.frame_count(), 0);
  EXPECT_EQ(r.porosity.rows(), 105);
  EXPECT_EQ(r.pressure_time_s.size(), 0);
  ASSERT_EQ(r.snapshots.size(), 1u);
  EXPECT_EQ(r.snapshots[0].id, (std::vector<std::int64_t>{0, 1}));
  EXPECT_TRUE(r.summary.is_object());
}

// ---- atomic writing -----------------------------------------------------------

TEST(InvariantSimulationWriter, DestroyedWriterLeavesNoFileAndNoTemporary) {
  ScratchDir dir;
  const SimulationFile s = make_simulation(5);
  std::string tmp;
  {
    SimulationWriter w(dir.path("run.h5"), s.header);
    tmp = w.temporary_path();
    w.append_porosity_frame(0.0, std::span<const double>(s.porosity.col(0).data(), s.porosity.rows()));
    w.append_pressure(0.0, 8.01e5, 8.0e5);
    EXPECT_TRUE(std::filesystem::exists(tmp));
    EXPECT_FALSE(std::filesystem::exists(dir.path("run.h5")));
  }
  EXPECT_FALSE(std::filesystem::exists(tmp));
  EXPECT_TRUE(dir.entries().empty()) << dir.entries().front();

  // An exception during the run unwinds the writer the same way.
  try {
    SimulationWriter w(dir.path("run.h5"), s.header);
    w.append_porosity_frame(0.0, std::span<const double>(s.porosity.col(0).data(), s.porosity.rows()));
    throw std::runtime_error("interrupted");
  } catch (const std::runtime_error&) {
  }
  EXPECT_TRUE(dir.entries().empty());

  // finish() renames into place and leaves nothing else.
  stream(dir.path("run.h5"), s);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"run.h5"});
}

TEST(BadInputSimulationWriter, InvalidHeaderCreatesNothing) {
  ScratchDir dir;
  SimulationHeader h = make_header();
  h.pressure_pa = -1.0;
  expect_error([&] { SimulationWriter w(dir.path("run.h5"), h); }, {"run.h5", "pressure_pa = -1", "> 0"});
  h = make_header();
  h.scene_hash = "0123456789abcdef";
  expect_error([&] { SimulationWriter w(dir.path("run.h5"), h); }, {"scene_hash = '0123456789abcdef'", "FNV-1a"});
  h = make_header();
  h.grid.cells[1] = 0;
  expect_error([&] { SimulationWriter w(dir.path("run.h5"), h); }, {"grid cells along y = 0"});
  h = make_header();
  h.grid.mask.resize(10);
  expect_error([&] { SimulationWriter w(dir.path("run.h5"), h); }, {"mask has 10 values", "105"});
  SimulationWriteOptions o;
  o.deflate_level = 10;
  expect_error<OptionError>([&] { SimulationWriter w(dir.path("run.h5"), make_header(), o); },
                            {"deflate_level = 10"});
  EXPECT_TRUE(dir.entries().empty());
}

TEST(BadInputSimulationWriter, RejectedAppendsNameDatasetValueAndConstraint) {
  ScratchDir dir;
  const SimulationFile s = make_simulation(3);
  SimulationWriter w(dir.path("run.h5"), s.header);
  std::vector<double> frame(s.porosity.col(0).data(), s.porosity.col(0).data() + 105);
  w.append_porosity_frame(1.0, frame);
  expect_error([&] { w.append_porosity_frame(1.0, frame); }, {"/time", "time[1] = 1 s", "strictly increasing"});
  expect_error([&] { w.append_porosity_frame(2.0, std::vector<double>(104, 0.5)); },
               {"/fields/porosity", "frame 1", "104 values", "105"});
  auto bad = frame;
  bad[17] = kNan;
  expect_error([&] { w.append_porosity_frame(2.0, bad); },
               {"/fields/porosity", "frame 1", "cell 17 (ix 2, iy 0, iz 1) = nan", "finite"});
  bad = frame;
  bad[18] = 1.25;
  expect_error([&] { w.append_porosity_frame(2.0, bad); }, {"cell 18", "= 1.25", "0 <= gas fraction <= 1"});
  bad = frame;
  bad[0] = 0.5;  // outside the mask
  expect_error([&] { w.append_porosity_frame(2.0, bad); }, {"cell 0 (ix 0, iy 0, iz 0) = 0.5", "= 1 outside the domain"});
  w.append_pressure(0.0, 8.01e5, 8.0e5);
  expect_error([&] { w.append_pressure(-0.004, 8.01e5, 8.0e5); }, {"/pressure/time", "strictly increasing"});
  expect_error([&] { w.append_pressure(0.004, kNan, 8.0e5); }, {"/pressure/bottom_pa", "sample 1 = nan"});
  expect_error([&] { w.append_bed_height(0.0, -0.01); }, {"/bed_height/height_m", "-0.01", ">= 0"});
  const std::vector<double> a{0.1, 0.2}, d{1e-3, 1e-3}, one{0.1}, zero_d{1e-3, 0.0}, nan_y{0.1, kNan};
  expect_error([&] { w.append_particle_snapshot(0.0, a, a, one, a, a, a, d); }, {"/particles", "snapshot 0", "z has 1"});
  expect_error([&] { w.append_particle_snapshot(0.0, a, a, a, a, a, a, zero_d); },
               {"/particles/diameter", "row 1 = 0", "> 0"});
  expect_error([&] { w.append_particle_snapshot(0.0, a, nan_y, a, a, a, a, d); },
               {"/particles/position", "row 1 component y = nan"});
  expect_error([&] { w.finish(nlohmann::json::array()); }, {"/summary", "array", "object"});
  // Rejected appends changed nothing: the file is still whole.
  w.append_porosity_frame(2.0, frame);
  w.finish(make_summary());
  const SimulationFile r = read_simulation_file(dir.path("run.h5"));
  EXPECT_EQ(r.frame_count(), 2);
  EXPECT_EQ(r.pressure_time_s.size(), 1);
  EXPECT_TRUE(r.snapshots.empty());
  expect_error<Error>([&] { w.finish(make_summary()); }, {"finish() called twice"});
}

// ---- bad input files ------------------------------------------------------------

class BadInputSimulationFile : public ::testing::Test {
 protected:
  void SetUp() override {
    SimulationWriteOptions o;
    o.precision = FieldPrecision::kFloat64;
    write_simulation_file(path(), make_simulation(10), o);
  }
  std::string path() const { return dir_.path("run.h5"); }
  void expect_read_error(std::initializer_list<std::string> needles) {
    expect_error([&] { (void)read_simulation_file(path()); }, needles);
    // ect check reports the same violation as a problem.
    const CheckReport r = check_file(path());
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.kind, FileKind::kSimulation);
    EXPECT_TRUE(any_contains(r.problems, *needles.begin())) << joined(r.problems);
  }
  ScratchDir dir_;
};

TEST_F(BadInputSimulationFile, MissingDatasetIsNamed) {
  {
    h5::Id f = open_rw(path());
    ASSERT_GE(H5Ldelete(f.get(), "/pressure/top_pa", H5P_DEFAULT), 0);
  }
  expect_read_error({"/pressure/top_pa", "missing dataset", path()});
}

TEST_F(BadInputSimulationFile, WrongShapeIsNamed) {
  {
    h5::Node root(open_rw(path()), path(), "/");
    ASSERT_GE(H5Ldelete(root.id(), "/particles/diameter", H5P_DEFAULT), 0);
    const std::vector<double> d(79, 1e-3);  // 80 rows expected
    root.open_group("particles").write_dataset("diameter", d.data(), {79});
  }
  expect_read_error({"/particles/diameter", "shape 79, expected 80"});
}

TEST_F(BadInputSimulationFile, WrongFieldShapeIsNamed) {
  {
    h5::Node root(open_rw(path()), path(), "/");
    ASSERT_GE(H5Ldelete(root.id(), "/fields/porosity", H5P_DEFAULT), 0);
    const std::vector<double> v(10 * 7 * 3 * 4, 0.5);
    root.open_group("fields").write_dataset("porosity", v.data(), {10, 7, 3, 4});
  }
  expect_read_error({"/fields/porosity", "shape 10x7x3x4, expected 10x7x3x5"});
}

TEST_F(BadInputSimulationFile, NanInFieldIsNamed) {
  edit_doubles(path(), "fields/porosity", [](std::vector<double>& v) { v[3 * 105 + 40] = kNan; });
  expect_read_error({"/fields/porosity", "frame 3", "cell 40 (ix 0, iy 2, iz 2) = nan", "finite"});
}

TEST_F(BadInputSimulationFile, GasFractionOutsideUnitIntervalIsNamed) {
  edit_doubles(path(), "fields/porosity", [](std::vector<double>& v) { v[7] = -0.125; });
  expect_read_error({"/fields/porosity", "frame 0", "cell 7", "-0.125", "0 <= gas fraction <= 1"});
}

TEST_F(BadInputSimulationFile, NonMonotonicTimesAreNamed) {
  edit_doubles(path(), "time", [](std::vector<double>& v) { v[4] = v[3]; });
  expect_read_error({"/time", "time[4]", "strictly increasing"});
}

TEST_F(BadInputSimulationFile, NonMonotonicPressureTimesAreNamed) {
  edit_doubles(path(), "pressure/time", [](std::vector<double>& v) { std::swap(v[1], v[2]); });
  expect_read_error({"/pressure/time", "time[2]", "strictly increasing"});
}

TEST_F(BadInputSimulationFile, SceneHashMismatchIsNamed) {
  rewrite_string(path(), "scene", "[bed]\nwidth_m = 0.06\n");  // edited scene, old hash
  expect_read_error({"/scene", "FNV-1a 64", "scene_hash", "altered"});
}

TEST_F(BadInputSimulationFile, UnknownVersionIsRefused) {
  {
    h5::Node root(open_rw(path()), path(), "/");
    root.set_attr_int32("format_version", 2);
  }
  expect_error([&] { (void)read_simulation_file(path()); }, {"format_version = 2", "libect-simulation", "supported: 1"});
  const CheckReport r = check_file(path());
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(any_contains(r.problems, "format_version = 2 is not supported")) << joined(r.problems);
}

TEST_F(BadInputSimulationFile, SummaryMustBeAJsonObject) {
  rewrite_string(path(), "summary", "{\"speed\": ");
  expect_read_error({"/summary", "not valid JSON"});
  rewrite_string(path(), "summary", "[1, 2]");
  expect_read_error({"/summary", "expected an object"});
}

TEST_F(BadInputSimulationFile, UnknownModelAndCellOrderAreNamed) {
  {
    h5::Node root(open_rw(path()), path(), "/");
    root.set_attr("model", std::string("lbm"));
  }
  expect_read_error({"model = 'lbm'", "dpm|tfm"});
  {
    h5::Node root(open_rw(path()), path(), "/");
    root.set_attr("model", std::string("dpm"));
    root.open_group("grid").set_attr("cell_order", std::string("c = (ix*ny + iy)*nz + iz"));
  }
  expect_read_error({"/grid", "cell_order"});
}

TEST_F(BadInputSimulationFile, TruncatedAndForeignFiles) {
  std::filesystem::resize_file(path(), std::filesystem::file_size(path()) / 2);
  expect_error([&] { (void)read_simulation_file(path()); }, {path()});
  expect_error([&] { (void)read_simulation_file(dir_.path("none.h5")); }, {"none.h5", "does not exist"});
  {
    h5::silence_error_stack();
    h5::Node root(h5::Id(H5Fcreate(dir_.path("other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)),
                  dir_.path("other.h5"), "/");
    h5::write_format_header(root, kTomogramFormat, kTomogramFormatVersion);
  }
  expect_error([&] { (void)read_simulation_file(dir_.path("other.h5")); },
               {"not a libect simulation", "libect-tomogram"});
}

// ---- ect check ---------------------------------------------------------------

TEST(UnitCheckSimulationFile, ValidFileIsSummarised) {
  ScratchDir dir;
  SimulationFile s = make_simulation(30);
  s.snapshots[1] = random_snapshot(0.08, 40, 2);  // every snapshot holds particle_count particles
  write_simulation_file(dir.path("run.h5"), s);
  const CheckReport r = check_file(dir.path("run.h5"));
  EXPECT_TRUE(r.ok) << joined(r.problems);
  EXPECT_EQ(r.kind, FileKind::kSimulation);
  EXPECT_TRUE(r.warnings.empty()) << joined(r.warnings);
  const auto& m = r.summary;
  EXPECT_EQ(m.format, "libect-simulation");
  EXPECT_EQ(m.model, "dpm");
  EXPECT_EQ(m.scene_hash, scene_text_hash(make_header().scene_text));
  EXPECT_EQ(m.cells, (std::vector<long>{5, 3, 7}));
  EXPECT_EQ(m.frames, 30);
  EXPECT_NEAR(m.frame_rate_hz, 100.0, 1e-9);
  EXPECT_NEAR(m.duration_s, 0.29, 1e-12);
  EXPECT_EQ(m.pressure_samples, 75);
  EXPECT_EQ(m.bed_height_samples, 30);
  EXPECT_EQ(m.particle_snapshots, 3);
  EXPECT_EQ(m.particle_rows, 120);
  const auto j = to_json(r);
  EXPECT_EQ(j.at("kind"), "simulation");
  EXPECT_EQ(j.at("summary").at("cells"), nlohmann::json::array({5, 3, 7}));
  EXPECT_NE(to_text(r).find("dpm simulation"), std::string::npos) << to_text(r);
}

TEST(UnitCheckSimulationFile, WarnsAboutIntervalsAndSnapshotSizes) {
  ScratchDir dir;
  SimulationFile s = make_simulation(30);
  s.header.frame_interval_s = 0.02;  // frames are 10 ms apart
  s.header.particle_count = 41;      // snapshots hold 40 (and 0)
  write_simulation_file(dir.path("run.h5"), s);
  const CheckReport r = check_file(dir.path("run.h5"));
  EXPECT_TRUE(r.ok) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.warnings, "frame_interval_s = 0.02")) << joined(r.warnings);
  EXPECT_TRUE(any_contains(r.warnings, "snapshot 0 has 40 particles, particle_count = 41")) << joined(r.warnings);
}

TEST(BadInputCheckSimulationFile, ListsStructuralProblems) {
  ScratchDir dir;
  write_simulation_file(dir.path("run.h5"), make_simulation(10));
  {
    h5::Node root(open_rw(dir.path("run.h5")), dir.path("run.h5"), "/");
    H5Adelete(root.id(), "gas_viscosity_pa_s");
    H5Ldelete(root.id(), "/bed_height/height_m", H5P_DEFAULT);
    const h5::Node t = root.open_dataset("pressure/time");
    const h5::Node p = root.open_dataset("pressure/top_pa");
    ASSERT_GE(H5DSdetach_scale(p.id(), t.id(), 0), 0);
  }
  const CheckReport r = check_file(dir.path("run.h5"));
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(any_contains(r.problems, "missing attribute 'gas_viscosity_pa_s'")) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.problems, "/bed_height/height_m: missing dataset")) << joined(r.problems);
  EXPECT_TRUE(any_contains(r.problems, "/pressure/top_pa: /pressure/time is not attached")) << joined(r.problems);
}

// ---- cell fields (velocities, granular temperature) ---------------------------------

namespace {

// Random values of `field` for every frame of `s`: velocities in (-0.5, 0.5) m/s, theta in
// (0, 1e-3) m^2/s^2, 0 outside the mask.
Eigen::MatrixXd random_cell_field(const SimulationFile& s, CellField field, unsigned seed) {
  std::mt19937_64 rng(seed);
  const int nc = cell_field_components(field);
  const bool theta = field == CellField::kGranularTemperature;
  std::uniform_real_distribution<double> u(theta ? 0.0 : -0.5, theta ? 1e-3 : 0.5);
  const long cells = s.header.grid.cell_count();
  Eigen::MatrixXd m(cells * nc, s.frame_count());
  for (long f = 0; f < s.frame_count(); ++f)
    for (long c = 0; c < cells; ++c)
      for (int k = 0; k < nc; ++k) m(c * nc + k, f) = s.header.grid.mask[static_cast<std::size_t>(c)] ? u(rng) : 0.0;
  return m;
}

SimulationFile simulation_with_fields(long frames) {
  SimulationFile s = make_simulation(frames);
  unsigned seed = 11;
  for (const auto& [f, name] : kCellFieldNames) s.cell_fields[f] = random_cell_field(s, f, seed++);
  return s;
}

}  // namespace

TEST(InvariantSimulationFile, CellFieldsRoundTripStreamedAndAtOnce) {
  ScratchDir dir;
  const SimulationFile s = simulation_with_fields(6);
  SimulationWriteOptions o;
  o.precision = FieldPrecision::kFloat64;
  write_simulation_file(dir.path("once.h5"), s, o);
  // Streamed: each frame's fields right after its porosity frame.
  o.cell_fields = {CellField::kGranularTemperature, CellField::kSolidsVelocity, CellField::kGasVelocity};
  {
    SimulationWriter w(dir.path("streamed.h5"), s.header, o);
    for (long f = 0; f < s.frame_count(); ++f) {
      w.append_porosity_frame(s.frame_time_s[f], std::span<const double>(s.porosity.col(f).data(), s.porosity.rows()));
      for (const CellField field : o.cell_fields) {
        const Eigen::MatrixXd& v = s.cell_fields.at(field);
        w.append_cell_field(field, std::span<const double>(v.col(f).data(), v.rows()));
      }
    }
    w.finish(make_summary());
  }
  for (const char* name : {"once.h5", "streamed.h5"}) {
    const SimulationFile r = read_simulation_file(dir.path(name));
    ASSERT_EQ(r.cell_fields.size(), 3u) << name;
    for (const auto& [field, values] : s.cell_fields) {
      EXPECT_TRUE(bit_equal(r.cell_fields.at(field), values)) << name << " " << to_string(field);
      // Partial reads: frames [2, 5).
      const Eigen::MatrixXd part = read_cell_field_frames(dir.path(name), field, 2, 5);
      EXPECT_TRUE(bit_equal(part, values.middleCols(2, 3))) << name << " " << to_string(field);
    }
    const SimulationFile h = read_simulation_header(dir.path(name));
    ASSERT_EQ(h.cell_fields.size(), 3u);
    EXPECT_EQ(h.cell_fields.at(CellField::kSolidsVelocity).rows(), 3 * 105);
    EXPECT_EQ(h.cell_fields.at(CellField::kSolidsVelocity).cols(), 0);
    const CheckReport rep = check_file(dir.path(name));
    EXPECT_TRUE(rep.ok) << joined(rep.problems);
  }
  // Component order: the dataset is frames x nz x ny x nx x 3, so element (f, c, k) is the value of cell c,
  // component k (x fastest in cell order). Read it back raw with HDF5.
  {
    h5::Node root = h5::open_file(dir.path("once.h5"));
    const h5::Node ds = root.open_dataset("fields/solids_velocity");
    EXPECT_EQ(ds.shape(), (std::vector<hsize_t>{6, 7, 3, 5, 3}));
    std::vector<double> raw(6 * 105 * 3);
    ds.read_all_into(raw.data());
    const Eigen::MatrixXd& v = s.cell_fields.at(CellField::kSolidsVelocity);
    EXPECT_EQ(raw[((4 * 105) + 52) * 3 + 2], v(52 * 3 + 2, 4));
  }
  // A file without cell fields reads with none, and a partial read of one is refused by name.
  write_simulation_file(dir.path("plain.h5"), make_simulation(3));
  EXPECT_TRUE(read_simulation_file(dir.path("plain.h5")).cell_fields.empty());
  expect_error([&] { (void)read_cell_field_frames(dir.path("plain.h5"), CellField::kGasVelocity, 0, 1); },
               {"/fields/gas_velocity", "not stored"});
}

TEST(BadInputSimulationWriter, CellFieldsAreCheckedAndMustKeepPaceWithTheFrames) {
  ScratchDir dir;
  const SimulationFile s = simulation_with_fields(2);
  SimulationWriteOptions o;
  o.cell_fields = {CellField::kSolidsVelocity, CellField::kGranularTemperature};
  SimulationWriter w(dir.path("run.h5"), s.header, o);
  const Eigen::MatrixXd& u = s.cell_fields.at(CellField::kSolidsVelocity);
  const Eigen::MatrixXd& th = s.cell_fields.at(CellField::kGranularTemperature);
  const auto col = [](const Eigen::MatrixXd& m, long f) { return std::span<const double>(m.col(f).data(), m.rows()); };
  // Before its porosity frame, undeclared, wrong size.
  expect_error([&] { w.append_cell_field(CellField::kSolidsVelocity, col(u, 0)); },
               {"/fields/solids_velocity", "before porosity frame 0"});
  w.append_porosity_frame(0.0, col(s.porosity, 0));
  expect_error([&] { w.append_cell_field(CellField::kGasVelocity, col(u, 0)); },
               {"/fields/gas_velocity", "not declared"});
  expect_error([&] { w.append_cell_field(CellField::kGranularTemperature, col(u, 0)); },
               {"/fields/granular_temperature", "has 315 values", "105"});
  // Values: negative theta, NaN velocity, non-zero outside the mask (cell 0 is outside).
  Eigen::VectorXd bad = th.col(0);
  bad[7] = -1e-6;
  expect_error([&] { w.append_cell_field(CellField::kGranularTemperature, std::span<const double>(bad.data(), 105)); },
               {"/fields/granular_temperature", "frame 0 cell 7", ">= 0"});
  Eigen::VectorXd nan_u = u.col(0);
  nan_u[3 * 9 + 1] = kNan;
  expect_error([&] { w.append_cell_field(CellField::kSolidsVelocity, std::span<const double>(nan_u.data(), 315)); },
               {"/fields/solids_velocity", "cell 9", "component y = nan"});
  Eigen::VectorXd outside = u.col(0);
  outside[2] = 0.25;
  expect_error([&] { w.append_cell_field(CellField::kSolidsVelocity, std::span<const double>(outside.data(), 315)); },
               {"cell 0 (ix 0, iy 0, iz 0) component z = 0.25", "outside the domain"});
  // The next frame waits for every declared field of this one.
  w.append_cell_field(CellField::kSolidsVelocity, col(u, 0));
  expect_error([&] { w.append_porosity_frame(0.01, col(s.porosity, 1)); },
               {"/fields/granular_temperature", "0 frames before porosity frame 1", "expected 1"});
  expect_error([&] { w.finish(make_summary()); }, {"/fields/granular_temperature", "before finish()"});
  // A field listed twice is refused by the options.
  SimulationWriteOptions twice;
  twice.cell_fields = {CellField::kGasVelocity, CellField::kGasVelocity};
  expect_error<OptionError>([&] { twice.validate(); }, {"cell_fields", "gas_velocity", "at most once"});
  EXPECT_EQ(cell_fields_from_string("all").size(), 3u);
  EXPECT_TRUE(cell_fields_from_string("none").empty());
  EXPECT_EQ(cell_fields_to_string(cell_fields_from_string("gas_velocity,granular_temperature")),
            "gas_velocity,granular_temperature");
  expect_error<OptionError>([&] { (void)cell_fields_from_string("gas_velocity,pressure"); }, {"pressure"});
}

TEST_F(BadInputSimulationFile, DamagedCellFieldIsNamed) {
  write_simulation_file(path(), simulation_with_fields(4), [] {
    SimulationWriteOptions o;
    o.precision = FieldPrecision::kFloat64;
    return o;
  }());
  edit_doubles(path(), "fields/granular_temperature", [](std::vector<double>& v) { v[2 * 105 + 33] = -0.5; });
  expect_read_error({"/fields/granular_temperature", "frame 2 cell 33", ">= 0"});
}
