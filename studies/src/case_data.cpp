// Inputs of one study case: sensitivity matrix on its mesh, FD phantom data on the data
// mesh, truths and noisy normalised frames (study_internal.hpp).
#include <algorithm>
#include <cstdint>

#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "study_internal.hpp"

namespace ect::studies::internal {
namespace {

geometry::Sensor load_case_sensor(const StudyCase& c) {
  auto s = geometry::load_sensor(c.sensor_file);
  if (c.particle_permittivity > 0) s.particle_permittivity = c.particle_permittivity;
  s.validate();
  return s;
}

}  // namespace

forward::MeshOptions mesh_for(const geometry::Sensor& s, double spacing_pixels) {
  forward::MeshOptions m;
  m.spacing_m = spacing_pixels * 2.0 * s.pipe_inner_radius_m / s.grid_size;
  return m;
}

CaseData prepare_case(const StudyOptions& options, std::size_t ci, const std::vector<MethodSetting>& settings,
                      const StageReport& report) {
  const StudyCase& sc = options.cases[ci];
  const int np = static_cast<int>(options.phantoms.size());
  CaseData cd;
  cd.sensor = load_case_sensor(sc);
  const geometry::PixelGrid grid(cd.sensor);
  CaseInfo& info = cd.info;
  info.name = sc.name;
  info.sensor_name = cd.sensor.name;
  info.sensor_file = sc.sensor_file;
  info.electrodes = cd.sensor.electrode_count;
  info.pairs = cd.sensor.pair_count();
  info.pixels = grid.mask_count();
  info.eps_low = cd.sensor.empty_permittivity;
  info.eps_high = cd.sensor.full_permittivity();
  info.packing_fraction = cd.sensor.packing_fraction;
  info.pixel_size_m = grid.pixel_size();

  // Sensitivity matrix on its own mesh.
  report(0.0, sc.name + ": sensitivity matrix");
  {
    const auto mesh = mesh_for(cd.sensor, options.sensitivity_spacing_pixels);
    const auto t0 = Clock::now();
    const forward::ForwardSolver solver(cd.sensor, mesh);
    const auto s = sensitivity::build_sensitivity(solver);
    info.sensitivity_seconds = seconds_since(t0);
    info.sensitivity_spacing_m = mesh.spacing_m;
    info.sensitivity_nodes = solver.mesh().node_count();
    cd.s = pipeline::masked_sensitivity(s);
    // Only when swept: it throws for a sensor with a non-positive row sum, which must not
    // stop a textbook-only study.
    if (std::any_of(settings.begin(), settings.end(), [](const MethodSetting& st) { return st.secant_rows(); }))
      cd.s_secant = pipeline::masked_sensitivity(s, pipeline::RowScaling::kSecant);
  }
  // FD data on the data mesh (a different spacing: the data are never S K).
  report(0.1, sc.name + ": FD phantom solves");
  const auto data_mesh = mesh_for(cd.sensor, options.data_spacing_pixels);
  cd.data_solver = std::make_unique<const forward::ForwardSolver>(cd.sensor, data_mesh);
  {
    const auto t0 = Clock::now();
    cd.reference = sim::fd_reference(*cd.data_solver, info.eps_low, info.eps_high);
    cd.c_clean = sim::fd_capacitances_batch(*cd.data_solver, options.phantoms, info.eps_low, info.eps_high);
    info.data_seconds = seconds_since(t0);
    info.data_solves = np + 2;
    info.data_spacing_m = data_mesh.spacing_m;
    info.data_nodes = cd.data_solver->mesh().node_count();
  }
  for (const auto& ph : options.phantoms) cd.truth.push_back(sim::truth_masked(ph, grid));
  for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
    const double level = options.noise_levels[ni];
    const int r = level > 0 ? options.noise_realisations : 1;
    Eigen::MatrixXd c(cd.c_clean.rows(), static_cast<Eigen::Index>(np) * r);
    for (int j = 0; j < np; ++j)
      for (int k = 0; k < r; ++k) c.col(j * r + k) = cd.c_clean.col(j);
    const std::uint64_t seed = options.seed + 1000003ULL * (ci + 1) + 7919ULL * (ni + 1);
    c = sim::add_noise(c, cd.reference.c_low, cd.reference.c_high, level, seed);
    cd.cn.push_back(sim::normalised_capacitance(c, cd.reference.c_low, cd.reference.c_high));
    cd.realisations.push_back(r);
  }
  return cd;
}

}  // namespace ect::studies::internal
