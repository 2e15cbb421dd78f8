#pragma once
// The answer of a fluidised-bed simulation (DPM or TFM) after its start-up time: what a
// simplification of a scene must be measured against, and what `ect compare` overlays with ECT.
#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "ect/io/simulation_file.hpp"

namespace ect::sim {

// Bed pressure drop and bed height statistics, and the gas fraction of the bed cells (domain cells
// whose centre lies below that frame's bed height; masked cells are skipped) as a PDF with bin 0.01.
struct SceneAnswer {
  double from_s = 0;                      // start of the statistics (the scene's start-up time)
  long frames = 0, pressure_samples = 0;  // used
  double pressure_drop_mean_pa = 0, pressure_drop_std_pa = 0;  // p_bottom - p_top
  double bed_height_mean_m = 0, bed_height_std_m = 0;
  double bed_gas_fraction_mean = 0;
  double emulsion_peak = 0;         // mode of the 3-bin smoothed PDF in [0.35, 0.70]
  double fraction_above_0_9 = 0;    // share of bed-cell values above 0.9 (bubbles)
  std::vector<double> pdf;          // density per bin, bins [k/100, (k+1)/100), k = 0..100 (1.0 in the last)
};

// The answer of a simulation file's data from `from_s` on (the run stores it in its summary).
SceneAnswer scene_answer(const io::SimulationFile& file, double from_s);

// The answer as the run summaries store it ("answer": from_s, frames, ..., pdf_bin, pdf).
nlohmann::json answer_json(const SceneAnswer& answer);

}  // namespace ect::sim
