// Tests of sim::synthesize_from_simulation and its pieces (maps, mixing rules) on small
// synthetic simulation files with known answers (coarse FD meshes, few frames).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "ect/calibration/build.hpp"
#include "ect/core/error.hpp"
#include "ect/io/simulation_file.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "ect/sim/from_simulation.hpp"
#include "support/support.hpp"

using namespace ect;

namespace {

const geometry::Sensor& pvc() {
  static const geometry::Sensor s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  return s;
}

// A box bed W x W x 2W (W = 12.5 mm, H0 = 25 mm) or a cylinder of diameter W in it, or a
// periodic slab W x 2.5 mm; gas fraction given by `field(x, y, z)` in every frame
// (`frames` frames, the field's time argument is the frame index).
struct BedSpec {
  double width = 0.0125, depth = 0.0125, height = 0.05;
  long nx = 10, ny = 10, nz = 40;
  double cylinder = 0.0;
  bool periodic_y = false;
  double packed_height = 0.025;
};

io::SimulationFile make_sim(const BedSpec& b, long frames,
                            const std::function<double(double, double, double, long)>& field) {
  io::SimulationFile s;
  auto& h = s.header;
  h.model = io::SimulationModel::kDpm;
  std::string scene = "[domain]\nlo_m = [0, 0, 0]\nhi_m = [" + std::to_string(b.width) + ", " +
                      std::to_string(b.depth) + ", " + std::to_string(b.height) + "]\nperiodic = [false, " +
                      (b.periodic_y ? "true" : "false") + ", false]\ncylinder_diameter_m = " +
                      std::to_string(b.cylinder) + "\n[particles]\n";
  if (b.packed_height > 0) scene += "packed_height_m = " + std::to_string(b.packed_height) + "\n";
  h.scene_text = scene;
  h.grid.cells = {b.nx, b.ny, b.nz};
  h.grid.lo_m = {0.0, 0.0, 0.0};
  h.grid.hi_m = {b.width, b.depth, b.height};
  h.pressure_pa = 1e5;
  h.temperature_k = 293.15;
  h.gas_density_kg_m3 = 1.15;
  h.gas_viscosity_pa_s = 1.8e-5;
  h.superficial_velocity_m_s = 0.3;
  h.particle_diameter_m = 5e-4;
  h.particle_density_kg_m3 = 925;
  h.particle_count = 1000;
  h.frame_interval_s = 0.01;
  h.pressure_interval_s = 0.004;
  h.provenance = "test";
  s.frame_time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) * 0.01);
  const long nc = h.grid.cell_count();
  s.porosity.resize(nc, frames);
  for (long f = 0; f < frames; ++f)
    for (long iz = 0; iz < b.nz; ++iz)
      for (long iy = 0; iy < b.ny; ++iy)
        for (long ix = 0; ix < b.nx; ++ix) {
          const double x = (ix + 0.5) * b.width / b.nx, y = (iy + 0.5) * b.depth / b.ny,
                       z = (iz + 0.5) * b.height / b.nz;
          s.porosity(h.grid.cell_index(ix, iy, iz), f) = field(x, y, z, f);
        }
  return s;
}

sim::FromSimulationOptions quick_options() {
  sim::FromSimulationOptions o;
  o.mesh.spacing_m = 6e-3;
  o.packed_start_s = 0.2;
  o.packed_end_s = 0.2;
  o.calibration_s = 0.2;
  o.truth_subsamples = 4;
  return o;
}

// Sensitivity on a mesh other than the synthetic recordings' (5 mm vs 6 mm), built once.
const data::SensitivityMatrix& coarse_sensitivity() {
  static const data::SensitivityMatrix s = [] {
    sensitivity::SensitivityOptions so;
    so.mesh.spacing_m = 5e-3;
    return sensitivity::build_sensitivity(pvc(), so);
  }();
  return s;
}

}  // namespace

TEST(KnownAnswerMixingRule, ValuesAtPackedFraction) {
  // eps_p = 2.25, eps_g = 1, phi = 0.6: B = 1.25/4.25, MG = (1 + 1.2 B)/(1 - 0.6 B) = 23/14;
  // Looyenga (0.6 * 2.25^(1/3) + 0.4)^3 = 1.66916; parallel 1.75.
  EXPECT_NEAR(sim::mixing_permittivity(sim::MixingRule::kMaxwellGarnett, 0.6, 2.25, 1.0), 23.0 / 14.0, 1e-12);
  EXPECT_NEAR(sim::mixing_permittivity(sim::MixingRule::kLooyenga, 0.6, 2.25, 1.0), 1.669162, 1e-6);
  EXPECT_NEAR(sim::mixing_permittivity(sim::MixingRule::kParallel, 0.6, 2.25, 1.0), 1.75, 1e-12);
}

TEST(InvariantMixingRule, EndpointsLinearityAndWienerBounds) {
  for (auto rule : {sim::MixingRule::kMaxwellGarnett, sim::MixingRule::kLooyenga, sim::MixingRule::kParallel}) {
    EXPECT_NEAR(sim::mixing_permittivity(rule, 0.0, 2.25, 1.0006), 1.0006, 1e-12) << to_string(rule);
    EXPECT_EQ(sim::mixing_rule_from_string(to_string(rule)), rule);
    double prev = 0.0;
    for (int k = 0; k <= 74; ++k) {
      const double phi = k / 100.0;
      const double e = sim::mixing_permittivity(rule, phi, 2.25, 1.0);
      const double series = 1.0 / (phi / 2.25 + (1.0 - phi));
      EXPECT_GE(e, series - 1e-12) << to_string(rule) << " " << phi;
      EXPECT_LE(e, 1.0 + 1.25 * phi + 1e-12) << to_string(rule) << " " << phi;
      if (k > 0) EXPECT_GT(e, prev);
      prev = e;
    }
  }
  // Parallel is linear in phi.
  const double a = sim::mixing_permittivity(sim::MixingRule::kParallel, 0.1, 2.25, 1.0);
  const double b = sim::mixing_permittivity(sim::MixingRule::kParallel, 0.5, 2.25, 1.0);
  const double c = sim::mixing_permittivity(sim::MixingRule::kParallel, 0.3, 2.25, 1.0);
  EXPECT_NEAR(c, 0.5 * (a + b), 1e-12);
}

TEST(BadInputMixingRule, OutOfRange) {
  EXPECT_THROW(sim::mixing_permittivity(sim::MixingRule::kMaxwellGarnett, 0.8, 2.25, 1.0), OptionError);
  EXPECT_THROW(sim::mixing_permittivity(sim::MixingRule::kLooyenga, -0.1, 2.25, 1.0), OptionError);
  EXPECT_THROW(sim::mixing_rule_from_string("bruggeman"), OptionError);
}

// Square <-> disc: both compositions are the identity, the square's boundary lands on the
// circle, and points close together stay close together (across the diagonals too).
TEST(InvariantConcentricMap, BijectiveAndContinuous) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    const double a = u(rng), b = u(rng);
    const auto d = sim::square_to_disc(a, b);
    EXPECT_LE(std::hypot(d[0], d[1]), 1.0 + 1e-12);
    const auto s = sim::disc_to_square(d[0], d[1]);
    ASSERT_NEAR(s[0], a, 1e-12);
    ASSERT_NEAR(s[1], b, 1e-12);
    // Continuity: a step of 1e-6 moves the image by at most a few 1e-6.
    const auto d2 = sim::square_to_disc(a + 1e-6, b - 1e-6);
    ASSERT_LT(std::hypot(d2[0] - d[0], d2[1] - d[1]), 5e-6) << a << " " << b;
  }
  for (int k = 0; k < 200; ++k) {
    const double t = u(rng);
    for (const auto& p : {sim::square_to_disc(1.0, t), sim::square_to_disc(t, -1.0)})
      EXPECT_NEAR(std::hypot(p[0], p[1]), 1.0, 1e-12);
  }
  // Points on the diagonal and the axes.
  const auto c = sim::square_to_disc(1.0, 1.0);
  EXPECT_NEAR(c[0], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(c[1], std::sqrt(0.5), 1e-12);
  const auto o = sim::disc_to_square(0.0, 0.0);
  EXPECT_EQ(o[0], 0.0);
  EXPECT_EQ(o[1], 0.0);
}

// Area preservation: a uniform sample of the disc maps to a uniform sample of the square, so
// the area-weighted PDF of a box cross-section's field is the same seen through the map.
TEST(VerificationConcentricMap, PreservesAreaWeightedPdf) {
  // Field on the square: a smooth bubble-like gas fraction in [0.4, 1].
  auto field = [](double a, double b) {
    const double r2 = (a - 0.3) * (a - 0.3) + (b + 0.2) * (b + 0.2);
    return 0.4 + 0.6 * std::exp(-r2 / 0.15) + 0.05 * std::sin(3 * a) * std::cos(2 * b);
  };
  const int nb = 40;  // bins over [0.3, 1.1]
  auto bin = [&](double v) { return std::clamp(static_cast<int>((v - 0.3) / 0.8 * nb), 0, nb - 1); };
  const int n = 1200;
  Eigen::VectorXd pdf_square = Eigen::VectorXd::Zero(nb), pdf_disc = Eigen::VectorXd::Zero(nb);
  Eigen::MatrixXd cells = Eigen::MatrixXd::Zero(8, 8);
  long in_disc = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = -1.0 + (i + 0.5) * 2.0 / n, y = -1.0 + (j + 0.5) * 2.0 / n;
      pdf_square[bin(field(x, y))] += 1.0;
      if (x * x + y * y < 1.0) {
        const auto s = sim::disc_to_square(x, y);
        pdf_disc[bin(field(s[0], s[1]))] += 1.0;
        cells(std::min(7, static_cast<int>((s[0] + 1) * 4)), std::min(7, static_cast<int>((s[1] + 1) * 4))) += 1.0;
        ++in_disc;
      }
    }
  pdf_square /= pdf_square.sum();
  pdf_disc /= pdf_disc.sum();
  // L1 distance of the PDFs: binning/sampling error only (a non-area-preserving radial map
  // x -> x |x|_inf / |x|_2 gives ~0.1 here).
  EXPECT_LT((pdf_square - pdf_disc).cwiseAbs().sum(), 0.01);
  // Every 1/64 of the square receives 1/64 of the disc's area.
  cells /= static_cast<double>(in_disc);
  EXPECT_LT((cells.array() - 1.0 / 64).abs().maxCoeff(), 0.002);
}

TEST(UnitCrossSectionMap, SimilarityConcentricAndExtrude) {
  sim::BedGeometry cyl;
  cyl.grid.cells = {10, 10, 40};
  cyl.grid.hi_m = {0.0125, 0.0125, 0.05};
  cyl.cylinder_diameter_m = 0.0125;
  const auto m = sim::make_cross_section_map(cyl, 0.15, sim::BedMap::kAuto, false);
  EXPECT_EQ(m.map, sim::BedMap::kSimilarity);
  EXPECT_NEAR(m.scale, 24.0, 1e-12);
  const auto p = m.to_bed(0.15, -0.075);
  EXPECT_NEAR(p[0], 0.00625 + 0.00625, 1e-12);
  EXPECT_NEAR(p[1], 0.00625 - 0.003125, 1e-12);
  EXPECT_THROW(sim::make_cross_section_map(cyl, 0.15, sim::BedMap::kConcentric, false), OptionError);

  sim::BedGeometry box = cyl;
  box.cylinder_diameter_m = 0.0;
  const auto c = sim::make_cross_section_map(box, 0.15, sim::BedMap::kAuto, false);
  EXPECT_EQ(c.map, sim::BedMap::kConcentric);
  EXPECT_NEAR(c.scale, 24.0, 1e-12);
  const auto q = c.to_bed(0.15 * std::sqrt(0.5), 0.15 * std::sqrt(0.5));  // the disc's diagonal -> the box corner
  EXPECT_NEAR(q[0], 0.0125, 1e-12);
  EXPECT_NEAR(q[1], 0.0125, 1e-12);
  EXPECT_EQ(box.thin_axis(), -1);

  sim::BedGeometry slab = box;
  slab.grid.cells = {10, 2, 40};
  slab.grid.hi_m = {0.025, 0.0025, 0.1};
  slab.periodic = {false, true, false};
  EXPECT_EQ(slab.thin_axis(), 1);
  const auto e = sim::make_cross_section_map(slab, 0.15, sim::BedMap::kAuto, true);
  EXPECT_EQ(e.map, sim::BedMap::kExtrude);
  EXPECT_EQ(e.profile_axis, 0);
  EXPECT_NEAR(e.scale, 12.0, 1e-12);
  EXPECT_NEAR(e.to_bed(-0.15, 0.1)[0], 0.0, 1e-12);
}

TEST(BadInputFromSimulation, SlabRefusedWithoutExtrude) {
  BedSpec b;
  b.width = 0.025;
  b.depth = 0.0025;
  b.ny = 2;
  b.periodic_y = true;
  b.nz = 20;
  b.height = 0.1;
  b.packed_height = 0.05;
  const auto s = make_sim(b, 2, [](double, double, double, long) { return 0.4; });
  try {
    sim::synthesize_from_simulation(s, "slab", pvc(), quick_options());
    FAIL() << "slab accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("pseudo-2D slab"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--extrude"), std::string::npos) << e.what();
  }
  auto o = quick_options();
  o.extrude = true;
  o.noise_fraction = 0.0;
  const auto r = sim::synthesize_from_simulation(s, "slab", pvc(), o);
  EXPECT_NE(r.summary.map.find("extrude"), std::string::npos);
  EXPECT_NE(r.run.provenance.find("extrude"), std::string::npos);
}

TEST(BadInputFromSimulation, NoFramesPlanesOutsideBedAndMissingPackedHeight) {
  BedSpec b;
  const auto empty = make_sim(b, 0, [](double, double, double, long) { return 0.4; });
  try {
    sim::synthesize_from_simulation(empty, "empty.h5", pvc(), quick_options());
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no porosity frames"), std::string::npos) << e.what();
  }
  // A bed only 3 mm high: plane P2 (0.05..0.1 m) maps to 2.1..4.2 mm by relative height.
  BedSpec low = b;
  low.height = 0.003;
  low.nz = 3;
  const auto shallow = make_sim(low, 2, [](double, double, double, long) { return 0.4; });
  try {
    sim::synthesize_from_simulation(shallow, "shallow.h5", pvc(), quick_options());
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("plane P2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside the simulated bed"), std::string::npos) << e.what();
  }
  BedSpec no_h0 = b;
  no_h0.packed_height = 0.0;
  const auto s = make_sim(no_h0, 2, [](double, double, double, long) { return 0.4; });
  try {
    sim::synthesize_from_simulation(s, "noh0.h5", pvc(), quick_options());
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("packed_height_m"), std::string::npos) << e.what();
  }
  auto o = quick_options();
  o.height_map = sim::HeightMap::kLengthScale;  // s = 24: P2 at 0.075 m -> 3.1 mm, inside
  EXPECT_NO_THROW(sim::synthesize_from_simulation(s, "noh0.h5", pvc(), o));
  o.slices = 0;
  EXPECT_THROW(sim::synthesize_from_simulation(s, "noh0.h5", pvc(), o), OptionError);
}

// Uniform beds through the whole chain: synthetic recordings -> calibration from the
// synthetic empty/full recordings -> pipeline::reconstruct_run with the library's defaults
// (sensitivity on another mesh) give porosity 0.40 (phi = 0.6) and 1.00 (phi = 0) everywhere.
TEST(KnownAnswerFromSimulation, UniformBedsReconstructToTheirPorosity) {
  for (const double gas : {0.4, 1.0})
    for (const double noise : {0.0, 0.05}) {
      BedSpec b;
      const auto s = make_sim(b, 6, [&](double, double, double, long) { return gas; });
      auto o = quick_options();
      o.noise_fraction = noise;
      const auto r = sim::synthesize_from_simulation(s, "uniform.h5", pvc(), o);
      ASSERT_NO_THROW(r.run.validate("run"));
      EXPECT_EQ(r.run.segment(data::kSegmentAnalysis).size(), 6);
      const auto cal = calibration::calibration_from_recordings(r.empty, r.full);
      const auto res = pipeline::reconstruct_run(r.run, coarse_sensitivity(), cal, pipeline::ReconstructRunOptions{});
      EXPECT_TRUE(res.summary.validated);
      EXPECT_TRUE(res.summary.validation.passed);
      const auto& seg = r.run.segment(data::kSegmentAnalysis);
      const auto& grid_mask = r.truth.mask;
      for (const auto& plane : res.tomogram.planes) {
        const Eigen::MatrixXf por = plane.porosity.middleCols(seg.begin, seg.size());
        double mean = 0.0, worst = 0.0;
        long count = 0;
        for (long p = 0; p < por.rows(); ++p) {
          if (!grid_mask[p]) continue;
          const double m = por.row(p).cast<double>().mean();
          mean += m;
          ++count;
          worst = std::max(worst, std::abs(m - gas));
        }
        mean /= count;
        EXPECT_NEAR(mean, gas, 0.01) << plane.name << " noise " << noise;
        // Without noise every pixel is exact to the solver; with 5 % noise, the mean over 6
        // frames of a pixel scatters more than 0.01, so only the image mean is checked.
        if (noise == 0.0) EXPECT_LT(worst, 0.01) << plane.name;
      }
      // Truth: uniform, NaN outside the mask.
      for (const auto& pt : r.truth.planes)
        for (long p = 0; p < pt.porosity.rows(); ++p) {
          if (grid_mask[p])
            EXPECT_NEAR(pt.porosity(p, 0), gas, 1e-6);
          else
            EXPECT_TRUE(std::isnan(pt.porosity(p, 0)));
        }
    }
}

// A gas column along the axis of a cylindrical bed: the truth has gas (1.0) at the centre and
// the packed bed (0.4) at the wall; the capacitances fall below the packed bed's; the results
// do not depend on the number of threads nor on the batch size.
TEST(InvariantFromSimulation, ThreadsAndBatchesDoNotChangeResults) {
  BedSpec b;
  b.cylinder = 0.0125;
  const auto s = make_sim(b, 5, [](double x, double y, double, long f) {
    const double dx = x - 0.00625 - 0.0005 * f, dy = y - 0.00625;
    return dx * dx + dy * dy < 0.003 * 0.003 ? 1.0 : 0.4;
  });
  auto o = quick_options();
  o.batch_frames = 2;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto serial = sim::synthesize_from_simulation(s, "cyl.h5", pvc(), o);
  omp_set_num_threads(2);
  o.batch_frames = 16;
  const auto parallel = sim::synthesize_from_simulation(s, "cyl.h5", pvc(), o);
  omp_set_num_threads(saved);
  ASSERT_EQ(serial.run.planes.size(), parallel.run.planes.size());
  for (std::size_t p = 0; p < serial.run.planes.size(); ++p)
    EXPECT_EQ((serial.run.planes[p].capacitance - parallel.run.planes[p].capacitance).cwiseAbs().maxCoeff(), 0.0);
  const auto& ta = serial.truth.planes[0].porosity;
  const auto& tb = parallel.truth.planes[0].porosity;
  for (long k = 0; k < ta.size(); ++k)
    ASSERT_TRUE(ta(k) == tb(k) || (std::isnan(ta(k)) && std::isnan(tb(k)))) << k;
  EXPECT_EQ(serial.summary.map, "similarity s=24");

  // Truth: centre pixel gas, a wall pixel packed.
  const geometry::PixelGrid grid(pvc());
  const auto& t = serial.truth.planes[0].porosity;
  EXPECT_NEAR(t(grid.pixel_at(0.0, 0.0), 0), 1.0, 1e-6);
  EXPECT_NEAR(t(grid.pixel_at(0.13, 0.0), 0), 0.4, 1e-6);
  // Gas column lowers the capacitances (noise free copy): plane-mean normalised value < 1.
  o.noise_fraction = 0.0;
  const auto clean = sim::synthesize_from_simulation(s, "cyl.h5", pvc(), o);
  const Eigen::VectorXd cl = clean.empty.planes[0].capacitance.col(0), ch = clean.full.planes[0].capacitance.col(0);
  const auto& seg = clean.run.segment(data::kSegmentAnalysis);
  const Eigen::VectorXd c = clean.run.planes[0].capacitance.col(seg.begin);
  const double cn = ((c - cl).array() / (ch - cl).array()).mean();
  EXPECT_LT(cn, 0.95);
  EXPECT_GT(cn, 0.5);
  // Packed segments: the uniform packed bed (normalised 1).
  const Eigen::VectorXd cp = clean.run.planes[0].capacitance.col(0);
  EXPECT_NEAR(((cp - cl).array() / (ch - cl).array()).mean(), 1.0, 1e-9);
}

// The file path: the same result as the in-memory simulation, provenance names the file hash.
TEST(UnitFromSimulation, FileAndMemoryAgree) {
  BedSpec b;
  auto s = make_sim(b, 3, [](double x, double, double z, long) { return x < 0.006 && z < 0.004 ? 0.9 : 0.45; });
  s.header.scene_hash.clear();
  const auto dir = test::fresh_output_dir("from-sim-file");
  const std::string path = (dir / "sim.h5").string();
  io::SimulationWriteOptions w;
  w.precision = io::FieldPrecision::kFloat64;
  io::write_simulation_file(path, s, w);
  const auto o = quick_options();
  const auto from_file = sim::synthesize_from_simulation_file(path, pvc(), o);
  const auto mem = sim::synthesize_from_simulation(s, "mem", pvc(), o);
  EXPECT_EQ((from_file.run.planes[1].capacitance - mem.run.planes[1].capacitance).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NE(from_file.run.provenance.find("sha256:"), std::string::npos);
  EXPECT_NE(from_file.run.provenance.find("concentric s=24"), std::string::npos);
  EXPECT_NE(from_file.run.provenance.find("maxwell-garnett"), std::string::npos);
  EXPECT_NE(from_file.run.provenance.find("slices 5"), std::string::npos);
  EXPECT_NE(from_file.run.provenance.find("FD mesh 6 mm"), std::string::npos);
  ASSERT_EQ(from_file.summary.slice_layers.size(), 2u);
  EXPECT_EQ(from_file.summary.slice_layers[0].size(), 5u);
  EXPECT_NEAR(from_file.summary.bed_heights_m[0], 0.025 * 0.025 / 0.6, 1e-12);
  // The analysis frames and the truth carry the simulation's frame times (ect compare's shared axis).
  auto o1 = o;
  o1.first_frame = 1;
  const auto later = sim::synthesize_from_simulation(s, "mem", pvc(), o1);
  const auto& seg = later.run.segment(data::kSegmentAnalysis);
  EXPECT_NEAR(later.run.time_s[seg.begin], s.frame_time_s[1], 1e-12);
  EXPECT_NEAR(later.run.time_s[seg.begin + 1], s.frame_time_s[2], 1e-12);
  EXPECT_NEAR(later.truth.time_s[0], s.frame_time_s[1], 1e-12);
  EXPECT_LT(later.run.time_s[0], 0.0);  // packed-start before the simulation's frames
  std::filesystem::remove_all(dir);
}

// The instrument's jump reaches the drift check as it would on the rig (design note 3.6.4 with
// a step instead of a ramp, so the expected change is the step itself): a 2 % step between the
// packed segments passes the 5 % check, a 6 % step fails it.
TEST(VerificationFromSimulation, JumpBetweenPackedSegmentsMeetsTheDriftCheck) {
  BedSpec b;
  const auto s = make_sim(b, 4, [](double, double, double, long) { return 0.45; });
  for (const double jump : {0.02, 0.06}) {
    auto o = quick_options();
    o.noise_fraction = 0.01;
    o.jump_fraction = jump;
    o.jump_time_s = o.packed_start_s;  // at the first simulation frame
    const auto r = sim::synthesize_from_simulation(s, "jump.h5", pvc(), o);
    const auto cal = calibration::calibration_from_recordings(r.empty, r.full);
    pipeline::ReconstructRunOptions ro;
    ro.force = true;  // image anyway, to read the report
    const auto res = pipeline::reconstruct_run(r.run, coarse_sensitivity(), cal, ro);
    ASSERT_TRUE(res.summary.validated);
    for (const auto& p : res.summary.validation.planes) EXPECT_NEAR(p.plane_mean_delta, jump, 0.003) << p.name;
    EXPECT_EQ(res.summary.validation.passed, jump < 0.05) << jump;
    ro.force = false;
    if (jump > 0.05)
      EXPECT_THROW(pipeline::reconstruct_run(r.run, coarse_sensitivity(), cal, ro), pipeline::ValidationFailed);
  }
}

// --forward linear: C = C_L + (C_H - C_L) S K. The sensitivity is the derivative at the empty
// sensor, so the model is close to FD for a weak perturbation of it (a dilute bed, phi <= 0.06)
// and off for a strong one (a packed bed with a gas column). The reported error is the
// difference of the linear and the FD recordings on the check frames.
TEST(VerificationFromSimulation, LinearForwardAgreesWithFdForWeakPerturbationsOnly) {
  BedSpec b;
  b.cylinder = 0.0125;
  auto column = [](double x, double y, double gas_in, double gas_out) {
    const double dx = x - 0.00625, dy = y - 0.00625;
    return dx * dx + dy * dy < 0.003 * 0.003 ? gas_in : gas_out;
  };
  const auto weak = make_sim(b, 2, [&](double x, double y, double, long f) { return column(x, y, 1.0, 0.94 + 0.01 * f); });
  const auto strong = make_sim(b, 2, [&](double x, double y, double, long f) { return column(x, y, 1.0, 0.4 + 0.01 * f); });
  auto o = quick_options();
  o.noise_fraction = 0.0;
  o.forward = sim::ForwardModel::kLinear;
  o.linear_check_every = 1;
  o.sensitivity = std::shared_ptr<const data::SensitivityMatrix>(&coarse_sensitivity(), [](const auto*) {});
  auto fd = o;
  fd.forward = sim::ForwardModel::kFd;
  std::array<sim::LinearForwardError, 2> err;
  for (int k = 0; k < 2; ++k) {
    const auto& s = k == 0 ? weak : strong;
    const auto lin = sim::synthesize_from_simulation(s, "lin.h5", pvc(), o);
    const auto ref = sim::synthesize_from_simulation(s, "fd.h5", pvc(), fd);
    err[k] = lin.summary.linear_error;
    EXPECT_EQ(err[k].frames, 2);
    EXPECT_EQ(lin.summary.forward, "linear");
    EXPECT_NE(lin.run.provenance.find("forward linear"), std::string::npos);
    // The reported max |dCn| is that of the two recordings' analysis frames.
    const auto& seg = lin.run.segment(data::kSegmentAnalysis);
    double worst = 0.0;
    for (std::size_t p = 0; p < lin.run.planes.size(); ++p) {
      const Eigen::MatrixXd cl = lin.run.planes[p].capacitance.middleCols(seg.begin, seg.size());
      const Eigen::MatrixXd cf = ref.run.planes[p].capacitance.middleCols(seg.begin, seg.size());
      const Eigen::VectorXd dc = ref.run.planes[p].capacitance.col(0) - lin.empty.planes[p].capacitance.col(0);
      for (long f = 0; f < cl.cols(); ++f)
        worst = std::max(worst, ((cl.col(f) - cf.col(f)).array() / dc.array()).abs().maxCoeff());
      // Packed segments and calibrations are FD in both modes.
      EXPECT_EQ((lin.full.planes[p].capacitance - ref.full.planes[p].capacitance).cwiseAbs().maxCoeff(), 0.0);
    }
    EXPECT_NEAR(err[k].cn_max, worst, 1e-6 * worst + 1e-12);
    EXPECT_GT(err[k].cn_rms, 0.0);
    EXPECT_LE(err[k].cn_rms, err[k].cn_max);
    RecordProperty(k == 0 ? "weak_cn_max" : "strong_cn_max", std::to_string(err[k].cn_max));
    RecordProperty(k == 0 ? "weak_porosity_rms" : "strong_porosity_rms", std::to_string(err[k].porosity_rms));
  }
  EXPECT_LT(err[0].cn_max, 0.01);
  EXPECT_GT(err[1].cn_max, 5.0 * err[0].cn_max);
  EXPECT_GT(err[1].porosity_rms, 3.0 * err[0].porosity_rms);
  // Every frame but the checks skips FD: 2 frames checked at every 2nd -> 1.
  o.linear_check_every = 2;
  EXPECT_EQ(sim::synthesize_from_simulation(strong, "lin.h5", pvc(), o).summary.linear_error.frames, 1);
}

// Resolution loss (chapter-7 hypothesis): a field of independent cell values, finer than the
// pixels once mapped (40 x 40 cells of 0.31 mm -> 7.5 mm at the sensor against 9.4 mm pixels),
// loses variance when averaged onto the pixels and over the electrode length's slices; its
// mean stays.
TEST(KnownAnswerFromSimulation, PdfVarianceFallsFromSimulationCellsToPixelTruth) {
  BedSpec b;
  b.nx = b.ny = 40;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.35, 0.95);
  const long frames = 2, cells = b.nx * b.ny * b.nz;
  std::vector<double> values(static_cast<std::size_t>(cells * frames));
  for (double& v : values) v = u(rng);
  const auto s = make_sim(b, frames, [&](double x, double y, double z, long f) {
    const long ix = static_cast<long>(x / b.width * b.nx), iy = static_cast<long>(y / b.depth * b.ny),
               iz = static_cast<long>(z / b.height * b.nz);
    return values[static_cast<std::size_t>(f * cells + (iz * b.ny + iy) * b.nx + ix)];
  });
  auto o = quick_options();
  o.noise_fraction = 0.0;
  const auto r = sim::synthesize_from_simulation(s, "random.h5", pvc(), o);
  ASSERT_FALSE(r.summary.slice_layers.empty());
  auto mean_var = [](const std::vector<double>& v) {
    double m = 0.0, q = 0.0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) q += (x - m) * (x - m);
    return std::pair{m, q / static_cast<double>(v.size())};
  };
  for (std::size_t p = 0; p < r.truth.planes.size(); ++p) {
    // The simulation's cells in the plane's layers (every cell of the box maps into the pipe).
    std::vector<double> sim_cells, pixels;
    std::vector<long> layers = r.summary.slice_layers[p];
    std::sort(layers.begin(), layers.end());
    layers.erase(std::unique(layers.begin(), layers.end()), layers.end());
    for (long f = 0; f < frames; ++f) {
      for (long iz : layers)
        for (long c = 0; c < b.nx * b.ny; ++c) sim_cells.push_back(s.porosity(iz * b.nx * b.ny + c, f));
      const auto& t = r.truth.planes[p].porosity;
      for (long px = 0; px < t.rows(); ++px)
        if (r.truth.mask[static_cast<std::size_t>(px)]) pixels.push_back(t(px, f));
    }
    const auto [ms, vs] = mean_var(sim_cells);
    const auto [mt, vt] = mean_var(pixels);
    RecordProperty("variance_sim_" + std::to_string(p), std::to_string(vs));
    RecordProperty("variance_truth_" + std::to_string(p), std::to_string(vt));
    EXPECT_NEAR(vs, 0.03, 0.003);        // uniform on [0.35, 0.95]: 0.6^2 / 12
    EXPECT_LT(vt, 0.6 * vs) << "plane " << p;
    EXPECT_NEAR(mt, ms, 0.01) << "plane " << p;
  }
}
