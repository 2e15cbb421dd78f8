#pragma once
// Synthetic simulation files with known porosity PDFs for the comparison tests.
//
// Grid 4 x 4 x 10 cells over [0, 0.04] x [0, 0.04] x [0, 0.10] m (cell height 0.01 m,
// centres at 0.005 + 0.01 iz), 10 frames at t = k / 100 s.
//   layers 0..5 (the bed): gas fraction 0.4 (emulsion), except in layers 2 and 3 the
//                          8 cells with ix < 2, which are 1.0 (a bubble);
//   layers 6..9:           1.0 (freeboard).
// Frames 0..2 (before the scene's start-up time 0.03 s) are 0.4 everywhere in the bed
// instead (no bubble), so that the window rule is visible in the PDF.
// Bed height series: `bed_height_m` at every frame time. Pressure: p_top = 8e5 Pa,
// p_bottom = p_top + 1000 +- 10 Pa alternating every 5 ms (std 10 Pa, mean 1000 Pa).
// Scene text: [time] startup_s = 0.03, [particles] packed_height_m = 0.05.
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "ect/io/simulation_file.hpp"

namespace ect::test {

inline constexpr const char* kSyntheticScene =
    "name = \"synthetic\"\n[time]\nstartup_s = 0.03\n[particles]\npacked_height_m = 0.05\n";

inline io::SimulationFile synthetic_simulation(double bed_height_m = 0.06, bool with_bed_height = true,
                                               const std::string& scene = kSyntheticScene) {
  io::SimulationFile f;
  io::SimulationHeader& h = f.header;
  h.model = io::SimulationModel::kDpm;
  h.scene_text = scene;
  h.grid.cells = {4, 4, 10};
  h.grid.lo_m = {0.0, 0.0, 0.0};
  h.grid.hi_m = {0.04, 0.04, 0.10};
  h.pressure_pa = 8e5;
  h.temperature_k = 293.15;
  h.gas_density_kg_m3 = 9.195;
  h.gas_viscosity_pa_s = 1.8e-5;
  h.superficial_velocity_m_s = 0.2;
  h.particle_diameter_m = 5e-4;
  h.particle_density_kg_m3 = 925.0;
  h.particle_count = 100;
  h.frame_interval_s = 0.01;
  h.pressure_interval_s = 0.005;
  h.provenance = "tests/comparison synthetic";
  const long frames = 10, cells = h.grid.cell_count();
  f.frame_time_s.resize(frames);
  f.porosity.resize(cells, frames);
  for (long k = 0; k < frames; ++k) {
    f.frame_time_s[k] = static_cast<double>(k) / 100.0;
    for (long iz = 0; iz < 10; ++iz)
      for (long iy = 0; iy < 4; ++iy)
        for (long ix = 0; ix < 4; ++ix) {
          double v = iz >= 6 ? 1.0 : 0.4;
          if (k >= 3 && (iz == 2 || iz == 3) && ix < 2) v = 1.0;
          f.porosity(h.grid.cell_index(ix, iy, iz), k) = v;
        }
  }
  if (with_bed_height) {
    f.bed_height_time_s = f.frame_time_s;
    f.bed_height_m = Eigen::VectorXd::Constant(frames, bed_height_m);
  }
  const long samples = 20;
  f.pressure_time_s.resize(samples);
  f.p_bottom_pa.resize(samples);
  f.p_top_pa.resize(samples);
  for (long k = 0; k < samples; ++k) {
    f.pressure_time_s[k] = static_cast<double>(k) / 200.0;
    f.p_top_pa[k] = 8e5;
    f.p_bottom_pa[k] = 8e5 + 1000.0 + (k % 2 == 0 ? 10.0 : -10.0);
  }
  f.summary = nlohmann::json::object();
  return f;
}

}  // namespace ect::test
