#include "ect/comparison/velocity_compare.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>

#include "ect/comparison/simulation_pdf.hpp"
#include "ect/core/error.hpp"

namespace ect::comparison {

namespace ea = ect::analysis;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

void add_note(std::string& note, const std::string& s) { note += (note.empty() ? "" : "; ") + s; }

const geometry::Plane* find_plane(const geometry::Sensor& s, const std::string& name) {
  for (const auto& p : s.planes)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace

void VelocityCompareOptions::validate() const {
  bubbles.validate();
  ccf.validate();
  const char* where = "velocity compare options";
  require(std::isnan(length_scale) || (std::isfinite(length_scale) && length_scale > 0.0), where, "length_scale",
          length_scale, "> 0 (sensor length per bed length) or NaN (from the truth's provenance)");
  require(solids_quantile > 0.0 && solids_quantile <= 1.0, where, "solids_quantile", solids_quantile, "in (0, 1]");
}

std::optional<double> length_scale_from_provenance(const std::string& p) {
  static const std::regex relative(R"(heights relative H0 ([0-9.eE+-]+) m / ([0-9.eE+-]+) m)");
  static const std::regex scale_map(R"(, map [a-z-]+ s=([0-9.eE+-]+))");
  std::smatch m;
  try {
    if (std::regex_search(p, m, relative)) {
      const double bed = std::stod(m[1].str()), rig = std::stod(m[2].str());
      if (bed > 0.0 && rig > 0.0) return rig / bed;
    } else if (p.find("heights scale 1/s") != std::string::npos && std::regex_search(p, m, scale_map)) {
      const double s = std::stod(m[1].str());
      if (s > 0.0) return s;
    }
  } catch (const std::logic_error&) {
  }
  return std::nullopt;
}

VelocityComparison compare_velocity(const data::Tomogram& tomo, long tomogram_begin, long tomogram_end,
                                    const io::SimulationFile& sim, long sim_begin, long sim_end,
                                    const data::Tomogram* truth, long truth_begin, const VelocityCompareOptions& o) {
  o.validate();
  VelocityComparison v;
  if (!tomo.sensor)
    throw DataError("tomogram: no sensor group (format_version 1): the plane heights for the velocity are unknown");
  const geometry::Sensor& sensor = *tomo.sensor;
  // Planes: the named ones, or the two lowest of the tomogram.
  v.lower_plane = o.lower_plane;
  v.upper_plane = o.upper_plane;
  if (v.lower_plane.empty() || v.upper_plane.empty()) {
    std::vector<const geometry::Plane*> in;
    for (const auto& p : tomo.planes)
      if (const auto* sp = find_plane(sensor, p.name)) in.push_back(sp);
    std::sort(in.begin(), in.end(), [](auto* a, auto* b) { return a->z_m < b->z_m; });
    if (in.size() < 2) throw DataError("tomogram: fewer than two planes with heights; no twin-plane velocity");
    if (v.lower_plane.empty()) v.lower_plane = in[0]->name;
    if (v.upper_plane.empty()) v.upper_plane = in[1]->name == v.lower_plane ? in[0]->name : in[1]->name;
  }
  const auto* lo = find_plane(sensor, v.lower_plane);
  const auto* up = find_plane(sensor, v.upper_plane);
  if (!lo || !up)
    throw OptionError("velocity compare options: plane '" + (lo ? v.upper_plane : v.lower_plane) +
                      "' is not a plane of the tomogram's sensor");
  if (lo == up || up->z_m <= lo->z_m)
    throw OptionError("velocity compare options: upper_plane '" + v.upper_plane + "' must lie above lower_plane '" +
                      v.lower_plane + "'");
  const double spacing = up->z_m - lo->z_m;

  // ECT side. The lag range shrinks to what the window holds (N > 2 max_lag).
  const long n = tomogram_end - tomogram_begin;
  ea::VelocityOptions vo;
  vo.ccf = o.ccf;
  vo.ccf.max_lag = static_cast<int>(std::min<long>(o.ccf.max_lag, std::max(1L, (n - 1) / 2)));
  vo.window = {tomogram_begin, tomogram_end};
  if (n < 3) throw DataError("tomogram: " + std::to_string(n) + " frames in the window; the velocity needs >= 3");
  v.tomogram = ea::twin_plane_velocity(tomo, v.lower_plane, v.upper_plane, spacing, vo);
  if (truth) {
    ea::VelocityOptions tvo = vo;
    tvo.window = {truth_begin, truth_begin + n};
    v.truth = ea::twin_plane_velocity(*truth, v.lower_plane, v.upper_plane, spacing, tvo);
  }
  if (!v.tomogram.overall.valid) add_note(v.note, "tomogram: " + v.tomogram.overall.flag);

  // The length scale.
  v.length_scale = o.length_scale;
  v.length_scale_source = "option";
  if (std::isnan(v.length_scale) && truth) {
    if (const auto s = length_scale_from_provenance(truth->provenance)) {
      v.length_scale = *s;
      v.length_scale_source = "truth provenance";
    }
  }
  if (std::isnan(v.length_scale)) {
    v.length_scale_source = "";
    v.bed_lower_m = v.bed_upper_m = kNaN;
    add_note(v.note, "length scale unknown (give length_scale, --length-scale): no bubble velocity between the planes");
    return v;
  }
  const io::SimulationGrid& g = sim.header.grid;
  v.bed_lower_m = g.lo_m[2] + lo->z_m / v.length_scale;
  v.bed_upper_m = g.lo_m[2] + up->z_m / v.length_scale;

  // Simulation side: every frame held, bubbles cut at h(t).
  ea::FieldGrid fg;
  fg.cells = g.cells;
  fg.lo_m = g.lo_m;
  for (int a = 0; a < 3; ++a) fg.cell_size_m[static_cast<std::size_t>(a)] = g.cell_size_m(a);
  fg.mask = g.mask;
  ea::BubbleAnalysis an(fg, o.bubbles);
  if (sim_begin < 0 || sim_end > sim.porosity.cols() || sim_end <= sim_begin)
    throw OptionError("compare_velocity: simulation frames [" + std::to_string(sim_begin) + ", " +
                      std::to_string(sim_end) + ") outside the " + std::to_string(sim.porosity.cols()) + " held");
  const long frames = sim_end - sim_begin;
  const bool series = sim.bed_height_time_s.size() > 0;
  for (long f = sim_begin; f < sim_end; ++f) {
    const Eigen::VectorXd col = sim.porosity.col(f);
    const double t = sim.frame_time_s[f];
    const double h = series ? file_bed_height(sim, t, "simulation") : solids_bed_height(g, col, o.solids_quantile);
    an.add_frame(t, {col.data(), static_cast<std::size_t>(col.size())}, h);
  }
  const ea::BubbleSummary bs = an.summary();
  v.simulation_frames = frames;
  v.simulation_bubbles = static_cast<long>(bs.rows.size());
  double sum = 0.0, sum2 = 0.0;
  for (const auto& p : bs.velocities)
    if (p.height_m >= v.bed_lower_m && p.height_m <= v.bed_upper_m) {
      ++v.simulation_pairs;
      sum += p.velocity_m_s[2];
      sum2 += p.velocity_m_s[2] * p.velocity_m_s[2];
    }
  if (v.simulation_pairs == 0) {
    add_note(v.note, "no simulated bubble pair between the planes' bed heights");
    return v;
  }
  const double m = sum / static_cast<double>(v.simulation_pairs);
  v.simulation_rise_velocity_m_s = m;
  v.simulation_rise_velocity_std_m_s = std::sqrt(std::max(0.0, sum2 / static_cast<double>(v.simulation_pairs) - m * m));
  v.simulation_rise_velocity_sensor_m_s = v.length_scale * m;
  if (v.tomogram.overall.valid) v.ratio = v.tomogram.overall.velocity_m_s / v.simulation_rise_velocity_sensor_m_s;
  return v;
}

nlohmann::json to_json(const VelocityComparison& v) {
  nlohmann::json j{{"lower_plane", v.lower_plane},
                   {"upper_plane", v.upper_plane},
                   {"length_scale", num(v.length_scale)},
                   {"length_scale_source", v.length_scale_source},
                   {"bed_lower_m", num(v.bed_lower_m)},
                   {"bed_upper_m", num(v.bed_upper_m)},
                   {"tomogram", ea::to_json(v.tomogram)},
                   {"simulation_frames", v.simulation_frames},
                   {"simulation_bubbles", v.simulation_bubbles},
                   {"simulation_pairs", v.simulation_pairs},
                   {"simulation_rise_velocity_m_s", num(v.simulation_rise_velocity_m_s)},
                   {"simulation_rise_velocity_std_m_s", num(v.simulation_rise_velocity_std_m_s)},
                   {"simulation_rise_velocity_sensor_m_s", num(v.simulation_rise_velocity_sensor_m_s)},
                   {"ratio", num(v.ratio)},
                   {"note", v.note}};
  j["truth"] = v.truth ? ea::to_json(*v.truth) : nlohmann::json(nullptr);
  return j;
}

}  // namespace ect::comparison
