#pragma once
// Radial porosity profile (thesis section 6.3.1, Fig. 6.11/6.12): the masked
// pixels are divided into concentric rings of equal area, i.e. equal pixel
// count (14 rings of 58 pixels for the 812-pixel 32x32 mask), and the
// time-averaged porosity of each ring is reported against the ring's mean radius.
//
// Ring membership rule (RingPartition):
//  * radius of pixel p = distance of its centre from the grid centre divided by
//    R = n/2 pixel widths, i.e. r/R in [0, ~1]: with row, col of p,
//        x = (col + 0.5 - n/2) / (n/2),   y = (n/2 - row - 0.5) / (n/2),   r = sqrt(x^2 + y^2).
//  * masked pixels are sorted by (r, flat index); pixels at exactly the same
//    radius (the 4- or 8-fold symmetric sets) are ordered by flat index, which
//    is what lets 812 pixels split into 14 x 58 although ties come in sets of 4/8.
//  * with N masked pixels and K rings, ring k (0 = centre) takes the sorted
//    positions [floor(k N / K), floor((k+1) N / K)); if K does not divide N the
//    ring sizes differ by at most one pixel, the larger rings lying outward.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "ect/analysis/window.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::analysis {

class RingPartition {
 public:
  // Throws OptionError if ring_count < 1 or > number of masked pixels, DataError
  // if mask.size() != grid_size^2.
  RingPartition(int grid_size, const std::vector<unsigned char>& mask, int ring_count);

  int ring_count() const { return static_cast<int>(rings_.size()); }
  int grid_size() const { return n_; }
  // Flat pixel indices of ring k, sorted by radius (innermost first).
  const std::vector<int>& ring(int k) const { return rings_[k]; }
  const std::vector<std::vector<int>>& rings() const { return rings_; }
  // Ring of flat pixel p, -1 outside the mask.
  int ring_of(int p) const { return ring_of_[p]; }
  // Mean r/R of the pixel centres of each ring.
  const Eigen::VectorXd& mean_radius() const { return mean_radius_; }
  // Smallest and largest pixel-centre r/R of each ring.
  const Eigen::VectorXd& min_radius() const { return min_radius_; }
  const Eigen::VectorXd& max_radius() const { return max_radius_; }
  // r/R of pixel p's centre (any pixel, masked or not).
  double radius(int p) const;

 private:
  int n_;
  std::vector<std::vector<int>> rings_;
  std::vector<int> ring_of_;
  Eigen::VectorXd mean_radius_, min_radius_, max_radius_;
};

struct RadialProfileOptions {
  int ring_count = 14;
  FrameWindow window;
  NonFinitePolicy non_finite = NonFinitePolicy::kSkip;
  void validate() const;  // ring_count >= 1 (the upper bound is checked against the mask)
};

struct RadialProfile {
  std::string plane;
  Eigen::VectorXd mean_radius;    // r/R per ring (pixel-centre mean)
  Eigen::VectorXd porosity;       // time-averaged ring porosity (mean over ring pixels and frames)
  Eigen::VectorXd porosity_std;   // std over frames of the ring-averaged porosity (population)
  std::vector<int> pixel_count;   // pixels per ring
  Eigen::VectorXd mean_image;     // time-averaged porosity per pixel (n*n, NaN outside the mask)
  long frames_used = 0;
  long frames_skipped = 0;        // frames with a non-finite masked pixel
};

RadialProfile radial_profile(const data::Tomogram& tomo, const std::string& plane,
                             const RadialProfileOptions& options);

// The radial profile accumulated block by block (per-pixel time sums and per-ring
// shifted moments, frame by frame as radial_profile, which is this over the whole
// window: the same bits for any split into blocks). Memory: n*n + 3 rings doubles.
class RadialAccumulator {
 public:
  // Validates the options; OptionError / DataError as RingPartition.
  RadialAccumulator(std::string plane, const RadialProfileOptions& options, int grid_size,
                    const std::vector<unsigned char>& mask);
  // Frames first_frame .. first_frame + porosity.cols() - 1, (n*n) x frames, in
  // order without gaps; non-finite frames skipped or DataError (kError).
  void add(const Eigen::Ref<const Eigen::MatrixXf>& porosity, long first_frame);
  // DataError if no frame was finite.
  RadialProfile finish() const;

 private:
  std::string plane_;
  NonFinitePolicy policy_;
  RingPartition rings_;
  std::vector<int> pixels_;
  Eigen::VectorXd pixel_sum_, ring_s1_, ring_s2_, shift_;
  long frames_ = 0, used_ = 0;
};

// JSON object: plane, rings, mean_radius_r_over_R, porosity, porosity_std,
// pixel_count (arrays, one entry per ring, centre first), frames_used,
// frames_skipped. mean_image is not included. Non-finite numbers are null.
nlohmann::json to_json(const RadialProfile& profile);

}  // namespace ect::analysis
