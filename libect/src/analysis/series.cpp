#include "ect/analysis/series.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "ect/analysis/format.hpp"
#include "ect/core/error.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

void RunOptions::validate() const {
  pdf.validate();
  radial.validate();
  spectra.validate();
  velocity.validate();
  if (plane_spacing_m)
    require(*plane_spacing_m > 0 && std::isfinite(*plane_spacing_m), "run options", "plane_spacing_m",
            *plane_spacing_m, "> 0");
}

namespace {
template <class T>
const T& find_plane(const std::vector<T>& v, const std::string& plane, const std::string& label, const char* what) {
  for (const auto& x : v)
    if (x.plane == plane) return x;
  throw DataError("run '" + label + "' has no " + what + " for plane '" + plane + "'");
}
}  // namespace

const PorosityPdf& RunAnalysis::pdf(const std::string& plane) const { return find_plane(pdfs, plane, label, "PDF"); }
const RadialProfile& RunAnalysis::radial_profile(const std::string& plane) const {
  return find_plane(radial, plane, label, "radial profile");
}
const PlaneFluctuation& RunAnalysis::plane_fluctuation(const std::string& plane) const {
  return find_plane(fluctuation, plane, label, "fluctuation");
}

RunAnalysis analyse_run(const data::Tomogram& tomo, const std::string& label, double pressure_pa,
                        const RunOptions& options) {
  options.validate();
  check_tomogram(tomo, "run '" + label + "'");
  RunAnalysis run;
  run.label = label;
  run.pressure_pa = pressure_pa;
  std::vector<std::string> planes = options.planes;
  if (planes.empty())
    for (const auto& p : tomo.planes) planes.push_back(p.name);

  PdfOptions po = options.pdf;
  po.window = options.window;
  po.non_finite = options.non_finite;
  RadialProfileOptions ro = options.radial;
  ro.window = options.window;
  ro.non_finite = options.non_finite;
  FluctuationOptions fo;
  fo.window = options.window;
  fo.non_finite = options.non_finite;
  SpectrumOptions so = options.spectra;
  so.window = options.window;
  so.non_finite = options.non_finite;
  std::optional<WelchEstimator> est;
  if (options.spectrum) est.emplace(so.welch);  // one FFT plan for all planes
  for (const auto& name : planes) {
    run.pdfs.push_back(porosity_pdf(tomo, name, po));
    run.radial.push_back(analysis::radial_profile(tomo, name, ro));
    run.fluctuation.push_back(analysis::plane_fluctuation(tomo, name, fo));
    if (est) run.spectra.push_back(plane_spectrum(tomo, name, so, *est));
  }
  if (options.plane_spacing_m) {
    if (tomo.planes.size() < 2)
      throw DataError("run '" + label + "': twin-plane velocity needs two planes; the tomogram has 1 plane (" +
                      tomo.planes.front().name + ")");
    const std::string lo = options.lower_plane.empty() ? tomo.planes[0].name : options.lower_plane;
    const std::string up = options.upper_plane.empty() ? tomo.planes[1].name : options.upper_plane;
    VelocityOptions vo = options.velocity;
    vo.window = options.window;
    vo.non_finite = options.non_finite;
    run.velocity = twin_plane_velocity(tomo, lo, up, *options.plane_spacing_m, vo);
  }
  return run;
}

SeriesComparison compare_runs(const std::vector<RunAnalysis>& runs, const std::string& plane) {
  if (runs.empty()) throw OptionError("compare_runs: runs = 0 violates at least one run");
  std::vector<std::size_t> order(runs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return runs[a].pressure_pa < runs[b].pressure_pa; });

  SeriesComparison c;
  c.plane = plane;
  const PorosityPdf& first = runs[order[0]].pdf(plane);
  const double w = first.bin_width;
  long lo = 0, hi = 0;
  int rings = static_cast<int>(runs[order[0]].radial_profile(plane).porosity.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const RunAnalysis& r = runs[order[i]];
    const PorosityPdf& p = r.pdf(plane);
    require(std::abs(p.bin_width - w) <= 1e-12 * w, "compare_runs", "bin_width of run '" + r.label + "'",
            p.bin_width, "== " + detail::to_text(w) + " (same bins for all runs)");
    const long p0 = std::lround(p.lower_edge / w);
    lo = i == 0 ? p0 : std::min(lo, p0);
    hi = i == 0 ? p0 + p.bin_count() : std::max(hi, p0 + p.bin_count());
    const int rr = static_cast<int>(r.radial_profile(plane).porosity.size());
    require(rr == rings, "compare_runs", "ring count of run '" + r.label + "'", rr, "== " + std::to_string(rings));
  }
  const int nruns = static_cast<int>(runs.size());
  c.pdf_centres.resize(hi - lo);
  for (long k = lo; k < hi; ++k) c.pdf_centres[k - lo] = (k + 0.5) * w;
  c.pdf_density.setZero(hi - lo, nruns);
  c.radial_radius.resize(rings, nruns);
  c.radial_porosity.resize(rings, nruns);
  for (int j = 0; j < nruns; ++j) {
    const RunAnalysis& r = runs[order[j]];
    const PorosityPdf& p = r.pdf(plane);
    const long p0 = std::lround(p.lower_edge / w);
    for (int k = 0; k < p.bin_count(); ++k) c.pdf_density(p0 - lo + k, j) = p.density[k];
    const RadialProfile& rp = r.radial_profile(plane);
    c.radial_radius.col(j) = rp.mean_radius;
    c.radial_porosity.col(j) = rp.porosity;
    const PlaneFluctuation& fl = r.plane_fluctuation(plane);
    SeriesRow row;
    row.label = r.label;
    row.pressure_pa = r.pressure_pa;
    row.mean_porosity = fl.mean_porosity;
    row.std_porosity = fl.std_porosity;
    row.std_permittivity = fl.std_permittivity;
    row.fraction_above_one = p.fraction_above_one;
    row.pdf_l1_to_first = pdf_l1_distance(first, p);
    if (r.velocity) {
      row.has_velocity = true;
      row.velocity_valid = r.velocity->overall.valid;
      row.velocity_m_s = r.velocity->overall.velocity_m_s;
      row.correlation_strength = r.velocity->overall.strength;
      row.velocity_flag = r.velocity->overall.flag;
    }
    c.labels.push_back(r.label);
    c.pressures_pa.push_back(r.pressure_pa);
    c.rows.push_back(row);
  }
  return c;
}

nlohmann::json to_json(const SeriesRow& r) {
  using detail_analysis::json_number;
  return {{"label", r.label},
          {"pressure_bar", json_number(r.pressure_pa / 1e5)},
          {"mean_porosity", json_number(r.mean_porosity)},
          {"std_porosity", json_number(r.std_porosity)},
          {"std_permittivity", json_number(r.std_permittivity)},
          {"fraction_above_one", json_number(r.fraction_above_one)},
          {"pdf_l1_to_first", json_number(r.pdf_l1_to_first)},
          {"velocity_m_s", json_number(r.velocity_m_s)},
          {"correlation_strength", json_number(r.correlation_strength)},
          {"velocity_valid", r.velocity_valid},
          {"velocity_flag", r.velocity_flag}};
}

std::string series_table_csv(const SeriesComparison& c) {
  std::string csv =
      "label,pressure_bar,mean_porosity,std_porosity,std_permittivity,fraction_above_one,pdf_l1_to_first,"
      "velocity_m_s,correlation_strength,velocity_valid,velocity_flag\n";
  for (const auto& r : c.rows)
    csv += "\"" + r.label + "\"," + csv_number(r.pressure_pa / 1e5) + "," + csv_number(r.mean_porosity) + "," +
           csv_number(r.std_porosity) + "," + csv_number(r.std_permittivity) + "," +
           csv_number(r.fraction_above_one) + "," + csv_number(r.pdf_l1_to_first) + "," +
           csv_number(r.velocity_m_s) + "," + csv_number(r.correlation_strength) + "," +
           (r.has_velocity ? (r.velocity_valid ? "1" : "0") : "") + ",\"" + r.velocity_flag + "\"\n";
  return csv;
}

}  // namespace ect::analysis
