#pragma once
// Two-point normalisation of raw capacitances, thesis section 3.3, eq. 3.3:
//   C_n = (C - C_L) / (C_H - C_L),
// C_L = empty vessel (gas only), C_H = packed bed, per pair. C_n = 0 for the empty
// vessel and 1 for the packed bed. Implemented as C_n = (C - offset) * scale with the
// per-pair offset = C_L [F] and scale = 1 / (C_H - C_L) [1/F] computed once, so a
// block (pairs x frames, one column per frame, pair order (1,2),(1,3)..(E-1,E))
// is normalised in one pass without per-frame allocation.
#include <Eigen/Core>
#include <string>
#include <utility>

#include "ect/data/calibration.hpp"
#include "ect/data/recording.hpp"

namespace ect::calibration {

// Number of electrodes E with E(E-1)/2 == pair_count, or -1 if there is none.
int electrode_count_for_pairs(long pair_count);
// Electrodes (a, b), 0-based, a < b, of pair `pair_index` in the order (1,2),(1,3)..(E-1,E).
std::pair<int, int> pair_electrodes(int electrode_count, int pair_index);
// "(a,b)" with 1-based electrode numbers, as used in every message; "#<index>" if
// electrode_count does not describe the pair index.
std::string pair_label(int electrode_count, int pair_index);

class Normaliser {
 public:
  // Throws DataError (naming plane and pair "(a,b)") if C_L and C_H differ in size,
  // are non-finite, or C_H <= C_L on any pair.
  explicit Normaliser(const data::PlaneCalibration& plane);

  int pair_count() const { return static_cast<int>(offset_.size()); }
  const std::string& plane_name() const { return plane_name_; }
  const Eigen::VectorXd& offset() const { return offset_; }  // C_L per pair [F]
  const Eigen::VectorXd& scale() const { return scale_; }    // 1 / (C_H - C_L) per pair [1/F]

  double normalise(int pair, double c) const { return (c - offset_[pair]) * scale_[pair]; }
  // In place. Rows must equal pair_count() (DataError otherwise).
  void apply(Eigen::Ref<Eigen::MatrixXd> block) const;
  // Into `out` of the same shape as `raw` (DataError otherwise); no allocation.
  void apply(const Eigen::Ref<const Eigen::MatrixXd>& raw, Eigen::Ref<Eigen::MatrixXd> out) const;
  void apply(const Eigen::Ref<const Eigen::MatrixXd>& raw, Eigen::Ref<Eigen::MatrixXf> out) const;

 private:
  void check_shape(Eigen::Index raw_rows, Eigen::Index raw_cols, Eigen::Index out_rows, Eigen::Index out_cols) const;
  std::string plane_name_;
  Eigen::VectorXd offset_;
  Eigen::VectorXd scale_;
};

// Checks that a recording can be used with a calibration: same electrode count,
// same sensor hash (when both are recorded) and a calibration plane for every
// recording plane. Throws DataError naming `where`, the mismatching values / plane.
void check_compatible(const data::Recording& recording, const data::Calibration& calibration,
                      const std::string& where);

}  // namespace ect::calibration
