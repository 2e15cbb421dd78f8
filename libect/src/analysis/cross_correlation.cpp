#include "ect/analysis/cross_correlation.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>

#include "ect/analysis/radial_profile.hpp"
#include "ect/core/error.hpp"
#include "internal.hpp"
#include "json_internal.hpp"

namespace ect::analysis {

void CcfOptions::validate() const {
  const std::string at = "cross-correlation options";
  require(max_lag >= 1, at, "max_lag", max_lag, ">= 1");
  require(std::isfinite(min_strength), at, "min_strength", min_strength, "finite");
  require(std::isfinite(min_coefficient) && min_coefficient <= 1.0, at, "min_coefficient", min_coefficient, "<= 1");
  require(max_secondary > 0 && max_secondary <= 1.0, at, "max_secondary", max_secondary, "in (0, 1]");
}

void VelocityOptions::validate() const {
  ccf.validate();
  const std::string at = "velocity options";
  require(sliding_length >= 0, at, "sliding_length", sliding_length, ">= 0 (0 = no sliding windows)");
  require(sliding_length == 0 || sliding_length > 2L * ccf.max_lag, at, "sliding_length", sliding_length,
          "> 2 * max_lag = " + std::to_string(2L * ccf.max_lag));
  require(sliding_step >= 0, at, "sliding_step", sliding_step, ">= 0 (0 = sliding_length / 2)");
  require(ring_count >= 1, at, "ring_count", ring_count, ">= 1");
}

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

// Relative height and prominence test for secondary maxima (see header).
bool find_secondary(const Eigen::VectorXd& y, int main, double& rel_height, int& where) {
  const int n = static_cast<int>(y.size());
  const double p = y[main], q = y.minCoeff();
  const double span = p - q;
  rel_height = 0.0;
  where = -1;
  if (!(span > 0)) return false;
  for (int j = 0; j < n; ++j) {
    if (j == main) continue;
    const bool left_ok = j == 0 || y[j] > y[j - 1];
    const bool right_ok = j == n - 1 || y[j] >= y[j + 1];
    if (!(left_ok && right_ok)) continue;
    const int a = std::min(j, main), b = std::max(j, main);
    const double valley = y.segment(a, b - a + 1).minCoeff();
    if ((y[j] - valley) < 0.1 * span) continue;  // a shoulder of the main peak, not a distinct maximum
    const double h = (y[j] - q) / span;
    if (h > rel_height) {
      rel_height = h;
      where = j;
    }
  }
  return where >= 0;
}

void add_flag(CcfResult& r, const std::string& reason) { r.flag += (r.flag.empty() ? "" : "; ") + reason; }

}  // namespace

CcfResult cross_correlate(const Eigen::Ref<const Eigen::VectorXd>& lower_x,
                          const Eigen::Ref<const Eigen::VectorXd>& upper_x, double frame_rate_hz,
                          double plane_spacing_m, const CcfOptions& options) {
  options.validate();
  const std::string at = "cross-correlation";
  const long n = lower_x.size();
  require(upper_x.size() == n, at, "upper plane frames", upper_x.size(), "== lower plane frames = " + std::to_string(n));
  require(n > 2L * options.max_lag, at, "frames", n,
          "> 2 * max_lag = " + std::to_string(2L * options.max_lag) + " (lengthen the window or reduce max_lag)");
  require(frame_rate_hz > 0 && std::isfinite(frame_rate_hz), at, "frame_rate_hz", frame_rate_hz, "> 0");
  require(plane_spacing_m > 0 && std::isfinite(plane_spacing_m), at, "plane_spacing_m", plane_spacing_m, "> 0");
  if (!lower_x.allFinite() || !upper_x.allFinite())
    throw DataError(at + ": the plane-averaged signals contain non-finite values");

  const Eigen::VectorXd f1 = (1.0 - lower_x.array()).matrix();
  const Eigen::VectorXd f2 = (1.0 - upper_x.array()).matrix();
  const double mu1 = f1.mean(), mu2 = f2.mean();
  const Eigen::VectorXd g1 = (f1.array() - mu1).matrix(), g2 = (f2.array() - mu2).matrix();
  const double s1 = std::sqrt(g1.squaredNorm() / static_cast<double>(n));
  const double s2 = std::sqrt(g2.squaredNorm() / static_cast<double>(n));
  // A signal is flat if its spread is at rounding level of its mean.
  const bool flat = !(s1 > 1e-12 * (1.0 + std::abs(mu1))) || !(s2 > 1e-12 * (1.0 + std::abs(mu2)));

  const int L = options.max_lag, nl = 2 * L + 1;
  CcfResult r;
  r.frames = n;
  r.lags.resize(nl);
  r.raw.resize(nl);
  r.normalised.setZero(nl);
  // One dot product per lag, on the centred signals; the raw product follows from
  //   sum f1 f2 = sum g1 g2 + mu2 sum g1 + mu1 sum g2 + len mu1 mu2
  // with the partial sums of g over the overlap taken from prefix sums.
  Eigen::VectorXd p1(n + 1), p2(n + 1);
  p1[0] = p2[0] = 0.0;
  for (long t = 0; t < n; ++t) {
    p1[t + 1] = p1[t] + g1[t];
    p2[t + 1] = p2[t] + g2[t];
  }
  for (int i = 0; i < nl; ++i) {
    const int m = i - L;
    r.lags[i] = m;
    const long t0 = std::max(0, -m), t1 = std::min(n, n - m);  // t in [t0, t1), t + m in range
    const double len = static_cast<double>(t1 - t0);
    const double c = g1.segment(t0, t1 - t0).dot(g2.segment(t0 + m, t1 - t0));
    const double sg1 = p1[t1] - p1[t0], sg2 = p2[t1 + m] - p2[t0 + m];
    r.raw[i] = (c + mu2 * sg1 + mu1 * sg2) / len + mu1 * mu2;
    if (!flat) r.normalised[i] = c / (len * s1 * s2);
  }
  r.raw_max = r.raw.maxCoeff();
  r.raw_min = r.raw.minCoeff();
  r.strength = r.raw_max > 0 ? (r.raw_max - r.raw_min) / r.raw_max : std::numeric_limits<double>::quiet_NaN();

  if (flat) {
    add_flag(r, "flat: a plane signal has zero variance over the window");
    return r;
  }
  const Eigen::VectorXd& y = options.peak_on == CcfKind::kRaw ? r.raw : r.normalised;
  int i = 0;
  y.maxCoeff(&i);
  r.peak_index = i;
  r.peak_coefficient = r.normalised[i];
  r.peak_lag = r.lags[i];
  r.peak_value = y[i];
  if (i == 0 || i == nl - 1) {
    add_flag(r, "edge: maximum at lag " + std::to_string(r.lags[i]) + " frames, the end of the lag range +-" +
                    std::to_string(L) + " (increase max_lag)");
  } else {
    double ym = y[i - 1], y0 = y[i], yp = y[i + 1];
    r.fit_used = options.fit;
    if (options.fit == PeakFit::kGaussian) {
      if (ym > 0 && y0 > 0 && yp > 0) {
        ym = std::log(ym);
        y0 = std::log(y0);
        yp = std::log(yp);
      } else {
        r.fit_used = PeakFit::kParabolic;
      }
    }
    const double den = ym - 2.0 * y0 + yp;
    const double delta = den < 0 ? 0.5 * (ym - yp) / den : 0.0;  // den < 0 at a strict maximum
    const double vertex = y0 - 0.25 * (ym - yp) * delta;
    r.peak_lag = r.lags[i] + delta;
    r.peak_value = r.fit_used == PeakFit::kGaussian ? std::exp(vertex) : vertex;
  }
  r.delay_s = r.peak_lag / frame_rate_hz;

  double rel = 0.0;
  int sec = -1;
  if (find_secondary(y, i, rel, sec) && rel >= options.max_secondary)
    add_flag(r, "ambiguous: secondary maximum at lag " + std::to_string(r.lags[sec]) + " frames reaches " +
                    fmt(rel) + " of the main peak (periodic signal?)");
  if (!(r.strength > options.min_strength))
    add_flag(r, "weak: CS = " + fmt(r.strength) + " violates > min_strength = " + fmt(options.min_strength));
  if (!(r.peak_coefficient >= options.min_coefficient))
    add_flag(r, "weak: normalised peak = " + fmt(r.peak_coefficient) + " violates >= min_coefficient = " +
                    fmt(options.min_coefficient));
  if (!(r.peak_lag > 0))
    add_flag(r, "non-positive delay: peak at lag " + fmt(r.peak_lag) +
                    " frames (reversed flow, or lower and upper plane swapped)");
  r.valid = r.flag.empty();
  if (r.valid) r.velocity_m_s = plane_spacing_m / r.delay_s;
  return r;
}

namespace detail_analysis {

ResolvedWindow check_velocity(const data::Tomogram& header, long frames, const std::string& lower_plane,
                              const std::string& upper_plane, double plane_spacing_m, const VelocityOptions& options) {
  if (header.planes.size() < 2)
    throw DataError("twin-plane velocity needs two planes; the tomogram has " + std::to_string(header.planes.size()) +
                    " plane (" + header.planes.front().name + ")");
  if (lower_plane == upper_plane)
    throw OptionError("twin-plane velocity: lower plane = upper plane = '" + lower_plane +
                      "' violates two different planes");
  header.plane(lower_plane);  // DataError naming a missing plane
  header.plane(upper_plane);
  require(plane_spacing_m > 0 && std::isfinite(plane_spacing_m), "twin-plane velocity", "plane_spacing_m",
          plane_spacing_m, "> 0 (z_upper - z_lower; pass the lower plane first)");
  const ResolvedWindow w = resolve_window(frames, options.window, "velocity " + lower_plane + "-" + upper_plane);
  require(w.size() > 2L * options.ccf.max_lag, "velocity", "window frames", w.size(),
          "> 2 * max_lag = " + std::to_string(2L * options.ccf.max_lag));
  return w;
}

void velocity_regions(const data::Tomogram& header, const VelocityOptions& options,
                      std::vector<std::vector<int>>& groups, std::vector<int>& ids) {
  groups.clear();
  ids.clear();
  if (options.region == CcfRegion::kRing) {
    const RingPartition rings(header.grid_size, header.mask, options.ring_count);
    groups = rings.rings();
    for (int k = 0; k < rings.ring_count(); ++k) ids.push_back(k);
  } else if (options.region == CcfRegion::kPixel) {
    for (int p : masked_pixels(header)) {
      groups.push_back({p});
      ids.push_back(p);
    }
  }
}

VelocityAnalysis velocity_from_series(const data::Tomogram& header, const ResolvedWindow& w,
                                      const std::string& lower_plane, const std::string& upper_plane,
                                      double plane_spacing_m, const VelocityOptions& options, const PlaneSeries& lo,
                                      const PlaneSeries& up, const std::vector<PlaneSeries>& region_lo,
                                      const std::vector<PlaneSeries>& region_up, std::vector<int> region_ids) {
  const double fr = header.frame_rate_hz;
  VelocityAnalysis out;
  out.lower_plane = lower_plane;
  out.upper_plane = upper_plane;
  out.plane_spacing_m = plane_spacing_m;
  out.frame_rate_hz = fr;
  out.window = w;
  out.non_finite_frames_lower = lo.non_finite_frames;
  out.non_finite_frames_upper = up.non_finite_frames;
  out.overall = cross_correlate(lo.values, up.values, fr, plane_spacing_m, options.ccf);
  if (options.sliding_length > 0) {
    const long len = std::min(options.sliding_length, w.size());
    const long step = options.sliding_step > 0 ? options.sliding_step : std::max(1L, len / 2);
    std::vector<double> v;
    for (long b = 0; b + len <= w.size(); b += step) {
      SlidingCcf s;
      s.begin_frame = w.begin + b;
      s.end_frame = w.begin + b + len;
      s.centre_time_s = 0.5 * (frame_time(header, s.begin_frame) + frame_time(header, s.end_frame - 1));
      s.ccf = cross_correlate(lo.values.segment(b, len), up.values.segment(b, len), fr, plane_spacing_m, options.ccf);
      if (s.ccf.valid) {
        ++out.sliding_valid;
        v.push_back(s.ccf.velocity_m_s);
      }
      out.sliding.push_back(std::move(s));
    }
    if (!v.empty()) {
      std::sort(v.begin(), v.end());
      const std::size_t h = v.size() / 2;
      out.sliding_median_velocity_m_s = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
    }
  }
  out.region = options.region;
  out.region_ids = std::move(region_ids);
  out.regions.resize(region_lo.size());
  // Regions are independent: correlate them in parallel. Exceptions cannot
  // leave an OpenMP region, so the first one is kept and rethrown.
  std::exception_ptr error;
#pragma omp parallel for schedule(dynamic, 8)
  for (long g = 0; g < static_cast<long>(region_lo.size()); ++g) {
    try {
      out.regions[g] = cross_correlate(region_lo[g].values, region_up[g].values, fr, plane_spacing_m, options.ccf);
    } catch (...) {
#pragma omp critical(ect_analysis_ccf_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace detail_analysis

VelocityAnalysis twin_plane_velocity(const data::Tomogram& tomo, const std::string& lower_plane,
                                     const std::string& upper_plane, double plane_spacing_m,
                                     const VelocityOptions& options) {
  options.validate();
  check_tomogram(tomo, "tomogram");
  const ResolvedWindow w =
      detail_analysis::check_velocity(tomo, frame_count(tomo), lower_plane, upper_plane, plane_spacing_m, options);
  const PlaneSeries lo = plane_series(tomo, lower_plane, Quantity::kPermittivity, options.window, options.non_finite);
  const PlaneSeries up = plane_series(tomo, upper_plane, Quantity::kPermittivity, options.window, options.non_finite);
  std::vector<std::vector<int>> groups;
  std::vector<int> ids;
  detail_analysis::velocity_regions(tomo, options, groups, ids);
  std::vector<PlaneSeries> region_lo(groups.size()), region_up(groups.size());
  std::exception_ptr error;
#pragma omp parallel for schedule(dynamic, 8)
  for (long g = 0; g < static_cast<long>(groups.size()); ++g) {
    try {
      region_lo[g] =
          region_series(tomo, lower_plane, Quantity::kPermittivity, groups[g], options.window, options.non_finite);
      region_up[g] =
          region_series(tomo, upper_plane, Quantity::kPermittivity, groups[g], options.window, options.non_finite);
    } catch (...) {
#pragma omp critical(ect_analysis_ccf_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  return detail_analysis::velocity_from_series(tomo, w, lower_plane, upper_plane, plane_spacing_m, options, lo, up,
                                               region_lo, region_up, std::move(ids));
}

double plane_spacing(const geometry::Sensor& sensor, const std::string& lower_plane, const std::string& upper_plane) {
  const geometry::Plane* lo = nullptr;
  const geometry::Plane* up = nullptr;
  std::string names;
  for (const auto& p : sensor.planes) {
    if (p.name == lower_plane) lo = &p;
    if (p.name == upper_plane) up = &p;
    names += (names.empty() ? "" : ",") + p.name;
  }
  const std::string where = sensor.source.empty() ? "sensor " + sensor.name : sensor.source;
  if (!lo) throw DataError(where + ": no plane '" + lower_plane + "' (planes: " + names + ")");
  if (!up) throw DataError(where + ": no plane '" + upper_plane + "' (planes: " + names + ")");
  return up->z_m - lo->z_m;
}

nlohmann::json to_json(const CcfResult& c) {
  using detail_analysis::json_number;
  return {{"valid", c.valid},
          {"flag", c.flag},
          {"frames", c.frames},
          {"peak_lag_frames", json_number(c.peak_lag)},
          {"delay_s", json_number(c.delay_s)},
          {"velocity_m_s", json_number(c.velocity_m_s)},
          {"correlation_strength", json_number(c.strength)},
          {"peak_coefficient", json_number(c.peak_coefficient)},
          {"raw_max", json_number(c.raw_max)},
          {"raw_min", json_number(c.raw_min)},
          {"fit", to_string(c.fit_used)}};
}

nlohmann::json to_json(const VelocityAnalysis& v) {
  using detail_analysis::json_number;
  nlohmann::json j = {{"lower_plane", v.lower_plane},
                      {"upper_plane", v.upper_plane},
                      {"plane_spacing_m", json_number(v.plane_spacing_m)},
                      {"frame_rate_hz", json_number(v.frame_rate_hz)},
                      {"window_frames", {v.window.begin, v.window.end}},
                      {"non_finite_frames", {v.non_finite_frames_lower, v.non_finite_frames_upper}},
                      {"overall", to_json(v.overall)},
                      {"sliding_windows", v.sliding.size()},
                      {"sliding_valid", v.sliding_valid},
                      {"sliding_median_velocity_m_s", json_number(v.sliding_median_velocity_m_s)},
                      {"region", to_string(v.region)}};
  if (v.region == CcfRegion::kRing) {
    nlohmann::json rings = nlohmann::json::array();
    for (std::size_t k = 0; k < v.regions.size(); ++k) {
      nlohmann::json r = to_json(v.regions[k]);
      r["ring"] = v.region_ids[k];
      rings.push_back(r);
    }
    j["rings"] = rings;
  } else if (v.region == CcfRegion::kPixel) {
    long valid = 0;
    for (const auto& r : v.regions) valid += r.valid;
    j["pixels"] = v.regions.size();
    j["pixels_valid"] = valid;
  }
  return j;
}

}  // namespace ect::analysis
