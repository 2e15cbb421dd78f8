#include "ect/sim/synthetic_recording.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "ect/calibration/gas.hpp"
#include "ect/concentration/concentration.hpp"
#include "ect/core/error.hpp"
#include "ect/forward/solver.hpp"
#include "ect/version.hpp"

namespace ect::sim {
namespace {

constexpr double kBar = 1e5;
// Air / nitrogen at 1 bar (thesis Table 3.1).
constexpr double kGasRef = kReferenceGasPermittivity;

// Parallel mixing of particles and gas (thesis eq. 3.25 for any porosity).
double mixture(double eps_p, double eps_g, double porosity) {
  return concentration::gas_solids_permittivity(eps_p, eps_g, porosity);
}

}  // namespace

void SyntheticRunOptions::validate(const geometry::Sensor& sensor) const {
  const char* w = "SyntheticRunOptions";
  require(frame_rate_hz > 0 && frame_rate_hz <= 10000, w, "frame_rate_hz", frame_rate_hz, "0 < rate <= 10000");
  require(packed_start_s > 0, w, "packed_start_s", packed_start_s, "> 0");
  require(ramp_s >= 0, w, "ramp_s", ramp_s, ">= 0");
  require(bubbling_s > 0, w, "bubbling_s", bubbling_s, "> 0");
  require(packed_end_s > 0, w, "packed_end_s", packed_end_s, "> 0");
  require(pressure_bar > 0 && pressure_bar <= 100, w, "pressure_bar", pressure_bar, "0 < P <= 100 bar");
  require(emulsion_porosity >= packed_porosity && emulsion_porosity < 1, w, "emulsion_porosity", emulsion_porosity,
          "packed_porosity <= emulsion_porosity < 1");
  require(bubble_velocity_m_s > 0, w, "bubble_velocity_m_s", bubble_velocity_m_s, "> 0");
  require(mean_bubble_interval_s > 0, w, "mean_bubble_interval_s", mean_bubble_interval_s, "> 0");
  require(min_bubble_radius_m > 0 && max_bubble_radius_m >= min_bubble_radius_m, w, "max_bubble_radius_m",
          max_bubble_radius_m, ">= min_bubble_radius_m > 0");
  require(max_bubble_radius_m < 0.9 * sensor.pipe_inner_radius_m, w, "max_bubble_radius_m", max_bubble_radius_m,
          "< 0.9 * pipe inner radius");
  require(bubble_shapes >= 1 && bubble_shapes <= 64, w, "bubble_shapes", bubble_shapes, "1..64");
  require(slice_samples >= 3 && slice_samples <= 64, w, "slice_samples", slice_samples, "3..64");
  require(length_samples >= 1 && length_samples <= 64, w, "length_samples", length_samples, "1..64");
  require(noise_fraction >= 0 && noise_fraction < 1, w, "noise_fraction", noise_fraction, "0 <= noise < 1");
  require(std::abs(drift_fraction) < 1, w, "drift_fraction", drift_fraction, "|drift| < 1");
  require(std::abs(jump_fraction) < 1, w, "jump_fraction", jump_fraction, "|jump| < 1");
  require(sensor.planes.size() >= 2 || planes.size() == 1, w, "planes", sensor.planes.size(),
          "the sensor needs two planes for a twin-plane recording");
  mesh.validate();
}

SyntheticRun make_synthetic_run(const geometry::Sensor& sensor, const SyntheticRunOptions& opt,
                                const SyntheticProgressFn& progress) {
  opt.validate(sensor);
  // Shares of the overall fraction: the FD solves take nearly all the time.
  constexpr double kSolvesStart = 0.02, kFramesStart = 0.95;
  if (progress) progress(0.0, "mesh");
  const auto t_start = std::chrono::steady_clock::now();
  std::vector<std::string> plane_names = opt.planes;
  if (plane_names.empty()) plane_names = {sensor.planes[0].name, sensor.planes[1].name};
  std::vector<double> plane_z;
  for (const auto& name : plane_names) {
    auto it = std::find_if(sensor.planes.begin(), sensor.planes.end(), [&](const auto& p) { return p.name == name; });
    if (it == sensor.planes.end()) throw OptionError("synth: sensor " + sensor.name + " has no plane '" + name + "'");
    plane_z.push_back(it->z_m);
  }

  forward::ForwardSolver solver(sensor, opt.mesh);
  const auto& mesh = solver.mesh();
  const double eps_p = sensor.particle_permittivity;
  const double eps_g1 = calibration::gas_permittivity(kGasRef, 1.0 * kBar);
  const double eps_gp = calibration::gas_permittivity(kGasRef, opt.pressure_bar * kBar);
  const double packed = opt.packed_porosity > 0 ? opt.packed_porosity : 1.0 - sensor.packing_fraction;

  // Cell permittivities with the gap filled by gas at the given permittivity.
  auto cells = [&](const forward::Medium& medium, double eps_gas) {
    Eigen::VectorXd c = solver.cell_permittivity(medium);
    for (long k = mesh.interior_cell_count(); k < mesh.cell_count(); ++k)
      if (mesh.cell_region()[k] == forward::Region::kGap) c[k] = eps_gas * sensor.gap_permittivity;
    return c;
  };

  std::mt19937_64 rng(opt.seed);
  // Bubble shapes: positions uniform over the allowed disc, radii uniform in range.
  struct Shape {
    double x, y, r;
  };
  std::vector<Shape> shapes;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int k = 0; k < opt.bubble_shapes; ++k) {
    const double r = opt.min_bubble_radius_m + uni(rng) * (opt.max_bubble_radius_m - opt.min_bubble_radius_m);
    const double reach = sensor.pipe_inner_radius_m - r - 0.005;
    const double rho = reach * std::sqrt(uni(rng)), ang = 2 * M_PI * uni(rng);
    shapes.push_back({rho * std::cos(ang), rho * std::sin(ang), r});
  }

  // FD solves: calibration states at 1 bar, background levels at P, bubble slices at P.
  const int n_levels = 6;
  std::vector<Eigen::VectorXd> media;
  media.push_back(cells(forward::Medium::uniform(eps_g1), eps_g1));                        // empty, 1 bar
  media.push_back(cells(forward::Medium::uniform(mixture(eps_p, eps_g1, packed)), eps_g1)); // packed, 1 bar
  for (int l = 0; l < n_levels; ++l) {
    const double por = packed + (opt.emulsion_porosity - packed) * l / (n_levels - 1);
    media.push_back(cells(forward::Medium::uniform(mixture(eps_p, eps_gp, por)), eps_gp));
  }
  const double eps_em = mixture(eps_p, eps_gp, opt.emulsion_porosity);
  const int ns = opt.slice_samples;
  for (const auto& sh : shapes)
    for (int i = 1; i < ns; ++i) {
      const double rho2 = sh.r * sh.r * i / (ns - 1);  // uniform in disc area
      media.push_back(cells(forward::Medium::function([=](double x, double y) {
                              const double dx = x - sh.x, dy = y - sh.y;
                              return dx * dx + dy * dy < rho2 ? eps_gp : eps_em;
                            }),
                            eps_gp));
    }
  if (progress) progress(kSolvesStart, "FD solves");
  const auto sols = solver.solve_batch(media, false, [&](long done, long total) {
    if (progress) progress(kSolvesStart + (kFramesStart - kSolvesStart) * static_cast<double>(done) / total, "FD solves");
  });
  if (progress) progress(kFramesStart, "frames");
  const int npair = sensor.pair_count();
  const Eigen::VectorXd c_empty = sols[0].pair_capacitance, c_full = sols[1].pair_capacitance;
  const Eigen::VectorXd dc = c_full - c_empty;
  auto level = [&](int l) -> const Eigen::VectorXd& { return sols[2 + l].pair_capacitance; };
  auto slice = [&](int shape, int i) -> const Eigen::VectorXd& {
    return i == 0 ? level(n_levels - 1) : sols[2 + n_levels + shape * (ns - 1) + (i - 1)].pair_capacitance;
  };

  // Bubble schedule in the bubbling window; one bubble in a plane at a time.
  const double u = opt.bubble_velocity_m_s, elen = sensor.electrode_length_m;
  const double t_bub0 = opt.packed_start_s + opt.ramp_s, t_bub1 = t_bub0 + opt.bubbling_s;
  const double span = plane_z.back() - plane_z.front();
  std::exponential_distribution<double> gap_dist(1.0 / opt.mean_bubble_interval_s);
  std::uniform_int_distribution<int> shape_dist(0, opt.bubble_shapes - 1);
  SyntheticRun out;
  double t_prev = t_bub0, r_prev = 0;
  while (true) {
    const int k = shape_dist(rng);
    const double r = shapes[k].r;
    const double t0 = t_prev + (r_prev + r + elen) / u + gap_dist(rng);
    // The whole passage through both planes must lie inside the bubbling window.
    if (t0 + (span + r + elen) / u > t_bub1) break;
    if (t0 - (r + elen) / u < t_bub0) {
      t_prev = t0;
      continue;
    }
    out.bubbles.push_back({shapes[k].x, shapes[k].y, r, t0, k});
    t_prev = t0;
    r_prev = r;
  }

  const double total = opt.packed_start_s + opt.ramp_s + opt.bubbling_s + opt.packed_end_s;
  const long nf = static_cast<long>(std::llround(total * opt.frame_rate_hz));
  auto make_recording = [&](long frames) {
    data::Recording rec;
    rec.sensor_name = sensor.name;
    rec.sensor_sha256 = sensor.source_sha256;
    rec.electrode_count = sensor.electrode_count;
    rec.frame_rate_hz = opt.frame_rate_hz;
    rec.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) / opt.frame_rate_hz);
    rec.conditions.gas = "nitrogen";
    rec.conditions.particles = sensor.particle_name;
    rec.provenance = std::string("libect ") + kVersion + " sim::make_synthetic_run (seed " +
                     std::to_string(opt.seed) + ", FD spacing " + std::to_string(opt.mesh.spacing_m) + " m)";
    for (const auto& name : plane_names) rec.planes.push_back({name, Eigen::MatrixXd::Zero(npair, frames)});
    return rec;
  };

  std::normal_distribution<double> normal(0.0, 1.0);
  // Per-plane, per-pair spread of the drift and the jump (instrument channels differ).
  std::vector<Eigen::VectorXd> drift_gain, jump_gain;
  for (std::size_t p = 0; p < plane_names.size(); ++p) {
    Eigen::VectorXd d(npair), j(npair);
    for (int m = 0; m < npair; ++m) {
      d[m] = 1.0 + 0.3 * normal(rng);
      j[m] = 1.0 + 0.3 * normal(rng);
    }
    drift_gain.push_back(d);
    jump_gain.push_back(j);
  }

  out.run = make_recording(nf);
  out.run.conditions.pressure_pa = opt.pressure_bar * kBar;
  out.run.conditions.superficial_velocity_m_s = 0.0;
  out.run.description = "synthetic twin-plane run: packed bed, ramp, bubbling at " + std::to_string(u) +
                        " m/s, packed bed; FD capacitances";
  const double rate = opt.frame_rate_hz;
  auto frame_of = [&](double t) { return static_cast<long>(std::llround(t * rate)); };
  out.run.segments = {{data::kSegmentPackedStart, 0, frame_of(opt.packed_start_s)},
                      {"ramp", frame_of(opt.packed_start_s), frame_of(t_bub0)},
                      {data::kSegmentAnalysis, frame_of(t_bub0), frame_of(t_bub1)},
                      {data::kSegmentPackedEnd, frame_of(t_bub1), nf}};
  // A zero-length ramp (ramp_s = 0) has no frames: no segment, rather than an empty one.
  std::erase_if(out.run.segments, [](const data::Segment& s) { return s.size() <= 0 && s.name == "ramp"; });

  Eigen::VectorXd c(npair);
  std::size_t first_bubble = 0;
  for (long f = 0; f < nf; ++f) {
    const double t = f / rate;
    for (std::size_t p = 0; p < plane_names.size(); ++p) {
      if (t < opt.packed_start_s || t >= t_bub1) {
        c = level(0);
      } else if (t < t_bub0) {
        const double s = (t - opt.packed_start_s) / opt.ramp_s * (n_levels - 1);
        const int l = std::min(static_cast<int>(s), n_levels - 2);
        c = level(l) + (s - l) * (level(l + 1) - level(l));
      } else {
        c = level(n_levels - 1);
        const double zp = plane_z[p] - plane_z.front();
        while (first_bubble < out.bubbles.size() &&
               out.bubbles[first_bubble].t0_s + (span + out.bubbles[first_bubble].radius_m + elen) / u < t)
          ++first_bubble;
        for (std::size_t b = first_bubble; b < out.bubbles.size(); ++b) {
          const auto& bub = out.bubbles[b];
          const double zc = (t - bub.t0_s) * u;  // bubble centre height above the lower plane
          if (zc - bub.radius_m - elen > zp) continue;
          if (zc + bub.radius_m + elen < zp) break;
          c.setZero();
          for (int q = 0; q < opt.length_samples; ++q) {
            const double zeta = zp + elen * ((q + 0.5) / opt.length_samples - 0.5);
            const double dz = zeta - zc;
            const double rho2 = bub.radius_m * bub.radius_m - dz * dz;
            if (rho2 <= 0) {
              c += level(n_levels - 1);
              continue;
            }
            const double s = rho2 / (bub.radius_m * bub.radius_m) * (ns - 1);
            const int i = std::min(static_cast<int>(s), ns - 2);
            c += slice(bub.shape, i) + (s - i) * (slice(bub.shape, i + 1) - slice(bub.shape, i));
          }
          c /= opt.length_samples;
          break;
        }
      }
      auto col = out.run.planes[p].capacitance.col(f);
      for (int m = 0; m < npair; ++m) {
        double v = c[m] + opt.drift_fraction * dc[m] * drift_gain[p][m] * (t / total);
        if (t >= opt.jump_time_s) v += opt.jump_fraction * dc[m] * jump_gain[p][m];
        col[m] = v + opt.noise_fraction * dc[m] * normal(rng);
      }
    }
  }

  // Calibration recordings at 1 bar, 2 s each, same noise level, no drift.
  const long ncal = static_cast<long>(std::llround(2.0 * rate));
  for (auto* rec : {&out.empty, &out.full}) {
    *rec = make_recording(ncal);
    const bool is_full = rec == &out.full;
    rec->conditions.pressure_pa = kBar;
    rec->description = is_full ? "synthetic packed-bed calibration at 1 bar" : "synthetic empty-vessel calibration at 1 bar";
    for (auto& pl : rec->planes)
      for (long f = 0; f < ncal; ++f)
        for (int m = 0; m < npair; ++m)
          pl.capacitance(m, f) = (is_full ? c_full[m] : c_empty[m]) + opt.noise_fraction * dc[m] * normal(rng);
  }
  out.plane_spacing_m = span;
  out.fd_solves = static_cast<long>(media.size());
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (progress) progress(1.0, "done");
  return out;
}

}  // namespace ect::sim
