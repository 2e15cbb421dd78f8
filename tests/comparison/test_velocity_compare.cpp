// Twin-plane velocity of a tomogram against the rise velocity of the simulated bubbles
// (comparison/velocity_compare.hpp), on a field with spherical bubbles rising at a known
// velocity and a tomogram whose planes see that field's layers at the mapped heights.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "../analysis/synthetic.hpp"
#include "ect/comparison/compare.hpp"
#include "ect/core/error.hpp"
#include "ect/geometry/sensor.hpp"
#include "support/support.hpp"

namespace cmp = ect::comparison;
using namespace ect;

namespace {

constexpr double kRise = 0.2;      // bubble rise velocity in the bed [m/s]
constexpr double kScale = 2.5;     // sensor length per bed length
constexpr double kRadius = 4e-3;   // bubble radius [m]
constexpr double kEmulsion = 0.4;
constexpr long kFrames = 200;      // 2 s at 100 Hz

// 16 x 16 x 60 cells of 1 mm; bubbles born at z = -r at irregular times rise at kRise
// through an emulsion of gas fraction 0.4; bed height 0.055 m.
io::SimulationFile rising_bubbles() {
  io::SimulationFile f;
  auto& h = f.header;
  h.scene_text = "[time]\nstartup_s = 0.0\n[particles]\npacked_height_m = 0.05\n";
  h.grid.cells = {16, 16, 60};
  h.grid.lo_m = {0.0, 0.0, 0.0};
  h.grid.hi_m = {0.016, 0.016, 0.06};
  h.pressure_pa = 1e5;
  h.temperature_k = 293.15;
  h.frame_interval_s = 0.01;
  const double births[] = {-0.2, -0.07, 0.05, 0.23, 0.34, 0.52, 0.61, 0.80, 0.97, 1.05, 1.21, 1.40, 1.49, 1.66, 1.83};
  f.frame_time_s = Eigen::VectorXd::LinSpaced(kFrames, 0.0, (kFrames - 1) * 0.01);
  f.porosity.setConstant(h.grid.cell_count(), kFrames, kEmulsion);
  for (long k = 0; k < kFrames; ++k) {
    const double t = f.frame_time_s[k];
    for (double b : births) {
      const double zc = -kRadius + (t - b) * kRise;
      for (long iz = 0; iz < 60; ++iz)
        for (long iy = 0; iy < 16; ++iy)
          for (long ix = 0; ix < 16; ++ix) {
            const double dx = (ix + 0.5) * 1e-3 - 0.008, dy = (iy + 0.5) * 1e-3 - 0.008, dz = (iz + 0.5) * 1e-3 - zc;
            if (dx * dx + dy * dy + dz * dz < kRadius * kRadius) f.porosity(h.grid.cell_index(ix, iy, iz), k) = 1.0;
          }
    }
  }
  f.bed_height_time_s = f.frame_time_s;
  f.bed_height_m = Eigen::VectorXd::Constant(kFrames, 0.055);
  return f;
}

// Two planes P1, P2 of the 30 cm sensor (z 0.025 and 0.075 m): each frame's image is the
// mean gas fraction of the cell layer at the plane's bed height z_p / kScale.
data::Tomogram plane_tomogram(const io::SimulationFile& f, const geometry::Sensor& sensor) {
  const auto& g = f.header.grid;
  auto layer_mean = [&](double z_bed, long k) {
    const long iz = static_cast<long>(z_bed / 1e-3);
    double s = 0.0;
    for (long iy = 0; iy < 16; ++iy)
      for (long ix = 0; ix < 16; ++ix) s += f.porosity(g.cell_index(ix, iy, iz), k);
    return static_cast<float>(s / 256.0);
  };
  auto t = test::make_tomogram(kFrames, 2, [&](int p, int, long k) {
    return layer_mean(sensor.planes[static_cast<std::size_t>(p)].z_m / kScale, k);
  });
  t.sensor = sensor;
  t.sensor_name = sensor.name;
  return t;
}

const geometry::Sensor& pvc() {
  static const geometry::Sensor s = geometry::load_sensor(test::source_path("sensors/pvc300-12e.toml"));
  return s;
}

}  // namespace

TEST(KnownAnswerVelocityCompare, TwinPlaneVelocityIsTheScaledBubbleRiseVelocity) {
  const auto sim = rising_bubbles();
  const auto tomo = plane_tomogram(sim, pvc());
  cmp::CompareOptions o;
  o.velocity_options.length_scale = kScale;
  const cmp::ComparisonReport r = cmp::compare(tomo, sim, &tomo, o);
  ASSERT_TRUE(r.velocity.has_value()) << r.velocity_skipped;
  const cmp::VelocityComparison& v = *r.velocity;
  EXPECT_EQ(v.lower_plane, "P1");
  EXPECT_EQ(v.upper_plane, "P2");
  EXPECT_EQ(v.length_scale_source, "option");
  EXPECT_NEAR(v.bed_lower_m, 0.025 / kScale, 1e-12);
  EXPECT_NEAR(v.bed_upper_m, 0.075 / kScale, 1e-12);
  ASSERT_TRUE(v.tomogram.overall.valid) << v.tomogram.overall.flag;
  EXPECT_NEAR(v.tomogram.overall.velocity_m_s, kScale * kRise, 0.02 * kScale * kRise);
  ASSERT_TRUE(v.truth.has_value());
  EXPECT_DOUBLE_EQ(v.truth->overall.velocity_m_s, v.tomogram.overall.velocity_m_s);
  EXPECT_EQ(v.simulation_frames, kFrames);
  EXPECT_GT(v.simulation_pairs, 50);  // about 10 frames per bubble between the planes
  EXPECT_NEAR(v.simulation_rise_velocity_m_s, kRise, 0.02 * kRise);
  EXPECT_LT(v.simulation_rise_velocity_std_m_s, 0.05 * kRise);
  EXPECT_NEAR(v.simulation_rise_velocity_sensor_m_s, kScale * v.simulation_rise_velocity_m_s, 1e-12);
  EXPECT_NEAR(v.ratio, 1.0, 0.03);
  EXPECT_TRUE(v.note.empty()) << v.note;
  RecordProperty("tomogram_velocity", std::to_string(v.tomogram.overall.velocity_m_s));
  RecordProperty("bubble_velocity", std::to_string(v.simulation_rise_velocity_m_s));
  RecordProperty("pairs", std::to_string(v.simulation_pairs));
  const nlohmann::json j = cmp::to_json(r);
  EXPECT_NEAR(j["velocity"]["ratio"].get<double>(), v.ratio, 1e-12);
  EXPECT_NE(cmp::summary_text(r).find("velocity P1->P2"), std::string::npos);
}

TEST(KnownAnswerVelocityCompare, WrongLengthScaleShowsInTheRatio) {
  // Heights and velocities scale together: twice the scale looks at other layers
  // (0.0125 and 0.0375 m) of the same bubbles and doubles the sensor-unit velocity.
  const auto sim = rising_bubbles();
  const auto tomo = plane_tomogram(sim, pvc());
  cmp::CompareOptions o;
  o.velocity_options.length_scale = 2.0 * kScale;
  const auto r = cmp::compare(tomo, sim, nullptr, o);
  ASSERT_TRUE(r.velocity.has_value());
  EXPECT_NEAR(r.velocity->simulation_rise_velocity_m_s, kRise, 0.03 * kRise);
  EXPECT_NEAR(r.velocity->ratio, 0.5, 0.03);
}

TEST(UnitVelocityCompare, LengthScaleFromTheSynthesisProvenance) {
  const std::string rel = "libect 0.1 sim::synthesize_from_simulation: simulation a.h5 (model tfm, scene_hash x, "
                          "frames 0..9), map extrude s=12, heights relative H0 0.05 m / 0.6 m, rule parallel";
  ASSERT_TRUE(cmp::length_scale_from_provenance(rel).has_value());
  EXPECT_NEAR(*cmp::length_scale_from_provenance(rel), 12.0, 1e-12);
  const std::string sc = "libect 0.1 sim::synthesize_from_simulation: simulation b (model dpm), map similarity s=24, "
                         "heights scale 1/s, rule maxwell-garnett";
  ASSERT_TRUE(cmp::length_scale_from_provenance(sc).has_value());
  EXPECT_NEAR(*cmp::length_scale_from_provenance(sc), 24.0, 1e-12);
  EXPECT_FALSE(cmp::length_scale_from_provenance("pipeline::reconstruct_run").has_value());
  EXPECT_FALSE(cmp::length_scale_from_provenance("heights relative H0 0 m / 0.6 m").has_value());
}

TEST(UnitVelocityCompare, TruthProvenanceGivesTheScaleAndUnknownScaleIsANote) {
  const auto sim = rising_bubbles();
  const auto tomo = plane_tomogram(sim, pvc());
  auto truth = tomo;
  truth.provenance = "x, map concentric s=9, heights relative H0 0.024 m / 0.06 m, rule parallel";
  auto r = cmp::compare(tomo, sim, &truth, {});
  ASSERT_TRUE(r.velocity.has_value());
  EXPECT_EQ(r.velocity->length_scale_source, "truth provenance");
  EXPECT_NEAR(r.velocity->length_scale, kScale, 1e-12);
  r = cmp::compare(tomo, sim, nullptr, {});
  ASSERT_TRUE(r.velocity.has_value());
  EXPECT_TRUE(std::isnan(r.velocity->ratio));
  EXPECT_EQ(r.velocity->simulation_pairs, 0);
  EXPECT_NE(r.velocity->note.find("length scale unknown"), std::string::npos);
  EXPECT_TRUE(r.velocity->tomogram.overall.valid);  // the ECT side is still reported
}

TEST(BadInputVelocityCompare, SkippedWithoutHeightsAndBadOptionsNamed) {
  const auto sim = rising_bubbles();
  auto tomo = plane_tomogram(sim, pvc());
  tomo.sensor.reset();
  auto r = cmp::compare(tomo, sim, nullptr, {});
  EXPECT_FALSE(r.velocity.has_value());
  EXPECT_NE(r.velocity_skipped.find("no sensor group"), std::string::npos);
  cmp::CompareOptions o;
  o.velocity = false;
  r = cmp::compare(tomo, sim, nullptr, o);
  EXPECT_TRUE(r.velocity_skipped.empty());
  o.velocity = true;
  o.velocity_options.length_scale = -1.0;
  try {
    o.validate();
    FAIL() << "negative length_scale accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("length_scale = -1"), std::string::npos) << e.what();
  }
  o.velocity_options.length_scale = kScale;
  o.velocity_options.upper_plane = "P9";
  const auto with_sensor = plane_tomogram(sim, pvc());
  EXPECT_THROW(cmp::compare(with_sensor, sim, nullptr, o), OptionError);
}
