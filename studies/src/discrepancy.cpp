// Discrepancy principle (noise level known) against the best fixed iteration count of
// the sweep (study_internal.hpp).
#include <algorithm>
#include <limits>

#include "study_internal.hpp"

namespace ect::studies::internal {
namespace rc = reconstruct;

void discrepancy_study(const StudyOptions& options, const CaseData& cd, std::size_t first_point, StudyResult& result) {
  // Noise > 0, iterative methods, textbook forms only (DiscrepancyPoint): product-form
  // points are skipped.
  const int n_max = *std::max_element(options.iterations.begin(), options.iterations.end());
  for (auto method : options.methods) {
    if (method == rc::Method::kLbp || method == rc::Method::kTikhonov) continue;
    for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
      const double level = options.noise_levels[ni];
      if (level <= 0) continue;
      DiscrepancyPoint d;
      d.case_name = cd.info.name;
      d.noise = level;
      d.method = method;
      d.minimum_error = std::numeric_limits<double>::infinity();
      int last_n = 0;
      for (std::size_t i = first_point; i < result.points.size(); ++i) {
        const auto& p = result.points[i];
        if (p.noise != level || p.setting.method != method || p.setting.product_form) continue;
        if (method != rc::Method::kIlbp && p.setting.relaxation != options.semiconvergence_relaxation) continue;
        if (p.relative_error < d.minimum_error) {
          d.minimum_error = p.relative_error;
          d.optimal_iterations = p.setting.iterations;
        }
        if (p.setting.iterations >= last_n) {
          last_n = p.setting.iterations;
          d.final_error = p.relative_error;
        }
      }
      if (d.optimal_iterations == 0) continue;  // relaxation not in the sweep
      MethodSetting st;
      st.method = method;
      st.iterations = n_max;
      st.relaxation = options.semiconvergence_relaxation;
      st.ilbp_gain = options.ilbp_gain;
      auto o = st.options();
      o.stopping = rc::StoppingRule::kDiscrepancy;
      o.noise_level = level;
      o.discrepancy_tau = options.discrepancy_tau;
      const rc::Reconstructor rec(cd.s, o);
      Eigen::MatrixXd k;
      const auto sum = rec.reconstruct(cd.cn[ni], k);
      d.iterations_mean = sum.iterations_mean;
      d.iterations_min = sum.iterations_min;
      d.iterations_max = sum.iterations_max;
      const int r = cd.realisations[ni];
      double e = 0;
      for (Eigen::Index f = 0; f < k.cols(); ++f)
        e += measure_frame(k.col(f), cd.truth[static_cast<std::size_t>(f / r)], cd.info.packing_fraction,
                           options.pdf_bin_width)
                 .relative_error;
      d.error = e / static_cast<double>(k.cols());
      result.discrepancy.push_back(d);
    }
  }
}

}  // namespace ect::studies::internal
