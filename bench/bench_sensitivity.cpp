// Time to build the full sensitivity matrix of pvc300-12e (two FD solves + field
// products + pixel integration), one thread, at the default resolution and at the
// resolution that reaches 0.1% (docs/forward-solver.md), and the extrapolated mode. Run:
//   OMP_NUM_THREADS=1 build/bench/bench_sensitivity
#include <benchmark/benchmark.h>
#include <omp.h>

#include "ect/sensitivity/sensitivity.hpp"

namespace {
const ect::geometry::Sensor& sensor() {
  static const auto s = ect::geometry::load_sensor(std::string(ECT_SOURCE_DIR) + "/sensors/pvc300-12e.toml");
  return s;
}

void BM_BuildSensitivity(benchmark::State& state) {
  omp_set_num_threads(1);
  ect::sensitivity::SensitivityOptions opt;
  opt.mesh.spacing_m = state.range(0) * 1e-4;  // argument in 0.1 mm
  long nodes = 0;
  for (auto _ : state) {
    const auto s = ect::sensitivity::build_sensitivity(sensor(), opt);
    nodes = s.resolution.nodes;
    benchmark::DoNotOptimize(s.raw.data());
  }
  state.counters["nodes"] = static_cast<double>(nodes);
  state.counters["spacing_mm"] = state.range(0) * 0.1;
}
// 2.3 mm: default; 1.0 mm: about the 0.1 % resolution of the study.
BENCHMARK(BM_BuildSensitivity)->Arg(23)->Arg(10)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Extrapolated mode (docs/forward-solver.md): three meshes H, H/2, H/4; argument H in 0.1 mm
// (140: the default, estimated error 0.089 %, 0.034 % from the FreeFem++ reference).
void BM_BuildSensitivityExtrapolated(benchmark::State& state) {
  omp_set_num_threads(1);
  ect::sensitivity::SensitivityOptions opt;
  opt.extrapolation.enabled = true;
  opt.extrapolation.base_spacing_m = state.range(0) * 1e-4;
  opt.extrapolation.max_rounds = 1;
  ect::sensitivity::SensitivitySummary sum;
  for (auto _ : state) {
    const auto s = ect::sensitivity::build_sensitivity(sensor(), opt, &sum);
    benchmark::DoNotOptimize(s.raw.data());
  }
  state.counters["finest_nodes"] = static_cast<double>(sum.extrapolation.level_nodes[2]);
  state.counters["estimated_error"] = sum.extrapolation.estimated_error;
}
BENCHMARK(BM_BuildSensitivityExtrapolated)->Arg(140)->Unit(benchmark::kMillisecond)->MinTime(2.0);
}  // namespace

BENCHMARK_MAIN();
