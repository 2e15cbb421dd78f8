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

#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/tomogram_file.hpp"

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
    std::mt19937 rng(5);
    std::normal_distribution<float> noise(0.0f, 0.02f);
    for (int pl = 0; pl < 2; ++pl) {
      ect::data::PlaneTomogram p;
      p.name = pl == 0 ? "P1" : "P2";
      p.permittivity.setConstant(1024, nf, std::nanf(""));
      p.porosity.setConstant(1024, nf, std::nanf(""));
      p.frame_flags.assign(nf, 0);
      for (long f = 0; f < nf; ++f)
        for (int q : grid.masked_pixels()) {
          const float k = 0.9f + noise(rng);
          p.permittivity(q, f) = k;
          p.porosity(q, f) = 1.0f - 0.6f * k;
        }
      tomo.planes.push_back(std::move(p));
    }
    return tomo;
  }();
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
