#include "ect/sim/import/particle_dump.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/core/hash.hpp"
#include "ect/sim/dpm/mapping.hpp"
#include "ect/version.hpp"
#include "parse_number.hpp"

namespace ect::sim::import {
namespace {

std::string num_text(double v) {
  std::ostringstream o;
  o.precision(8);
  o << v;
  return o.str();
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

using detail::parse_double;
using detail::parse_long;

// Line reader that names the file and line in its errors.
class DumpReader {
 public:
  explicit DumpReader(const std::string& path) : path_(path), in_(path) {
    if (!in_) throw DataError("particle dump " + path + ": cannot open the file");
  }
  // Next line; false at the end of the file.
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_;
    return true;
  }
  // Next line, which must exist.
  std::string expect_line(const std::string& what) {
    std::string l;
    if (!next(l)) fail(what, "end of file");
    return l;
  }
  [[noreturn]] void fail(const std::string& expected, const std::string& found) const {
    throw DataError("particle dump " + path_ + ", line " + std::to_string(line_) + ": expected " + expected +
                    ", found '" + (found.size() > 80 ? found.substr(0, 80) + "..." : found) + "'");
  }
  long line() const { return line_; }

 private:
  std::string path_;
  std::ifstream in_;
  long line_ = 0;
};

}  // namespace

bool looks_like_particle_dump(const std::string& path) {
  std::ifstream in(path);
  std::string l;
  for (int k = 0; k < 20 && std::getline(in, l); ++k) {
    const std::string t = trim(l);
    if (t.empty()) continue;
    return t.rfind("ITEM: TIMESTEP", 0) == 0 || t.rfind("ITEM: TIME", 0) == 0 || t.rfind("ITEM: UNITS", 0) == 0;
  }
  return false;
}

std::vector<ParticleSnapshot> read_particle_dump(const std::string& path, double length_scale) {
  require(std::isfinite(length_scale) && length_scale > 0, "read_particle_dump", "length_scale", length_scale, "> 0");
  DumpReader r(path);
  std::vector<ParticleSnapshot> out;
  std::string line;
  while (r.next(line)) {
    std::string t = trim(line);
    if (t.empty()) continue;
    // Optional headers of `dump_modify units/time yes`.
    if (t == "ITEM: UNITS" || t == "ITEM: TIME") {
      r.expect_line("the value of " + t);
      continue;
    }
    if (t != "ITEM: TIMESTEP") r.fail("'ITEM: TIMESTEP' (start of a snapshot)", t);
    ParticleSnapshot s;
    const std::string ts = trim(r.expect_line("the timestep (an integer)"));
    if (!parse_long(ts, s.timestep)) r.fail("the timestep (an integer)", ts);
    t = trim(r.expect_line("'ITEM: NUMBER OF ATOMS'"));
    if (t != "ITEM: NUMBER OF ATOMS") r.fail("'ITEM: NUMBER OF ATOMS'", t);
    long n = 0;
    const std::string ns = trim(r.expect_line("the number of atoms"));
    if (!parse_long(ns, n) || n < 0) r.fail("the number of atoms (an integer >= 0)", ns);
    t = trim(r.expect_line("'ITEM: BOX BOUNDS ...'"));
    if (t.rfind("ITEM: BOX BOUNDS", 0) != 0) r.fail("'ITEM: BOX BOUNDS <x> <y> <z>'", t);
    const auto flags = split(t.substr(16));
    for (const auto& f : flags)
      if (f == "xy" || f == "xz" || f == "yz")
        r.fail("an orthogonal box (triclinic boxes are not supported)", t);
    for (int a = 0; a < 3; ++a) s.periodic[a] = a < static_cast<int>(flags.size()) && flags[a] == "pp";
    for (int a = 0; a < 3; ++a) {
      const std::string b = r.expect_line("box bounds 'lo hi' of axis " + std::string(1, "xyz"[a]));
      const auto w = split(b);
      double lo = 0, hi = 0;
      if (w.size() != 2 || !parse_double(w[0], lo) || !parse_double(w[1], hi) || !(hi > lo))
        r.fail("two numbers 'lo hi' with hi > lo for the box along " + std::string(1, "xyz"[a]), trim(b));
      s.lo_m[a] = lo * length_scale;
      s.hi_m[a] = hi * length_scale;
    }
    t = trim(r.expect_line("'ITEM: ATOMS <columns>'"));
    if (t.rfind("ITEM: ATOMS", 0) != 0) r.fail("'ITEM: ATOMS <columns>'", t);
    const auto cols = split(t.substr(11));
    auto column = [&](const std::string& name) {
      const auto it = std::find(cols.begin(), cols.end(), name);
      return it == cols.end() ? -1 : static_cast<int>(it - cols.begin());
    };
    std::array<int, 3> pc{column("x"), column("y"), column("z")};
    bool scaled = false;
    if (pc[0] < 0 || pc[1] < 0 || pc[2] < 0) {
      pc = {column("xs"), column("ys"), column("zs")};
      scaled = true;
    }
    if (pc[0] < 0 || pc[1] < 0 || pc[2] < 0) r.fail("position columns 'x y z' or 'xs ys zs' in the ATOMS header", t);
    int size_col = column("diameter");
    double size_factor = 1.0;
    if (size_col < 0) {
      size_col = column("radius");
      size_factor = 2.0;
    }
    if (size_col < 0) r.fail("a 'radius' or 'diameter' column in the ATOMS header", t);
    s.x.resize(n);
    s.y.resize(n);
    s.z.resize(n);
    s.diameter.resize(n);
    for (long i = 0; i < n; ++i) {
      const std::string a = r.expect_line("atom line " + std::to_string(i + 1) + " of " + std::to_string(n));
      const auto w = split(a);
      if (w.size() != cols.size())
        r.fail(std::to_string(cols.size()) + " values (the ATOMS columns) on atom line " + std::to_string(i + 1) +
                   " of " + std::to_string(n),
               trim(a));
      std::array<double, 3> p{};
      for (int k = 0; k < 3; ++k) {
        if (!parse_double(w[pc[k]], p[k])) r.fail("a number in column '" + cols[pc[k]] + "'", w[pc[k]]);
        p[k] = scaled ? s.lo_m[k] + p[k] * (s.hi_m[k] - s.lo_m[k]) : p[k] * length_scale;
      }
      double d = 0;
      if (!parse_double(w[size_col], d) || !(d > 0))
        r.fail("a positive number in column '" + cols[size_col] + "'", w[size_col]);
      s.x[i] = p[0];
      s.y[i] = p[1];
      s.z[i] = p[2];
      s.diameter[i] = d * size_factor * length_scale;
    }
    out.push_back(std::move(s));
  }
  if (out.empty()) throw DataError("particle dump " + path + ": no snapshot ('ITEM: TIMESTEP') in the file");
  return out;
}

void ParticleDumpOptions::validate() const {
  const char* w = "ParticleDumpOptions";
  const bool all_zero = cells[0] == 0 && cells[1] == 0 && cells[2] == 0;
  for (int a = 0; a < 3; ++a)
    require(all_zero || (cells[a] >= 1 && cells[a] <= 4096), w, "cells[" + std::to_string(a) + "]", cells[a],
            "1..4096 on every axis, or all 0 (default grid)");
  require(std::isfinite(window_factor) && window_factor > 0 && window_factor <= 10, w, "window_factor", window_factor,
          "0 < n/d_p <= 10");
  require(std::isfinite(length_scale) && length_scale > 0, w, "length_scale", length_scale, "> 0");
  require(std::isfinite(timestep_s) && timestep_s >= 0, w, "timestep_s", timestep_s, ">= 0 (0 = frame_interval_s)");
  require(std::isfinite(frame_interval_s) && frame_interval_s > 0, w, "frame_interval_s", frame_interval_s, "> 0");
  bed.validate(w);
}

void ImportedBed::validate(const char* w) const {
  require(std::isfinite(cylinder_diameter_m) && cylinder_diameter_m >= 0, w, "bed.cylinder_diameter_m",
          cylinder_diameter_m, ">= 0 (0 = box bed)");
  require(std::isfinite(pressure_pa) && pressure_pa > 0, w, "bed.pressure_pa", pressure_pa, "> 0");
  require(std::isfinite(temperature_k) && temperature_k > 0, w, "bed.temperature_k", temperature_k, "> 0");
}

io::SimulationFile particle_dump_to_simulation(const std::vector<ParticleSnapshot>& snaps,
                                               const ParticleDumpOptions& opt, const std::string& source) {
  opt.validate();
  if (snaps.empty()) throw DataError("particle dump " + source + ": no snapshots");
  const auto& s0 = snaps.front();
  for (std::size_t k = 1; k < snaps.size(); ++k)
    for (int a = 0; a < 3; ++a)
      if (std::abs(snaps[k].lo_m[a] - s0.lo_m[a]) > 1e-9 * (s0.hi_m[a] - s0.lo_m[a]) ||
          std::abs(snaps[k].hi_m[a] - s0.hi_m[a]) > 1e-9 * (s0.hi_m[a] - s0.lo_m[a]))
        throw DataError("particle dump " + source + ": snapshot " + std::to_string(k) + " (timestep " +
                        std::to_string(snaps[k].timestep) + ") has another box than the first along " +
                        std::string(1, "xyz"[a]) + " (a moving or shrink-wrapped box: fix the box for the dump)");
  // Mean diameter over all snapshots (the window's and the default grid's length).
  double dsum = 0.0;
  long dn = 0, n_max = 0;
  for (const auto& s : snaps) {
    for (double d : s.diameter) dsum += d;
    dn += static_cast<long>(s.diameter.size());
    n_max = std::max(n_max, static_cast<long>(s.diameter.size()));
  }
  if (dn == 0) throw DataError("particle dump " + source + ": no particles in any snapshot");
  const double d_mean = dsum / static_cast<double>(dn);

  dpm::MappingGrid mg;
  const bool default_grid = opt.cells[0] == 0;
  for (int a = 0; a < 3; ++a) {
    const double len = s0.hi_m[a] - s0.lo_m[a];
    // + 1e-9: the mean of equal diameters may round up and lose a cell.
    mg.cells[a] = default_grid ? std::max(1, static_cast<int>(std::floor(len / (3.0 * d_mean) + 1e-9)))
                               : static_cast<int>(opt.cells[a]);
    mg.lo_m[a] = s0.lo_m[a];
    mg.hi_m[a] = s0.hi_m[a];
    mg.boundary[a] = s0.periodic[a] ? dpm::GridBoundary::kPeriodic : dpm::GridBoundary::kWall;
  }
  const dpm::MappingWindow window(mg, opt.window_factor * d_mean);

  // Frame times.
  std::vector<double> times(snaps.size());
  for (std::size_t k = 0; k < snaps.size(); ++k)
    times[k] = opt.timestep_s > 0 ? static_cast<double>(snaps[k].timestep) * opt.timestep_s
                                  : static_cast<double>(k) * opt.frame_interval_s;
  double interval = opt.frame_interval_s;
  if (opt.timestep_s > 0 && snaps.size() > 1) {
    interval = (times.back() - times.front()) / static_cast<double>(snaps.size() - 1);
    for (std::size_t k = 1; k < snaps.size(); ++k)
      if (!(times[k] > times[k - 1]) || std::abs(times[k] - times[k - 1] - interval) > 0.01 * interval)
        throw DataError("particle dump " + source + ": snapshot intervals are not uniform (timesteps " +
                        std::to_string(snaps[k - 1].timestep) + " -> " + std::to_string(snaps[k].timestep) +
                        ", mean interval " + num_text(interval) + " s); dump at a fixed interval");
  }

  io::SimulationFile sim;
  auto& h = sim.header;
  h.model = io::SimulationModel::kDpm;
  auto vec = [](const std::array<double, 3>& v) {
    return "[" + num_text(v[0]) + ", " + num_text(v[1]) + ", " + num_text(v[2]) + "]";
  };
  std::ostringstream scene;
  scene << "# imported from a LAMMPS/LIGGGHTS particle dump: " << source << "\n[domain]\nlo_m = " << vec(s0.lo_m)
        << "\nhi_m = " << vec(s0.hi_m) << "\nperiodic = [" << (s0.periodic[0] ? "true" : "false") << ", "
        << (s0.periodic[1] ? "true" : "false") << ", " << (s0.periodic[2] ? "true" : "false")
        << "]\ncylinder_diameter_m = " << num_text(opt.bed.cylinder_diameter_m) << "\n[particles]\ndiameter_m = "
        << num_text(d_mean) << "\n";
  h.scene_text = scene.str();
  h.scene_hash = io::scene_text_hash(h.scene_text);
  h.grid.cells = {mg.cells[0], mg.cells[1], mg.cells[2]};
  h.grid.lo_m = s0.lo_m;
  h.grid.hi_m = s0.hi_m;
  const long nc = h.grid.cell_count();
  const double cx = 0.5 * (s0.lo_m[0] + s0.hi_m[0]), cy = 0.5 * (s0.lo_m[1] + s0.hi_m[1]);
  if (opt.bed.cylinder_diameter_m > 0) {
    h.grid.mask.assign(nc, 1);
    const double r2 = 0.25 * opt.bed.cylinder_diameter_m * opt.bed.cylinder_diameter_m;
    for (long iz = 0; iz < mg.cells[2]; ++iz)
      for (long iy = 0; iy < mg.cells[1]; ++iy)
        for (long ix = 0; ix < mg.cells[0]; ++ix) {
          const double x = mg.lo_m[0] + (ix + 0.5) * mg.spacing(0) - cx, y = mg.lo_m[1] + (iy + 0.5) * mg.spacing(1) - cy;
          if (x * x + y * y > r2) h.grid.mask[h.grid.cell_index(ix, iy, iz)] = 0;
        }
  }
  h.pressure_pa = opt.bed.pressure_pa;
  h.temperature_k = opt.bed.temperature_k;
  // Nominal gas (air/nitrogen at the given conditions): the chain uses pressure and temperature only.
  h.gas_density_kg_m3 = opt.bed.pressure_pa * 0.028 / (8.314462618 * opt.bed.temperature_k);
  h.gas_viscosity_pa_s = 1.8e-5;
  h.superficial_velocity_m_s = 0.0;
  h.particle_diameter_m = d_mean;
  h.particle_density_kg_m3 = 1000.0;  // not in the dump; nominal
  h.particle_count = n_max;
  h.frame_interval_s = interval;
  h.pressure_interval_s = interval;
  h.provenance = std::string("libect ") + kVersion + " sim::import::particle_dump_to_simulation: " + source + ", " +
                 std::to_string(snaps.size()) + " snapshots, grid " + std::to_string(mg.cells[0]) + " x " +
                 std::to_string(mg.cells[1]) + " x " + std::to_string(mg.cells[2]) + (default_grid ? " (default)" : "") +
                 ", DPM mapping window semi-width " + num_text(opt.window_factor) + " d_mean (d_mean " +
                 num_text(d_mean) + " m); gas properties nominal";
  sim.frame_time_s.resize(static_cast<long>(snaps.size()));
  sim.porosity.resize(nc, static_cast<long>(snaps.size()));
  constexpr double kPi = std::numbers::pi;
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    const auto& s = snaps[k];
    const std::size_t n = s.x.size();
    std::vector<double> x(s.x), y(s.y), z(s.z), vol(n);
    // Positions into the box: periodic axes wrap, walls clamp (a particle overlapping a wall).
    for (std::size_t i = 0; i < n; ++i) {
      double* p[3] = {&x[i], &y[i], &z[i]};
      for (int a = 0; a < 3; ++a) {
        const double lo = mg.lo_m[a], len = mg.hi_m[a] - mg.lo_m[a];
        if (s.periodic[a])
          *p[a] = lo + std::fmod(std::fmod(*p[a] - lo, len) + len, len);
        else
          *p[a] = std::clamp(*p[a], lo, lo + len * (1.0 - 1e-12));
      }
      vol[i] = kPi / 6.0 * s.diameter[i] * s.diameter[i] * s.diameter[i];
    }
    const auto phi = window.solids_fraction(x, y, z, vol);
    for (long c = 0; c < nc; ++c)
      sim.porosity(c, static_cast<long>(k)) =
          !h.grid.mask.empty() && h.grid.mask[c] == 0 ? 1.0 : std::clamp(1.0 - phi[c], 0.0, 1.0);
    sim.frame_time_s[static_cast<long>(k)] = times[k];
  }
  return sim;
}

io::SimulationFile read_particle_dump_simulation(const std::string& path, const ParticleDumpOptions& options) {
  options.validate();
  return particle_dump_to_simulation(read_particle_dump(path, options.length_scale), options, file_source(path));
}

}  // namespace ect::sim::import
