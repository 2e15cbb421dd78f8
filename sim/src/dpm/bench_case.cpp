#include "ect/sim/dpm/bench_case.hpp"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {
namespace {

// CPython's random module: MT19937 seeded by init_by_array, random() with 53 bits, gauss().
class PythonRandom {
 public:
  explicit PythonRandom(std::uint32_t seed) {
    init_genrand(19650218u);
    const std::uint32_t key[1] = {seed};
    int i = 1, j = 0;
    for (int k = kN; k; --k) {
      mt_[i] = (mt_[i] ^ ((mt_[i - 1] ^ (mt_[i - 1] >> 30)) * 1664525u)) + key[j] + static_cast<std::uint32_t>(j);
      ++i, ++j;
      if (i >= kN) mt_[0] = mt_[kN - 1], i = 1;
      if (j >= 1) j = 0;
    }
    for (int k = kN - 1; k; --k) {
      mt_[i] = (mt_[i] ^ ((mt_[i - 1] ^ (mt_[i - 1] >> 30)) * 1566083941u)) - static_cast<std::uint32_t>(i);
      ++i;
      if (i >= kN) mt_[0] = mt_[kN - 1], i = 1;
    }
    mt_[0] = 0x80000000u;
    index_ = kN;
  }
  double random() {
    const std::uint32_t a = next() >> 5, b = next() >> 6;
    return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
  }
  double uniform(double a, double b) { return a + (b - a) * random(); }
  double gauss(double mu, double sigma) {
    double z;
    if (has_next_) {
      z = next_gauss_;
      has_next_ = false;
    } else {
      const double x2pi = random() * 2.0 * std::numbers::pi;
      const double g2rad = std::sqrt(-2.0 * std::log(1.0 - random()));
      z = std::cos(x2pi) * g2rad;
      next_gauss_ = std::sin(x2pi) * g2rad;
      has_next_ = true;
    }
    return mu + z * sigma;
  }

 private:
  static constexpr int kN = 624;
  void init_genrand(std::uint32_t s) {
    mt_[0] = s;
    for (int i = 1; i < kN; ++i) mt_[i] = 1812433253u * (mt_[i - 1] ^ (mt_[i - 1] >> 30)) + static_cast<std::uint32_t>(i);
  }
  std::uint32_t next() {
    if (index_ >= kN) {
      for (int k = 0; k < kN; ++k) {
        const std::uint32_t y = (mt_[k] & 0x80000000u) | (mt_[(k + 1) % kN] & 0x7fffffffu);
        mt_[k] = mt_[(k + 397) % kN] ^ (y >> 1) ^ ((y & 1u) ? 0x9908b0dfu : 0u);
      }
      index_ = 0;
    }
    std::uint32_t y = mt_[index_++];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680u;
    y ^= (y << 15) & 0xefc60000u;
    y ^= y >> 18;
    return y;
  }
  std::array<std::uint32_t, kN> mt_{};
  int index_ = kN;
  bool has_next_ = false;
  double next_gauss_ = 0;
};

// Round-trips a value through printf formatting (the data file's precision).
double printed(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return std::strtod(buf, nullptr);
}

std::uint64_t state_digest(const ParticleStore& p) {
  std::uint64_t h = 1469598103934665603ull;
  for (const auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz}) {
    const auto* b = reinterpret_cast<const unsigned char*>(v->data());
    for (std::size_t k = 0; k < v->size() * sizeof(double); ++k) h = (h ^ b[k]) * 1099511628211ull;
  }
  return h;
}

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

BenchPacking generate_bench_packing(int n, double sf) {
  require(n > 0, "bench packing", "n", n, "> 0");
  require(std::isfinite(sf) && sf >= 1.0, "bench packing", "spacing_factor", sf, ">= 1 (no initial overlaps)");
  const double d = 0.5e-3, lx = 0.025, ly = 0.025, lz = 0.1;
  const double a = sf * d;
  const int nx = static_cast<int>((lx - d) / a), ny = static_cast<int>((ly - d) / a);
  PythonRandom rng(12345);
  BenchPacking p;
  p.spacing_factor = sf;
  for (int k = 0; static_cast<int>(p.position.size()) < n; ++k) {
    const double z = d / 2 + 1e-5 + k * a;
    require(z <= lz - d, "bench packing", "n", n, "fits into the 0.1 m high box at this spacing");
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (static_cast<int>(p.position.size()) >= n) break;
        const double jit = 0.08 * (a - d);
        const double x = d / 2 + 1e-5 + i * a + rng.uniform(0, 2 * jit);
        const double y = d / 2 + 1e-5 + j * a + rng.uniform(0, 2 * jit);
        const double zz = z + rng.uniform(0, 2 * jit);
        p.position.push_back({printed("%.8g", x), printed("%.8g", y), printed("%.8g", zz)});
      }
  }
  for (int i = 0; i < n; ++i) {
    const double vx = rng.gauss(0, 0.05), vy = rng.gauss(0, 0.05), vz = rng.gauss(0, 0.05);
    p.velocity.push_back({printed("%.5g", vx), printed("%.5g", vy), printed("%.5g", vz)});
  }
  return p;
}

void write_lammps_data(const BenchPacking& p, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw Error("cannot write " + tmp);
    char line[256];
    std::snprintf(line, sizeof line, "DEM benchmark: %zu spheres d=0.5mm rho=925 jittered lattice a=%.3g d\n\n",
                  p.position.size(), p.spacing_factor);
    f << line << p.position.size() << " atoms\n1 atom types\n\n";
    f << "0 0.025 xlo xhi\n0 0.025 ylo yhi\n0 0.1 zlo zhi\n\nAtoms\n\n";
    for (std::size_t i = 0; i < p.position.size(); ++i) {
      std::snprintf(line, sizeof line, "%zu 1 %g %g %.8g %.8g %.8g\n", i + 1, p.diameter_m, p.density_kg_m3,
                    p.position[i][0], p.position[i][1], p.position[i][2]);
      f << line;
    }
    f << "\nVelocities\n\n";
    for (std::size_t i = 0; i < p.velocity.size(); ++i) {
      std::snprintf(line, sizeof line, "%zu %.5g %.5g %.5g 0 0 0\n", i + 1, p.velocity[i][0], p.velocity[i][1],
                    p.velocity[i][2]);
      f << line;
    }
    if (!f) throw Error("write failed: " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

BenchPacking read_lammps_data(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw DataError("cannot open LAMMPS data file " + path);
  BenchPacking p;
  std::string line;
  long n = -1;
  std::vector<std::array<double, 5>> atoms;  // d rho x y z by id
  while (std::getline(f, line)) {
    if (n < 0 && line.find(" atoms") != std::string::npos) n = std::stol(line);
    if (line.rfind("Atoms", 0) == 0) {
      if (n <= 0) throw DataError(path + ": Atoms section before a positive atom count");
      atoms.assign(n, {});
      std::getline(f, line);
      for (long k = 0; k < n; ++k) {
        if (!std::getline(f, line)) throw DataError(path + ": Atoms section ends after " + std::to_string(k) + " lines");
        std::istringstream is(line);
        long id = 0, type = 0;
        std::array<double, 5> a{};
        is >> id >> type >> a[0] >> a[1] >> a[2] >> a[3] >> a[4];
        if (!is || id < 1 || id > n) throw DataError(path + ": bad Atoms line '" + line + "'");
        atoms[id - 1] = a;
      }
    }
    if (line.rfind("Velocities", 0) == 0) {
      if (n <= 0) throw DataError(path + ": Velocities section before a positive atom count");
      p.velocity.assign(n, {});
      std::getline(f, line);
      for (long k = 0; k < n; ++k) {
        if (!std::getline(f, line))
          throw DataError(path + ": Velocities section ends after " + std::to_string(k) + " lines");
        std::istringstream is(line);
        long id = 0;
        std::array<double, 3> v{};
        is >> id >> v[0] >> v[1] >> v[2];
        if (!is || id < 1 || id > n) throw DataError(path + ": bad Velocities line '" + line + "'");
        p.velocity[id - 1] = v;
      }
    }
  }
  if (atoms.empty()) throw DataError(path + ": no Atoms section");
  p.diameter_m = atoms[0][0];
  p.density_kg_m3 = atoms[0][1];
  for (const auto& a : atoms) {
    if (a[0] != p.diameter_m || a[1] != p.density_kg_m3)
      throw DataError(path + ": only monodisperse data (one diameter and density) is supported");
    p.position.push_back({a[2], a[3], a[4]});
  }
  if (p.velocity.empty()) p.velocity.assign(p.position.size(), {0, 0, 0});
  return p;
}

DemOptions lammps_bench_options(int threads) {
  DemOptions o;
  o.contact.model = ContactModel::kLammpsHookeHistory;
  o.contact.kn_n_m = 200.0;
  o.contact.gamma_n_1_s = 11518.0;
  o.contact.mu = 0.1;
  o.integrator = Integrator::kVelocityVerlet;
  o.dt_s = 1.9e-6;
  o.skin_m = 1e-4;
  o.gravity_m_s2 = {0, 0, -9.81};
  o.box_lo_m = {0, 0, 0};
  o.box_hi_m = {0.025, 0.025, 0.1};
  o.add_box_walls();
  o.threads = threads;
  return o;
}

void BenchCaseOptions::validate() const {
  require(threads >= 1, "bench", "threads", threads, ">= 1");
  require(nsettle >= -1, "bench", "nsettle", nsettle, ">= 0 (or -1 for the case default)");
  require(nrun >= -1, "bench", "nrun", nrun, ">= 0 (or -1 for the case default)");
}

BenchCaseSummary run_bench_case(const BenchCaseOptions& o,
                                const std::function<void(const char*, const BenchPhase&)>& phase_done) {
  o.validate();
  const bool big = o.which == BenchCase::k286k;
  const long nsettle = o.nsettle >= 0 ? o.nsettle : (big ? 1000 : 5000);
  const long nrun = o.nrun >= 0 ? o.nrun : (big ? 2000 : 20000);
  const BenchPacking pk = o.data_path.empty() ? generate_bench_packing(big ? 286000 : 20000, big ? 1.02 : 1.2)
                                              : read_lammps_data(o.data_path);
  ParticleStore particles;
  const std::size_t n = pk.position.size();
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t i = o.reverse_order ? n - 1 - q : q;
    particles.add_sphere(pk.position[i][0], pk.position[i][1], pk.position[i][2], pk.diameter_m, pk.density_kg_m3,
                         pk.velocity[i][0], pk.velocity[i][1], pk.velocity[i][2], static_cast<std::int64_t>(i + 1));
  }
  const auto t0 = std::chrono::steady_clock::now();
  DemSystem s(lammps_bench_options(o.threads), std::move(particles));
  BenchCaseSummary out;
  out.particles = static_cast<long>(n);
  out.threads = o.threads;
  out.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto phase = [&](long steps, const char* name) {
    const double c0 = cpu_seconds();
    const DemSummary r = s.run(steps);
    BenchPhase b;
    b.steps = steps;
    b.end_step = s.step_count();
    b.wall_seconds = r.wall_seconds;
    b.cpu_seconds = cpu_seconds() - c0;
    b.particle_steps_per_s = r.particle_steps_per_s;
    b.particle_steps_per_cpu_s = b.cpu_seconds > 0 ? static_cast<double>(n) * steps / b.cpu_seconds : 0.0;
    b.kinetic_energy_j = r.kinetic_energy_j;
    b.rotational_energy_j = r.rotational_energy_j;
    b.coordination = 2.0 * static_cast<double>(r.contacts) / static_cast<double>(n);
    b.bed_top_m = s.max_z();
    b.list_rebuilds = r.list_rebuilds;
    b.max_overlap_fraction = r.max_overlap_fraction;
    b.state_digest = state_digest(s.particles());
    if (phase_done) phase_done(name, b);
    return b;
  };
  out.settle = phase(nsettle, "settle");
  out.run = phase(nrun, "run");
  return out;
}

}  // namespace ect::sim::dpm
