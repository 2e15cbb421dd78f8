// Accuracy side of scripts/bench-sensitivity-anchor.sh: a sensitivity file of `ect sensitivity`
// and the output of bench/fem/pvc300-12e.edp against the stored FreeFem++ reference
// (tests/data/pvc300-12e-fem-reference.csv, P2 at h = 1 mm, 724 k dofs).
// Usage: fem_compare S.h5 REFERENCE.csv FEM_STDOUT.txt [FEM_MAP.txt [FINE_FEM_MAP.txt]]
// Prints the largest relative capacitance error over the 66 pairs, empty and full, of ours and of
// the FEM run, and, with the maps (per-pixel field products, -sens 1), the Pearson correlation of
// each pair's map over the masked pixels (smallest and mean over pairs): ours against the FEM map,
// and, with a finer FEM map, ours and the FEM map against it. The FEM maps bin each triangle by its
// barycentre, so their own pixel noise bounds how close to 1 the correlations can come.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ect/forward/solver.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/io/sensitivity_file.hpp"

namespace {
using Caps = std::vector<std::pair<double, double>>;

Caps read_reference(const std::string& path) {
  std::ifstream in(path);
  Caps out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#' || line.rfind("pair", 0) == 0) continue;
    std::stringstream ls(line);
    std::vector<std::string> f;
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    out.emplace_back(std::stod(f.at(3)), std::stod(f.at(4)));
  }
  return out;
}

Caps read_fem_caps(const std::string& path) {
  std::ifstream in(path);
  Caps out;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("pair ", 0) != 0) continue;
    std::stringstream ls(line.substr(5));
    int a, b;
    double e, f;
    ls >> a >> b >> e >> f;
    out.emplace_back(e, f);
  }
  return out;
}

// One row of n*n values per pair; scaled to farads per unit eps like SensitivityMatrix::raw.
Eigen::MatrixXd read_fem_map(const std::string& path, int pairs, int pixels, double scale) {
  std::ifstream in(path);
  Eigen::MatrixXd m(pairs, pixels);
  for (int k = 0; k < pairs; ++k) {
    int a, b;
    in >> a >> b;
    for (int p = 0; p < pixels; ++p) {
      in >> m(k, p);
      m(k, p) *= scale;
    }
  }
  if (!in) throw std::runtime_error("fem_compare: " + path + " is not a map of " + std::to_string(pairs) + " rows");
  return m;
}

double max_error(const Caps& c, const Caps& ref) {
  double worst = 0.0;
  for (std::size_t m = 0; m < ref.size(); ++m)
    worst = std::max({worst, std::abs(c[m].first - ref[m].first) / ref[m].first,
                      std::abs(c[m].second - ref[m].second) / ref[m].second});
  return worst;
}

void correlate(const char* what, const Eigen::MatrixXd& x, const Eigen::MatrixXd& y,
               const ect::geometry::PixelGrid& grid) {
  double lo = 1.0, sum = 0.0;
  for (int m = 0; m < x.rows(); ++m) {
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    const double n = grid.mask_count();
    for (int p : grid.masked_pixels()) {
      sx += x(m, p), sy += y(m, p), sxx += x(m, p) * x(m, p), syy += y(m, p) * y(m, p), sxy += x(m, p) * y(m, p);
    }
    const double r = (sxy - sx * sy / n) / std::sqrt((sxx - sx * sx / n) * (syy - sy * sy / n));
    lo = std::min(lo, r);
    sum += r;
  }
  std::printf("map correlation %s: min %.6f mean %.6f over %d pairs\n", what, lo, sum / x.rows(),
              static_cast<int>(x.rows()));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s S.h5 REFERENCE.csv FEM_STDOUT.txt [FEM_MAP.txt [FINE_FEM_MAP.txt]]\n", argv[0]);
    return 2;
  }
  try {
    const auto s = ect::io::read_sensitivity(argv[1]);
    const Caps ref = read_reference(argv[2]), fem = read_fem_caps(argv[3]);
    const int np = s.pair_count();
    if (static_cast<int>(ref.size()) != np || static_cast<int>(fem.size()) != np)
      throw std::runtime_error("fem_compare: reference or FEM output does not have " + std::to_string(np) + " pairs");
    Caps ours;
    for (int m = 0; m < np; ++m) ours.emplace_back(s.pair_empty[m], s.pair_full[m]);
    std::printf("capacitance max relative error vs reference: ours %.4f%%, FEM %.4f%%\n", 100 * max_error(ours, ref),
                100 * max_error(fem, ref));
    if (argc > 4) {
      const ect::geometry::PixelGrid grid(s.sensor);
      const double scale = -ect::forward::kEpsilon0 * s.sensor.electrode_length_m;
      const Eigen::MatrixXd map = read_fem_map(argv[4], np, grid.pixel_count(), scale);
      correlate("ours vs FEM", s.raw, map, grid);
      if (argc > 5) {
        const Eigen::MatrixXd fine = read_fem_map(argv[5], np, grid.pixel_count(), scale);
        correlate("ours vs fine FEM", s.raw, fine, grid);
        correlate("FEM vs fine FEM", map, fine, grid);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fem_compare: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
