// Resolution study of the FD solver on pvc300-12e (docs/forward-solver.md):
//  * Richardson triple at spacing h0, h0/2, h0/4 (refinement 1, 2, 4): observed order
//    and extrapolated ("converged") capacitance of every pair, empty and full;
//  * a sweep of spacings: max relative error over all 66 pairs (empty and full)
//    against the extrapolated values, and the single-thread time to build the
//    sensitivity matrix. Writes CSV + PNG/SVG (error vs build time).
// Usage: forward_convergence_study OUTDIR [h0_mm=5]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ect/plot/chart.hpp"
#include "ect/sensitivity/sensitivity.hpp"

using namespace ect;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUTDIR [h0_mm]\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  std::filesystem::create_directories(out);
  const double h0 = (argc > 2 ? std::atof(argv[2]) : 5.0) * 1e-3;
  const auto sensor = geometry::load_sensor(std::string(ECT_SOURCE_DIR) + "/sensors/pvc300-12e.toml");
  const int np = sensor.pair_count();

  struct Run {
    double spacing_mm;
    int refinement;
    long nodes;
    double seconds;
    Eigen::VectorXd empty, full;
  };
  auto solve = [&](double h, int ref) {
    omp_set_num_threads(1);
    sensitivity::SensitivityOptions opt;
    opt.mesh.spacing_m = h;
    opt.mesh.refinement = ref;
    const auto t0 = std::chrono::steady_clock::now();
    const auto s = sensitivity::build_sensitivity(sensor, opt);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "  h %.3f mm x%d: %ld nodes, %.2f s\n", h * 1e3, ref, s.resolution.nodes, sec);
    return Run{h * 1e3, ref, s.resolution.nodes, sec, s.pair_empty, s.pair_full};
  };

  std::fprintf(stderr, "Richardson triple\n");
  std::vector<Run> tri = {solve(h0, 1), solve(h0, 2), solve(h0, 4)};
  Eigen::VectorXd conv_e(np), conv_f(np), order_e(np), order_f(np);
  auto richardson = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& c,
                        Eigen::VectorXd& conv, Eigen::VectorXd& order) {
    for (int m = 0; m < np; ++m) {
      const double d1 = a[m] - b[m], d2 = b[m] - c[m];
      const double p = std::log2(std::abs(d1 / d2));
      order[m] = p;
      const double pp = std::clamp(p, 1.0, 3.0);  // guard against noisy ratios
      conv[m] = c[m] - d2 / (std::pow(2.0, pp) - 1.0);
    }
  };
  richardson(tri[0].empty, tri[1].empty, tri[2].empty, conv_e, order_e);
  richardson(tri[0].full, tri[1].full, tri[2].full, conv_f, order_f);

  {
    std::ofstream f(out + "/richardson.csv");
    f << "pair,a,b,empty_h0_F,empty_h0/2_F,empty_h0/4_F,empty_extrapolated_F,empty_order,full_h0_F,full_h0/2_F,"
         "full_h0/4_F,full_extrapolated_F,full_order\n";
    const auto pairs = sensor.pairs();
    for (int m = 0; m < np; ++m)
      f << m << "," << pairs[m].first + 1 << "," << pairs[m].second + 1 << "," << tri[0].empty[m] << ","
        << tri[1].empty[m] << "," << tri[2].empty[m] << "," << conv_e[m] << "," << order_e[m] << ","
        << tri[0].full[m] << "," << tri[1].full[m] << "," << tri[2].full[m] << "," << conv_f[m] << ","
        << order_f[m] << "\n";
  }

  std::fprintf(stderr, "Sweep\n");
  std::vector<Run> sweep;
  for (double hmm : {8.0, 6.0, 5.0, 4.0, 3.2, 2.8, 2.3, 2.0, 1.6, 1.3, 1.1}) sweep.push_back(solve(hmm * 1e-3, 1));
  std::ofstream f(out + "/sweep.csv");
  f << "spacing_mm,nodes,build_seconds_1thread,max_rel_error_empty,max_rel_error_full,worst_pair_empty\n";
  plot::LineChart chart;
  chart.title = "pvc300-12e sensitivity build: accuracy against time (1 thread)";
  chart.x = {"build time [s]", true, {}, {}};
  chart.y = {"max relative error over 66 pairs [-]", true, {}, {}};
  plot::Series se{"empty", {}, {}, plot::SeriesStyle::kLineMarkers}, sf{"full (LLDPE)", {}, {}, plot::SeriesStyle::kLineMarkers};
  for (const auto& r : sweep) {
    Eigen::Index worst = 0;
    const double ee = ((r.empty - conv_e).cwiseQuotient(conv_e)).cwiseAbs().maxCoeff(&worst);
    const double ef = ((r.full - conv_f).cwiseQuotient(conv_f)).cwiseAbs().maxCoeff();
    f << r.spacing_mm << "," << r.nodes << "," << r.seconds << "," << ee << "," << ef << "," << worst << "\n";
    se.x.push_back(r.seconds);
    se.y.push_back(ee);
    sf.x.push_back(r.seconds);
    sf.y.push_back(ef);
    std::printf("h %.2f mm  nodes %7ld  build %.3f s  max err empty %.3e full %.3e\n", r.spacing_mm, r.nodes,
                r.seconds, ee, ef);
  }
  chart.series = {se, sf};
  plot::write_png(chart, out + "/error_vs_time.png");
  plot::write_svg(chart, out + "/error_vs_time.svg");
  plot::write_csv(chart, out + "/error_vs_time.csv");
  const auto p = sensor.pairs();
  for (int m : {sensor.pair_index(0, 1), sensor.pair_index(0, 3), sensor.pair_index(0, 6)})
    std::printf("C(%d,%d): empty %.6e %.6e %.6e -> %.6e (order %.2f); full %.6e %.6e %.6e -> %.6e (order %.2f)\n",
                p[m].first + 1, p[m].second + 1, tri[0].empty[m], tri[1].empty[m], tri[2].empty[m], conv_e[m],
                order_e[m], tri[0].full[m], tri[1].full[m], tri[2].full[m], conv_f[m], order_f[m]);
  return 0;
}
