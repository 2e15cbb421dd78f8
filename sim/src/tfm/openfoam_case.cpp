// The OpenFOAM v1912 side-by-side of the TFM (openfoam_case.hpp): case writer, log and field parsers,
// and the bench that runs both codes.
#include "ect/sim/tfm/openfoam_case.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ect/core/error.hpp"
#include "ect/sim/import/openfoam_reader.hpp"
#include "ect/sim/tfm/solver.hpp"

namespace ect::sim::tfm {
namespace {

namespace fs = std::filesystem;

constexpr const char* kBashrc = "/usr/share/openfoam/etc/bashrc";

std::string num(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// Header of every OpenFOAM dictionary file.
std::string foam_header(const std::string& cls, const std::string& location, const std::string& object) {
  return "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       " + cls +
         ";\n    location    \"" + location + "\";\n    object      " + object +
         ";\n}\n// Written by libect (ect tfm bench, sim/src/tfm/openfoam_case.cpp) from a TFM scene.\n\n";
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream f(path, std::ios::trunc);
  f << text;
  if (!f) throw Error("cannot write " + path.string());
}

const char* radial_name(RadialModel r) {
  switch (r) {
    case RadialModel::kCarnahanStarling: return "CarnahanStarling";
    case RadialModel::kSinclairJackson: return "SinclairJackson";
    case RadialModel::kLunSavage: return "LunSavage";
    case RadialModel::kMaAhmadi: break;
  }
  return nullptr;
}

// Boundary conditions of one field: inlet, outlet, walls, and the depth patches (empty in 2-D).
std::string boundary(const std::string& inlet, const std::string& outlet, const std::string& walls, bool two_d) {
  std::string b = "boundaryField\n{\n    inlet\n    {\n" + inlet + "    }\n    outlet\n    {\n" + outlet +
                  "    }\n    walls\n    {\n" + walls + "    }\n";
  if (two_d) b += "    frontAndBack\n    {\n        type            empty;\n    }\n";
  return b + "}\n";
}

std::string vol_field(const std::string& cls, const std::string& object, const std::string& dims,
                      const std::string& internal, const std::string& bc) {
  return foam_header(cls, "0", object) + "dimensions      " + dims + ";\n\ninternalField   " + internal + ";\n\n" + bc;
}

void require_cmd(const std::string& program) {
  const std::string cmd = ". " + std::string(kBashrc) + " >/dev/null 2>&1; command -v " + program + " >/dev/null 2>&1";
  if (!fs::exists(kBashrc) || std::system(("bash -c '" + cmd + "'").c_str()) != 0)
    throw Error("`" + program + "` not found: install Debian's OpenFOAM (apt-get install openfoam; "
                "scripts/bench-tfm.sh does) - it provides " + kBashrc);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

void OpenFoamCaseOptions::validate() const {
  const char* w = "openfoam case options";
  require(steps >= 1, w, "steps", steps, ">= 1");
  require(outer_correctors >= 1, w, "outer_correctors", outer_correctors, ">= 1");
  require(std::isfinite(p_tolerance_pa) && p_tolerance_pa > 0, w, "p_tolerance_pa", p_tolerance_pa, "finite and > 0");
}

void TfmBenchOptions::validate() const {
  const char* w = "tfm bench options";
  require(steps >= 10, w, "steps", steps, ">= 10 (the first tenth is start-up)");
  require(threads >= 0, w, "threads", threads, ">= 0");
  require(!work_dir.empty(), w, "work_dir", std::string("(empty)"), "a directory");
  require(bands >= 1 && bands <= 1000, w, "bands", bands, "1 <= bands <= 1000");
}

TfmScene openfoam_comparable(const TfmScene& scene, std::vector<std::string>* changes) {
  TfmScene s = scene;
  auto note = [&](const std::string& what) {
    if (changes) changes->push_back(what);
  };
  if (s.drag != TfmDrag::kErgunWenYu) {
    note("drag " + to_string(s.drag) + " -> ergun-wen-yu (v1912: GidaspowErgunWenYu)");
    s.drag = TfmDrag::kErgunWenYu;
  }
  if (s.radial == RadialModel::kMaAhmadi) {
    note("radial ma-ahmadi -> sinclair-jackson (v1912 has no Ma-Ahmadi g0)");
    s.radial = RadialModel::kSinclairJackson;
  }
  if (s.friction == FrictionModel::kPlastic) {
    note("friction plastic -> johnson-jackson (v1912 has no packing limiter of that form)");
    s.friction = FrictionModel::kJohnsonJackson;
  }
  s.validate();
  return s;
}

void write_openfoam_case(const TfmScene& scene, const std::string& dir, const OpenFoamCaseOptions& options) {
  options.validate();
  scene.validate();
  const std::string w = "tfm scene '" + scene.name + "' for OpenFOAM v1912";
  require(scene.shape == TfmShape::kBox, w, "domain.shape", to_string(scene.shape), "box (a cylinder is a mask)");
  require(scene.wall == TfmWall::kPartialSlip, w, "domain.wall", to_string(scene.wall),
          "partial-slip (OpenFOAM: no-slip solids)");
  require(scene.drag == TfmDrag::kErgunWenYu, w, "closures.drag", to_string(scene.drag),
          "ergun-wen-yu (openfoam_comparable)");
  require(radial_name(scene.radial) != nullptr, w, "closures.radial", to_string(scene.radial),
          "carnahan-starling, sinclair-jackson or lun-savage");
  require(scene.friction != FrictionModel::kPlastic, w, "closures.friction", to_string(scene.friction),
          "none or johnson-jackson");

  const int nx = scene.cells[0], ny = scene.cells[1], nz = scene.cells[2];
  const double lx = scene.size_m[0], ly = scene.size_m[1], lz = scene.size_m[2];
  const bool two_d = ny == 1;
  const fs::path d(dir);
  fs::create_directories(d);

  // Mesh: OpenFOAM x = ours x, OpenFOAM y = our z (vertical), OpenFOAM z = our y (depth).
  {
    std::ostringstream m;
    m << foam_header("dictionary", "system", "blockMeshDict") << "scale   1;\n\nvertices\n(\n"
      << "    (0 0 0)\n    (" << num(lx) << " 0 0)\n    (" << num(lx) << " " << num(lz) << " 0)\n    (0 " << num(lz)
      << " 0)\n    (0 0 " << num(ly) << ")\n    (" << num(lx) << " 0 " << num(ly) << ")\n    (" << num(lx) << " "
      << num(lz) << " " << num(ly) << ")\n    (0 " << num(lz) << " " << num(ly) << ")\n);\n\nblocks\n(\n"
      << "    hex (0 1 2 3 4 5 6 7) (" << nx << " " << nz << " " << ny << ") simpleGrading (1 1 1)\n);\n\n"
      << "edges\n(\n);\n\nboundary\n(\n"
      << "    inlet\n    {\n        type patch;\n        faces ((1 5 4 0));\n    }\n"
      << "    outlet\n    {\n        type patch;\n        faces ((3 7 6 2));\n    }\n"
      << "    walls\n    {\n        type wall;\n        faces ((0 4 7 3) (2 6 5 1)"
      << (two_d ? "" : " (0 3 2 1) (4 5 6 7)") << ");\n    }\n";
    if (two_d) m << "    frontAndBack\n    {\n        type empty;\n        faces ((0 3 2 1) (4 5 6 7));\n    }\n";
    m << ");\n\nmergePatchPairs\n(\n);\n";
    write_text(d / "system" / "blockMeshDict", m.str());
  }
  const double dt = scene.dt_s, end = options.steps * scene.dt_s;
  {
    std::ostringstream c;
    c << foam_header("dictionary", "system", "controlDict") << "application     twoPhaseEulerFoam;\n"
      << "startFrom       startTime;\nstartTime       0;\nstopAt          endTime;\nendTime         " << num(end)
      << ";\ndeltaT          " << num(dt) << ";\nwriteControl    timeStep;\nwriteInterval   " << options.steps
      << ";\npurgeWrite      0;\nwriteFormat     ascii;\nwritePrecision  8;\nwriteCompression off;\n"
      << "timeFormat      general;\ntimePrecision   8;\nrunTimeModifiable no;\nadjustTimeStep  no;\n";
    write_text(d / "system" / "controlDict", c.str());
  }
  write_text(d / "system" / "fvSchemes",
             foam_header("dictionary", "system", "fvSchemes") +
                 "ddtSchemes\n{\n    default     Euler;\n}\n\ngradSchemes\n{\n    default     Gauss linear;\n}\n\n"
                 "divSchemes\n{\n    default                         none;\n"
                 "    \"div\\(phi,alpha.*\\)\"            Gauss vanLeer;\n"
                 "    \"div\\(phir,alpha.*\\)\"           Gauss vanLeer;\n"
                 "    \"div\\(alphaRhoPhi.*,U.*\\)\"      Gauss limitedLinearV 1;\n"
                 "    \"div\\(phi.*,U.*\\)\"              Gauss limitedLinearV 1;\n"
                 "    \"div\\(alphaRhoPhi.*,(h|e).*\\)\"  Gauss limitedLinear 1;\n"
                 "    \"div\\(alphaRhoPhi.*,K.*\\)\"      Gauss limitedLinear 1;\n"
                 "    \"div\\(alphaPhi.*,p\\)\"           Gauss limitedLinear 1;\n"
                 "    div(alphaRhoPhi.particles,Theta.particles) Gauss limitedLinear 1;\n"
                 "    div((((alpha.air*thermo:rho.air)*nuEff.air)*dev2(T(grad(U.air))))) Gauss linear;\n"
                 "    div((((thermo:rho.particles*nut.particles)*dev2(T(grad(U.particles))))+(((thermo:rho.particles*"
                 "lambda.particles)*div(phi.particles))*I))) Gauss linear;\n}\n\n"
                 "laplacianSchemes\n{\n    default     Gauss linear uncorrected;\n    bounded     Gauss linear "
                 "uncorrected;\n}\n\ninterpolationSchemes\n{\n    default     linear;\n}\n\n"
                 "snGradSchemes\n{\n    default     uncorrected;\n    bounded     uncorrected;\n}\n");
  {
    std::ostringstream s;
    const std::string smooth = "        solver          smoothSolver;\n        smoother        symGaussSeidel;\n";
    s << foam_header("dictionary", "system", "fvSolution") << "solvers\n{\n    \"alpha.*\"\n    {\n"
      << "        nAlphaCorr      1;\n        nAlphaSubCycles 2;\n        smoothLimiter   0.1;\n"
      << "        implicitPhasePressure yes;\n" << smooth
      << "        tolerance       1e-9;\n        relTol          0;\n        minIter         1;\n    }\n"
      << "    p_rgh\n    {\n        solver          GAMG;\n        smoother        DIC;\n        tolerance       "
      << num(options.p_tolerance_pa) << ";\n        relTol          0;\n    }\n"
      << "    p_rghFinal\n    {\n        $p_rgh;\n        relTol          0;\n    }\n";
    for (const char* eq : {"\"U.*\"", "\"(h|e).*\"", "\"Theta.*\""})
      s << "    " << eq << "\n    {\n" << smooth
        << "        tolerance       1e-6;\n        relTol          0;\n        minIter         1;\n    }\n";
    s << "}\n\nPIMPLE\n{\n    nOuterCorrectors    " << options.outer_correctors
      << ";\n    nCorrectors         1;\n    nNonOrthogonalCorrectors 0;\n}\n\n"
      << "relaxationFactors\n{\n    equations\n    {\n        \".*\"            1;\n    }\n}\n";
    write_text(d / "system" / "fvSolution", s.str());
  }

  // constant/
  write_text(d / "constant" / "g", foam_header("uniformDimensionedVectorField", "constant", "g") +
                                       "dimensions      [0 1 -2 0 0 0 0];\nvalue           (0 -9.81 0);\n");
  {
    std::ostringstream p;
    p << foam_header("dictionary", "constant", "phaseProperties") << "phases (particles air);\n\n"
      << "particles\n{\n    diameterModel constant;\n    constantCoeffs\n    {\n        d               "
      << num(scene.diameter_m) << ";\n    }\n    alphaMax        " << num(scene.eps_s_max)
      << ";\n    residualAlpha   1e-6;\n}\n\n"
      << "air\n{\n    diameterModel constant;\n    constantCoeffs\n    {\n        d               1;\n    }\n"
      << "    residualAlpha   0;\n}\n\n"
      << "blending\n{\n    default\n    {\n        type            none;\n        continuousPhase air;\n    }\n}\n\n"
      << "sigma\n(\n    (particles and air) 0\n);\n\naspectRatio\n(\n);\n\n"
      << "drag\n(\n    (particles in air)\n    {\n        type            GidaspowErgunWenYu;\n"
      << "        residualRe      1e-3;\n        swarmCorrection\n        {\n            type        none;\n"
      << "        }\n    }\n);\n\nvirtualMass\n(\n);\n\n"
      << "heatTransfer\n(\n    (particles in air)\n    {\n        type            RanzMarshall;\n"
      << "        residualAlpha   1e-3;\n    }\n);\n\nlift\n(\n);\n\nwallLubrication\n(\n);\n\n"
      << "turbulentDispersion\n(\n);\n\npMin            " << num(0.1 * scene.pressure_pa()) << ";\n";
    write_text(d / "constant" / "phaseProperties", p.str());
  }
  write_text(d / "constant" / "turbulenceProperties.air",
             foam_header("dictionary", "constant", "turbulenceProperties.air") + "simulationType  laminar;\n");
  {
    const JohnsonJacksonOptions jj;  // the same constants as ours (closures.hpp)
    std::ostringstream t;
    t << foam_header("dictionary", "constant", "turbulenceProperties.particles") << "simulationType  RAS;\n\nRAS\n{\n"
      << "    RASModel kineticTheory;\n    turbulence      on;\n    printCoeffs     on;\n\n"
      << "    kineticTheoryCoeffs\n    {\n        equilibrium             off;\n        e                       "
      << num(scene.restitution) << ";\n        alphaMax                " << num(scene.eps_s_max)
      << ";\n        alphaMinFriction        "
      << num(scene.friction == FrictionModel::kJohnsonJackson ? jj.eps_s_min : scene.eps_s_max)
      << ";\n        residualAlpha           1e-4;\n        viscosityModel          Gidaspow;\n"
      << "        conductivityModel       Gidaspow;\n        granularPressureModel   Lun;\n"
      << "        frictionalStressModel   JohnsonJackson;\n        radialModel             "
      << radial_name(scene.radial) << ";\n\n        JohnsonJacksonCoeffs\n        {\n            Fr                      "
      << num(scene.friction == FrictionModel::kJohnsonJackson ? jj.fr_pa : 0.0) << ";\n            eta                     "
      << num(jj.eta) << ";\n            p                       " << num(jj.p) << ";\n            phi                     "
      << num(jj.phi_deg) << ";\n            alphaDeltaMin           " << num(jj.delta_min)
      << ";\n        }\n    }\n\n    phasePressureCoeffs\n    {\n        preAlphaExp     500;\n        expMax          1000;\n"
      << "        alphaMax        " << num(scene.eps_s_max) << ";\n        g0              1000;\n    }\n}\n";
    write_text(d / "constant" / "turbulenceProperties.particles", t.str());
  }
  const auto thermo = [&](const std::string& phase, const std::string& eos, double mol_weight, double cp,
                          double mu, double pr) {
    std::ostringstream t;
    t << foam_header("dictionary", "constant", "thermophysicalProperties." + phase) << "thermoType\n{\n"
      << "    type            heRhoThermo;\n    mixture         pureMixture;\n    transport       const;\n"
      << "    thermo          hConst;\n    equationOfState " << eos << ";\n    specie          specie;\n"
      << "    energy          sensibleInternalEnergy;\n}\n\nmixture\n{\n    specie\n    {\n        molWeight   "
      << num(mol_weight) << ";\n    }\n";
    if (eos == "rhoConst") t << "    equationOfState\n    {\n        rho         " << num(scene.density_kg_m3) << ";\n    }\n";
    t << "    thermodynamics\n    {\n        Cp          " << num(cp) << ";\n        Hf          0;\n    }\n"
      << "    transport\n    {\n        mu          " << num(mu) << ";\n        Pr          " << num(pr)
      << ";\n    }\n}\n";
    write_text(d / "constant" / ("thermophysicalProperties." + phase), t.str());
  };
  const double molar_g = (scene.molar_mass_kg_mol > 0 ? scene.molar_mass_kg_mol : 0.0280134) * 1e3;
  thermo("air", "perfectGas", molar_g, 1007.0, scene.gas_viscosity_pa_s(), 0.7);
  thermo("particles", "rhoConst", 100.0, 6000.0, 0.0, 1.0);

  // 0/: the initial bed from the same builder as ours.
  TfmSolver solver(tfm_options(scene, 1));
  set_initial_state(scene, solver);
  const long n = solver.cell_count();
  std::ostringstream alpha_s, alpha_g;
  alpha_s << "nonuniform List<scalar>\n" << n << "\n(\n";
  alpha_g << "nonuniform List<scalar>\n" << n << "\n(\n";
  // OpenFOAM cell (i, j, k) = ours (ix, iz, iy): x fastest, then our z, then our y.
  for (int iy = 0; iy < ny; ++iy)
    for (int iz = 0; iz < nz; ++iz)
      for (int ix = 0; ix < nx; ++ix) {
        const double es = solver.eps_s()[static_cast<std::size_t>((static_cast<long>(iz) * ny + iy) * nx + ix)];
        alpha_s << num(es) << "\n";
        alpha_g << num(1.0 - es) << "\n";
      }
  alpha_s << ")";
  alpha_g << ")";
  const std::string zero_grad = "        type            zeroGradient;\n";
  const std::string dimless = "[0 0 0 0 0 0 0]";
  write_text(d / "0" / "alpha.particles",
             vol_field("volScalarField", "alpha.particles", dimless, alpha_s.str(),
                       boundary(zero_grad, zero_grad, zero_grad, two_d)));
  write_text(d / "0" / "alpha.air",
             vol_field("volScalarField", "alpha.air", dimless, alpha_g.str(),
                       boundary(zero_grad, zero_grad, zero_grad, two_d)));
  const double u = scene.superficial_velocity_m_s();
  const std::string u_in = "uniform (0 " + num(u) + " 0)";
  write_text(d / "0" / "U.air",
             vol_field("volVectorField", "U.air", "[0 1 -1 0 0 0 0]", "uniform (0 " + num(u) + " 0)",
                       boundary("        type            interstitialInletVelocity;\n        inletVelocity   " + u_in +
                                    ";\n        alpha           alpha.air;\n        value           " + u_in + ";\n",
                                "        type            pressureInletOutletVelocity;\n        phi             phi.air;\n"
                                "        value           " + u_in + ";\n",
                                "        type            noSlip;\n", two_d)));
  const std::string zero_u = "        type            fixedValue;\n        value           uniform (0 0 0);\n";
  // Our walls: Johnson-Jackson partial slip with the scene's specularity; v1912 has the same condition.
  const std::string jj_u = "        type            JohnsonJacksonParticleSlip;\n        specularityCoefficient " +
                           num(scene.specularity) + ";\n        value           uniform (0 0 0);\n";
  write_text(d / "0" / "U.particles", vol_field("volVectorField", "U.particles", "[0 1 -1 0 0 0 0]", "uniform (0 0 0)",
                                                boundary(zero_u, zero_u, jj_u, two_d)));
  const std::string p0 = num(scene.pressure_pa());
  const std::string calc = "        type            calculated;\n        value           uniform " + p0 + ";\n";
  write_text(d / "0" / "p", vol_field("volScalarField", "p", "[1 -1 -2 0 0 0 0]", "uniform " + p0,
                                      boundary(calc, calc, calc, two_d)));
  const std::string ffp = "        type            fixedFluxPressure;\n        value           uniform " + p0 + ";\n";
  write_text(d / "0" / "p_rgh",
             vol_field("volScalarField", "p_rgh", "[1 -1 -2 0 0 0 0]", "uniform " + p0,
                       boundary(ffp,
                                "        type            prghPressure;\n        p               uniform " + p0 +
                                    ";\n        value           uniform " + p0 + ";\n",
                                ffp, two_d)));
  const std::string th = num(scene.theta_initial_m2_s2);
  write_text(d / "0" / "Theta.particles",
             vol_field("volScalarField", "Theta.particles", "[0 2 -2 0 0 0 0]", "uniform " + th,
                       boundary("        type            fixedValue;\n        value           uniform " + th + ";\n",
                                zero_grad, zero_grad, two_d)));
  const std::string tk = num(scene.temperature_k);
  const std::string fixed_t = "        type            fixedValue;\n        value           uniform " + tk + ";\n";
  const std::string out_t = "        type            inletOutlet;\n        phi             phi.air;\n"
                            "        inletValue      uniform " + tk + ";\n        value           uniform " + tk + ";\n";
  write_text(d / "0" / "T.air", vol_field("volScalarField", "T.air", "[0 0 0 1 0 0 0]", "uniform " + tk,
                                          boundary(fixed_t, out_t, zero_grad, two_d)));
  write_text(d / "0" / "T.particles", vol_field("volScalarField", "T.particles", "[0 0 0 1 0 0 0]", "uniform " + tk,
                                                boundary(zero_grad, zero_grad, zero_grad, two_d)));
  const std::string calc0 = "        type            calculated;\n        value           uniform 0;\n";
  write_text(d / "0" / "nut.particles", vol_field("volScalarField", "nut.particles", "[0 2 -1 0 0 0 0]", "uniform 0",
                                                  boundary(calc0, calc0, calc0, two_d)));
  write_text(d / "0" / "alphat.particles",
             vol_field("volScalarField", "alphat.particles", "[1 -1 -1 0 0 0 0]", "uniform 0",
                       boundary(calc0, calc0, calc0, two_d)));
}

double OpenFoamLog::cell_steps_per_s(long cells) const {
  const long n = steps();
  if (n < 10) return 0.0;
  const long first = n / 10;
  const double cpu = execution_s[static_cast<std::size_t>(n - 1)] - execution_s[static_cast<std::size_t>(first - 1)];
  return cpu > 0 ? static_cast<double>(cells) * static_cast<double>(n - first) / cpu : 0.0;
}

OpenFoamLog parse_openfoam_log(const std::string& text, const std::string& name) {
  OpenFoamLog log;
  std::istringstream in(text);
  std::string line;
  bool open_step = false;
  while (std::getline(in, line)) {
    if (line.rfind("Time = ", 0) == 0) {
      if (open_step) throw DataError(name + ": step at " + line + " follows a step without ExecutionTime");
      log.time_s.push_back(std::strtod(line.c_str() + 7, nullptr));
      open_step = true;
    } else if (line.rfind("ExecutionTime = ", 0) == 0) {
      if (open_step) {
        log.execution_s.push_back(std::strtod(line.c_str() + 16, nullptr));
        open_step = false;
      }
    } else if (line.rfind("PIMPLE: iteration ", 0) == 0) {
      ++log.outer_iterations;
    } else if (line == "End") {
      log.ended = true;
    }
  }
  if (open_step) log.time_s.pop_back();  // the last step did not finish
  if (log.time_s.empty()) throw DataError(name + ": no completed time step (\"Time = \" ... \"ExecutionTime = \")");
  return log;
}

BedProfile bed_profile(const std::vector<double>& eps_s, const std::array<int, 3>& cells,
                       const std::array<double, 3>& size_m, int bands) {
  const long nx = cells[0], ny = cells[1], nz = cells[2];
  require(static_cast<long>(eps_s.size()) == nx * ny * nz, "bed profile", "eps_s size", static_cast<long>(eps_s.size()),
          "= cells");
  require(bands >= 1, "bed profile", "bands", bands, ">= 1");
  std::vector<double> layer(static_cast<std::size_t>(nz), 0.0);
  for (long iz = 0; iz < nz; ++iz)
    for (long c = iz * nx * ny; c < (iz + 1) * nx * ny; ++c) layer[static_cast<std::size_t>(iz)] += eps_s[static_cast<std::size_t>(c)];
  const double h = size_m[2] / static_cast<double>(nz);
  BedProfile p;
  double total = 0;
  for (double l : layer) total += l;
  double below = 0;
  p.bed_height_m = size_m[2];
  for (long iz = 0; iz < nz; ++iz) {
    const double l = layer[static_cast<std::size_t>(iz)];
    if (total > 0 && below + l >= 0.99 * total) {
      p.bed_height_m = h * (static_cast<double>(iz) + (0.99 * total - below) / l);  // linear within the layer
      break;
    }
    below += l;
  }
  p.band_height_m = size_m[2] / bands;
  p.band_eps_s.assign(static_cast<std::size_t>(bands), 0.0);
  std::vector<double> weight(static_cast<std::size_t>(bands), 0.0);
  for (long iz = 0; iz < nz; ++iz) {
    const int b = std::min(bands - 1, static_cast<int>((static_cast<double>(iz) + 0.5) * h / p.band_height_m));
    p.band_eps_s[static_cast<std::size_t>(b)] += layer[static_cast<std::size_t>(iz)];
    weight[static_cast<std::size_t>(b)] += static_cast<double>(nx * ny);
  }
  for (int b = 0; b < bands; ++b)
    if (weight[static_cast<std::size_t>(b)] > 0) p.band_eps_s[static_cast<std::size_t>(b)] /= weight[static_cast<std::size_t>(b)];
  return p;
}

TfmBenchResult run_tfm_bench(const TfmScene& scene_in, const TfmBenchOptions& options) {
  options.validate();
  TfmBenchResult r;
  const TfmScene scene = openfoam_comparable(scene_in, &r.closure_changes);
  r.scene = scene.name;
  r.cells = static_cast<long>(scene.cells[0]) * scene.cells[1] * scene.cells[2];
  r.dt_s = scene.dt_s;
  const double end = options.steps * scene.dt_s;

  // Ours: the same simulated time (the control may take more steps than OpenFOAM's fixed dt).
  {
    TfmSolver solver(tfm_options(scene, options.threads));
    set_initial_state(scene, solver);
    const auto t0 = std::chrono::steady_clock::now();
    solver.advance_to(end);
    TfmBenchSide& s = r.ours;
    s.code = "libect";
    s.command = "ect tfm bench (in process, " + std::to_string(options.threads) + " thread(s))";
    s.steps = solver.summary().steps;
    s.simulated_s = solver.time_s();
    s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.cell_steps_per_s = solver.summary().cell_steps_per_s;
    s.outer_iterations_per_step =
        s.steps > 0 ? static_cast<double>(s.steps + solver.summary().rejected_steps) / static_cast<double>(s.steps) : 0;
    s.profile = bed_profile(solver.eps_s(), scene.cells, scene.size_m, options.bands);
  }
  if (!options.openfoam) return r;

  require_cmd("blockMesh");
  require_cmd("twoPhaseEulerFoam");
  const fs::path dir = fs::absolute(fs::path(options.work_dir) / ("openfoam-" + scene.name));
  fs::remove_all(dir);
  OpenFoamCaseOptions co;
  co.steps = options.steps;
  write_openfoam_case(scene, dir.string(), co);
  r.case_dir = dir.string();
  const auto run = [&](const std::string& program) {
    const fs::path log = dir / ("log." + program);
    const std::string cmd = "cd '" + dir.string() + "' && . " + kBashrc + " >/dev/null 2>&1 && " + program + " > '" +
                            log.string() + "' 2>&1";
    const int status = std::system(("bash -c \"" + cmd + "\"").c_str());
    if (status != 0)
      throw Error("OpenFOAM `" + program + "` failed (exit status " + std::to_string(status) + "); see " + log.string());
    return read_text(log.string());
  };
  run("blockMesh");
  const std::string text = run("twoPhaseEulerFoam");
  const OpenFoamLog log = parse_openfoam_log(text, (dir / "log.twoPhaseEulerFoam").string());
  TfmBenchSide s;
  s.code = "openfoam";
  s.command = "twoPhaseEulerFoam (OpenFOAM v1912, serial) in " + dir.string();
  s.steps = log.steps();
  s.simulated_s = log.time_s.back();
  s.wall_s = log.execution_s.back();
  s.cell_steps_per_s = log.cell_steps_per_s(r.cells);
  s.outer_iterations_per_step = static_cast<double>(log.outer_iterations) / static_cast<double>(log.steps());
  // The last time directory, written at the end.
  std::string last;
  double last_t = -1;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_directory()) continue;
    char* stop = nullptr;
    const std::string name = e.path().filename().string();
    const double t = std::strtod(name.c_str(), &stop);
    if (stop && *stop == '\0' && t > last_t) {
      last_t = t;
      last = e.path().string();
    }
  }
  if (last_t <= 0) throw DataError(dir.string() + ": no time directory written by twoPhaseEulerFoam");
  const std::vector<double> of = import::read_internal_field(last + "/alpha.particles", r.cells);
  // Back to our cell order (OpenFOAM: x, our z, our y).
  const int nx = scene.cells[0], ny = scene.cells[1], nz = scene.cells[2];
  std::vector<double> ours_order(of.size());
  for (int iy = 0; iy < ny; ++iy)
    for (int iz = 0; iz < nz; ++iz)
      for (int ix = 0; ix < nx; ++ix)
        ours_order[static_cast<std::size_t>((static_cast<long>(iz) * ny + iy) * nx + ix)] =
            of[static_cast<std::size_t>((static_cast<long>(iy) * nz + iz) * nx + ix)];
  s.profile = bed_profile(ours_order, scene.cells, scene.size_m, options.bands);
  r.openfoam = s;
  return r;
}

}  // namespace ect::sim::tfm
