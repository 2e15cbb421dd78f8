#pragma once
// Synthetic rig recordings made with the full finite-difference solver.
//
// Scene (thesis section 6.2.3, Figure 6.8): a packed bed, a ramp while the gas
// flow comes up and the bed expands homogeneously, a bubbling period in which
// spherical gas bubbles rise through the measurement planes at a known
// velocity, and the packed bed again after the gas is stopped. Capacitances come
// from FD solves of the actual cross-sections (never from the linear S*K model):
// for each bubble shape, the plane cuts a disc of radius sqrt(R^2 - dz^2); the FD
// capacitances of each bubble are tabulated on a grid of disc radii and
// interpolated in disc area, then averaged over the electrode length (the
// electrodes see a 5 cm slab, not a plane). At most one bubble crosses a plane at a
// time (bubbles are scheduled so), so no superposition is assumed.
// Instrument effects: Gaussian noise, a slow linear drift and a jump (thesis
// Figure 3.6), all as fractions of each pair's C_H - C_L.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ect/data/recording.hpp"
#include "ect/forward/polar_mesh.hpp"
#include "ect/geometry/sensor.hpp"

namespace ect::sim {

struct Bubble {
  double x_m = 0, y_m = 0;   // axis position in the cross-section [m]
  double radius_m = 0.04;    // sphere radius [m]
  double t0_s = 0;           // time the bubble centre crosses the LOWER plane [s]
  int shape = 0;             // index into the tabulated shapes
};

struct SyntheticRunOptions {
  double frame_rate_hz = 100.0;
  double packed_start_s = 10.0;
  double ramp_s = 20.0;
  double bubbling_s = 60.0;
  double packed_end_s = 10.0;
  double pressure_bar = 1.0;            // absolute; sets the gas permittivity (ideal gas)
  double packed_porosity = 0.4;         // 1 - packing fraction of the sensor file is used if <= 0
  double emulsion_porosity = 0.45;      // homogeneous bed porosity while fluidised
  double bubble_velocity_m_s = 0.8;     // rise velocity (what twin-plane CCF should recover)
  double mean_bubble_interval_s = 0.35; // mean time between bubble arrivals
  double min_bubble_radius_m = 0.025;
  double max_bubble_radius_m = 0.055;
  int bubble_shapes = 6;                // distinct (position, radius) shapes tabulated with FD
  int slice_samples = 8;                // disc radii per shape in the lookup table
  int length_samples = 5;               // axial samples across the electrode length
  double noise_fraction = 0.01;         // std of Gaussian noise / (C_H - C_L)
  double drift_fraction = 0.015;        // linear drift over the whole run / (C_H - C_L)
  double jump_fraction = 0.01;          // step at jump_time_s / (C_H - C_L)
  double jump_time_s = 55.0;
  std::uint64_t seed = 20080101;
  std::vector<std::string> planes;      // two sensor planes (default: the first two)
  forward::MeshOptions mesh = [] {
    forward::MeshOptions m;
    m.spacing_m = 4e-3;
    return m;
  }();
  void validate(const geometry::Sensor& sensor) const;
};

struct SyntheticRun {
  data::Recording run;     // the recording with segments packed-start, ramp, analysis, packed-end
  data::Recording empty;   // 2 s of empty vessel at 1 bar (for `ect calibrate --empty`)
  data::Recording full;    // 2 s of packed bed at 1 bar (for `ect calibrate --full`)
  std::vector<Bubble> bubbles;
  double plane_spacing_m = 0;
  long fd_solves = 0;
  double seconds = 0;
};

// Progress: overall fraction done in [0, 1] and a stage name: "mesh", "FD solves" (moves
// with each solved permittivity map: 8 levels + bubble_shapes x (slice_samples - 1)),
// "frames", "done". Called from the calling thread or, during the solves, from one solving
// thread at a time.
using SyntheticProgressFn = std::function<void(double fraction, const char* stage)>;
SyntheticRun make_synthetic_run(const geometry::Sensor& sensor, const SyntheticRunOptions& options,
                                const SyntheticProgressFn& progress = {});

}  // namespace ect::sim
