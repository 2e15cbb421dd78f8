#pragma once
// Synthetic calibrations and runs for the calibration tests (12 electrodes, 66 pairs).
#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"

namespace ect_test {

inline constexpr int kElectrodes = 12;
inline constexpr int kPairs = 66;

// C_L between 5 and 200 fF, span C_H - C_L between 10 % and 40 % of C_L.
inline ect::data::Calibration make_calibration(int planes, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> cl(5e-15, 200e-15);
  std::uniform_real_distribution<double> rel(0.1, 0.4);
  ect::data::Calibration cal;
  cal.sensor_name = "synthetic";
  cal.electrode_count = kElectrodes;
  for (int p = 0; p < planes; ++p) {
    ect::data::PlaneCalibration pc;
    pc.name = "P" + std::to_string(p + 1);
    pc.c_low.resize(kPairs);
    pc.c_high.resize(kPairs);
    for (int m = 0; m < kPairs; ++m) {
      pc.c_low[m] = cl(rng);
      pc.c_high[m] = pc.c_low[m] * (1.0 + rel(rng));
    }
    pc.noise_low = Eigen::VectorXd::Zero(kPairs);
    pc.noise_high = Eigen::VectorXd::Zero(kPairs);
    cal.planes.push_back(pc);
  }
  return cal;
}

struct RunSpec {
  long start_frames = 100;
  long analysis_frames = 200;
  long end_frames = 100;
  // Drifts per plane, per pair, in units of the span C_H,0 - C_L,0 (empty = none).
  std::vector<Eigen::VectorXd> start_drift;
  std::vector<Eigen::VectorXd> end_drift;
  double noise = 0.01;  // Gaussian noise, std in units of the span
  unsigned seed = 1;
};

// Packed bed at start and end (C_H,0 plus drift), a half-full bed (C_n = 0.5) in between.
inline ect::data::Recording make_run(const ect::data::Calibration& cal, const RunSpec& spec) {
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, spec.noise);
  ect::data::Recording r;
  r.sensor_name = cal.sensor_name;
  r.electrode_count = cal.electrode_count;
  r.frame_rate_hz = 100.0;
  const long f = spec.start_frames + spec.analysis_frames + spec.end_frames;
  r.time_s = Eigen::VectorXd::LinSpaced(f, 0.0, (f - 1) / 100.0);
  r.segments = {{ect::data::kSegmentPackedStart, 0, spec.start_frames},
                {ect::data::kSegmentAnalysis, spec.start_frames, spec.start_frames + spec.analysis_frames},
                {ect::data::kSegmentPackedEnd, spec.start_frames + spec.analysis_frames, f}};
  for (std::size_t p = 0; p < cal.planes.size(); ++p) {
    const auto& pc = cal.planes[p];
    const Eigen::VectorXd span = pc.c_high - pc.c_low;
    ect::data::PlaneRecording pr;
    pr.name = pc.name;
    pr.capacitance.resize(kPairs, f);
    for (long j = 0; j < f; ++j) {
      const bool start = j < spec.start_frames;
      const bool end = j >= spec.start_frames + spec.analysis_frames;
      for (int m = 0; m < kPairs; ++m) {
        double cn = (start || end) ? 1.0 : 0.5;
        if (start && p < spec.start_drift.size()) cn += spec.start_drift[p][m];
        if (end && p < spec.end_drift.size()) cn += spec.end_drift[p][m];
        pr.capacitance(m, j) = pc.c_low[m] + (cn + noise(rng)) * span[m];
      }
    }
    r.planes.push_back(pr);
  }
  return r;
}

// A constant recording (one value per pair + noise, absolute [F]).
inline ect::data::Recording make_constant(const std::vector<Eigen::VectorXd>& level, double noise_f, long frames,
                                          unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_f);
  ect::data::Recording r;
  r.sensor_name = "synthetic";
  r.electrode_count = kElectrodes;
  r.time_s = Eigen::VectorXd::LinSpaced(frames, 0.0, (frames - 1) / 100.0);
  for (std::size_t p = 0; p < level.size(); ++p) {
    ect::data::PlaneRecording pr;
    pr.name = "P" + std::to_string(p + 1);
    pr.capacitance.resize(level[p].size(), frames);
    for (long j = 0; j < frames; ++j)
      for (Eigen::Index m = 0; m < level[p].size(); ++m) pr.capacitance(m, j) = level[p][m] + noise(rng);
    r.planes.push_back(pr);
  }
  return r;
}

}  // namespace ect_test
