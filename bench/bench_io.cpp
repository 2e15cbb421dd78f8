// Writing and reading a one-minute two-plane tomogram file (6000 frames x 1024 pixels
// x 2 planes, K = 0.9 with noise of 0.02, as float32 reconstructions look): the
// streaming writer for every compression, and the parallel reader. Run:
//   build/bench/bench_io                       (all cores)
//   OMP_NUM_THREADS=1 build/bench/bench_io     (one core)
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "bench_tomogram.hpp"

#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/tomogram_file.hpp"

namespace {
const ect::data::Tomogram& tomogram() {
  static const ect::data::Tomogram t =
      ect::bench::make_bench_tomogram(5, [](long, int, float noise) { return 0.9f + noise; });
  return t;
}

std::string scratch_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("ect-bench-io-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

void BM_WriteTomogram(benchmark::State& state) {
  const auto c = static_cast<ect::io::Compression>(state.range(0));
  ect::io::TomogramWriteOptions o;
  o.compression = c;
  const std::string path = scratch_file(ect::io::to_string(c) + ".h5");
  for (auto _ : state) ect::io::write_tomogram(path, tomogram(), o);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.SetLabel(ect::io::to_string(c));
  std::filesystem::remove(path);
}
BENCHMARK(BM_WriteTomogram)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadTomogram(benchmark::State& state) {
  const auto c = static_cast<ect::io::Compression>(state.range(0));
  ect::io::TomogramWriteOptions o;
  o.compression = c;
  const std::string path = scratch_file("read-" + ect::io::to_string(c) + ".h5");
  ect::io::write_tomogram(path, tomogram(), o);
  for (auto _ : state) benchmark::DoNotOptimize(ect::io::read_tomogram(path));
  state.SetLabel(ect::io::to_string(c));
  std::filesystem::remove(path);
}
BENCHMARK(BM_ReadTomogram)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
}  // namespace

BENCHMARK_MAIN();
