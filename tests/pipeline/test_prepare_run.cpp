// pipeline::prepare_run, the preparation `ect validate` and `ect reconstruct` share, and
// the gas permittivity of the concentration model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "ect/calibration/build.hpp"
#include "ect/calibration/gas.hpp"
#include "ect/core/error.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sim/synthetic_recording.hpp"
#include "known_answer_world.hpp"
#include "support/support.hpp"

using namespace ect;
using ect::known_answer::world;

namespace {

struct Runs {
  sim::SyntheticRun ok, drifted;
  data::Calibration calibration;
  Runs() : ok(make(0.015)), drifted(make(0.2)), calibration(calibration::calibration_from_recordings(ok.empty, ok.full)) {}
  static sim::SyntheticRun make(double drift) {
    sim::SyntheticRunOptions o = test::short_synthetic_run(drift, 2);
    o.jump_fraction = 0.0;
    return sim::make_synthetic_run(world().sensor, o);
  }
};
const Runs& runs() {
  static const Runs r;
  return r;
}

data::Recording at(data::Recording r, double pressure_pa, double temperature_k) {
  r.conditions.pressure_pa = pressure_pa;
  r.conditions.temperature_k = temperature_k;
  return r;
}

// The validation reconstruct_run reaches (from its summary, or from the refusal).
calibration::ValidationReport reconstruct_validation(const data::Recording& rec, const data::SensitivityMatrix& s,
                                                     const pipeline::ReconstructRunOptions& o) {
  try {
    return pipeline::reconstruct_run(rec, s, runs().calibration, o).summary.validation;
  } catch (const pipeline::ValidationFailed& e) {
    return e.report();
  }
}

}  // namespace

TEST(InvariantPrepareRun, ReconstructRunReachesThePreparedVerdict) {
  data::SensitivityMatrix no_gas = world().s;
  no_gas.gas_derivative.resize(0);  // a sensitivity without dC/deps_gas
  struct Case {
    const char* name;
    data::Recording rec;
    const data::SensitivityMatrix* s;
    int median;
    bool expect_pass;
  };
  const auto& r = runs();
  const Case cases[] = {
      {"pass", r.ok.run, &world().s, 1, true},
      {"fail", r.drifted.run, &world().s, 1, false},
      {"pass, median 5", r.ok.run, &world().s, 5, true},
      {"fail, median 5", r.drifted.run, &world().s, 5, false},
      {"pass, 330 K, 3 bar", at(r.ok.run, 3e5, 330.0), &world().s, 1, true},
      {"fail, 330 K, 3 bar", at(r.drifted.run, 3e5, 330.0), &world().s, 1, false},
      {"pass, 3 bar, no gas derivative", at(r.ok.run, 3e5, 293.15), &no_gas, 1, true},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    pipeline::ReconstructRunOptions o;
    o.preparation.median_window = c.median;
    const auto prep = pipeline::prepare_run(c.rec, r.calibration, c.s, o.preparation);
    ASSERT_TRUE(prep.validated);
    EXPECT_EQ(prep.validation.passed, c.expect_pass);
    EXPECT_EQ(prep.validation.to_json(), reconstruct_validation(c.rec, *c.s, o).to_json());
  }
}

TEST(InvariantPrepareRun, TemperatureMedianAndPressureChangeTheFigures) {
  // The edge cases above are edges: each input changes the verdict's figures.
  const auto& r = runs();
  const pipeline::RunPreparationOptions o;
  const auto base = pipeline::prepare_run(at(r.ok.run, 3e5, 293.15), r.calibration, &world().s, o);
  const auto warm = pipeline::prepare_run(at(r.ok.run, 3e5, 330.0), r.calibration, &world().s, o);
  const auto one_bar = pipeline::prepare_run(r.ok.run, r.calibration, &world().s, o);
  EXPECT_TRUE(base.pressure_corrected);
  EXPECT_FALSE(one_bar.pressure_corrected);
  EXPECT_NE(base.validation.planes[0].start_offset, warm.validation.planes[0].start_offset);
  EXPECT_NE(base.validation.planes[0].start_offset, one_bar.validation.planes[0].start_offset);
  pipeline::RunPreparationOptions median = o;
  median.median_window = 5;
  const auto filtered = pipeline::prepare_run(r.ok.run, r.calibration, &world().s, median);
  ASSERT_TRUE(filtered.filtered.has_value());
  EXPECT_LT(filtered.recording().frame_count(), r.ok.run.frame_count());  // decimated
  EXPECT_NE(filtered.validation.planes[0].max_abs_delta, one_bar.validation.planes[0].max_abs_delta);
}

TEST(InvariantPrepareRun, MissingGasDerivativeOrSensitivityIsANoteNotAnError) {
  const auto& r = runs();
  const data::Recording rec = at(r.ok.run, 3e5, 293.15);
  data::SensitivityMatrix no_gas = world().s;
  no_gas.gas_derivative.resize(0);
  const auto a = pipeline::prepare_run(rec, r.calibration, &no_gas, {});
  const auto b = pipeline::prepare_run(rec, r.calibration, nullptr, {});
  EXPECT_FALSE(a.pressure_corrected);
  EXPECT_FALSE(b.pressure_corrected);
  ASSERT_FALSE(a.notes.empty());
  ASSERT_FALSE(b.notes.empty());
  EXPECT_NE(a.notes[0].find("no gas derivative"), std::string::npos) << a.notes[0];
  EXPECT_NE(b.notes[0].find("no sensitivity file"), std::string::npos) << b.notes[0];
  // Without the correction both see the same (uncorrected) calibration.
  EXPECT_EQ(a.validation.to_json(), b.validation.to_json());
  EXPECT_EQ(b.packing_fraction, 0.0);  // unknown without a sensitivity file
  EXPECT_EQ(a.packing_fraction, world().sensor.packing_fraction);
}

TEST(BadInputPrepareRun, RecordingWithoutPackedSegmentsIsNotValidated) {
  const auto prep = pipeline::prepare_run(runs().ok.empty, runs().calibration, &world().s, {});
  EXPECT_FALSE(prep.validated);
  ASSERT_FALSE(prep.notes.empty());
  EXPECT_NE(prep.notes.back().find("drift check and drift correction skipped"), std::string::npos);
}

TEST(KnownAnswerGasPermittivity, ConcentrationModelUsesTheRecordingsGasPressureAndTemperature) {
  data::Recording rec = runs().ok.run;
  rec.conditions.gas = "nitrogen";
  rec.conditions.pressure_pa = 20e5;
  rec.conditions.temperature_k = ect::kReferenceTemperatureK;
  // Thesis Table 3.1: 20 bar -> 1.0112 = 20 (1.00056 - 1) + 1.
  EXPECT_NEAR(pipeline::concentration_gas_permittivity(rec, false), 1.0112, 1e-12);
  rec.conditions.temperature_k = 2 * ect::kReferenceTemperatureK;  // half the number density
  EXPECT_NEAR(pipeline::concentration_gas_permittivity(rec, false), 1.0056, 1e-12);
  EXPECT_EQ(pipeline::concentration_gas_permittivity(rec, true), calibration::GasReference{}.permittivity);
  rec.conditions.gas = "argon";
  try {
    pipeline::concentration_gas_permittivity(rec, false);
    FAIL() << "expected DataError for a gas without a permittivity model";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("gas 'argon' has no permittivity model (known: air, nitrogen)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(pipeline::concentration_gas_permittivity(rec, true), calibration::GasReference{}.permittivity);
}

TEST(InvariantGasPermittivity, ConstantSwitchHoldsTheConcentrationModelAt1Bar) {
  // At 3 bar the default model uses eps_g(3 bar); the switch holds it at the 1 bar value.
  const data::Recording rec = at(runs().ok.run, 3e5, ect::kReferenceTemperatureK);
  pipeline::ReconstructRunOptions o;
  o.segment = data::kSegmentPackedStart;
  const auto from_conditions = pipeline::reconstruct_run(rec, world().s, runs().calibration, o);
  o.constant_gas_permittivity = true;
  const auto held = pipeline::reconstruct_run(rec, world().s, runs().calibration, o);
  const auto k_low = [](const pipeline::ReconstructRunResult& r) {
    return nlohmann::json::parse(r.tomogram.parameters_json)["k_low"].get<double>();
  };
  EXPECT_NEAR(k_low(from_conditions), 1.0 + 3 * (calibration::GasReference{}.permittivity - 1.0), 1e-12);
  EXPECT_EQ(k_low(held), calibration::GasReference{}.permittivity);
  // The images share the permittivity K; the porosity differs through K_L and K_H.
  const auto& mask = held.tomogram.mask;
  const auto max_diff = [&mask](const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
    double d = 0.0;
    for (Eigen::Index f = 0; f < a.cols(); ++f)
      for (Eigen::Index p = 0; p < a.rows(); ++p)
        if (mask[static_cast<std::size_t>(p)]) d = std::max(d, static_cast<double>(std::abs(a(p, f) - b(p, f))));
    return d;
  };
  EXPECT_EQ(max_diff(from_conditions.tomogram.planes[0].permittivity, held.tomogram.planes[0].permittivity), 0.0);
  EXPECT_GT(max_diff(from_conditions.tomogram.planes[0].porosity, held.tomogram.planes[0].porosity), 1e-6);
}
