#include "ect/analysis/fluctuation.hpp"

#include <algorithm>
#include <cmath>

#include "ect/analysis/format.hpp"
#include "ect/core/error.hpp"
#include "internal.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

PlaneFluctuation plane_fluctuation(const data::Tomogram& tomo, const std::string& plane,
                                   const FluctuationOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const auto& pt = tomo.plane(plane);
  const ResolvedWindow w = resolve_window(tomo, options.window, "fluctuation of plane " + plane);
  const std::vector<int> pixels = masked_pixels(tomo);
  const double inv_n = 1.0 / static_cast<double>(pixels.size());

  // Shifted moments (shift = first used frame's average) for an accurate variance.
  double s_eps = 0, s2_eps = 0, s_x = 0, s2_x = 0, shift_eps = 0, shift_x = 0;
  long used = 0;
  for (long f = w.begin; f < w.end; ++f) {
    const float* ce = pt.porosity.col(f).data();
    const float* cx = pt.permittivity.col(f).data();
    double ae = 0, ax = 0;
    bool ok = true;
    for (int p : pixels) {
      ok &= std::isfinite(ce[p]) && std::isfinite(cx[p]);
      ae += ce[p];
      ax += cx[p];
    }
    if (!ok) {
      if (options.non_finite == NonFinitePolicy::kError)
        throw DataError("fluctuation of plane " + plane + " frame " + std::to_string(f) +
                        ": non-finite porosity or permittivity in a masked pixel "
                        "(use non_finite = skip to leave such frames out)");
      continue;
    }
    ae *= inv_n;
    ax *= inv_n;
    if (used == 0) {
      shift_eps = ae;
      shift_x = ax;
    }
    const double de = ae - shift_eps, dx = ax - shift_x;
    s_eps += de;
    s2_eps += de * de;
    s_x += dx;
    s2_x += dx * dx;
    ++used;
  }
  if (used == 0)
    throw DataError("fluctuation of plane " + plane + ": all " + std::to_string(w.size()) +
                    " frames of the window have non-finite values");
  const double t = static_cast<double>(used);
  PlaneFluctuation r;
  r.plane = plane;
  r.frames_used = used;
  r.frames_skipped = w.size() - used;
  r.mean_porosity = shift_eps + s_eps / t;
  r.std_porosity = std::sqrt(std::max(0.0, s2_eps / t - (s_eps / t) * (s_eps / t)));
  r.mean_permittivity = shift_x + s_x / t;
  r.std_permittivity = std::sqrt(std::max(0.0, s2_x / t - (s_x / t) * (s_x / t)));
  return r;
}

nlohmann::json to_json(const PlaneFluctuation& f) {
  using detail_analysis::json_number;
  return {{"plane", f.plane},
          {"mean_porosity", json_number(f.mean_porosity)},
          {"std_porosity", json_number(f.std_porosity)},
          {"mean_permittivity", json_number(f.mean_permittivity)},
          {"std_permittivity", json_number(f.std_permittivity)},
          {"frames_used", f.frames_used},
          {"frames_skipped", f.frames_skipped}};
}

std::string fluctuation_csv(const std::vector<PlaneFluctuation>& planes) {
  std::string csv = "plane,mean_porosity,std_porosity,mean_permittivity,std_permittivity,frames_used,frames_skipped\n";
  for (const auto& f : planes)
    csv += f.plane + "," + csv_number(f.mean_porosity) + "," + csv_number(f.std_porosity) + "," +
           csv_number(f.mean_permittivity) + "," + csv_number(f.std_permittivity) + "," +
           std::to_string(f.frames_used) + "," + std::to_string(f.frames_skipped) + "\n";
  return csv;
}

}  // namespace ect::analysis
