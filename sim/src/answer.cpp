#include "ect/sim/answer.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "ect/core/error.hpp"

namespace ect::sim {

SceneAnswer scene_answer(const io::SimulationFile& f, double from_s) {
  SceneAnswer a;
  a.from_s = from_s;
  const io::SimulationGrid& g = f.header.grid;
  const long nc = g.cell_count();
  const long layer = g.cells[0] * g.cells[1];
  const double h = g.cell_size_m(2);
  std::vector<double> hist(101, 0.0);
  double sum = 0, sum_h = 0, sum_h2 = 0;
  long values = 0;
  if (f.bed_height_time_s.size() != f.frame_time_s.size())
    throw DataError("scene answer: " + std::to_string(f.bed_height_time_s.size()) + " bed heights for " +
                    std::to_string(f.frame_time_s.size()) + " frames (one per frame expected)");
  for (long fr = 0; fr < f.frame_count(); ++fr) {
    if (f.frame_time_s[fr] < from_s - 1e-12) continue;
    ++a.frames;
    const double bed = f.bed_height_m[fr] - g.lo_m[2];
    sum_h += bed;
    sum_h2 += bed * bed;
    for (long c = 0; c < nc; ++c) {
      if ((c / layer + 0.5) * h > bed) continue;
      if (!g.mask.empty() && g.mask[c] == 0) continue;
      const double e = f.porosity(c, fr);
      hist[std::clamp(static_cast<int>(std::floor(e * 100.0)), 0, 100)] += 1;
      sum += e;
      ++values;
    }
  }
  double dp = 0, dp2 = 0;
  for (long k = 0; k < f.pressure_time_s.size(); ++k) {
    if (f.pressure_time_s[k] < from_s - 1e-12) continue;
    const double d = f.p_bottom_pa[k] - f.p_top_pa[k];
    dp += d;
    dp2 += d * d;
    ++a.pressure_samples;
  }
  if (a.pressure_samples > 0) {
    a.pressure_drop_mean_pa = dp / a.pressure_samples;
    a.pressure_drop_std_pa =
        std::sqrt(std::max(0.0, dp2 / a.pressure_samples - a.pressure_drop_mean_pa * a.pressure_drop_mean_pa));
  }
  if (a.frames > 0) {
    a.bed_height_mean_m = sum_h / a.frames;
    a.bed_height_std_m = std::sqrt(std::max(0.0, sum_h2 / a.frames - a.bed_height_mean_m * a.bed_height_mean_m));
  }
  if (values > 0) {
    a.bed_gas_fraction_mean = sum / values;
    a.pdf.resize(101);
    for (int k = 0; k <= 100; ++k) a.pdf[k] = hist[k] / values / 0.01;
    // Mode of the 3-bin smoothed PDF in [0.35, 0.70); equal smoothed values go to the higher raw bin.
    double best = -1;
    int best_k = 35;
    for (int k = 35; k < 70; ++k) {
      const double sm = (a.pdf[k - 1] + a.pdf[k] + a.pdf[k + 1]) / 3.0;
      if (sm > best || (sm == best && a.pdf[k] > a.pdf[best_k])) best = sm, best_k = k;
    }
    a.emulsion_peak = (best_k + 0.5) / 100.0;
    double above = 0;
    for (int k = 90; k <= 100; ++k) above += hist[k];
    a.fraction_above_0_9 = above / values;
  }
  return a;
}

nlohmann::json answer_json(const SceneAnswer& a) {
  return {{"from_s", a.from_s},
          {"frames", a.frames},
          {"pressure_samples", a.pressure_samples},
          {"pressure_drop_mean_pa", a.pressure_drop_mean_pa},
          {"pressure_drop_std_pa", a.pressure_drop_std_pa},
          {"bed_height_mean_m", a.bed_height_mean_m},
          {"bed_height_std_m", a.bed_height_std_m},
          {"bed_gas_fraction_mean", a.bed_gas_fraction_mean},
          {"emulsion_peak", a.emulsion_peak},
          {"fraction_above_0_9", a.fraction_above_0_9},
          {"pdf_bin", 0.01},
          {"pdf", a.pdf}};
}

}  // namespace ect::sim
