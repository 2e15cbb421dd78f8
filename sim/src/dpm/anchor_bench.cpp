#include "ect/sim/dpm/anchor_bench.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {

namespace {

// The physics of the shared benchmark (bench_case.hpp: lammps_bench_options), as numbers.
constexpr double kKn = 200.0, kGammaN = 11518.0, kMu = 0.1, kDt = 1.9e-6, kSkin = 1e-4;
constexpr double kBox[3] = {0.025, 0.025, 0.1};

std::string common_tail() {
  std::ostringstream s;
  s << "compute         rke all erotate/sphere\n"
       "compute         cn all contact/atom\n"
       "compute         cnave all reduce ave c_cn\n"
       "compute         zmax all reduce max z\n"
       "thermo_style    custom step atoms ke c_rke c_cnave c_zmax\n"
       "thermo          5000\n"
       "thermo_modify   norm no lost ignore\n"
       "run             ${NSETTLE}\n"
       "run             ${NRUN}\n";
  return s.str();
}

bool on_path(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

}  // namespace

std::string anchor_input(AnchorCode code) {
  std::ostringstream s;
  s.precision(17);
  const double kt = 2.0 / 7.0 * kKn, gamma_t = 0.5 * kGammaN;
  s << "# libect DEM benchmark (" << to_string(code)
    << "): gran/hooke/history, kn 200 N/m, kt 2/7 kn, gamma_n 11518 1/s,\n"
       "# gamma_t gamma_n/2, mu 0.1, six frictional walls, gravity, nve/sphere, dt 1.9e-6 s, skin 0.1 mm.\n"
       "# Written by ect dpm bench (sim/src/dpm/anchor_bench.cpp); variables NSETTLE NRUN DATA.\n";
  if (code == AnchorCode::kLammps) {
    s << "units           si\n"
         "atom_style      sphere\n"
         "atom_modify     map array sort 1000 0.001\n"
         "boundary        f f f\n"
         "processors      * * 1\n"
         "newton          off\n"
         "comm_modify     vel yes\n"
         "read_data       ${DATA}\n"
      << "neighbor        " << kSkin << " bin\n"
      << "neigh_modify    delay 0 every 1 check yes\n";
    const std::string law = std::to_string(kKn) + " NULL " + std::to_string(kGammaN) + " NULL " + std::to_string(kMu) + " 1";
    s << "pair_style      gran/hooke/history " << law << "\n"
      << "pair_coeff      * *\n"
      << "timestep        " << kDt << "\n"
      << "fix             g all gravity 9.81 vector 0 0 -1\n"
      << "fix             int all nve/sphere\n"
      << "fix             wx all wall/gran hooke/history " << law << " xplane 0.0 " << kBox[0] << "\n"
      << "fix             wy all wall/gran hooke/history " << law << " yplane 0.0 " << kBox[1] << "\n"
      << "fix             wz all wall/gran hooke/history " << law << " zplane 0.0 " << kBox[2] << "\n";
  } else {
    s << "atom_style      granular\n"
         "atom_modify     map array sort 1000 0.001\n"
         "boundary        f f f\n"
         "processors      * * 1\n"
         "newton          off\n"
         "communicate     single vel yes\n"
         "units           si\n"
         "read_data       ${DATA}\n"
      << "neighbor        " << kSkin << " bin\n"
      << "neigh_modify    delay 0 every 1 check yes\n"
      << "fix             m1 all property/global kn peratomtypepair 1 " << kKn << "\n"
      << "fix             m2 all property/global kt peratomtypepair 1 " << kt << "\n"
      << "fix             m3 all property/global gamman peratomtypepair 1 " << kGammaN << "\n"
      << "fix             m4 all property/global gammat peratomtypepair 1 " << gamma_t << "\n"
      << "fix             m5 all property/global coefficientFriction peratomtypepair 1 " << kMu << "\n"
      << "pair_style      gran model hooke/stiffness tangential history\n"
      << "pair_coeff      * *\n"
      << "timestep        " << kDt << "\n"
      << "fix             g all gravity 9.81 vector 0.0 0.0 -1.0\n";
    const char* axis[3] = {"xplane", "yplane", "zplane"};
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side)
        s << "fix             w" << axis[a][0] << side + 1
          << " all wall/gran model hooke/stiffness tangential history primitive type 1 " << axis[a] << " "
          << (side == 0 ? 0.0 : kBox[a]) << "\n";
    s << "fix             int all nve/sphere\n";
  }
  s << common_tail();
  return s.str();
}

AnchorRun parse_anchor_log(AnchorCode code, const std::string& text, const std::string& log_name) {
  AnchorRun r;
  r.code = code;
  r.log_path = log_name;
  std::istringstream in(text);
  std::string line;
  AnchorPhase* phases[2] = {&r.settle, &r.run};
  int phase = 0;
  bool in_thermo = false;
  while (std::getline(in, line) && phase < 2) {
    std::istringstream ls(line);
    std::string first;
    ls >> first;
    if (first == "Step") {
      in_thermo = true;
      continue;
    }
    if (first == "Loop") {
      // Loop time of T on P procs for N steps with M atoms
      std::string of, on, procs, for_, steps, with;
      double t = 0;
      int p = 0;
      long n = 0, m = 0;
      std::string time_word;
      ls >> time_word >> of >> t >> on >> p >> procs >> for_ >> n >> steps >> with >> m;
      if (!ls) throw DataError(log_name + ": cannot read the line '" + line + "'");
      AnchorPhase& ph = *phases[phase];
      ph.loop_s = t;
      ph.procs = p;
      ph.steps = n;
      ph.atoms = m;
      ph.particle_steps_per_s = t > 0 ? static_cast<double>(m) * n / t : 0.0;
      ++phase;
      in_thermo = false;
      continue;
    }
    if (in_thermo) {
      std::istringstream ts(line);
      long step = 0, atoms = 0;
      double ke = 0, rke = 0, cn = 0, zmax = 0;
      if (ts >> step >> atoms >> ke >> rke >> cn >> zmax) {
        AnchorPhase& ph = *phases[phase];
        ph.end_step = step;
        ph.kinetic_energy_j = ke;
        ph.rotational_energy_j = rke;
        ph.coordination = cn;
        ph.bed_top_m = zmax;
      }
    }
  }
  if (phase < 2)
    throw DataError(log_name + ": " + std::to_string(phase) + " of the 2 runs finished (no 'Loop time' line)");
  return r;
}

void AnchorOptions::validate() const {
  const std::string w = "anchor options";
  require(!data_path.empty(), w, "data_path", std::string("(empty)"), "a LAMMPS data file");
  require(!work_dir.empty(), w, "work_dir", std::string("(empty)"), "a folder");
  require(nsettle >= 0, w, "nsettle", nsettle, ">= 0");
  require(nrun >= 1, w, "nrun", nrun, ">= 1");
  require(ranks >= 1, w, "ranks", ranks, ">= 1");
}

AnchorRun run_anchor(const AnchorOptions& o) {
  o.validate();
  namespace fs = std::filesystem;
  const std::string exe = o.code == AnchorCode::kLammps ? "lmp" : "liggghts";
  if (!on_path(exe))
    throw Error("`" + exe + "` not found on PATH: install Debian's " +
                std::string(o.code == AnchorCode::kLammps ? "lammps" : "liggghts") +
                " package (scripts/bench-anchors.sh does: apt-get install liggghts lammps)");
  if (o.ranks > 1 && !on_path("mpirun")) throw Error("`mpirun` not found on PATH for ranks = " + std::to_string(o.ranks));
  fs::create_directories(o.work_dir);
  const fs::path dir(o.work_dir);
  const std::string name = to_string(o.code) + "_" + std::to_string(o.ranks) + "p";
  const fs::path input = dir / ("in." + to_string(o.code) + "_bench");
  {
    std::ofstream f(input);
    f << anchor_input(o.code);
    if (!f) throw Error("cannot write " + input.string());
  }
  const fs::path log = dir / ("log." + name), screen = dir / ("out." + name);
  std::string cmd;
  if (o.ranks > 1) cmd = "mpirun --allow-run-as-root -np " + std::to_string(o.ranks) + " --bind-to core ";
  cmd += exe + " -in '" + input.string() + "' -var NSETTLE " + std::to_string(o.nsettle) + " -var NRUN " +
         std::to_string(o.nrun) + " -var DATA '" + fs::absolute(o.data_path).string() + "' -log '" + log.string() + "'";
  const int status = std::system((cmd + " > '" + screen.string() + "' 2>&1").c_str());
  std::ifstream in(screen);
  std::stringstream text;
  text << in.rdbuf();
  if (status != 0) throw Error("`" + cmd + "` failed (exit status " + std::to_string(status) + "); see " + screen.string());
  AnchorRun r = parse_anchor_log(o.code, text.str(), screen.string());
  r.program = cmd;
  return r;
}

}  // namespace ect::sim::dpm
