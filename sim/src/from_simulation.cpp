#include "ect/sim/from_simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <string_view>
#include <unordered_map>
#include <sstream>
#include <toml++/toml.h>

#include "ect/calibration/gas.hpp"
#include "ect/core/error.hpp"
#include "ect/core/gas_reference.hpp"
#include "ect/core/hash.hpp"
#include "ect/forward/solver.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "ect/sim/phantoms.hpp"
#include "ect/version.hpp"

namespace ect::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMaxSolidsFraction = 0.74;  // densest sphere packing
constexpr double kCalibrationPressurePa = 1e5;

std::string num_text(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

// mixing_permittivity without the checks (inner loops; inputs checked once).
double mix(MixingRule rule, double phi, double eps_p, double eps_g);

// A bed column (ix, iy) with the weight of the samples that fell in it.
struct ColumnWeight {
  long column;
  double weight;
};
using Weights = std::vector<ColumnWeight>;

void add_weight(Weights& w, long column, double weight) {
  for (auto& cw : w)
    if (cw.column == column) {
      cw.weight += weight;
      return;
    }
  w.push_back({column, weight});
}

long axis_index(const io::SimulationGrid& g, int axis, double v) {
  const long n = g.cells[axis];
  const long i = static_cast<long>(std::floor((v - g.lo_m[axis]) / g.cell_size_m(axis)));
  return std::clamp(i, 0L, n - 1);
}

// Adds the bed columns of sensor point (x_s, y_s) with `weight` (extrude: spread evenly over the depth).
void add_point(Weights& w, const CrossSectionMap& map, const io::SimulationGrid& g, double x_s, double y_s,
               double weight) {
  const auto p = map.to_bed(x_s, y_s);
  const long nx = g.cells[0];
  if (map.map == BedMap::kExtrude) {
    const int a = map.profile_axis, d = 1 - a;
    const long ia = axis_index(g, a, p[a]);
    const long nd = g.cells[d];
    for (long k = 0; k < nd; ++k) {
      const long ix = a == 0 ? ia : k, iy = a == 0 ? k : ia;
      add_weight(w, iy * nx + ix, weight / static_cast<double>(nd));
    }
    return;
  }
  add_weight(w, axis_index(g, 1, p[1]) * nx + axis_index(g, 0, p[0]), weight);
}

// Mean of `value(cell)` over the weights in layer iz, in-domain cells only (mask); `outside`
// if no weight falls inside the domain.
template <class F>
double layer_mean(const Weights& w, const io::SimulationGrid& g, long iz, F&& value, double outside) {
  const long layer = iz * g.cells[0] * g.cells[1];
  double s = 0.0, ws = 0.0;
  for (const auto& cw : w) {
    const long c = layer + cw.column;
    if (!g.mask.empty() && g.mask[c] == 0) continue;
    s += cw.weight * value(c);
    ws += cw.weight;
  }
  return ws > 0 ? s / ws : outside;
}

// Cell permittivities of the solver's mesh with the given interior values and the gap filled
// with the gas (as sim::make_synthetic_run does: the gap sees the operating gas).
Eigen::VectorXd base_cells(const forward::ForwardSolver& solver, double eps_interior, double eps_gas) {
  const auto& mesh = solver.mesh();
  Eigen::VectorXd c = solver.cell_permittivity(forward::Medium::uniform(eps_interior));
  for (long k = mesh.interior_cell_count(); k < mesh.cell_count(); ++k)
    if (mesh.cell_region()[k] == forward::Region::kGap) c[k] = eps_gas * solver.sensor().gap_permittivity;
  return c;
}

}  // namespace

double mixing_permittivity(MixingRule rule, double phi, double eps_p, double eps_g) {
  require(std::isfinite(phi) && phi >= 0.0 && phi <= kMaxSolidsFraction + 1e-9, "mixing_permittivity",
          "solids_fraction", phi, "0 <= phi <= 0.74");
  require(std::isfinite(eps_g) && eps_g > 0.0, "mixing_permittivity", "eps_gas", eps_g, "> 0");
  require(std::isfinite(eps_p) && eps_p >= eps_g, "mixing_permittivity", "eps_particle", eps_p, ">= eps_gas");
  return mix(rule, phi, eps_p, eps_g);
}

namespace {
double mix(MixingRule rule, double phi, double eps_p, double eps_g) {
  switch (rule) {
    case MixingRule::kMaxwellGarnett: {
      const double b = (eps_p - eps_g) / (eps_p + 2.0 * eps_g);
      return eps_g * (1.0 + 2.0 * phi * b) / (1.0 - phi * b);
    }
    case MixingRule::kLooyenga: {
      const double c = phi * std::cbrt(eps_p) + (1.0 - phi) * std::cbrt(eps_g);
      return c * c * c;
    }
    case MixingRule::kParallel:
      return phi * eps_p + (1.0 - phi) * eps_g;
  }
  return eps_g;
}
}  // namespace

std::array<double, 2> square_to_disc(double a, double b) {
  a = std::clamp(a, -1.0, 1.0);
  b = std::clamp(b, -1.0, 1.0);
  if (a == 0.0 && b == 0.0) return {0.0, 0.0};
  double r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = kPi / 4.0 * (b / a);
  } else {
    r = b;
    phi = kPi / 2.0 - kPi / 4.0 * (a / b);
  }
  return {r * std::cos(phi), r * std::sin(phi)};
}

std::array<double, 2> disc_to_square(double x, double y) {
  double r = std::hypot(x, y);
  if (r == 0.0) return {0.0, 0.0};
  if (r > 1.0) {
    x /= r;
    y /= r;
    r = 1.0;
  }
  if (std::abs(x) >= std::abs(y)) {
    const double a = std::copysign(r, x);
    return {a, a * std::atan(y / x) * 4.0 / kPi};
  }
  const double b = std::copysign(r, y);
  return {b * std::atan(x / y) * 4.0 / kPi, b};
}

int BedGeometry::thin_axis() const {
  for (int a = 0; a < 2; ++a) {
    const double ext = grid.hi_m[a] - grid.lo_m[a], other = grid.hi_m[1 - a] - grid.lo_m[1 - a];
    if (grid.cells[a] <= 2 && grid.cells[1 - a] > 2) return a;
    if (periodic[a] && ext < 0.25 * other) return a;
  }
  return -1;
}

BedGeometry BedGeometry::from_header(const io::SimulationHeader& header) {
  BedGeometry b;
  b.grid = header.grid;
  toml::table t;
  try {
    t = toml::parse(header.scene_text);
  } catch (const toml::parse_error& e) {
    throw DataError("simulation scene: not valid TOML: " + std::string(e.description()));
  }
  auto number = [&](const char* table, const char* key, double& out) {
    const auto node = t[table][key];
    if (!node) return;
    if (auto v = node.value<double>()) {
      out = *v;
      return;
    }
    throw DataError(std::string("simulation scene: [") + table + "] " + key + " is not a number");
  };
  number("domain", "cylinder_diameter_m", b.cylinder_diameter_m);
  number("particles", "packed_height_m", b.packed_height_m);
  if (const auto* arr = t["domain"]["periodic"].as_array()) {
    if (arr->size() != 3) throw DataError("simulation scene: [domain] periodic must have 3 entries");
    for (int a = 0; a < 3; ++a) {
      auto v = (*arr)[a].value<bool>();
      if (!v) throw DataError("simulation scene: [domain] periodic entries must be true/false");
      b.periodic[a] = *v;
    }
  }
  return b;
}

std::array<double, 2> CrossSectionMap::to_bed(double x_s, double y_s) const {
  switch (map) {
    case BedMap::kSimilarity:
      return {centre_x_m + x_s / scale, centre_y_m + y_s / scale};
    case BedMap::kConcentric: {
      const auto uv = disc_to_square(x_s / pipe_radius_m, y_s / pipe_radius_m);
      return {centre_x_m + uv[0] * half_x_m, centre_y_m + uv[1] * half_y_m};
    }
    case BedMap::kExtrude: {
      std::array<double, 2> p{centre_x_m, centre_y_m};
      const double half = profile_axis == 0 ? half_x_m : half_y_m;
      p[profile_axis] += std::clamp(x_s / pipe_radius_m, -1.0, 1.0) * half;
      return p;
    }
    case BedMap::kAuto:
      break;
  }
  throw OptionError("CrossSectionMap: unresolved map");
}

std::string CrossSectionMap::describe() const { return to_string(map) + " s=" + num_text(scale); }

CrossSectionMap make_cross_section_map(const BedGeometry& bed, double pipe_radius_m, BedMap map, bool extrude) {
  const auto& g = bed.grid;
  require(pipe_radius_m > 0, "make_cross_section_map", "pipe_radius_m", pipe_radius_m, "> 0");
  CrossSectionMap m;
  m.pipe_radius_m = pipe_radius_m;
  m.centre_x_m = 0.5 * (g.lo_m[0] + g.hi_m[0]);
  m.centre_y_m = 0.5 * (g.lo_m[1] + g.hi_m[1]);
  m.half_x_m = 0.5 * (g.hi_m[0] - g.lo_m[0]);
  m.half_y_m = 0.5 * (g.hi_m[1] - g.lo_m[1]);
  const int thin = bed.thin_axis();
  const bool cylinder = bed.cylinder_diameter_m > 0;
  if (thin >= 0 && !extrude)
    throw OptionError("from-simulation: the bed is a pseudo-2D slab (axis " + std::string(thin == 0 ? "x" : "y") +
                      ": " + std::to_string(g.cells[thin]) + " cells, " + num_text(g.hi_m[thin] - g.lo_m[thin]) +
                      " m" + (bed.periodic[thin] ? ", periodic" : "") +
                      ") with no cross-section to map onto the sensor; compare its PDFs directly, or pass "
                      "--extrude for an extruded profile (a visual aid only)");
  if (map == BedMap::kExtrude && !extrude)
    throw OptionError("from-simulation: map = extrude needs --extrude (an extruded profile is a visual aid only)");
  if (thin >= 0 && map != BedMap::kAuto && map != BedMap::kExtrude)
    throw OptionError("from-simulation: map = " + to_string(map) + " does not apply to a pseudo-2D slab; use --extrude");
  BedMap resolved = map;
  if (thin >= 0 || map == BedMap::kExtrude)
    resolved = BedMap::kExtrude;
  else if (map == BedMap::kAuto)
    resolved = cylinder ? BedMap::kSimilarity : BedMap::kConcentric;
  if (resolved == BedMap::kConcentric && cylinder)
    throw OptionError("from-simulation: map = concentric needs a box bed; this bed is a cylinder of diameter " +
                      num_text(bed.cylinder_diameter_m) + " m (use similarity)");
  m.map = resolved;
  switch (resolved) {
    case BedMap::kSimilarity:
      // A box bed with the similarity map keeps only its inscribed disc.
      m.radius_m = cylinder ? 0.5 * bed.cylinder_diameter_m : std::min(m.half_x_m, m.half_y_m);
      m.scale = pipe_radius_m / m.radius_m;
      break;
    case BedMap::kConcentric:
      m.scale = pipe_radius_m / std::sqrt(m.half_x_m * m.half_y_m);
      break;
    case BedMap::kExtrude:
      m.profile_axis = thin >= 0 ? 1 - thin : (g.hi_m[0] - g.lo_m[0] >= g.hi_m[1] - g.lo_m[1] ? 0 : 1);
      m.scale = pipe_radius_m / (m.profile_axis == 0 ? m.half_x_m : m.half_y_m);
      break;
    case BedMap::kAuto:
      break;
  }
  return m;
}

void FromSimulationOptions::validate() const {
  const char* w = "FromSimulationOptions";
  require(std::isfinite(rig_packed_height_m) && rig_packed_height_m > 0, w, "rig_packed_height_m",
          rig_packed_height_m, "> 0");
  require(std::isfinite(bed_packed_height_m) && bed_packed_height_m >= 0, w, "bed_packed_height_m",
          bed_packed_height_m, ">= 0 (0 = from the scene)");
  require(slices >= 1 && slices <= 64, w, "slices", slices, "1..64");
  require(std::isfinite(noise_fraction) && noise_fraction >= 0 && noise_fraction < 1, w, "noise_fraction",
          noise_fraction, "0 <= noise < 1");
  require(std::isfinite(drift_fraction) && std::abs(drift_fraction) < 1, w, "drift_fraction", drift_fraction,
          "|drift| < 1");
  require(std::isfinite(jump_fraction) && std::abs(jump_fraction) < 1, w, "jump_fraction", jump_fraction,
          "|jump| < 1");
  require(std::isfinite(jump_time_s) && jump_time_s >= 0, w, "jump_time_s", jump_time_s, ">= 0");
  require(std::isfinite(packed_start_s) && packed_start_s > 0 && packed_start_s <= 600, w, "packed_start_s",
          packed_start_s, "0 < t <= 600 s (the drift check needs packed frames)");
  require(std::isfinite(packed_end_s) && packed_end_s > 0 && packed_end_s <= 600, w, "packed_end_s", packed_end_s,
          "0 < t <= 600 s (the drift check needs packed frames)");
  require(std::isfinite(calibration_s) && calibration_s > 0 && calibration_s <= 600, w, "calibration_s",
          calibration_s, "0 < t <= 600 s");
  require(first_frame >= 0, w, "first_frame", first_frame, ">= 0");
  require(frames >= 0, w, "frames", frames, ">= 0 (0 = all)");
  require(truth_subsamples >= 1 && truth_subsamples <= 64, w, "truth_subsamples", truth_subsamples, "1..64");
  require(batch_frames >= 1 && batch_frames <= 4096, w, "batch_frames", batch_frames, "1..4096");
  require(linear_check_every >= 1, w, "linear_check_every", linear_check_every, ">= 1");
  mesh.validate();
  if (forward == ForwardModel::kLinear && !sensitivity) sensitivity_mesh.validate();
}

std::string LinearForwardError::describe() const {
  return std::to_string(frames) + " frames, dCn rms " + num_text(cn_rms) + " max " + num_text(cn_max) +
         ", relative rms " + num_text(relative_rms) + ", LBP porosity rms " + num_text(porosity_rms) +
         " plane-mean max " + num_text(porosity_mean_max);
}

FromSimulationResult synthesize_from_simulation(const io::SimulationFile& sim, const FrameReader& read_frames,
                                                const std::string& source, const geometry::Sensor& sensor,
                                                const FromSimulationOptions& opt) {
  opt.validate();
  const auto t_start = std::chrono::steady_clock::now();
  const auto& h = sim.header;
  const auto& g = h.grid;
  const long n_sim = sim.frame_count();
  if (n_sim == 0) throw DataError("from-simulation: simulation " + source + " has no porosity frames");
  if (opt.first_frame >= n_sim)
    throw OptionError("from-simulation: first_frame = " + std::to_string(opt.first_frame) + " but the simulation has " +
                      std::to_string(n_sim) + " frames");
  const long f0 = opt.first_frame;
  const long nf = opt.frames > 0 ? std::min(opt.frames, n_sim - f0) : n_sim - f0;
  require(h.frame_interval_s > 0, "from-simulation", "frame_interval_s", h.frame_interval_s, "> 0");
  const double rate = 1.0 / h.frame_interval_s;

  // 1. Cross-section map.
  const BedGeometry bed = BedGeometry::from_header(h);
  const double radius = sensor.pipe_inner_radius_m;
  const CrossSectionMap map = make_cross_section_map(bed, radius, opt.map, opt.extrude);

  // 2. Heights: plane slab -> cell layers.
  std::vector<std::string> plane_names = opt.planes;
  if (plane_names.empty()) {
    for (std::size_t p = 0; p < std::min<std::size_t>(2, sensor.planes.size()); ++p)
      plane_names.push_back(sensor.planes[p].name);
  }
  if (plane_names.empty()) throw OptionError("from-simulation: sensor " + sensor.name + " has no planes");
  double height_factor = 1.0 / map.scale;
  std::string height_text = "scale 1/s";
  if (opt.height_map == HeightMap::kRelative) {
    const double h0 = opt.bed_packed_height_m > 0 ? opt.bed_packed_height_m : bed.packed_height_m;
    if (!(h0 > 0))
      throw OptionError("from-simulation: the scene gives no [particles] packed_height_m for the relative height "
                        "map: set the bed packed height (--bed-packed-height) or use --height-map scale");
    height_factor = h0 / opt.rig_packed_height_m;
    height_text = "relative H0 " + num_text(h0) + " m / " + num_text(opt.rig_packed_height_m) + " m";
  }
  FromSimulationSummary summary;
  summary.map = map.describe();
  summary.scale = map.scale;
  summary.planes = plane_names;
  const double elen = sensor.electrode_length_m;
  const double z_lo = g.lo_m[2], z_hi = g.hi_m[2];
  std::vector<long> layers;  // distinct layers, sorted
  for (const auto& name : plane_names) {
    auto it = std::find_if(sensor.planes.begin(), sensor.planes.end(), [&](const auto& p) { return p.name == name; });
    if (it == sensor.planes.end()) throw OptionError("from-simulation: sensor " + sensor.name + " has no plane '" + name + "'");
    const double zp = it->z_m;
    const double b_lo = z_lo + (zp - 0.5 * elen) * height_factor, b_hi = z_lo + (zp + 0.5 * elen) * height_factor;
    if (b_lo < z_lo - 1e-12 || b_hi > z_hi + 1e-12)
      throw OptionError("from-simulation: plane " + name + " at z = " + num_text(zp) + " m (electrodes " +
                        num_text(elen) + " m) maps to bed heights [" + num_text(b_lo) + ", " + num_text(b_hi) +
                        "] m, outside the simulated bed [" + num_text(z_lo) + ", " + num_text(z_hi) +
                        "] m (height map " + height_text + "); choose other --planes or height options");
    summary.bed_heights_m.push_back(z_lo + zp * height_factor);
    std::vector<long> sl;
    for (int q = 0; q < opt.slices; ++q) {
      const double zeta = zp + elen * ((q + 0.5) / opt.slices - 0.5);
      sl.push_back(axis_index(g, 2, z_lo + zeta * height_factor));
    }
    for (long iz : sl) layers.push_back(iz);
    summary.slice_layers.push_back(sl);
  }
  std::sort(layers.begin(), layers.end());
  layers.erase(std::unique(layers.begin(), layers.end()), layers.end());
  auto layer_slot = [&](long iz) {
    return static_cast<long>(std::lower_bound(layers.begin(), layers.end(), iz) - layers.begin());
  };
  const long nl = static_cast<long>(layers.size());

  // 3. Permittivities.
  const double eps_p = sensor.particle_permittivity;
  const double alpha = sensor.packing_fraction;
  const double eps_g = calibration::gas_permittivity(kReferenceGasPermittivity, h.pressure_pa, h.temperature_k);
  const double eps_g1 = calibration::gas_permittivity(kReferenceGasPermittivity, kCalibrationPressurePa);
  require(alpha > 0 && alpha <= kMaxSolidsFraction, "from-simulation", "sensor packing_fraction", alpha,
          "0 < alpha <= 0.74");
  const double eps_packed = mixing_permittivity(opt.rule, alpha, eps_p, eps_g);
  summary.eps_gas = eps_g;
  summary.eps_packed = eps_packed;
  auto eps_of_gas_fraction = [&](double gf) {
    const double phi = std::clamp(1.0 - gf, 0.0, kMaxSolidsFraction);
    return mix(opt.rule, phi, eps_p, eps_g);
  };

  // 4. Solver, and the bed columns under every interior mesh cell.
  forward::ForwardSolver solver(sensor, opt.mesh);
  const auto& mesh = solver.mesh();
  const long ni = mesh.interior_cell_count();
  const int nt = mesh.angular_count();
  const double bed_cell = std::min(g.cell_size_m(0), g.cell_size_m(1)) * map.scale;  // in sensor metres
  std::vector<Weights> cell_w(ni);
  for (long c = 0; c < ni; ++c) {
    const int i = static_cast<int>(c / nt), j = static_cast<int>(c % nt);
    const double ra = mesh.radii()[i], rb = mesh.radii()[i + 1];
    const double t0 = mesh.angles()[j];
    double dt = mesh.angles()[(j + 1) % nt] - t0;
    if (dt <= 0) dt += 2.0 * kPi;
    const double size = std::max(rb - ra, rb * dt);
    const int q = std::clamp(static_cast<int>(std::ceil(2.0 * size / bed_cell)), 2, 16);
    for (int u = 0; u < q; ++u) {
      const double r = ra + (u + 0.5) * (rb - ra) / q;
      for (int v = 0; v < q; ++v) {
        const double t = t0 + (v + 0.5) * dt / q;
        add_point(cell_w[c], map, g, r * std::cos(t), r * std::sin(t), r);
      }
    }
  }
  const Eigen::VectorXd base_run = base_cells(solver, eps_g, eps_g);

  const int npair = sensor.pair_count();
  const std::size_t np = plane_names.size();
  std::vector<Eigen::MatrixXd> c_sim(np, Eigen::MatrixXd::Zero(npair, nf));  // analysis frames, clean
  // 7. Truth on the pixel grid (analysis frames).
  const geometry::PixelGrid grid(sensor);
  const int n = grid.n();
  const int qs = opt.truth_subsamples;
  const double hp = grid.pixel_size();
  std::vector<Weights> pix_w(grid.pixel_count());
  for (int pix : grid.masked_pixels()) {
    const double cx = grid.centre_x(pix), cy = grid.centre_y(pix);
    for (int u = 0; u < qs; ++u)
      for (int v = 0; v < qs; ++v) {
        const double x = cx + ((u + 0.5) / qs - 0.5) * hp, y = cy + ((v + 0.5) / qs - 0.5) * hp;
        if (x * x + y * y < radius * radius) add_point(pix_w[pix], map, g, x, y, 1.0);
      }
  }
  FromSimulationResult out;
  data::Tomogram& tr = out.truth;
  tr.sensor_name = sensor.name;
  tr.sensor_sha256 = sensor.source_sha256;
  tr.sensor = sensor;
  tr.grid_size = n;
  tr.mask.assign(grid.pixel_count(), 0);
  for (int pix : grid.masked_pixels()) tr.mask[pix] = 1;
  tr.frame_rate_hz = rate;
  tr.method = "truth";
  tr.parameters_json = "{\"map\":\"" + to_string(map.map) + "\",\"scale\":" + num_text(map.scale) + ",\"rule\":\"" +
                       to_string(opt.rule) + "\",\"slices\":" + std::to_string(opt.slices) +
                       ",\"truth_subsamples\":" + std::to_string(qs) + "}";
  tr.model = to_string(opt.rule);
  tr.packing_fraction = alpha;
  tr.recording_source = source;
  tr.pressure_pa = h.pressure_pa;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t p = 0; p < np; ++p) {
    data::PlaneTomogram pt;
    pt.name = plane_names[p];
    pt.porosity = Eigen::MatrixXf::Constant(grid.pixel_count(), nf, nan);
    pt.permittivity = Eigen::MatrixXf::Constant(grid.pixel_count(), nf, nan);
    pt.frame_flags.assign(nf, 0);
    tr.planes.push_back(std::move(pt));
  }
  const auto t_fd = std::chrono::steady_clock::now();
  long fd_solves = 0, fd_reused = 0;
  // Uniform beds: packed and empty at the run's conditions; empty and packed at calibration conditions.
  const bool linear = opt.forward == ForwardModel::kLinear;
  const double eps_full1 = mixing_permittivity(opt.rule, alpha, eps_p, eps_g1);
  std::vector<Eigen::VectorXd> ref_media{base_cells(solver, eps_packed, eps_g), base_cells(solver, eps_g1, eps_g1),
                                         base_cells(solver, eps_full1, eps_g1)};
  if (linear) ref_media.push_back(base_run);
  const auto refs = solver.solve_batch(ref_media, false);
  fd_solves += static_cast<long>(refs.size());
  const Eigen::VectorXd c_packed = refs[0].pair_capacitance, c_low = refs[1].pair_capacitance,
                        c_high = refs[2].pair_capacitance;
  const Eigen::VectorXd dc = c_high - c_low;

  // Linear model: S on the masked pixels, its LBP operator, the run's references.
  std::shared_ptr<const data::SensitivityMatrix> sens = opt.sensitivity;
  Eigen::MatrixXd s_masked;  // M x N
  Eigen::VectorXd lbp_d;     // S^T 1
  Eigen::VectorXd c_low_run, dc_run;
  std::vector<Eigen::MatrixXd> k_eps(np);  // per plane: masked pixels x batch, normalised permittivity
  const auto& masked = grid.masked_pixels();
  const long nmask = static_cast<long>(masked.size());
  LinearForwardError lerr;
  double sum_cn2 = 0.0, sum_rel2 = 0.0, sum_por2 = 0.0;
  long n_cn = 0, n_rel = 0, n_por = 0;
  std::string sens_text;
  if (linear) {
    if (!sens) {
      sensitivity::SensitivityOptions so;
      so.mesh = opt.sensitivity_mesh;
      sens = std::make_shared<const data::SensitivityMatrix>(sensitivity::build_sensitivity(sensor, so));
      sens_text = "built on a " + num_text(opt.sensitivity_mesh.spacing_m * 1e3) + " mm mesh";
    } else {
      sens_text = "given, " + num_text(sens->resolution.spacing_m * 1e3) + " mm mesh";
    }
    if (!sens->sensor.source_sha256.empty() && !sensor.source_sha256.empty() &&
        sens->sensor.source_sha256 != sensor.source_sha256)
      throw OptionError("from-simulation: the sensitivity matrix was made for sensor file sha256 " +
                        sens->sensor.source_sha256 + ", not for " + sensor.name + " (sha256 " +
                        sensor.source_sha256 + ")");
    if (sens->normalised.rows() != npair || sens->normalised.cols() != grid.pixel_count())
      throw OptionError("from-simulation: the sensitivity matrix is " + std::to_string(sens->normalised.rows()) +
                        " x " + std::to_string(sens->normalised.cols()) + ", expected " + std::to_string(npair) +
                        " pairs x " + std::to_string(grid.pixel_count()) + " pixels of sensor " + sensor.name);
    s_masked.resize(npair, nmask);
    for (long k = 0; k < nmask; ++k) s_masked.col(k) = sens->normalised.col(masked[k]);
    lbp_d = s_masked.colwise().sum().transpose();
    if (!(lbp_d.minCoeff() > 0))
      throw DataError("from-simulation: the sensitivity matrix has a masked pixel with column sum <= 0 (LBP undefined)");
    c_low_run = refs[3].pair_capacitance;
    dc_run = c_packed - c_low_run;
  }
  const double keps_den = eps_packed - eps_g;

  for (long b0 = 0; b0 < nf; b0 += opt.batch_frames) {
    const long nb = std::min(opt.batch_frames, nf - b0);
    const Eigen::MatrixXd gas = read_frames(f0 + b0, f0 + b0 + nb);
    if (gas.rows() != g.cell_count() || gas.cols() != nb)
      throw DataError("from-simulation: frames " + std::to_string(f0 + b0) + ".." + std::to_string(f0 + b0 + nb) +
                      " of " + source + " have " + std::to_string(gas.rows()) + " x " + std::to_string(gas.cols()) +
                      " values, expected " + std::to_string(g.cell_count()) + " x " + std::to_string(nb));
    // Frames solved with FD: all (fd), or the check frames (linear).
    std::vector<long> fd_frames;
    for (long f = 0; f < nb; ++f)
      if (!linear || (b0 + f) % opt.linear_check_every == 0) fd_frames.push_back(f);
    const long nfd = static_cast<long>(fd_frames.size());
    std::vector<Eigen::VectorXd> media(static_cast<std::size_t>(nfd * nl));
#pragma omp parallel for schedule(static)
    for (long k = 0; k < nfd * nl; ++k) {
      const long f = fd_frames[k / nl], l = k % nl;
      const long iz = layers[l];
      Eigen::VectorXd e = base_run;
      const long layer_cells = g.cells[0] * g.cells[1], layer0 = iz * layer_cells;
      Eigen::VectorXd layer_eps(layer_cells);
      for (long k2 = 0; k2 < layer_cells; ++k2) layer_eps[k2] = eps_of_gas_fraction(gas(layer0 + k2, f));
      for (long c = 0; c < ni; ++c)
        e[c] = layer_mean(cell_w[c], g, iz, [&](long cell) { return layer_eps[cell - layer0]; }, eps_g);
      media[k] = std::move(e);
    }
    // Identical fields (an undisturbed layer) are solved once: same input, same bits out.
    std::vector<long> unique_of(media.size());
    std::vector<Eigen::VectorXd> unique_media;
    {
      std::unordered_multimap<std::size_t, long> seen;
      for (std::size_t k = 0; k < media.size(); ++k) {
        const std::string_view bytes(reinterpret_cast<const char*>(media[k].data()),
                                     static_cast<std::size_t>(media[k].size()) * sizeof(double));
        const std::size_t hk = std::hash<std::string_view>{}(bytes);
        long found = -1;
        auto [it, stop] = seen.equal_range(hk);
        for (; it != stop; ++it)
          if (unique_media[it->second] == media[k]) {
            found = it->second;
            break;
          }
        if (found < 0) {
          found = static_cast<long>(unique_media.size());
          seen.emplace(hk, found);
          unique_media.push_back(std::move(media[k]));
        } else {
          ++fd_reused;
        }
        unique_of[k] = found;
      }
    }
    const auto sols = solver.solve_batch(unique_media, false);
    fd_solves += static_cast<long>(sols.size());
    std::vector<std::vector<Eigen::VectorXd>> c_fd(np, std::vector<Eigen::VectorXd>(nb));
    for (long j = 0; j < nfd; ++j)
      for (std::size_t p = 0; p < np; ++p) {
        Eigen::VectorXd acc = Eigen::VectorXd::Zero(npair);
        for (long iz : summary.slice_layers[p]) acc += sols[unique_of[j * nl + layer_slot(iz)]].pair_capacitance;
        c_fd[p][fd_frames[j]] = acc / static_cast<double>(opt.slices);
        if (!linear) c_sim[p].col(b0 + fd_frames[j]) = c_fd[p][fd_frames[j]];
      }
    for (std::size_t p = 0; p < np; ++p) {
      auto& pt = tr.planes[p];
      const auto& sl = summary.slice_layers[p];
      if (linear) k_eps[p].resize(nmask, nb);
#pragma omp parallel for schedule(static)
      for (long f = 0; f < nb; ++f) {
        const auto col = gas.col(f);
        for (long k = 0; k < nmask; ++k) {
          const int pix = masked[k];
          double s = 0.0, se = 0.0;
          for (long iz : sl) {
            s += layer_mean(pix_w[pix], g, iz, [&](long cell) { return col[cell]; }, 1.0);
            if (linear)
              se += layer_mean(pix_w[pix], g, iz, [&](long cell) { return eps_of_gas_fraction(col[cell]); }, eps_g);
          }
          const double por = s / static_cast<double>(sl.size());
          pt.porosity(pix, b0 + f) = static_cast<float>(por);
          pt.permittivity(pix, b0 + f) = static_cast<float>((1.0 - por) / alpha);
          if (linear) k_eps[p](k, f) = (se / static_cast<double>(sl.size()) - eps_g) / keps_den;
        }
      }
      if (!linear) continue;
      // C = C_L + (C_H - C_L) .* (S K), and its error on the check frames.
      const Eigen::MatrixXd cn_lin = s_masked * k_eps[p];
      for (long f = 0; f < nb; ++f)
        c_sim[p].col(b0 + f) = c_low_run + dc_run.cwiseProduct(cn_lin.col(f));
      for (long f : fd_frames) {
        const Eigen::VectorXd cl = c_sim[p].col(b0 + f);
        const Eigen::VectorXd& cf = c_fd[p][f];
        const Eigen::VectorXd dcn = (cl - cf).cwiseQuotient(dc_run);
        sum_cn2 += dcn.squaredNorm();
        n_cn += npair;
        lerr.cn_max = std::max(lerr.cn_max, dcn.cwiseAbs().maxCoeff());
        const double rel = (cl - cf).norm() / cf.norm();
        sum_rel2 += rel * rel;
        ++n_rel;
        // LBP porosity difference: -alpha D^-1 S^T dCn.
        const Eigen::VectorXd dpor = -alpha * (s_masked.transpose() * dcn).cwiseQuotient(lbp_d);
        sum_por2 += dpor.squaredNorm();
        n_por += nmask;
        lerr.porosity_mean_max = std::max(lerr.porosity_mean_max, std::abs(dpor.mean()));
      }
    }
  }
  if (linear) {
    lerr.frames = n_rel / static_cast<long>(np);
    lerr.cn_rms = n_cn > 0 ? std::sqrt(sum_cn2 / n_cn) : 0.0;
    lerr.relative_rms = n_rel > 0 ? std::sqrt(sum_rel2 / n_rel) : 0.0;
    lerr.porosity_rms = n_por > 0 ? std::sqrt(sum_por2 / n_por) : 0.0;
  }
  summary.seconds_fd = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_fd).count();

  // 5-6. Recordings.
  const long n_start = std::max(1L, std::lround(opt.packed_start_s * rate));
  const long n_end = std::max(1L, std::lround(opt.packed_end_s * rate));
  const long n_run = n_start + nf + n_end;
  const long n_cal = std::max(1L, std::lround(opt.calibration_s * rate));
  std::ostringstream prov;
  prov << "libect " << kVersion << " sim::synthesize_from_simulation: simulation " << source << " (model "
       << io::to_string(h.model) << ", scene_hash " << h.scene_hash << ", frames " << f0 << ".." << f0 + nf - 1
       << "), map " << map.describe() << ", heights " << height_text << ", rule " << to_string(opt.rule)
       << " (eps_p " << num_text(eps_p) << ", eps_g " << num_text(eps_g) << "), slices " << opt.slices
       << ", FD mesh " << num_text(opt.mesh.spacing_m * 1e3) << " mm, forward " << to_string(opt.forward);
  if (linear)
    prov << " (C = C_L + (C_H - C_L) S K, S " << sens_text << "; against FD on every " << opt.linear_check_every
         << "th frame: " << lerr.describe() << ")";
  prov << ", noise " << num_text(opt.noise_fraction)
       << ", drift " << num_text(opt.drift_fraction) << ", jump " << num_text(opt.jump_fraction) << ", packed "
       << to_string(opt.packed) << ", seed " << opt.seed
       << "; geometric scaling only, not dynamic similarity";
  summary.provenance = prov.str();
  auto make_recording = [&](long frames) {
    data::Recording rec;
    rec.sensor_name = sensor.name;
    rec.sensor_sha256 = sensor.source_sha256;
    rec.electrode_count = sensor.electrode_count;
    rec.frame_rate_hz = rate;
    rec.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) / rate);
    rec.conditions.gas = "nitrogen";
    rec.conditions.particles = sensor.particle_name;
    rec.provenance = summary.provenance;
    for (const auto& name : plane_names) rec.planes.push_back({name, Eigen::MatrixXd::Zero(npair, frames)});
    return rec;
  };
  out.run = make_recording(n_run);
  // The analysis frames carry the simulation's frame times (the packed segments come before and
  // after, possibly at negative times), so that `ect compare` finds the simulation window in them.
  // The simulation's times are copied, not recomputed, so that a window [t_first, t_last + dt)
  // holds exactly the analysis frames.
  if (sim.frame_time_s.size() >= f0 + nf) {
    const double dt = h.frame_interval_s, t_first = sim.frame_time_s[f0], t_last = sim.frame_time_s[f0 + nf - 1];
    for (long k = 0; k < n_start; ++k) out.run.time_s[k] = t_first - static_cast<double>(n_start - k) * dt;
    out.run.time_s.segment(n_start, nf) = sim.frame_time_s.segment(f0, nf);
    for (long k = 0; k < n_end; ++k) out.run.time_s[n_start + nf + k] = t_last + static_cast<double>(k + 1) * dt;
  }
  out.run.conditions.pressure_pa = h.pressure_pa;
  out.run.conditions.temperature_k = h.temperature_k;
  out.run.conditions.superficial_velocity_m_s = h.superficial_velocity_m_s;
  out.run.description = "synthetic recording from a " + io::to_string(h.model) + " simulation: packed bed (" +
                        to_string(opt.packed) + "), " + std::to_string(nf) + " simulation frames, packed bed; " + (linear ? std::string("linear-model") : std::string("FD")) + " capacitances";
  out.run.segments = {{data::kSegmentPackedStart, 0, n_start},
                      {data::kSegmentAnalysis, n_start, n_start + nf},
                      {data::kSegmentPackedEnd, n_start + nf, n_run}};
  const double duration = n_run / rate;
  for (std::size_t p = 0; p < np; ++p) {
    Eigen::MatrixXd c(npair, n_run);
    const Eigen::VectorXd first = opt.packed == PackedSource::kSimulation ? Eigen::VectorXd(c_sim[p].col(0)) : c_packed;
    const Eigen::VectorXd last = opt.packed == PackedSource::kSimulation ? Eigen::VectorXd(c_sim[p].col(nf - 1)) : c_packed;
    for (long f = 0; f < n_start; ++f) c.col(f) = first;
    c.middleCols(n_start, nf) = c_sim[p];
    for (long f = n_start + nf; f < n_run; ++f) c.col(f) = last;
    for (long f = 0; f < n_run; ++f) {
      const double t = f / rate;
      double k = opt.drift_fraction * (t / duration);
      if (opt.jump_fraction != 0.0 && t >= opt.jump_time_s) k += opt.jump_fraction;
      if (k != 0.0) c.col(f) += k * dc;
    }
    out.run.planes[p].capacitance = add_noise(c, c_low, c_high, opt.noise_fraction, opt.seed + p);
  }
  for (auto* rec : {&out.empty, &out.full}) {
    const bool is_full = rec == &out.full;
    *rec = make_recording(n_cal);
    rec->conditions.pressure_pa = kCalibrationPressurePa;
    rec->description = is_full ? "synthetic packed-bed calibration at 1 bar (uniform phi = alpha, " + to_string(opt.rule) + ")"
                               : "synthetic empty-vessel calibration at 1 bar";
    for (std::size_t p = 0; p < np; ++p) {
      const Eigen::MatrixXd c = (is_full ? c_high : c_low).replicate(1, n_cal);
      rec->planes[p].capacitance = add_noise(c, c_low, c_high, opt.noise_fraction, opt.seed + (is_full ? 2000 : 1000) + p);
    }
  }

  tr.time_s = out.run.time_s.segment(n_start, nf);
  tr.provenance = summary.provenance + "; truth: mapped gas fraction, mean over the slices, area average per pixel";
  summary.frames = nf;
  summary.forward = to_string(opt.forward);
  summary.fd_solves = fd_solves;
  summary.fd_reused = fd_reused;
  summary.linear_error = lerr;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out.summary = summary;
  return out;
}

FromSimulationResult synthesize_from_simulation(const io::SimulationFile& sim, const std::string& source,
                                                const geometry::Sensor& sensor, const FromSimulationOptions& opt) {
  if (sim.porosity.cols() != sim.frame_count() || (sim.frame_count() > 0 && sim.porosity.rows() != sim.header.grid.cell_count()))
    throw DataError("from-simulation: simulation " + source + " holds " + std::to_string(sim.porosity.rows()) + " x " +
                    std::to_string(sim.porosity.cols()) + " porosity values for " +
                    std::to_string(sim.header.grid.cell_count()) + " cells x " + std::to_string(sim.frame_count()) +
                    " frames");
  return synthesize_from_simulation(
      sim, [&](long b, long e) -> Eigen::MatrixXd { return sim.porosity.middleCols(b, e - b); }, source, sensor, opt);
}

FromSimulationResult synthesize_from_simulation_file(const std::string& path, const geometry::Sensor& sensor,
                                                     const FromSimulationOptions& opt) {
  const io::SimulationFile header = io::read_simulation_header(path);
  return synthesize_from_simulation(
      header, [&](long b, long e) { return io::read_porosity_frames(path, b, e); }, file_source(path), sensor, opt);
}

}  // namespace ect::sim
