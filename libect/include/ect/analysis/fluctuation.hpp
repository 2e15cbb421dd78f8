#pragma once
// Plane fluctuation (thesis section 6.3.2, Fig. 6.13) and average gas fraction
// (Fig. 6.16). For each frame t of the window the plane average over the masked
// pixels is formed,
//     eps_bar(t) = (1/N_mask) sum_p eps_p(t),   x_bar(t) = (1/N_mask) sum_p K_EN,p(t),
// and the fluctuation is the population standard deviation over time
//     sigma_eps = sqrt( (1/T) sum_t (eps_bar(t) - <eps_bar>)^2 ),  idem for x_bar.
// <eps_bar> is the average gas fraction of the plane. Frames with a non-finite
// masked pixel (in either quantity) are left out under NonFinitePolicy::kSkip.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "ect/analysis/window.hpp"
#include "ect/data/tomogram.hpp"

namespace ect::analysis {

struct FluctuationOptions {
  FrameWindow window;
  NonFinitePolicy non_finite = NonFinitePolicy::kSkip;
  void validate() const {}  // no numeric fields; the window is checked against the tomogram
};

struct PlaneFluctuation {
  std::string plane;
  double mean_porosity = 0.0;      // average gas fraction <eps_bar> [-]
  double std_porosity = 0.0;       // sigma of eps_bar over time [-]
  double mean_permittivity = 0.0;  // <x_bar>, normalised permittivity [-]
  double std_permittivity = 0.0;   // sigma of x_bar over time [-]
  long frames_used = 0;
  long frames_skipped = 0;
};

PlaneFluctuation plane_fluctuation(const data::Tomogram& tomo, const std::string& plane,
                                   const FluctuationOptions& options);

// The fluctuation accumulated block by block (shifted moments of the plane
// averages, frame by frame as plane_fluctuation, which is this over the whole
// window: the same bits for any split into blocks).
class FluctuationAccumulator {
 public:
  // `pixels`: the masked flat indices.
  FluctuationAccumulator(std::string plane, const FluctuationOptions& options, std::vector<int> pixels);
  // Frames first_frame .. first_frame + porosity.cols() - 1 of both quantities,
  // (n*n) x frames each, in order without gaps; frames with a non-finite masked
  // pixel in either quantity skipped, or DataError (kError).
  void add(const Eigen::Ref<const Eigen::MatrixXf>& porosity, const Eigen::Ref<const Eigen::MatrixXf>& permittivity,
           long first_frame);
  // DataError if no frame was finite.
  PlaneFluctuation finish() const;

 private:
  std::string plane_;
  NonFinitePolicy policy_;
  std::vector<int> pixels_;
  double s_eps_ = 0, s2_eps_ = 0, s_x_ = 0, s2_x_ = 0, shift_eps_ = 0, shift_x_ = 0;
  long frames_ = 0, used_ = 0;
};

// JSON object: plane, mean_porosity, std_porosity, mean_permittivity,
// std_permittivity, frames_used, frames_skipped. Non-finite numbers are null.
nlohmann::json to_json(const PlaneFluctuation& fluctuation);

// CSV table, one line per plane: header
// plane,mean_porosity,std_porosity,mean_permittivity,std_permittivity,frames_used,frames_skipped
// (numbers with 9 significant digits, "nan" for non-finite values).
std::string fluctuation_csv(const std::vector<PlaneFluctuation>& planes);

}  // namespace ect::analysis
