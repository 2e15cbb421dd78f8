#include "ect/sim/analytics/simulation_analytics.hpp"

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "ect/core/error.hpp"
#include "ect/io/simulation_file.hpp"

namespace ect::sim::analytics {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

struct Window {
  double begin = 0.0, end = kInf;
  std::string rule;
};

std::optional<double> side(const std::string& s, const std::string& text) {
  if (s.empty()) return std::nullopt;
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  if (used != s.size() || !std::isfinite(v))
    throw OptionError("simulation analysis: window = '" + text + "' violates the form begin:end (numbers in s, either side may be empty)");
  return v;
}

struct SceneFacts {
  std::optional<double> startup_s, packed_height_m;
};
SceneFacts scene_facts(const std::string& text, const std::string& path) {
  SceneFacts f;
  toml::table t;
  try {
    t = toml::parse(text);
  } catch (const toml::parse_error& e) {
    throw DataError(path + ": /scene is not valid TOML: " + std::string(e.description()));
  }
  if (auto v = t["time"]["startup_s"].value<double>()) f.startup_s = *v;
  if (auto v = t["particles"]["packed_height_m"].value<double>()) f.packed_height_m = *v;
  return f;
}

Window resolve_window(const std::string& text, const SceneFacts& facts) {
  Window w;
  if (text.empty()) {
    w.begin = facts.startup_s.value_or(0.0);
    w.rule = facts.startup_s ? "startup" : "all";
    return w;
  }
  const auto colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw OptionError("simulation analysis: window = '" + text + "' violates the form begin:end");
  w.begin = side(text.substr(0, colon), text).value_or(-kInf);
  w.end = side(text.substr(colon + 1), text).value_or(kInf);
  if (!(w.begin < w.end)) throw OptionError("simulation analysis: window = '" + text + "' violates begin < end");
  w.rule = "option";
  return w;
}

bool inside(double t, const Window& w) { return t >= w.begin && t < w.end; }

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

// Rows of a snapshot sorted by id (snapshots may reorder particles).
std::vector<std::size_t> id_order(const io::ParticleSnapshot& s) {
  std::vector<std::size_t> order(static_cast<std::size_t>(s.size()));
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (!s.id.empty())
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s.id[a] < s.id[b]; });
  return order;
}

Box file_box(const io::SimulationGrid& g) { return {{g.lo_m[0], g.lo_m[1], g.lo_m[2]}, {g.hi_m[0], g.hi_m[1], g.hi_m[2]}}; }

nlohmann::json window_json(const Window& w) {
  return {{"begin_s", num(w.begin)}, {"end_s", num(w.end)}, {"rule", w.rule}};
}

// Eq. 4.9 at a radius bin's centre.
double davidson_harrison_velocity_at(const analysis::HistogramBin& b, const SimulationAnalysisOptions& o) {
  return analysis::davidson_harrison_velocity(0.5 * (b.lo + b.hi), o.bubbles.gravity_m_s2);
}

SimulationAnalysis bubbles(const std::string& path, const SimulationAnalysisOptions& o, const Window& w,
                           const SceneFacts& facts) {
  const io::SimulationFile head = io::read_simulation_header(path);
  const io::SimulationGrid& g = head.header.grid;
  analysis::FieldGrid fg;
  fg.cells = g.cells;
  fg.lo_m = g.lo_m;
  for (int a = 0; a < 3; ++a) fg.cell_size_m[static_cast<std::size_t>(a)] = g.cell_size_m(a);
  fg.mask = g.mask;
  analysis::BubbleOptions bo = o.bubbles;
  if (std::isnan(bo.passage_height_m) && facts.packed_height_m && *facts.packed_height_m > 0.0)
    bo.passage_height_m = o.passage_relative_height * *facts.packed_height_m;
  long begin = -1, end = -1;
  for (long f = 0; f < head.frame_count(); ++f)
    if (inside(head.frame_time_s[f], w)) {
      if (begin < 0) begin = f;
      end = f + 1;
    }
  if (begin < 0)
    throw OptionError(path + ": the window [" + csv_number(w.begin) + ", " + csv_number(w.end) +
                      ") s holds none of the " + std::to_string(head.frame_count()) + " porosity frames");
  // Bed height at a frame time: the file's series, linearly interpolated (held at the ends);
  // no cut without a series.
  const Eigen::VectorXd& ht = head.bed_height_time_s;
  const Eigen::VectorXd& hv = head.bed_height_m;
  auto bed_height = [&](double t) {
    if (ht.size() == 0) return kInf;
    if (t <= ht[0]) return hv[0];
    if (t >= ht[ht.size() - 1]) return hv[hv.size() - 1];
    const auto it = std::upper_bound(ht.data(), ht.data() + ht.size(), t);
    const long k = static_cast<long>(it - ht.data());
    const double a = (t - ht[k - 1]) / (ht[k] - ht[k - 1]);
    return hv[k - 1] + a * (hv[k] - hv[k - 1]);
  };
  analysis::BubbleAnalysis an(fg, bo);
  const long chunk = 32;  // frames read at a time (memory: chunk x cells)
  const long snapshots = static_cast<long>(head.snapshot_time_s.size());
  long next_snapshot = 0, frames_with_particles = 0;
  for (long f0 = begin; f0 < end; f0 += chunk) {
    const long f1 = std::min(end, f0 + chunk);
    const Eigen::MatrixXd frames = io::read_porosity_frames(path, f0, f1);
    for (long f = f0; f < f1; ++f) {
      const double t = head.frame_time_s[f];
      // Particles for the slip velocity (eq. 4.8) when a snapshot was taken at this frame's time.
      std::optional<io::ParticleSnapshot> snap;
      while (next_snapshot < snapshots && head.snapshot_time_s[next_snapshot] < t - 1e-6) ++next_snapshot;
      if (next_snapshot < snapshots && std::abs(head.snapshot_time_s[next_snapshot] - t) <= 1e-6)
        snap = io::read_particle_snapshot(path, next_snapshot);
      analysis::FrameParticles fp;
      if (snap) fp = {snap->x, snap->y, snap->z, snap->vx, snap->vy, snap->vz};
      an.add_frame(t, std::span<const double>(frames.col(f - f0).data(), static_cast<std::size_t>(frames.rows())),
                   bed_height(t), snap ? &fp : nullptr);
      frames_with_particles += snap ? 1 : 0;
    }
  }
  const analysis::BubbleSummary s = an.summary();
  SimulationAnalysis out;
  out.summary = analysis::to_json(s);
  out.summary["passage_relative_height"] = o.passage_relative_height;
  out.summary["frames_with_particles"] = frames_with_particles;
  out.summary["bed_cut"] = ht.size() > 0 ? "file bed-height series" : "none (no bed-height series)";
  std::ostringstream rows, vel, pdf, rh, vr;
  rows << "frame,time_s,x_m,y_m,z_m,radius_m,cells\n";
  for (const auto& r : s.rows)
    rows << r.frame << ',' << csv_number(r.time_s) << ',' << csv_number(r.centroid_m[0]) << ','
         << csv_number(r.centroid_m[1]) << ',' << csv_number(r.centroid_m[2]) << ',' << csv_number(r.radius_m) << ','
         << r.cells << '\n';
  vel << "time_s,height_m,radius_m,vx_m_s,vy_m_s,vz_m_s,davidson_harrison_m_s,slip_vz_m_s\n";
  for (const auto& v : s.velocities)
    vel << csv_number(v.time_s) << ',' << csv_number(v.height_m) << ',' << csv_number(v.radius_m) << ','
        << csv_number(v.velocity_m_s[0]) << ',' << csv_number(v.velocity_m_s[1]) << ','
        << csv_number(v.velocity_m_s[2]) << ',' << csv_number(v.davidson_harrison_m_s) << ','
        << (v.has_slip ? csv_number(v.slip_velocity_m_s[2]) : "") << '\n';
  pdf << "radius_lo_m,radius_hi_m,count,density_per_m\n";
  for (const auto& b : s.size_pdf)
    pdf << csv_number(b.lo) << ',' << csv_number(b.hi) << ',' << b.count << ',' << csv_number(b.value) << '\n';
  rh << "height_lo_m,height_hi_m,count,mean_radius_m\n";
  for (const auto& b : s.radius_vs_height)
    rh << csv_number(b.lo) << ',' << csv_number(b.hi) << ',' << b.count << ',' << csv_number(b.value) << '\n';
  vr << "radius_lo_m,radius_hi_m,count,mean_vz_m_s,davidson_harrison_m_s,slip_count,mean_slip_vz_m_s\n";
  for (std::size_t k = 0; k < s.velocity_vs_radius.size(); ++k) {
    const auto& b = s.velocity_vs_radius[k];
    const auto& sl = s.slip_vs_radius[k];
    vr << csv_number(b.lo) << ',' << csv_number(b.hi) << ',' << b.count << ',' << csv_number(b.value) << ','
       << csv_number(davidson_harrison_velocity_at(b, o)) << ',' << sl.count << ',' << csv_number(sl.value) << '\n';
  }
  {
    ChartSpec pdfc{"bubble_size_pdf", "Bubble size PDF (thesis Fig. 4.6)", "equivalent radius [mm]", "density [1/mm]"};
    ChartSeries ps{"bubbles", {}, {}, false};
    for (const auto& b : s.size_pdf) ps.x.push_back(0.5e3 * (b.lo + b.hi)), ps.y.push_back(b.value * 1e-3);
    pdfc.series.push_back(ps);
    out.charts.push_back(pdfc);
    ChartSpec vc{"bubble_velocity", "Bubble rise and slip velocity (thesis Figs. 4.7, 4.8)", "equivalent radius [mm]",
                 "velocity [m/s]"};
    ChartSeries rise{"rise velocity", {}, {}, true}, slip{"slip velocity (eq. 4.8)", {}, {}, true},
        dh{"Davidson-Harrison (eq. 4.9)", {}, {}, false};
    double rmax = 0.0;
    for (const auto& v : s.velocities) {
      rise.x.push_back(v.radius_m * 1e3), rise.y.push_back(v.velocity_m_s[2]);
      if (v.has_slip) slip.x.push_back(v.radius_m * 1e3), slip.y.push_back(v.slip_velocity_m_s[2]);
      rmax = std::max(rmax, v.radius_m);
    }
    for (int k = 0; k <= 50; ++k) {
      const double r = rmax * k / 50.0;
      dh.x.push_back(r * 1e3), dh.y.push_back(analysis::davidson_harrison_velocity(r, o.bubbles.gravity_m_s2));
    }
    for (auto* c : {&rise, &slip, &dh})
      if (!c->x.empty() && rmax > 0.0) vc.series.push_back(*c);
    if (!vc.series.empty()) out.charts.push_back(vc);
    ChartSpec hc{"bubble_radius_vs_height", "Equivalent bubble radius against height (thesis Fig. 4.4)",
                 "height above the distributor [mm]", "mean equivalent radius [mm]"};
    ChartSeries hs{"bubbles", {}, {}, false};
    for (const auto& b : s.radius_vs_height) hs.x.push_back(0.5e3 * (b.lo + b.hi)), hs.y.push_back(b.value * 1e3);
    hc.series.push_back(hs);
    if (!s.rows.empty()) out.charts.push_back(hc);
    if (s.rows.empty()) out.charts.clear();
  }
  out.tables = {{"bubbles.csv", rows.str()},
                {"bubble_velocities.csv", vel.str()},
                {"bubble_size_pdf.csv", pdf.str()},
                {"bubble_radius_vs_height.csv", rh.str()},
                {"bubble_velocity_vs_radius.csv", vr.str()}};
  return out;
}

SimulationAnalysis pressure(const std::string& path, const SimulationAnalysisOptions& o, const Window& w) {
  const io::SimulationFile head = io::read_simulation_header(path);
  analysis::PressureSpectrumOptions po = o.pressure;
  po.window_begin_s = w.begin;
  po.window_end_s = w.end;
  if (head.pressure_time_s.size() == 0) throw DataError(path + ": /pressure holds no samples");
  const analysis::PressureSpectrum s =
      analysis::pressure_drop_spectrum(head.pressure_time_s, head.p_bottom_pa, head.p_top_pa, po);
  SimulationAnalysis out;
  out.summary = analysis::to_json(s);
  out.summary["pressure_pa"] = head.header.pressure_pa;
  auto table = [](const analysis::PowerSpectrum& p) {
    std::ostringstream os;
    os << "frequency_hz,psd_pa2_per_hz\n";
    for (Eigen::Index k = 0; k < p.psd.size(); ++k)
      os << csv_number(p.frequency_hz[k]) << ',' << csv_number(p.psd[k]) << '\n';
    return os.str();
  };
  out.tables = {{"pressure_welch.csv", table(s.welch)}, {"pressure_periodogram.csv", table(s.periodogram)}};
  ChartSpec c{"pressure_spectrum", "Spectrum of the bed pressure drop (thesis Fig. 4.10)", "frequency [Hz]",
              "PSD [Pa^2/Hz]"};
  c.log_y = true;
  for (const auto* ps : {&s.periodogram, &s.welch}) {
    ChartSeries cs{ps == &s.welch ? "Welch" : "periodogram", {}, {}, false};
    for (Eigen::Index k = 1; k < ps->psd.size(); ++k) cs.x.push_back(ps->frequency_hz[k]), cs.y.push_back(ps->psd[k]);
    c.series.push_back(cs);
  }
  out.charts.push_back(c);
  return out;
}

std::vector<long> snapshots_in(const io::SimulationFile& head, const Window& w, const std::string& path) {
  std::vector<long> idx;
  for (long s = 0; s < static_cast<long>(head.snapshot_time_s.size()); ++s)
    if (inside(head.snapshot_time_s[s], w)) idx.push_back(s);
  if (idx.empty())
    throw OptionError(path + ": the window [" + csv_number(w.begin) + ", " + csv_number(w.end) + ") s holds none of the " +
                      std::to_string(head.snapshot_time_s.size()) + " particle snapshots");
  return idx;
}

SimulationAnalysis granular(const std::string& path, const SimulationAnalysisOptions& o, const Window& w) {
  const io::SimulationFile head = io::read_simulation_header(path);
  const std::vector<long> idx = snapshots_in(head, w, path);
  GranularOptions go = o.granular;
  if (!(go.default_diameter_m > 0.0)) go.default_diameter_m = head.header.particle_diameter_m;
  GranularTemperature gt(file_box(head.header.grid), go);
  for (long i : idx) {
    const io::ParticleSnapshot s = io::read_particle_snapshot(path, i);
    gt.add_snapshot({s.x, s.y, s.z, s.vx, s.vy, s.vz, s.diameter});
  }
  const GranularSummary g = gt.summary();
  SimulationAnalysis out;
  out.summary = to_json(g);
  out.summary["pressure_pa"] = head.header.pressure_pa;
  std::ostringstream tc, pc, vd;
  tc << "theta_lo_m2_s2,theta_hi_m2_s2,cell_samples\n";
  for (std::size_t k = 0; k < g.theta_class_counts.size(); ++k)
    tc << csv_number(g.theta_class_edges[k]) << ',' << csv_number(g.theta_class_edges[k + 1]) << ','
       << g.theta_class_counts[k] << '\n';
  pc << "porosity_lo,porosity_hi,cell_samples,mean_theta_m2_s2\n";
  for (std::size_t k = 0; k < g.porosity_class_counts.size(); ++k)
    pc << csv_number(g.porosity_class_edges[k]) << ',' << csv_number(g.porosity_class_edges[k + 1]) << ','
       << g.porosity_class_counts[k] << ',' << csv_number(g.porosity_class_mean_theta[k]) << '\n';
  vd << "theta_class,component,class,count\n";
  static const char* kComp[4] = {"x", "y", "z", "abs"};
  for (std::size_t k = 0; k < g.velocity_distribution.size(); ++k)
    for (int c = 0; c < 4; ++c)
      for (int b = 0; b < 25; ++b)
        vd << k << ',' << kComp[c] << ',' << b << ',' << g.velocity_distribution[k][static_cast<std::size_t>(c)][static_cast<std::size_t>(b)] << '\n';
  if (g.cell_samples > 0) {
    ChartSpec d{"granular_theta_distribution", "Granular temperature distribution (thesis Fig. 4.13)",
                "granular temperature [m^2/s^2]", "fraction of cell samples [-]"};
    d.log_x = true;
    ChartSeries ds{"cells", {}, {}, false};
    for (std::size_t k = 0; k < g.theta_class_counts.size(); ++k) {
      ds.x.push_back(std::sqrt(g.theta_class_edges[k] * g.theta_class_edges[k + 1]));
      ds.y.push_back(static_cast<double>(g.theta_class_counts[k]) / static_cast<double>(g.cell_samples));
    }
    d.series.push_back(ds);
    out.charts.push_back(d);
    ChartSpec pcs{"granular_porosity_classes", "Granular temperature per porosity class (thesis Fig. 4.15)",
                  "porosity [-]", "mean granular temperature [m^2/s^2]"};
    ChartSeries ps{"cells", {}, {}, true};
    for (std::size_t k = 0; k < g.porosity_class_counts.size(); ++k)
      if (g.porosity_class_counts[k] > 0)
        ps.x.push_back(0.5 * (g.porosity_class_edges[k] + g.porosity_class_edges[k + 1])),
            ps.y.push_back(g.porosity_class_mean_theta[k]);
    pcs.series.push_back(ps);
    out.charts.push_back(pcs);
  }
  out.tables = {{"granular_theta_classes.csv", tc.str()},
                {"granular_porosity_classes.csv", pc.str()},
                {"granular_velocity_distribution.csv", vd.str()}};
  return out;
}

SimulationAnalysis mixing(const std::string& path, const SimulationAnalysisOptions& o, const Window& w) {
  const io::SimulationFile head = io::read_simulation_header(path);
  const std::vector<long> idx = snapshots_in(head, w, path);
  MixingOptions mo = o.mixing;
  if (!(mo.particle_diameter_m > 0.0)) mo.particle_diameter_m = head.header.particle_diameter_m;
  std::vector<double> times;
  for (long i : idx) times.push_back(head.snapshot_time_s[i]);
  MixingWindowOptions wo;
  wo.begin_s = times.front();
  wo.end_s = times.back();
  wo.windows = o.mixing_windows;
  if (!(wo.end_s > wo.begin_s))
    throw OptionError(path + ": the window holds one particle snapshot; mixing needs several");
  std::vector<std::int64_t> ids0;
  auto positions = [&](std::size_t k) {
    const io::ParticleSnapshot s = io::read_particle_snapshot(path, idx[k]);
    const auto order = id_order(s);
    PositionArrays p;
    std::vector<std::int64_t> ids;
    for (std::size_t r : order) {
      p.x.push_back(s.x[r]), p.y.push_back(s.y[r]), p.z.push_back(s.z[r]);
      ids.push_back(s.id.empty() ? static_cast<std::int64_t>(r) : s.id[r]);
    }
    if (ids0.empty()) ids0 = ids;
    if (ids != ids0)
      throw DataError(path + ": particle snapshot " + std::to_string(idx[k]) +
                      " holds other particle ids than the first snapshot of the window (mixing needs the same particles)");
    return p;
  };
  const MixingSummary m = mixing_windows(file_box(head.header.grid), times, positions, mo, wo);
  SimulationAnalysis out;
  out.summary = to_json(m);
  out.summary["pressure_pa"] = head.header.pressure_pa;
  std::ostringstream mi, t95;
  mi << "window,time_s,average_height,lacey,nearest_neighbours,neighbour_distance,neighbour_distance_x,"
        "neighbour_distance_y,neighbour_distance_z,sphere_spreading\n";
  for (std::size_t k = 0; k < m.windows.size(); ++k)
    for (std::size_t s = 0; s < m.windows[k].values.size(); ++s) {
      const MixingValues& v = m.windows[k].values[s];
      mi << k << ',' << csv_number(m.windows[k].time_s[s]) << ',' << csv_number(v.average_height) << ','
         << csv_number(v.lacey) << ',' << csv_number(v.nearest_neighbours) << ',' << csv_number(v.neighbour_distance)
         << ',' << csv_number(v.neighbour_distance_axis[0]) << ',' << csv_number(v.neighbour_distance_axis[1]) << ','
         << csv_number(v.neighbour_distance_axis[2]) << ',' << csv_number(v.sphere_spreading) << '\n';
    }
  t95 << "index,fit,window,begin_s,end_s,t95_s,rms\n";
  for (std::size_t i = 0; i < 5; ++i)
    for (std::size_t k = 0; k < m.windows.size(); ++k) {
      const auto& win = m.windows[k];
      t95 << to_string(static_cast<MixingIndex>(i)) << ',' << to_string(table_5_1_fit(static_cast<MixingIndex>(i)))
          << ',' << k << ',' << csv_number(win.begin_s) << ',' << csv_number(win.end_s) << ','
          << (win.fitted[i] ? csv_number(win.fits[i].t95_s) : "") << ','
          << (win.fitted[i] ? csv_number(win.fits[i].rms) : "") << '\n';
    }
  out.tables = {{"mixing_indices.csv", mi.str()}, {"mixing_t95.csv", t95.str()}};
  // The first window with snapshots: the five indices and their Table 5.1 fits.
  for (const auto& win : m.windows) {
    if (win.values.size() < 2) continue;
    ChartSpec c{"mixing_indices", "Mixing indices of the first window (thesis 5.3) and their fits (Table 5.1)",
                "time from the window start [s]", "mixing index [-]"};
    for (std::size_t i = 0; i < 5; ++i) {
      const auto index = static_cast<MixingIndex>(i);
      ChartSeries d{to_string(index), {}, {}, true, static_cast<int>(i)};
      for (std::size_t k = 0; k < win.values.size(); ++k)
        d.x.push_back(win.time_s[k]), d.y.push_back(win.values[k].value(index));
      c.series.push_back(d);
      if (win.fitted[i]) {
        ChartSeries f{to_string(index) + " fit", {}, {}, false, static_cast<int>(i)};
        for (int k = 0; k <= 100; ++k) {
          const double t = win.time_s.back() * k / 100.0;
          f.x.push_back(t), f.y.push_back(evaluate(win.fits[i], t));
        }
        c.series.push_back(f);
      }
    }
    out.charts.push_back(c);
    break;
  }
  return out;
}
}  // namespace

void SimulationAnalysisOptions::validate() const {
  const std::string at = "simulation analysis options";
  bubbles.validate();
  require(passage_relative_height > 0.0 && std::isfinite(passage_relative_height), at, "passage_relative_height",
          passage_relative_height, "> 0");
  pressure.validate();
  granular.validate();
  require(mixing_windows >= 1, at, "mixing_windows", mixing_windows, ">= 1");
  // The mixing options are checked once the diameter is known (0 = the file's).
  MixingOptions m = mixing;
  if (!(m.particle_diameter_m > 0.0)) m.particle_diameter_m = 1.0;
  m.validate();
}

SimulationAnalysis analyse_simulation(SimulationAnalysisKind kind, const std::string& path,
                                      const SimulationAnalysisOptions& options) {
  options.validate();
  const io::SimulationFile head = io::read_simulation_header(path);
  const SceneFacts facts = scene_facts(head.header.scene_text, path);
  const Window w = resolve_window(options.window, facts);
  SimulationAnalysis out;
  switch (kind) {
    case SimulationAnalysisKind::kBubbles:
      out = bubbles(path, options, w, facts);
      break;
    case SimulationAnalysisKind::kPressure:
      out = pressure(path, options, w);
      break;
    case SimulationAnalysisKind::kGranular:
      out = granular(path, options, w);
      break;
    case SimulationAnalysisKind::kMixing:
      out = mixing(path, options, w);
      break;
  }
  out.summary["file"] = path;
  out.summary["analysis"] = to_string(kind);
  out.summary["model"] = io::to_string(head.header.model);
  out.summary["window_s"] = window_json(w);
  return out;
}

SimulationSeries analyse_simulation_series(const std::vector<std::string>& paths,
                                           const std::vector<std::string>& labels,
                                           const SimulationAnalysisOptions& options) {
  options.validate();
  if (paths.empty()) throw OptionError("simulation series: no simulation files given");
  if (!labels.empty() && labels.size() != paths.size())
    throw OptionError("simulation series: " + std::to_string(labels.size()) + " labels for " +
                      std::to_string(paths.size()) + " files");
  SimulationSeries out;
  nlohmann::json runs = nlohmann::json::array(), notes = nlohmann::json::array();
  // Per run: pressure [bar] and the figures of the series (NaN when not available).
  struct Row {
    double p_bar = 0.0;
    std::vector<double> v;
  };
  static const std::vector<std::string> kColumns = {
      "mean_radius_m", "mean_rise_velocity_m_s", "mean_slip_velocity_m_s", "mean_davidson_harrison_m_s",
      "passage_frequency_hz", "dp_std_pa", "dominant_frequency_hz", "mean_frequency_hz", "mean_theta_m2_s2",
      "anisotropy_x", "anisotropy_y", "anisotropy_z"};
  std::vector<Row> rows;
  auto get = [](const nlohmann::json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::numeric_limits<double>::quiet_NaN();
  };
  for (std::size_t r = 0; r < paths.size(); ++r) {
    const std::string label =
        labels.empty() ? std::filesystem::path(paths[r]).stem().string() : labels[r];
    out.labels.push_back(label);
    const io::SimulationFile head = io::read_simulation_header(paths[r]);
    nlohmann::json run = {{"file", paths[r]}, {"label", label}, {"pressure_bar", head.header.pressure_pa / 1e5}};
    std::vector<std::pair<SimulationAnalysisKind, SimulationAnalysis>> results;
    for (const auto& [kind, name] : kSimulationAnalysisKindNames) {
      try {
        results.emplace_back(kind, analyse_simulation(kind, paths[r], options));
        run[std::string(name)] = results.back().second.summary;
      } catch (const Error& e) {
        notes.push_back(label + ": " + std::string(name) + " left out: " + e.what());
      }
    }
    Row row{head.header.pressure_pa / 1e5, std::vector<double>(kColumns.size() + 10,
                                                                 std::numeric_limits<double>::quiet_NaN())};
    const nlohmann::json b = run.value("bubbles", nlohmann::json::object());
    const nlohmann::json p = run.value("pressure", nlohmann::json::object());
    const nlohmann::json g = run.value("granular", nlohmann::json::object());
    const nlohmann::json m = run.value("mixing", nlohmann::json::object());
    row.v[0] = get(b, "mean_radius_m"), row.v[1] = get(b, "mean_rise_velocity_m_s");
    row.v[2] = get(b, "mean_slip_velocity_m_s"), row.v[3] = get(b, "mean_davidson_harrison_m_s");
    row.v[4] = get(b, "passage_frequency_hz"), row.v[5] = get(p, "std_pa");
    row.v[6] = get(p, "dominant_frequency_hz"), row.v[7] = get(p, "mean_frequency_hz");
    row.v[8] = get(g, "mean_theta_m2_s2"), row.v[9] = get(g, "anisotropy_x");
    row.v[10] = get(g, "anisotropy_y"), row.v[11] = get(g, "anisotropy_z");
    for (std::size_t i = 0; i < 5; ++i) {
      const std::string name = to_string(static_cast<MixingIndex>(i));
      if (m.contains("indices") && m["indices"].contains(name)) {
        row.v[12 + 2 * i] = get(m["indices"][name], "mean_t95_s");
        row.v[13 + 2 * i] = get(m["indices"][name], "t95_margin_2sigma_s");
      }
    }
    rows.push_back(row);
    runs.push_back(run);
    out.runs.push_back(std::move(results));
  }
  out.series.summary = {{"runs", runs}, {"notes", notes}};
  std::ostringstream csv;
  csv << "label,pressure_bar";
  for (const auto& c : kColumns) csv << ',' << c;
  for (std::size_t i = 0; i < 5; ++i) {
    const std::string name = to_string(static_cast<MixingIndex>(i));
    csv << ",t95_" << name << "_s,t95_" << name << "_margin_2sigma_s";
  }
  csv << '\n';
  for (std::size_t r = 0; r < rows.size(); ++r) {
    csv << out.labels[r] << ',' << csv_number(rows[r].p_bar);
    for (double v : rows[r].v) csv << ',' << csv_number(v);
    csv << '\n';
  }
  out.series.tables = {{"series.csv", csv.str()}};
  // Charts against the operating pressure (the thesis's figures of chapters 4 and 5).
  auto chart = [&](const std::string& name, const std::string& title, const std::string& y_label,
                   const std::vector<std::pair<std::string, std::size_t>>& columns, double scale) {
    ChartSpec c{name, title, "operating pressure [bar]", y_label};
    c.log_x = true;
    for (const auto& [label, col] : columns) {
      ChartSeries sr{label, {}, {}, true};
      for (const auto& row : rows) sr.x.push_back(row.p_bar), sr.y.push_back(row.v[col] * scale);
      c.series.push_back(sr);
    }
    out.series.charts.push_back(c);
  };
  chart("series_bubbles", "Mean bubble radius against pressure", "mean equivalent radius [mm]",
        {{"bubbles", 0}}, 1e3);
  chart("series_bubble_velocity", "Bubble velocities against pressure", "velocity [m/s]",
        {{"rise", 1}, {"slip (eq. 4.8)", 2}, {"Davidson-Harrison (eq. 4.9)", 3}}, 1.0);
  chart("series_frequency", "Bubble passage and spectral frequencies (thesis Table 4.3)", "frequency [Hz]",
        {{"passage", 4}, {"dominant (Welch)", 6}, {"mean (Welch)", 7}}, 1.0);
  chart("series_dp_std", "Std of the bed pressure drop against pressure (thesis Fig. 7.4)", "std of dp [Pa]",
        {{"dp", 5}}, 1.0);
  chart("series_granular", "Mean granular temperature against pressure (thesis Fig. 4.14)",
        "granular temperature [m^2/s^2]", {{"theta", 8}}, 1.0);
  chart("series_anisotropy", "Anisotropy of the granular temperature (thesis Table 4.4)", "theta_a / theta [-]",
        {{"x", 9}, {"y", 10}, {"z", 11}}, 1.0);
  std::vector<std::pair<std::string, std::size_t>> t95;
  for (std::size_t i = 0; i < 5; ++i) t95.emplace_back(to_string(static_cast<MixingIndex>(i)), 12 + 2 * i);
  chart("series_t95", "95 % mixing time against pressure (thesis Fig. 5.13)", "t95 [s]", t95, 1.0);
  return out;
}

}  // namespace ect::sim::analytics
