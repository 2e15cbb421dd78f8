// Frames per second of every reconstruction method on pvc300-12e (M = 66 pairs,
// N = 812 pixels), 1 and 2 threads, beside a plain dense GEMM of the same shape
// (the upper bound for linear methods). Uses the real FD sensitivity matrix
// (spacing 4 mm, built once). Run:  build/bench/bench_reconstruct
#include <benchmark/benchmark.h>
#include <omp.h>

#include <random>

#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"

namespace {
using namespace ect;
constexpr int kFrames = 2048;

const Eigen::MatrixXd& sensitivity_matrix() {
  static const Eigen::MatrixXd s = [] {
    sensitivity::SensitivityOptions o;
    o.mesh.spacing_m = 4e-3;
    const auto sm = sensitivity::build_sensitivity(
        geometry::load_sensor(std::string(ECT_SOURCE_DIR) + "/sensors/pvc300-12e.toml"), o);
    return pipeline::masked_sensitivity(sm);
  }();
  return s;
}

// Normalised capacitances of random smooth-ish frames: consistent data S*K plus noise.
const Eigen::MatrixXd& frames() {
  static const Eigen::MatrixXd c = [] {
    const auto& s = sensitivity_matrix();
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.3, 1.0);
    Eigen::MatrixXd k(s.cols(), kFrames);
    for (long f = 0; f < kFrames; ++f) k.col(f).setConstant(u(rng));
    Eigen::MatrixXd cn = s * k;
    std::normal_distribution<double> n(0.0, 0.01);
    for (long i = 0; i < cn.size(); ++i) cn.data()[i] += n(rng);
    return cn;
  }();
  return c;
}

void run_method(benchmark::State& state, reconstruct::Method method, reconstruct::Precision precision) {
  const int threads = static_cast<int>(state.range(0));
  omp_set_num_threads(threads);
  Eigen::setNbThreads(1);
  reconstruct::ReconstructionOptions o;
  o.method = method;
  o.threads = threads;
  o.precision = precision;
  const reconstruct::Reconstructor r(sensitivity_matrix(), o);
  Eigen::MatrixXd k;
  reconstruct::ReconstructionWorkspace ws;
  for (auto _ : state) {
    r.reconstruct(frames(), k, ws);
    benchmark::DoNotOptimize(k.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(kFrames) * state.iterations(),
                                                      benchmark::Counter::kIsRate);
}

void BM_PlainGemm(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  Eigen::setNbThreads(threads);
  const Eigen::MatrixXd r = sensitivity_matrix().transpose();
  Eigen::MatrixXd k(r.rows(), kFrames);
  for (auto _ : state) {
    k.noalias() = r * frames();
    benchmark::DoNotOptimize(k.data());
  }
  Eigen::setNbThreads(1);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(kFrames) * state.iterations(),
                                                      benchmark::Counter::kIsRate);
}

#define ECT_BENCH(name, method, prec)                                                              \
  void name(benchmark::State& s) { run_method(s, reconstruct::Method::method, reconstruct::Precision::prec); } \
  BENCHMARK(name)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK(BM_PlainGemm)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
ECT_BENCH(BM_Lbp, kLbp, kFloat64)
ECT_BENCH(BM_Tikhonov, kTikhonov, kFloat64)
ECT_BENCH(BM_Landweber, kLandweber, kFloat64)
ECT_BENCH(BM_Ilbp50, kIlbp, kFloat64)
ECT_BENCH(BM_Ilbp50Float32, kIlbp, kFloat32)
ECT_BENCH(BM_ProjectedLandweber50, kProjectedLandweber, kFloat64)
ECT_BENCH(BM_ProjectedLandweber50Float32, kProjectedLandweber, kFloat32)
}  // namespace

BENCHMARK_MAIN();
