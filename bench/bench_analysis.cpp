// All rig analyses (PDF, radial profile, fluctuation, twin-plane velocity, spectrum)
// of a one-minute two-plane tomogram (6000 frames x 1024 pixels x 2 planes) held in
// memory, one thread. Run: build/bench/bench_analysis
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "ect/analysis/series.hpp"
#include "ect/geometry/pixel_grid.hpp"

namespace {
const ect::data::Tomogram& tomogram() {
  static const ect::data::Tomogram t = [] {
    ect::data::Tomogram tomo;
    const ect::geometry::PixelGrid grid(32, 0.15, ect::geometry::PixelRule::kCentreInside);
    const long nf = 6000;
    tomo.sensor_name = "pvc300-12e";
    tomo.grid_size = 32;
    tomo.mask.resize(1024);
    for (int p = 0; p < 1024; ++p) tomo.mask[p] = grid.in_mask(p);
    tomo.frame_rate_hz = 100;
    tomo.time_s = Eigen::VectorXd::LinSpaced(nf, 0.0, (nf - 1) / 100.0);
    std::mt19937 rng(3);
    std::normal_distribution<float> noise(0.0f, 0.02f);
    for (int pl = 0; pl < 2; ++pl) {
      ect::data::PlaneTomogram p;
      p.name = pl == 0 ? "P1" : "P2";
      p.permittivity.setConstant(1024, nf, std::nanf(""));
      p.porosity.setConstant(1024, nf, std::nanf(""));
      p.frame_flags.assign(nf, 0);
      for (long f = 0; f < nf; ++f) {
        // A bubble train delayed by 6.25 frames between the planes.
        const double phase = 2 * M_PI * (f - 6.25 * pl) / 37.0;
        const float bubble = static_cast<float>(std::max(0.0, std::sin(phase)) * 0.4);
        for (int q : grid.masked_pixels()) {
          const float k = 0.9f - bubble + noise(rng);
          p.permittivity(q, f) = k;
          p.porosity(q, f) = 1.0f - 0.6f * k;
        }
      }
      tomo.planes.push_back(std::move(p));
    }
    return tomo;
  }();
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
