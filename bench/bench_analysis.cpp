// All rig analyses (PDF, radial profile, fluctuation, twin-plane velocity, spectrum)
// of a one-minute two-plane tomogram (6000 frames x 1024 pixels x 2 planes) held in
// memory, one thread. Run: build/bench/bench_analysis
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "bench_tomogram.hpp"

#include "ect/analysis/series.hpp"
#include "ect/geometry/pixel_grid.hpp"

namespace {
const ect::data::Tomogram& tomogram() {
  // A bubble train delayed by 6.25 frames between the planes, noise 0.02.
  static const ect::data::Tomogram t = ect::bench::make_bench_tomogram(3, [](long f, int pl, float noise) {
    const double phase = 2 * M_PI * (f - 6.25 * pl) / 37.0;
    const float bubble = static_cast<float>(std::max(0.0, std::sin(phase)) * 0.4);
    return 0.9f - bubble + noise;
  });
  return t;
}

void BM_AllAnalyses(benchmark::State& state) {
  ect::analysis::RunOptions opt;
  opt.plane_spacing_m = 0.05;
  const auto& t = tomogram();
  for (auto _ : state) {
    auto r = ect::analysis::analyse_run(t, "bench", 1e5, opt);
    benchmark::DoNotOptimize(&r);
  }
}
BENCHMARK(BM_AllAnalyses)->Unit(benchmark::kMillisecond)->UseRealTime();
}  // namespace

BENCHMARK_MAIN();
