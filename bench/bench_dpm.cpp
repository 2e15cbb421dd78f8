// DEM-only benchmark on the shared LIGGGHTS/LAMMPS case (shared/bench: in.lammps_bench,
// in.liggghts_bench, gen_data.py): 0.5 mm spheres settling in a 25 x 25 x 100 mm box with six
// frictional walls, LAMMPS gran/hooke/history physics (kn 200 N/m, gamma_n 11518 1/s, kt = 2/7 kn,
// gamma_t = gamma_n / 2, mu 0.1), velocity Verlet, dt 1.9e-6 s, skin 0.1 mm.
// Phase 1 (NSETTLE steps) collapses the lattice; phase 2 (NRUN steps) is the timed figure,
// particle-steps/s = N * NRUN / phase-2 wall time, as the README measures LAMMPS and LIGGGHTS.
//
// usage: bench_dpm [--data FILE | --n 20000 --spacing 1.2] [--nsettle 5000] [--nrun 20000]
//                  [--threads N] [--write-data FILE] [--reverse-order]
// Without --data the packing is generated in memory exactly as gen_data.py does (same Mersenne
// Twister stream and the same printed precision), so no Python is needed; --write-data writes it
// in the LAMMPS data format for a byte-wise comparison with gen_data.py's file. --reverse-order
// stores the particles in reverse order: the same physics with different round-off, i.e. another
// realisation of the chaotic settling (the spread of the end-of-run figures).
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ect/sim/dpm/dem.hpp"

using namespace ect::sim::dpm;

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

struct Packing {
  std::vector<std::array<double, 3>> pos, vel;
  double d = 0.5e-3, rho = 925.0;
};

// gen_data.py N out spacing_factor, line by line.
Packing generate(int n, double sf) {
  const double d = 0.5e-3, lx = 0.025, ly = 0.025, lz = 0.1;
  const double a = sf * d;
  const int nx = static_cast<int>((lx - d) / a), ny = static_cast<int>((ly - d) / a);
  PythonRandom rng(12345);
  Packing p;
  for (int k = 0; static_cast<int>(p.pos.size()) < n; ++k) {
    const double z = d / 2 + 1e-5 + k * a;
    if (z > lz - d) throw std::runtime_error("box too small");
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (static_cast<int>(p.pos.size()) >= n) break;
        const double jit = 0.08 * (a - d);
        const double x = d / 2 + 1e-5 + i * a + rng.uniform(0, 2 * jit);
        const double y = d / 2 + 1e-5 + j * a + rng.uniform(0, 2 * jit);
        const double zz = z + rng.uniform(0, 2 * jit);
        p.pos.push_back({printed("%.8g", x), printed("%.8g", y), printed("%.8g", zz)});
      }
  }
  for (int i = 0; i < n; ++i) {
    const double vx = rng.gauss(0, 0.05), vy = rng.gauss(0, 0.05), vz = rng.gauss(0, 0.05);
    p.vel.push_back({printed("%.5g", vx), printed("%.5g", vy), printed("%.5g", vz)});
  }
  return p;
}

void write_data(const Packing& p, double sf, const std::string& path) {
  std::ofstream f(path);
  char line[256];
  std::snprintf(line, sizeof line, "DEM benchmark: %zu spheres d=0.5mm rho=925 jittered lattice a=%.3g d\n\n",
                p.pos.size(), sf);
  f << line;
  f << p.pos.size() << " atoms\n1 atom types\n\n";
  f << "0 0.025 xlo xhi\n0 0.025 ylo yhi\n0 0.1 zlo zhi\n\nAtoms\n\n";
  for (std::size_t i = 0; i < p.pos.size(); ++i) {
    std::snprintf(line, sizeof line, "%zu 1 %g %g %.8g %.8g %.8g\n", i + 1, p.d, p.rho, p.pos[i][0], p.pos[i][1],
                  p.pos[i][2]);
    f << line;
  }
  f << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.vel.size(); ++i) {
    std::snprintf(line, sizeof line, "%zu %.5g %.5g %.5g 0 0 0\n", i + 1, p.vel[i][0], p.vel[i][1], p.vel[i][2]);
    f << line;
  }
}

// LAMMPS data file with "Atoms" (id type diameter density x y z) and "Velocities" sections.
Packing read_data(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path);
  Packing p;
  std::string line;
  long n = -1;
  std::vector<std::array<double, 5>> atoms;  // d rho x y z by id
  while (std::getline(f, line)) {
    if (line.find(" atoms") != std::string::npos && n < 0) n = std::stol(line);
    if (line.rfind("Atoms", 0) == 0) {
      atoms.assign(n, {});
      std::getline(f, line);
      for (long k = 0; k < n; ++k) {
        std::getline(f, line);
        std::istringstream is(line);
        long id, type;
        std::array<double, 5> a;
        is >> id >> type >> a[0] >> a[1] >> a[2] >> a[3] >> a[4];
        if (!is || id < 1 || id > n) throw std::runtime_error("bad Atoms line: " + line);
        atoms[id - 1] = a;
      }
    }
    if (line.rfind("Velocities", 0) == 0) {
      p.vel.assign(n, {});
      std::getline(f, line);
      for (long k = 0; k < n; ++k) {
        std::getline(f, line);
        std::istringstream is(line);
        long id;
        std::array<double, 3> v;
        is >> id >> v[0] >> v[1] >> v[2];
        if (!is || id < 1 || id > n) throw std::runtime_error("bad Velocities line: " + line);
        p.vel[id - 1] = v;
      }
    }
  }
  if (atoms.empty()) throw std::runtime_error(path + ": no Atoms section");
  p.d = atoms[0][0];
  p.rho = atoms[0][1];
  for (const auto& a : atoms) {
    if (a[0] != p.d || a[1] != p.rho) throw std::runtime_error(path + ": only monodisperse data is supported");
    p.pos.push_back({a[2], a[3], a[4]});
  }
  if (p.vel.empty()) p.vel.assign(p.pos.size(), {0, 0, 0});
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data, write_path;
  int n = 20000, threads = 1;
  double sf = 1.2;
  long nsettle = 5000, nrun = 20000;
  bool reverse = false;  // store particles in reverse id order: same physics, other round-off
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&]() -> std::string {
      if (k + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++k];
    };
    if (a == "--data") data = next();
    else if (a == "--n") n = std::stoi(next());
    else if (a == "--spacing") sf = std::stod(next());
    else if (a == "--nsettle") nsettle = std::stol(next());
    else if (a == "--nrun") nrun = std::stol(next());
    else if (a == "--threads") threads = std::stoi(next());
    else if (a == "--write-data") write_path = next();
    else if (a == "--reverse-order") reverse = true;
    else {
      std::cerr << "bench_dpm: unknown argument " << a << "\n";
      return 2;
    }
  }
  try {
    const Packing pk = data.empty() ? generate(n, sf) : read_data(data);
    if (!write_path.empty()) {
      write_data(pk, sf, write_path);
      std::cout << "wrote " << write_path << "\n";
      return 0;
    }
    ParticleStore particles;
    for (std::size_t q = 0; q < pk.pos.size(); ++q) {
      const std::size_t i = reverse ? pk.pos.size() - 1 - q : q;
      particles.add_sphere(pk.pos[i][0], pk.pos[i][1], pk.pos[i][2], pk.d, pk.rho, pk.vel[i][0], pk.vel[i][1],
                           pk.vel[i][2], static_cast<std::int64_t>(i + 1));
    }
    DemOptions o;
    o.contact.model = ContactModel::kLammpsHookeHistory;
    o.contact.kn_n_m = 200.0;
    o.contact.gamma_n_1_s = 11518.0;
    o.contact.mu = 0.1;
    o.integrator = Integrator::kVelocityVerlet;
    o.dt_s = 1.9e-6;
    o.skin_m = 1e-4;
    o.box_lo_m = {0, 0, 0};
    o.box_hi_m = {0.025, 0.025, 0.1};
    o.add_box_walls();
    o.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    DemSystem s(o, std::move(particles));
    const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double np = static_cast<double>(s.particles().size());
    // Wall-clock particle-steps/s is the figure of the README; the process CPU time (all threads)
    // is printed too, because on a shared machine the wall clock also counts time spent waiting.
    auto report = [&](const char* phase, const DemSummary& r, double cpu) {
      std::printf(
          "%-8s step %6ld  KE %.4e J  rot KE %.4e J  coordination %.3f  bed top %.3f mm  rebuilds %ld  max "
          "overlap %.3g d  wall %.2f s  cpu %.2f s  %.3e particle-steps/s (wall)  %.3e (cpu)\n",
          phase, s.step_count(), r.kinetic_energy_j, r.rotational_energy_j, 2.0 * r.contacts / np,
          s.max_z() * 1e3, r.list_rebuilds, r.max_overlap_fraction, r.wall_seconds, cpu, r.particle_steps_per_s,
          cpu > 0 ? np * r.steps / cpu : 0.0);
      std::fflush(stdout);
    };
    std::printf("bench_dpm: N = %.0f, threads = %d, setup %.3f s\n", np, threads, setup);
    std::fflush(stdout);
    std::clock_t c0 = std::clock();
    const DemSummary settle = s.run(nsettle);
    report("settle", settle, static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    c0 = std::clock();
    const DemSummary run = s.run(nrun);
    report("run", run, static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
  } catch (const std::exception& e) {
    std::cerr << "bench_dpm: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
