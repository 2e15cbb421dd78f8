#include "ect/comparison/simulation_pdf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "ect/core/error.hpp"
#include "ect/metrics/metrics.hpp"

namespace ect::comparison {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string text(double v) { return detail::to_text(v); }

// Population mean and std of a series.
std::pair<double, double> mean_std(const std::vector<double>& v) {
  if (v.empty()) return {kNaN, kNaN};
  double m = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return {m, std::sqrt(s / static_cast<double>(v.size()))};
}

}  // namespace

double file_bed_height(const io::SimulationFile& f, double t, const std::string& where) {
  const Eigen::VectorXd& ts = f.bed_height_time_s;
  const Eigen::VectorXd& hs = f.bed_height_m;
  if (ts.size() == 0)
    throw DataError(where + ": /bed_height holds no samples; use bed_height = solids-volume (--bed-height "
                            "solids-volume) or bed_cut off (--no-bed-cut)");
  const double slack = 0.5 * f.header.frame_interval_s;
  const long n = ts.size();
  if (t < ts[0] - slack || t > ts[n - 1] + slack)
    throw DataError(where + ": frame time " + text(t) + " s lies outside the bed-height series [" + text(ts[0]) +
                    ", " + text(ts[n - 1]) + "] s; use bed_height = solids-volume (--bed-height solids-volume)");
  if (t <= ts[0]) return hs[0];
  if (t >= ts[n - 1]) return hs[n - 1];
  const long k = static_cast<long>(std::upper_bound(ts.data(), ts.data() + n, t) - ts.data());  // ts[k-1] <= t < ts[k]
  const double a = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
  return hs[k - 1] + a * (hs[k] - hs[k - 1]);
}


Range parse_range(const std::string& s, const std::string& where, const std::string& field) {
  Range r;
  if (s.empty()) return r;
  auto bad = [&] { return OptionError(where + ": " + field + " = '" + s + "' violates the form a:b (numbers, either side may be empty)"); };
  const auto colon = s.find(':');
  if (colon == std::string::npos || s.find(':', colon + 1) != std::string::npos) throw bad();
  auto side = [&](const std::string& p) -> std::optional<double> {
    if (p.empty()) return std::nullopt;
    try {
      std::size_t used = 0;
      const double v = std::stod(p, &used);
      if (used != p.size() || !std::isfinite(v)) throw bad();
      return v;
    } catch (const std::logic_error&) {
      throw bad();
    }
  };
  r.lo = side(s.substr(0, colon));
  r.hi = side(s.substr(colon + 1));
  if (r.lo && r.hi && !(*r.lo < *r.hi))
    throw OptionError(where + ": " + field + " = '" + s + "' violates a < b");
  return r;
}

void SimulationPdfOptions::validate() const {
  const std::string at = "simulation pdf options";
  parse_range(window, at, "window");
  const Range sl = parse_range(slab, at, "slab");
  const Range rs = parse_range(relative_slab, at, "relative_slab");
  require(slab.empty() || relative_slab.empty(), at, "relative_slab", "'" + relative_slab + "'",
          "empty when slab is given (slab = '" + slab + "'): give one of them");
  if (sl.lo) require(*sl.lo >= 0.0, at, "slab", "'" + slab + "'", "z0 >= 0 (heights above the grid bottom)");
  if (rs.lo) require(*rs.lo >= 0.0, at, "relative_slab", "'" + relative_slab + "'", "a >= 0");
  require(std::isfinite(solids_quantile) && solids_quantile > 0.0 && solids_quantile <= 1.0, at, "solids_quantile",
          solids_quantile, "in (0, 1]");
  require(std::isfinite(bin_width) && bin_width > 0.0 && bin_width <= 0.5, at, "bin_width", bin_width, "in (0, 0.5]");
  require(std::isfinite(packed_porosity) && packed_porosity > 0.0 && packed_porosity < 1.0, at, "packed_porosity",
          packed_porosity, "in (0, 1)");
}

SceneFacts scene_facts(const std::string& scene_text, const std::string& where) {
  SceneFacts f;
  if (scene_text.empty()) return f;
  toml::table t;
  try {
    t = toml::parse(scene_text);
  } catch (const toml::parse_error& e) {
    throw DataError(where + ": /scene is not valid TOML: " + std::string(e.description()));
  }
  if (auto v = t["time"]["startup_s"].value<double>()) f.startup_time_s = *v;
  if (auto v = t["particles"]["packed_height_m"].value<double>()) f.packed_height_m = *v;
  return f;
}

SimulationSelection select_simulation(const io::SimulationFile& h, const SimulationPdfOptions& o,
                                      const std::string& where) {
  o.validate();
  SimulationSelection s;
  const long frames = h.frame_count();
  if (frames == 0) throw DataError(where + ": the file holds no porosity frames");
  const Eigen::VectorXd& t = h.frame_time_s;
  const SceneFacts facts = scene_facts(h.header.scene_text, where);
  const Range w = parse_range(o.window, "simulation pdf options", "window");
  if (w.lo || w.hi) {
    s.window_rule = "option";
    s.window_begin_s = w.lo.value_or(-kInf);
    s.window_end_s = w.hi.value_or(kInf);
  } else if (facts.startup_time_s) {
    s.window_rule = "startup";
    s.window_begin_s = *facts.startup_time_s;
    s.window_end_s = kInf;
  } else {
    s.window_rule = "all";
    s.window_begin_s = -kInf;
    s.window_end_s = kInf;
  }
  s.frame_begin = static_cast<long>(std::lower_bound(t.data(), t.data() + frames, s.window_begin_s) - t.data());
  s.frame_end = static_cast<long>(std::lower_bound(t.data(), t.data() + frames, s.window_end_s) - t.data());
  if (s.frame_end <= s.frame_begin)
    throw OptionError(where + ": window [" + text(s.window_begin_s) + ", " + text(s.window_end_s) +
                      ") s (" + s.window_rule + ") holds no frame of the simulation, whose frames are at [" +
                      text(t[0]) + ", " + text(t[frames - 1]) + "] s");
  if (!std::isfinite(s.window_begin_s)) s.window_begin_s = t[s.frame_begin];
  if (!std::isfinite(s.window_end_s)) s.window_end_s = t[s.frame_end - 1] + h.header.frame_interval_s;

  const double height = h.header.grid.hi_m[2] - h.header.grid.lo_m[2];
  Range sl = parse_range(o.slab, "simulation pdf options", "slab");
  if (!o.relative_slab.empty()) {
    if (!facts.packed_height_m || !(*facts.packed_height_m > 0.0))
      throw OptionError(where + ": relative_slab = '" + o.relative_slab +
                        "' needs [particles] packed_height_m > 0 in the stored scene, which has none; give slab in metres");
    const Range r = parse_range(o.relative_slab, "simulation pdf options", "relative_slab");
    if (r.lo) sl.lo = *r.lo * *facts.packed_height_m;
    if (r.hi) sl.hi = *r.hi * *facts.packed_height_m;
  }
  s.slab_lo_m = sl.lo.value_or(0.0);
  s.slab_hi_m = sl.hi.value_or(height);
  const std::string given = o.relative_slab.empty() ? "slab = '" + o.slab + "'"
                                                    : "relative_slab = '" + o.relative_slab + "' (H0 = " +
                                                          text(facts.packed_height_m.value_or(kNaN)) + " m)";
  if (s.slab_lo_m >= height || s.slab_hi_m <= 0.0)
    throw OptionError(where + ": " + given + " -> [" + text(s.slab_lo_m) + ", " + text(s.slab_hi_m) +
                      "] m lies outside the grid's height [0, " + text(height) + "] m");
  // A slab must hold at least one cell centre.
  const double dz = h.header.grid.cell_size_m(2);
  bool any = false;
  for (long iz = 0; iz < h.header.grid.cells[2] && !any; ++iz) {
    const double zc = (static_cast<double>(iz) + 0.5) * dz;
    any = zc >= s.slab_lo_m && zc <= s.slab_hi_m;
  }
  if (!any)
    throw OptionError(where + ": " + given + " -> [" + text(s.slab_lo_m) + ", " + text(s.slab_hi_m) +
                      "] m holds no cell centre (cell height " + text(dz) + " m)");
  return s;
}

double solids_bed_height(const io::SimulationGrid& g, const Eigen::Ref<const Eigen::VectorXd>& eps, double q) {
  const long nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
  const long layer = nx * ny;
  std::vector<double> solids(static_cast<std::size_t>(nz), 0.0);
  double total = 0.0;
  for (long iz = 0; iz < nz; ++iz) {
    double s = 0.0;
    for (long c = iz * layer; c < (iz + 1) * layer; ++c)
      if (g.mask.empty() || g.mask[static_cast<std::size_t>(c)]) s += 1.0 - eps[c];
    solids[static_cast<std::size_t>(iz)] = s;
    total += s;
  }
  if (!(total > 0.0)) return 0.0;
  const double dz = g.cell_size_m(2), target = q * total;
  double below = 0.0;
  for (long iz = 0; iz < nz; ++iz) {
    const double s = solids[static_cast<std::size_t>(iz)];
    if (below + s >= target && s > 0.0)
      return (static_cast<double>(iz) + std::clamp((target - below) / s, 0.0, 1.0)) * dz;
    below += s;
  }
  return static_cast<double>(nz) * dz;
}

namespace {

// The cell values of the selection for one bed-height rule, and the mean height.
struct Collected {
  std::vector<float> values;
  double mean_height = 0.0;
};

}  // namespace

SimulationPdf simulation_porosity_pdf(const io::SimulationFile& f, const SimulationPdfOptions& o, const std::string& where) {
  SimulationPdf r;
  r.selection = select_simulation(f, o, where);
  const SimulationSelection& sel = r.selection;
  const io::SimulationGrid& g = f.header.grid;
  const long nx = g.cells[0], ny = g.cells[1], nz = g.cells[2], layer = nx * ny;
  if (f.porosity.rows() != g.cell_count() || f.porosity.cols() != f.frame_count())
    throw DataError(where + ": porosity is " + std::to_string(f.porosity.rows()) + " x " +
                    std::to_string(f.porosity.cols()) + ", expected cells x frames = " +
                    std::to_string(g.cell_count()) + " x " + std::to_string(f.frame_count()));
  const double dz = g.cell_size_m(2);
  // Layers whose centre lies in the slab.
  std::vector<long> layers;
  for (long iz = 0; iz < nz; ++iz) {
    const double zc = (static_cast<double>(iz) + 0.5) * dz;
    if (zc >= sel.slab_lo_m && zc <= sel.slab_hi_m) layers.push_back(iz);
  }
  auto inside = [&](long c) { return g.mask.empty() || g.mask[static_cast<std::size_t>(c)] != 0; };

  // Bed height of every frame of the window by a rule.
  auto heights = [&](bool file, double q) {
    std::vector<double> h;
    for (long fr = sel.frame_begin; fr < sel.frame_end; ++fr)
      h.push_back(file ? file_bed_height(f, f.frame_time_s[fr], where) : solids_bed_height(g, f.porosity.col(fr), q));
    return h;
  };
  auto collect = [&](const std::vector<double>* h) {
    Collected c;
    for (long fr = sel.frame_begin; fr < sel.frame_end; ++fr) {
      const double hb = h ? (*h)[static_cast<std::size_t>(fr - sel.frame_begin)] : kInf;
      for (long iz : layers) {
        if ((static_cast<double>(iz) + 0.5) * dz >= hb) break;
        for (long cell = iz * layer; cell < (iz + 1) * layer; ++cell)
          if (inside(cell)) c.values.push_back(static_cast<float>(f.porosity(cell, fr)));
      }
    }
    if (h) c.mean_height = mean_std(*h).first;
    return c;
  };
  analysis::PdfOptions po;
  po.bin_width = o.bin_width;
  po.packed_porosity = o.packed_porosity;
  auto make_pdf = [&](const Collected& c, const std::string& rule) {
    if (c.values.empty())
      throw DataError(where + ": no cell of the slab [" + text(sel.slab_lo_m) + ", " + text(sel.slab_hi_m) +
                      "] m lies below the bed height (" + rule + ", mean " + text(c.mean_height) +
                      " m) in the window; lower the slab or use bed_cut off (--no-bed-cut)");
    analysis::PorosityPdf p = analysis::porosity_pdf(std::span<const float>(c.values), po);
    p.plane = "simulation";
    p.frames_used = sel.frames();
    return p;
  };

  std::vector<double> h;
  if (o.bed_cut) {
    const bool file = o.bed_height == BedHeightSource::kFile;
    h = heights(file, o.solids_quantile);
    r.bed_height_rule = file ? "file" : "solids-volume q=" + text(o.solids_quantile);
  } else {
    r.bed_height_rule = "none";
  }
  const Collected main = collect(o.bed_cut ? &h : nullptr);
  r.pdf = make_pdf(main, r.bed_height_rule);
  r.mean_bed_height_m = o.bed_cut ? main.mean_height : kNaN;
  r.cells_per_frame = static_cast<double>(main.values.size()) / static_cast<double>(sel.frames());

  // Slab average per frame (all domain cells of the slab).
  std::vector<double> slab_avg;
  for (long fr = sel.frame_begin; fr < sel.frame_end; ++fr) {
    double s = 0.0;
    long n = 0;
    for (long iz : layers)
      for (long cell = iz * layer; cell < (iz + 1) * layer; ++cell)
        if (inside(cell)) {
          s += f.porosity(cell, fr);
          ++n;
        }
    if (n > 0) slab_avg.push_back(s / static_cast<double>(n));
  }
  std::tie(r.slab_mean_porosity, r.slab_std_porosity) = mean_std(slab_avg);

  if (o.bed_cut && o.sensitivity) {
    for (double q : {0.95, 0.995}) {
      SensitivityEntry e;
      e.solids_quantile = q;
      const std::vector<double> hq = heights(false, q);
      const Collected c = collect(&hq);
      e.mean_bed_height_m = c.mean_height;
      e.pdf = make_pdf(c, "solids-volume q=" + text(q));
      e.l1_to_main = analysis::pdf_l1_distance(r.pdf, e.pdf);
      e.wasserstein1_to_main = pdf_distances(r.pdf, e.pdf).wasserstein1;
      r.sensitivity.push_back(std::move(e));
    }
  }
  return r;
}

SimulationPdf simulation_porosity_pdf(const std::string& path, const SimulationPdfOptions& options) {
  options.validate();
  io::SimulationFile f = io::read_simulation_header(path);
  const SimulationSelection sel = select_simulation(f, options, path);
  // Only the window's frames are read (memory: the window, not the run); the same
  // window selects them again from the shortened time axis, and the frame numbers are
  // moved back to the file's.
  f.porosity = io::read_porosity_frames(path, sel.frame_begin, sel.frame_end);
  f.frame_time_s = Eigen::VectorXd(f.frame_time_s.segment(sel.frame_begin, sel.frames()));
  SimulationPdf r = simulation_porosity_pdf(f, options, path);
  if (r.selection.frames() != sel.frames())
    throw Error(path + ": window selected " + std::to_string(r.selection.frames()) + " frames of the read part, expected " +
                std::to_string(sel.frames()));
  r.selection = sel;
  return r;
}

PressureDropStats pressure_drop_stats(const io::SimulationFile& h, double begin_s, double end_s) {
  std::vector<double> dp;
  for (long k = 0; k < h.pressure_time_s.size(); ++k) {
    const double t = h.pressure_time_s[k];
    if (t >= begin_s && t < end_s) dp.push_back(h.p_bottom_pa[k] - h.p_top_pa[k]);
  }
  PressureDropStats s;
  std::tie(s.mean_pa, s.std_pa) = mean_std(dp);
  s.samples = static_cast<long>(dp.size());
  return s;
}

// ------------------------------------------------------------------ features

void FeatureOptions::validate() const {
  const std::string at = "feature options";
  require(std::isfinite(emulsion_lo) && std::isfinite(emulsion_hi) && emulsion_lo < emulsion_hi, at, "emulsion_hi",
          emulsion_hi, "> emulsion_lo = " + text(emulsion_lo));
  require(std::isfinite(bubble_lo) && std::isfinite(bubble_hi) && bubble_lo < bubble_hi, at, "bubble_hi", bubble_hi,
          "> bubble_lo = " + text(bubble_lo));
  require(std::isfinite(min_prominence) && min_prominence >= 0.0, at, "min_prominence", min_prominence, ">= 0");
  require(smoothing_bins >= 1 && smoothing_bins % 2 == 1, at, "smoothing_bins", smoothing_bins, "odd and >= 1");
}

Eigen::VectorXd smoothed_density(const analysis::PorosityPdf& pdf, int bins) {
  const long n = pdf.bin_count(), half = bins / 2;
  Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
  for (long k = 0; k < n; ++k) {
    double sum = 0.0;
    for (long j = k - half; j <= k + half; ++j)
      if (j >= 0 && j < n) sum += pdf.density[j];
    s[k] = sum / static_cast<double>(bins);
  }
  return s;
}

PdfFeatures pdf_features(const analysis::PorosityPdf& pdf, const FeatureOptions& o) {
  o.validate();
  PdfFeatures f;
  f.fraction_above_one = pdf.fraction_above_one;
  f.fraction_below_packed = pdf.fraction_below_packed;
  f.mean = pdf.mean;
  f.variance = pdf.variance;
  const Eigen::VectorXd s = smoothed_density(pdf, o.smoothing_bins);
  const long n = s.size();
  // Bin centres compared with a tolerance far below a bin, so that a centre at 0.355
  // or 1.045 counts as in range whatever the rounding.
  const double tol = 1e-9 * pdf.bin_width;
  auto in = [&](long k, double lo, double hi) {
    const double c = pdf.bin_centre(static_cast<int>(k));
    return c >= lo - tol && c <= hi + tol;
  };
  // Smoothed values equal to rounding (a delta spread over three bins) are told apart
  // by the raw density, so that the peak of a delta is its own bin.
  auto same = [](double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); };
  f.emulsion_peak = kNaN;
  f.emulsion_height = 0.0;
  long best = -1;
  for (long k = 0; k < n; ++k) {
    if (!in(k, o.emulsion_lo, o.emulsion_hi) || !(s[k] > 0.0)) continue;
    const bool higher = best < 0 || (s[k] > f.emulsion_height && !same(s[k], f.emulsion_height)) ||
                        (same(s[k], f.emulsion_height) && pdf.density[k] > pdf.density[best]);
    if (higher) {
      best = k;
      f.emulsion_height = s[k];
      f.emulsion_peak = pdf.bin_centre(static_cast<int>(k));
    }
  }
  f.bubble_peak = kNaN;
  for (long k = 0; k < n; ++k) {
    if (!in(k, o.bubble_lo, o.bubble_hi) || !(s[k] > 0.0)) continue;
    // A plateau [k, e] of equal values counts once, at its first bin.
    if (k > 0 && s[k - 1] == s[k]) continue;
    long e = k;
    while (e + 1 < n && s[e + 1] == s[k]) ++e;
    const bool left_lower = k == 0 || s[k - 1] < s[k];
    const bool right_lower = e == n - 1 || s[e + 1] < s[k];
    if (!left_lower || !right_lower) continue;
    // Prominence: lowest point on each side before a higher bin (or the end).
    double lmin = s[k], rmin = s[k];
    for (long j = k - 1; j >= 0 && s[j] <= s[k]; --j) lmin = std::min(lmin, s[j]);
    for (long j = e + 1; j < n && s[j] <= s[k]; ++j) rmin = std::min(rmin, s[j]);
    long jl = k - 1;
    while (jl >= 0 && s[jl] <= s[k]) --jl;
    long jr = e + 1;
    while (jr < n && s[jr] <= s[k]) ++jr;
    // Towards an end without a higher bin the PDF falls to 0 beyond its bins.
    if (jl < 0) lmin = 0.0;
    if (jr >= n) rmin = 0.0;
    const double prom = s[k] - std::max(lmin, rmin);
    if (prom > f.bubble_prominence) {
      // Location: the bin of the plateau with the largest raw density (first of equals).
      long at = k;
      for (long j = k + 1; j <= e; ++j)
        if (pdf.density[j] > pdf.density[at]) at = j;
      f.bubble_prominence = prom;
      f.bubble_peak = pdf.bin_centre(static_cast<int>(at));
    }
  }
  f.bubble_prominence_ratio = f.emulsion_height > 0.0 ? f.bubble_prominence / f.emulsion_height : kNaN;
  f.bubble_peak_present = f.emulsion_height > 0.0 && f.bubble_prominence > o.min_prominence * f.emulsion_height;
  return f;
}

PdfDistances pdf_distances(const analysis::PorosityPdf& a, const analysis::PorosityPdf& b) {
  const double w = a.bin_width;
  require(std::abs(a.bin_width - b.bin_width) <= 1e-12 * w, "pdf_distances", "bin_width", b.bin_width,
          "== first PDF's bin_width = " + text(a.bin_width));
  const double ia = a.lower_edge / w, ib = b.lower_edge / w;
  require(std::abs(ia - std::round(ia)) < 1e-6 && std::abs(ib - std::round(ib)) < 1e-6, "pdf_distances",
          "lower_edge", b.lower_edge, "a whole multiple of bin_width (aligned bins)");
  const long a0 = std::lround(ia), b0 = std::lround(ib);
  const long lo = std::min(a0, b0), hi = std::max(a0 + a.bin_count(), b0 + b.bin_count());
  Eigen::VectorXd p = Eigen::VectorXd::Zero(hi - lo), q = Eigen::VectorXd::Zero(hi - lo);
  p.segment(a0 - lo, a.bin_count()) = a.density * w;
  q.segment(b0 - lo, b.bin_count()) = b.density * w;
  PdfDistances d;
  d.l1 = metrics::pdf_l1(p, q);
  d.hellinger = metrics::pdf_hellinger(p, q);
  d.wasserstein1 = metrics::pdf_wasserstein1(p, q, w);
  return d;
}

nlohmann::json to_json(const PdfFeatures& f) {
  return {{"emulsion_peak", num(f.emulsion_peak)},
          {"emulsion_height", num(f.emulsion_height)},
          {"bubble_peak_present", f.bubble_peak_present},
          {"bubble_peak", num(f.bubble_peak)},
          {"bubble_prominence", num(f.bubble_prominence)},
          {"bubble_prominence_ratio", num(f.bubble_prominence_ratio)},
          {"fraction_above_one", num(f.fraction_above_one)},
          {"fraction_below_packed", num(f.fraction_below_packed)},
          {"mean", num(f.mean)},
          {"variance", num(f.variance)}};
}

nlohmann::json to_json(const PdfDistances& d) {
  return {{"l1", num(d.l1)}, {"hellinger", num(d.hellinger)}, {"wasserstein1", num(d.wasserstein1)}};
}

}  // namespace ect::comparison
