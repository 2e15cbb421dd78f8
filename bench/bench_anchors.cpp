// Reconstruction side by side with its anchors (docs/benchmarks.md, "Against the anchors"):
// OpenBLAS GEMM of the same shape as the linear methods (812 x 66 by 66 x 2048, beta = 0, as
// one call and as calls of 256 columns; the anchor is the faster) and the same library behind
// our products, in float64 and float32; our linear and
// iterative methods on the same frames. Runs alternate (anchor, ours, anchor, ...) and the best
// of `--reps` is kept, so that a shared machine's load hits both alike. With `--dump DIR` the
// sensitivity matrix, the LBP operator, the frames, the relaxation and our projected-Landweber
// and iLBP images are written as raw little-endian arrays for scripts/bench_anchors_numpy.py
// (the numpy + OpenBLAS anchor of the iterative methods).
// Usage: bench_anchors [--reps N] [--dump DIR]      (one thread; pvc300-12e, FD S at 4 mm)
#include <cblas.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/reconstruct/reconstructor.hpp"
#include "ect/sensitivity/sensitivity.hpp"

namespace {
using namespace ect;
constexpr int kFrames = 2048;

Eigen::MatrixXd sensitivity_matrix() {
  sensitivity::SensitivityOptions o;
  o.mesh.spacing_m = 4e-3;
  const auto sm = sensitivity::build_sensitivity(
      geometry::load_sensor(std::string(ECT_SOURCE_DIR) + "/sensors/pvc300-12e.toml"), o);
  return pipeline::masked_sensitivity(sm);
}

// The frames of bench_reconstruct: uniform beds S*K plus 1 % noise.
Eigen::MatrixXd frames(const Eigen::MatrixXd& s) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.3, 1.0);
  Eigen::MatrixXd k(s.cols(), kFrames);
  for (long f = 0; f < kFrames; ++f) k.col(f).setConstant(u(rng));
  Eigen::MatrixXd cn = s * k;
  std::normal_distribution<double> n(0.0, 0.01);
  for (long i = 0; i < cn.size(); ++i) cn.data()[i] += n(rng);
  return cn;
}

double seconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class M>
void dump(const std::string& path, const M& m) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(m.data()), static_cast<std::streamsize>(m.size() * sizeof(m.data()[0])));
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 7;
  std::string dir;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--dump") && i + 1 < argc) dir = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_anchors [--reps N] [--dump DIR]\n");
      return 2;
    }
  }
  const Eigen::MatrixXd s = sensitivity_matrix();
  const Eigen::MatrixXd cn = frames(s);
  const int m = static_cast<int>(s.rows()), n = static_cast<int>(s.cols());

  using reconstruct::Method;
  using reconstruct::Precision;
  auto recon = [&](Method method, Precision p) {
    reconstruct::ReconstructionOptions o;
    o.method = method;
    o.precision = p;
    return reconstruct::Reconstructor(s, o);
  };
  const auto lbp64 = recon(Method::kLbp, Precision::kFloat64), lbp32 = recon(Method::kLbp, Precision::kFloat32);
  const auto lw64 = recon(Method::kLandweber, Precision::kFloat64);
  const auto plw64 = recon(Method::kProjectedLandweber, Precision::kFloat64),
             plw32 = recon(Method::kProjectedLandweber, Precision::kFloat32);
  const auto ilbp64 = recon(Method::kIlbp, Precision::kFloat64), ilbp32 = recon(Method::kIlbp, Precision::kFloat32);
  std::printf("openblas %s, config %s\n", openblas_get_corename(), openblas_get_config());

  // Anchor operands: the LBP operator and the frames, as the linear methods use them.
  const Eigen::MatrixXd& r64 = *lbp64.linear_operator();
  const Eigen::MatrixXf r32 = r64.cast<float>(), cn32 = cn.cast<float>();
  Eigen::MatrixXd g64(n, kFrames);
  Eigen::MatrixXf g32(n, kFrames);
  Eigen::MatrixXd kd;
  Eigen::MatrixXf kf;
  reconstruct::ReconstructionWorkspace ws;
  struct Row {
    const char* name;
    std::function<void()> run;
    double best = 1e300;
    int repeat = 10;  // the linear rows are short: more samples per round
  };
  std::vector<Row> rows = {
      {"anchor_dgemm", [&] {
         cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, kFrames, m, 1.0, r64.data(), n, cn.data(), m, 0.0,
                     g64.data(), n);
       }},
      {"anchor_dgemm_256", [&] {
         for (int j = 0; j < kFrames; j += 256)
           cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, 256, m, 1.0, r64.data(), n,
                       cn.data() + static_cast<long>(j) * m, m, 0.0, g64.data() + static_cast<long>(j) * n, n);
       }},
      {"lbp_f64", [&] { lbp64.reconstruct(cn, kd, ws); }},
      {"landweber_f64", [&] { lw64.reconstruct(cn, kd, ws); }},
      {"lbp_f64_to_f32", [&] { lbp64.reconstruct(cn, kf, ws); }},
      {"anchor_sgemm", [&] {
         cblas_sgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, kFrames, m, 1.0f, r32.data(), n, cn32.data(), m,
                     0.0f, g32.data(), n);
       }},
      {"anchor_sgemm_256", [&] {
         for (int j = 0; j < kFrames; j += 256)
           cblas_sgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, 256, m, 1.0f, r32.data(), n,
                       cn32.data() + static_cast<long>(j) * m, m, 0.0f, g32.data() + static_cast<long>(j) * n, n);
       }},
      {"lbp_f32", [&] { lbp32.reconstruct(cn, kf, ws); }},
      {"lbp_f32_to_f64", [&] { lbp32.reconstruct(cn, kd, ws); }},
      {"plw50_f64", [&] { plw64.reconstruct(cn, kd, ws); }, 1e300, 1},
      {"plw50_f32", [&] { plw32.reconstruct(cn, kf, ws); }, 1e300, 1},
      {"ilbp50_f64", [&] { ilbp64.reconstruct(cn, kd, ws); }, 1e300, 1},
      {"ilbp50_f32", [&] { ilbp32.reconstruct(cn, kf, ws); }, 1e300, 1},
  };
  for (int r = 0; r < reps; ++r)
    for (Row& row : rows)
      for (int k = 0; k < row.repeat; ++k) row.best = std::min(row.best, seconds(row.run));
  for (const Row& row : rows) std::printf("%-16s %12.0f frames/s\n", row.name, kFrames / row.best);
  const auto rate = [&](const char* name) {
    for (const Row& row : rows)
      if (!std::strcmp(row.name, name)) return kFrames / row.best;
    return 0.0;
  };
  std::printf("ratio lbp_f64 / dgemm = %.3f, lbp_f32 / sgemm = %.3f (goal >= 0.9)\n",
              rate("lbp_f64") / std::max(rate("anchor_dgemm"), rate("anchor_dgemm_256")),
              rate("lbp_f32") / std::max(rate("anchor_sgemm"), rate("anchor_sgemm_256")));

  if (!dir.empty()) {
    dump(dir + "/s.f64", s);
    dump(dir + "/lbp.f64", r64);
    dump(dir + "/cn.f64", cn);
    Eigen::MatrixXd k;
    plw64.reconstruct(cn, k, ws);
    dump(dir + "/plw50.f64", k);
    plw32.reconstruct(cn, kf, ws);
    dump(dir + "/plw50.f32", kf);
    ilbp64.reconstruct(cn, k, ws);
    dump(dir + "/ilbp50.f64", k);
    std::ofstream meta(dir + "/meta.txt");
    meta.precision(17);
    meta << m << " " << n << " " << kFrames << " " << plw64.relaxation() << " " << ilbp64.ilbp_gain() << " "
         << ilbp64.options().ilbp_clip << " " << plw64.options().iterations << "\n";
  }
  return 0;
}
