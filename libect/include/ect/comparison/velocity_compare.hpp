#pragma once
// Twin-plane velocity of a tomogram against the rise velocity of the simulation's bubbles
// (design note section 3.5; issue "ECT versus simulation"; docs/compare.md "Velocity").
//
// ECT side: the plane-average cross-correlation velocity v_ECT = (z_upper - z_lower) / delay
//   (analysis/cross_correlation.hpp, thesis section 6.3.3) of the tomogram, and of the truth
//   tomogram when given (the same field at pixel resolution: no reconstruction, no noise).
// Simulation side: bubbles detected in every frame of the window with the DPM analytics'
//   rule (analysis/bubbles.hpp, thesis eqs. 4.6-4.7, cut at the bed height h(t)), matched
//   between consecutive frames; the rise velocity of a pair is its centroid's dz/dt. Pairs
//   whose mean centroid height lies in the bed slab between the two planes count.
// Geometry: the synthetic chain maps a sensor height z_p (above the distributor) to the bed
//   height z_bed = lo_z + z_p / s and keeps time, so a bed velocity v appears to the sensor
//   as s v (s = length_scale, sensor length per bed length: H0_rig / H0_bed for
//   `ect synth --height-map relative`, the map's s for `--height-map scale`). The comparison
//   is made in sensor units: ratio = v_ECT / (s v_sim). The twin-plane velocity measures
//   the delay of plane-average voidage, which is dominated by the larger, faster bubbles;
//   the bubble mean weights every tracked pair equally, so a ratio above 1 is expected in
//   a bed with a wide bubble-size distribution and is reported, not corrected.
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "ect/analysis/bubbles.hpp"
#include "ect/analysis/cross_correlation.hpp"
#include "ect/data/tomogram.hpp"
#include "ect/io/simulation_file.hpp"

namespace ect::comparison {

struct VelocityCompareOptions {
  std::string lower_plane, upper_plane;  // "" = the tomogram's first two planes (by height)
  // s, sensor length per bed length, > 0; NaN = from the truth tomogram's provenance
  // (length_scale_from_provenance), else the comparison is skipped with a note.
  double length_scale = std::numeric_limits<double>::quiet_NaN();
  analysis::BubbleOptions bubbles;
  analysis::CcfOptions ccf;
  double solids_quantile = 0.99;  // bed height by the solids volume when the file has no series
  void validate() const;          // OptionError naming the field
};

struct VelocityComparison {
  std::string lower_plane, upper_plane;
  double length_scale = 0.0;               // s used
  std::string length_scale_source;         // "option" | "truth provenance"
  double bed_lower_m = 0.0, bed_upper_m = 0.0;  // plane heights in the bed, above the grid bottom [m]
  analysis::VelocityAnalysis tomogram;     // sensor units
  std::optional<analysis::VelocityAnalysis> truth;
  long simulation_frames = 0;
  long simulation_bubbles = 0;             // detections in all frames
  long simulation_pairs = 0;               // matched pairs between the planes' bed heights
  double simulation_rise_velocity_m_s = std::numeric_limits<double>::quiet_NaN();  // mean dz/dt, bed units
  double simulation_rise_velocity_std_m_s = std::numeric_limits<double>::quiet_NaN();
  double simulation_rise_velocity_sensor_m_s = std::numeric_limits<double>::quiet_NaN();  // s x mean
  double ratio = std::numeric_limits<double>::quiet_NaN();  // tomogram velocity / sensor-unit bubble velocity
  std::string note;                        // why a number is NaN, "" otherwise
};

// s from the provenance of a truth tomogram written by `ect synth --from-sim`: "heights
// relative H0 A m / B m" gives B / A, "heights scale 1/s" the map's "s=V"; nullopt when the
// provenance holds neither.
std::optional<double> length_scale_from_provenance(const std::string& provenance);

// The comparison over the tomogram frames [tomogram_begin, tomogram_end) and the simulation
// frames [sim_begin, sim_end) held in `sim` (columns of its porosity and frame_time_s).
// `truth_begin` is the truth's first frame of the same window. Throws OptionError (options,
// planes) and DataError (tomogram without plane heights). A velocity that the data do not
// give (no valid correlation peak, no bubble pair between the planes, unknown s) is NaN
// with the reason in `note`.
VelocityComparison compare_velocity(const data::Tomogram& tomo, long tomogram_begin, long tomogram_end,
                                    const io::SimulationFile& sim, long sim_begin, long sim_end,
                                    const data::Tomogram* truth, long truth_begin, const VelocityCompareOptions& options);

nlohmann::json to_json(const VelocityComparison& v);

}  // namespace ect::comparison
