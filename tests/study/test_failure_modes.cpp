// Where reconstruction methods fail, and that the toolkit notices (project issue 5):
// divergence above 2/sigma_max^2, noise amplification of weak regularisation,
// semiconvergence under noise and the discrepancy principle, concentration models at
// and beyond the ends of their range, and sensitivity matrices used with the wrong sensor.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "ect/concentration/concentration.hpp"
#include "ect/core/error.hpp"
#include "ect/io/sensitivity_file.hpp"
#include "ect/reconstruct/reconstructor.hpp"
#include "study_fixtures.hpp"

using namespace ect;
using namespace ect::study_test;
namespace rc = ect::reconstruct;
namespace fs = std::filesystem;

namespace {

template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception)";
}

rc::ReconstructionOptions landweber(int iterations, double relative_relaxation) {
  rc::ReconstructionOptions o;
  o.method = rc::Method::kLandweber;
  o.iterations = iterations;
  o.relaxation = relative_relaxation;
  o.relaxation_mode = rc::ParameterMode::kRelative;
  return o;
}

// Mean relative image error over the frames of `cn` (phantom j = column / copies).
double mean_error(const Eigen::MatrixXd& k, const PhantomData& d, int copies) {
  const geometry::PixelGrid grid(pvc());
  double sum = 0.0;
  for (Eigen::Index f = 0; f < k.cols(); ++f)
    sum += sim::compare_images(k.col(f), d.truth[static_cast<std::size_t>(f / copies)], grid).relative_error;
  return sum / static_cast<double>(k.cols());
}

}  // namespace

// --- Landweber above the stability limit -------------------------------------------

TEST(InvariantDivergence, RelaxationAboveLimitIsRefusedUnlessAllowed) {
  for (auto method : {rc::Method::kLandweber, rc::Method::kProjectedLandweber}) {
    auto o = landweber(50, 1.2);
    o.method = method;
    const std::string msg = error_of<OptionError>([&] { rc::Reconstructor r(pvc_masked(), o); });
    EXPECT_NE(msg.find("relaxation = 1.2"), std::string::npos) << rc::to_string(method) << ": " << msg;
    o.relaxation_mode = rc::ParameterMode::kAbsolute;
    const rc::Reconstructor ok(pvc_masked(), landweber(50, 0.5));
    o.relaxation = 1.01 * ok.relaxation_limit();
    EXPECT_THROW(rc::Reconstructor(pvc_masked(), o), OptionError) << rc::to_string(method);
  }
}

TEST(InvariantDivergence, UnprojectedLandweberAboveLimitIsReportedDivergent) {
  const auto& d = pvc_phantom_data();
  const Eigen::MatrixXd cn = noisy_normalised(d, 0.01, 2, 7);
  auto o = landweber(200, 1.2);
  o.allow_divergent = true;
  const rc::Reconstructor r(pvc_masked(), o);
  EXPECT_TRUE(r.explicit_iteration());
  EXPECT_EQ(r.linear_operator(), nullptr);
  Eigen::MatrixXd k;
  const auto s = r.reconstruct(cn, k);
  EXPECT_TRUE(s.diverged);
  EXPECT_EQ(s.diverged_frames, cn.cols());
  EXPECT_GT(s.max_residual_growth, o.divergence_factor);

  // Just below the limit the same iteration is monotone and nothing is flagged.
  auto below = landweber(200, 0.98);
  below.allow_divergent = true;
  below.stopping = rc::StoppingRule::kDiscrepancy;  // forces the explicit iteration
  below.noise_level = 1e-9;                         // never reached: runs all 200 updates
  const rc::Reconstructor rb(pvc_masked(), below);
  ASSERT_TRUE(rb.explicit_iteration());
  const auto sb = rb.reconstruct(cn, k);
  EXPECT_FALSE(sb.diverged);
  EXPECT_EQ(sb.diverged_frames, 0);
  EXPECT_LE(sb.max_residual_growth, 1.0 + 1e-9);
  EXPECT_TRUE(k.allFinite());
}

TEST(InvariantDivergence, ProjectionKeepsTheIterateBoundedAboveTheLimit) {
  const auto& d = pvc_phantom_data();
  const Eigen::MatrixXd cn = noisy_normalised(d, 0.01, 2, 8);
  auto o = landweber(200, 1.5);
  o.method = rc::Method::kProjectedLandweber;
  o.allow_divergent = true;
  const rc::Reconstructor r(pvc_masked(), o);
  Eigen::MatrixXd k;
  r.reconstruct(cn, k);
  ASSERT_TRUE(k.allFinite());
  EXPECT_GE(k.minCoeff(), 0.0);
  EXPECT_LE(k.maxCoeff(), 1.0);
}

// --- Noise amplification of weak regularisation -------------------------------------

TEST(InvariantNoiseGain, TikhonovGainGrowsAsTShrinksUpToOneOverSigmaMin) {
  const rc::Reconstructor probe(pvc_masked(), landweber(1, 0.5));
  const auto& sv = probe.singular_values();
  const double smax = sv[0], smin = sv[sv.size() - 1];
  EXPECT_NEAR(probe.condition_number(), smax / smin, 1e-9 * smax / smin);
  EXPECT_GT(probe.condition_number(), 1e2);  // S is ill-conditioned: the reason for regularisation

  // A fixed pure-noise frame: ||R(t) z|| must grow strictly as t falls (every SVD
  // component sigma/(sigma^2 + t) |u^T z| grows).
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 0.01);
  Eigen::MatrixXd z(pvc_masked().rows(), 1);
  for (Eigen::Index m = 0; m < z.rows(); ++m) z(m, 0) = normal(rng);

  double last_gain = 0.0, last_out = 0.0;
  for (double t : {1e2, 1.0, 1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12}) {
    rc::ReconstructionOptions o;
    o.method = rc::Method::kTikhonov;
    o.tikhonov_t = t;
    const rc::Reconstructor r(pvc_masked(), o);
    const double gain = r.noise_gain();
    EXPECT_GT(gain, last_gain) << "t = " << t;
    EXPECT_LE(gain, (1.0 + 1e-9) / (2.0 * std::sqrt(r.tikhonov_t()))) << "t = " << t;  // max of s/(s^2+t)
    EXPECT_LE(gain, (1.0 + 1e-9) / smin) << "t = " << t;
    Eigen::MatrixXd k;
    r.reconstruct(z, k);
    EXPECT_GT(k.norm(), last_out) << "t = " << t;
    last_gain = gain;
    last_out = k.norm();
  }
  // t far below sigma_min^2: the plain pseudo-inverse, gain 1/sigma_min.
  EXPECT_NEAR(last_gain * smin, 1.0, 1e-3);
}

TEST(InvariantNoiseGain, LandweberGainGrowsWithIterationsUpToOneOverSigmaMin) {
  const rc::Reconstructor probe(pvc_masked(), landweber(1, 0.45));
  const auto& sv = probe.singular_values();
  const double smin = sv[sv.size() - 1];
  double last = 0.0;
  for (int n : {1, 10, 100, 1000, 10000, 100000, 1000000}) {
    const rc::Reconstructor r(pvc_masked(), landweber(n, 0.45));
    const double gain = r.noise_gain();
    EXPECT_GT(gain, last) << "N = " << n;
    // Filter f/sigma with f = 1-(1-L s^2)^N <= min(1, N L s^2): gain <= min(1/smin, sqrt(N L)).
    EXPECT_LE(gain, (1.0 + 1e-9) * std::min(1.0 / smin, std::sqrt(n * r.relaxation()))) << "N = " << n;
    last = gain;
  }
  // Keeping every singular value (huge N) approaches the pseudo-inverse only if
  // N L smin^2 >> 1; report how close 10^6 steps get.
  const rc::Reconstructor r(pvc_masked(), landweber(1000000, 0.45));
  const double f_min = rc::landweber_filter(r.relaxation(), smin, 1000000);
  EXPECT_GE(last * smin, f_min * (1.0 - 1e-9));
}

// --- Semiconvergence and the discrepancy principle ----------------------------------

TEST(KnownAnswerSemiconvergence, ErrorFallsThenRisesAndDiscrepancyStopsNearTheMinimum) {
  const auto& d = pvc_phantom_data();
  const int copies = 6;
  const double level = 0.05;
  const Eigen::MatrixXd cn = noisy_normalised(d, level, copies, 2024);
  const std::vector<int> grid_n{1, 2, 3, 5, 8, 12, 20, 30, 50, 80, 120, 200, 300, 500, 800, 1200, 2000, 3000, 5000};
  std::vector<double> err;
  for (int n : grid_n) {
    const rc::Reconstructor r(pvc_masked(), landweber(n, 0.5));
    Eigen::MatrixXd k;
    r.reconstruct(cn, k);
    err.push_back(mean_error(k, d, copies));
  }
  const auto best = std::min_element(err.begin(), err.end()) - err.begin();
  const double e_min = err[static_cast<std::size_t>(best)];
  const int n_opt = grid_n[static_cast<std::size_t>(best)];
  std::ostringstream trace;
  for (std::size_t i = 0; i < grid_n.size(); ++i) trace << grid_n[i] << ":" << err[i] << " ";
  // Falls, then rises: an interior minimum, clearly below both ends.
  EXPECT_GT(best, 0) << trace.str();
  EXPECT_LT(best, static_cast<long>(grid_n.size()) - 1) << trace.str();
  EXPECT_GT(err.front(), 1.1 * e_min) << trace.str();
  EXPECT_GT(err.back(), 1.2 * e_min) << trace.str();

  // Discrepancy principle with the known noise level: explicit Landweber stops per frame.
  auto o = landweber(5000, 0.5);
  o.stopping = rc::StoppingRule::kDiscrepancy;
  o.noise_level = level;
  const rc::Reconstructor r(pvc_masked(), o);
  Eigen::MatrixXd k;
  const auto s = r.reconstruct(cn, k);
  const double e_dp = mean_error(k, d, copies);
  std::cout << "[semiconvergence] " << trace.str() << "\n[discrepancy] mean iterations " << s.iterations_mean
            << " (min " << s.iterations_min << ", max " << s.iterations_max << "), error " << e_dp
            << "; optimum N " << n_opt << " error " << e_min << "\n";
  EXPECT_EQ(s.stopped_early_frames, cn.cols());
  EXPECT_LT(e_dp, 1.15 * e_min) << trace.str();
  EXPECT_LT(s.iterations_mean, 4.0 * n_opt);
  EXPECT_GT(s.iterations_mean, n_opt / 4.0);
}

// --- Concentration models at and beyond the ends of their range ---------------------

TEST(InvariantConcentrationEdges, NoNonFiniteLeakAndOutOfRangePixelsAreCounted) {
  const double big = std::numeric_limits<double>::max(), inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> values{0.0,  1.0,   -0.0, 1e-300, -1e-300, std::nextafter(1.0, 2.0),
                                   0.5,  -0.3,  1.3,  -10.0,  10.0,    1e300,
                                   -big, big,   nan,  inf,    -inf};
  long below = 0, above = 0, non_finite = 0;
  for (double v : values) {
    if (!std::isfinite(v)) ++non_finite;
    else if (v < 0) ++below;
    else if (v > 1) ++above;
  }
  for (double k_high : {1.750224, 4.0004, 1.00056 * (1.0 + 1e-9), 1.00056 * (1.0 + 1e-15)}) {
    for (const auto& [model, model_name] : concentration::kConcentrationModelNames) {
      for (auto policy : {concentration::RangePolicy::kClamp, concentration::RangePolicy::kExtrapolate}) {
        concentration::ConcentrationOptions o;
        o.model = model;
        o.k_high = k_high;
        o.range_policy = policy;
        o.extrapolation_limit = 0.25;  // series at K = 4 needs limit < 1/3
        const concentration::ConcentrationConverter conv(o);
        Eigen::MatrixXd block = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<long>(values.size()));
        const Eigen::MatrixXd in = block;
        const auto s = conv.convert(block, concentration::ConcentrationQuantity::kPorosity);
        const std::string where = std::string(model_name) + " " + concentration::to_string(policy) +
                                  " K_H = " + std::to_string(k_high);
        EXPECT_EQ(s.values, static_cast<long>(values.size())) << where;
        EXPECT_EQ(s.non_finite, non_finite) << where;
        EXPECT_EQ(s.clamped_low, below) << where;
        EXPECT_EQ(s.clamped_high, above) << where;
        for (Eigen::Index i = 0; i < in.rows(); ++i) {
          EXPECT_EQ(std::isfinite(block(i, 0)), std::isfinite(in(i, 0))) << where << " K_EN = " << in(i, 0);
        }
        // The ends of the range are exact: K_EN = 0 -> porosity 1, K_EN = 1 -> 1 - alpha.
        EXPECT_DOUBLE_EQ(block(0, 0), 1.0) << where;
        EXPECT_NEAR(block(1, 0), 1.0 - o.packing_fraction, 1e-12) << where;
        // K -> 1: every model tends to parallel, |X - K_EN| <= g/4.
        if (k_high < 1.001) {
          EXPECT_NEAR(conv.volume_fraction(0.5), 0.5, 1e-6) << where;
        }
        if (policy == concentration::RangePolicy::kClamp) {
          EXPECT_GE(block.col(0).head(14).minCoeff(), 1.0 - o.packing_fraction - 1e-12) << where;
          EXPECT_LE(block.col(0).head(14).maxCoeff(), 1.0 + 1e-12) << where;
        }
      }
    }
  }
}

TEST(BadInputConcentrationEdges, UnitRatioIsRefused) {
  concentration::ConcentrationOptions o;
  o.k_high = o.k_low;
  const std::string msg = error_of<OptionError>([&] { concentration::ConcentrationConverter c(o); });
  EXPECT_NE(msg.find("k_high"), std::string::npos) << msg;
}

TEST(InvariantConcentrationEdges, NoisyReconstructionOutOfRangeCountMatches) {
  // An unprojected LBP of 5%-noise data leaves [0, 1] in many pixels; the converter
  // counts exactly those and returns finite porosities for every one.
  const auto& d = pvc_phantom_data();
  const Eigen::MatrixXd cn = noisy_normalised(d, 0.05, 3, 99);
  rc::ReconstructionOptions o;
  o.method = rc::Method::kLbp;
  const rc::Reconstructor r(pvc_masked(), o);
  Eigen::MatrixXd k;
  r.reconstruct(cn, k);
  const long low = (k.array() < 0.0).count(), high = (k.array() > 1.0).count();
  ASSERT_GT(low + high, 0);
  concentration::ConcentrationOptions co;  // inverted Maxwell, extrapolate: the thesis pipeline
  const concentration::ConcentrationConverter conv(co);
  Eigen::MatrixXd por = k;
  const auto s = conv.convert(por, concentration::ConcentrationQuantity::kPorosity);
  EXPECT_EQ(s.clamped_low, low);
  EXPECT_EQ(s.clamped_high, high);
  EXPECT_EQ(s.non_finite, 0);
  EXPECT_TRUE(por.allFinite());
}

// --- A sensitivity matrix used with the wrong sensor --------------------------------

namespace {

data::Recording recording_for(const geometry::Sensor& s) {
  data::Recording r;
  r.sensor_name = s.name;
  r.sensor_sha256 = s.source_sha256;
  r.electrode_count = s.electrode_count;
  r.time_s = Eigen::VectorXd::LinSpaced(2, 0.0, 0.01);
  r.planes.push_back({s.planes.front().name, Eigen::MatrixXd::Constant(s.pair_count(), 2, 1e-13)});
  return r;
}

data::Calibration calibration_for(const geometry::Sensor& s) {
  data::Calibration c;
  c.sensor_name = s.name;
  c.sensor_sha256 = s.source_sha256;
  c.electrode_count = s.electrode_count;
  return c;
}

// pvc300-12e with the electrodes numbered clockwise: same geometry, different file bytes.
fs::path reversed_sensor_file() {
  const fs::path out = fs::temp_directory_path() / ("ect-study-reversed-" + std::to_string(::getpid()) + ".toml");
  std::ifstream in(source_path("sensors/pvc300-12e.toml"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string from = "direction = \"counter-clockwise\"";
  const auto pos = text.find(from);
  if (pos == std::string::npos) throw Error("test: pvc300-12e.toml has no counter-clockwise direction line");
  text.replace(pos, from.size(), "direction = \"clockwise\"");
  std::ofstream(out) << text;
  return out;
}

}  // namespace

TEST(BadInputSensorMismatch, OtherSensorIsDetected) {
  const auto lab = geometry::load_sensor(source_path("sensors/lab100-8e-guarded.toml"));
  const std::string msg = error_of<DataError>(
      [&] { pipeline::check_same_sensor(recording_for(lab), calibration_for(lab), pvc_sensitivity()); });
  EXPECT_NE(msg.find("8 electrodes"), std::string::npos) << msg;
  // The reconstructor alone refuses frames of the wrong length.
  const rc::Reconstructor r(pvc_masked(), landweber(10, 0.5));
  Eigen::MatrixXd k;
  EXPECT_THROW(r.reconstruct(Eigen::MatrixXd::Zero(lab.pair_count(), 1), k), DataError);
  // The matching sensor passes.
  EXPECT_NO_THROW(pipeline::check_same_sensor(recording_for(pvc()), calibration_for(pvc()), pvc_sensitivity()));
}

TEST(BadInputSensorMismatch, ReversedNumberingChangesTheHashAndIsDetected) {
  const fs::path file = reversed_sensor_file();
  const auto reversed = geometry::load_sensor(file.string());
  EXPECT_EQ(reversed.numbering, geometry::Numbering::kClockwise);
  EXPECT_EQ(reversed.electrode_count, pvc().electrode_count);
  EXPECT_NE(reversed.source_sha256, pvc().source_sha256);
  // Recording of the reversed sensor with the matrix of the original one.
  const std::string msg = error_of<DataError>(
      [&] { pipeline::check_same_sensor(recording_for(reversed), calibration_for(reversed), pvc_sensitivity()); });
  EXPECT_NE(msg.find("sensor mismatch"), std::string::npos) << msg;
  // And the other way round, through a stored matrix (the provenance survives the file).
  sensitivity::SensitivityOptions o;
  o.mesh.spacing_m = 8e-3;
  const auto s_rev = sensitivity::build_sensitivity(reversed, o);
  const fs::path h5 = fs::temp_directory_path() / ("ect-study-reversed-" + std::to_string(::getpid()) + ".h5");
  io::write_sensitivity(h5.string(), s_rev);
  const auto stored = io::read_sensitivity(h5.string());
  EXPECT_EQ(stored.sensor.source_sha256, reversed.source_sha256);
  EXPECT_THROW(pipeline::check_same_sensor(recording_for(pvc()), calibration_for(pvc()), stored), DataError);
  EXPECT_NO_THROW(pipeline::check_same_sensor(recording_for(reversed), calibration_for(reversed), stored));
  // A byte-identical copy of the original file elsewhere is the same sensor.
  const fs::path copy = fs::temp_directory_path() / ("ect-study-copy-" + std::to_string(::getpid()) + ".toml");
  fs::copy_file(source_path("sensors/pvc300-12e.toml"), copy, fs::copy_options::overwrite_existing);
  const auto same = geometry::load_sensor(copy.string());
  EXPECT_NO_THROW(pipeline::check_same_sensor(recording_for(same), calibration_for(same), pvc_sensitivity()));
  fs::remove(file);
  fs::remove(h5);
  fs::remove(copy);
}
