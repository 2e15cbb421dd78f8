// Linear model S K against the full FD solver over a sweep of contrasts, one sweep per
// distinct sensor file (study_internal.hpp).
#include <algorithm>
#include <cmath>

#include "ect/metrics/metrics.hpp"
#include "ect/pipeline/reconstruct_run.hpp"
#include "ect/sensitivity/sensitivity.hpp"
#include "study_internal.hpp"

namespace ect::studies::internal {
namespace rc = reconstruct;

void linear_model_study(const StudyOptions& options, StudyResult& result,
                        const std::function<void(double fraction, const std::string& stage)>& report) {
  const auto labels = phantom_labels(options.phantoms);
  const int np = static_cast<int>(options.phantoms.size());
  // Linear model against the full solver, one sweep per distinct sensor file. Textbook S
  // only (validate() refuses a product-form linear_setting): the sweep rescales the
  // stored rows per contrast, which is the model being tested.
  std::vector<std::string> files;
  for (const auto& c : options.cases)
    if (std::find(files.begin(), files.end(), c.sensor_file) == files.end()) files.push_back(c.sensor_file);
  for (std::size_t fi = 0; fi < files.size() && !options.linear_contrasts.empty(); ++fi) {
    const auto sensor = geometry::load_sensor(files[fi]);
    report(0.85 + 0.15 * static_cast<double>(fi) / static_cast<double>(files.size()), sensor.name + ": linear model sweep");
    const geometry::PixelGrid grid(sensor);
    const forward::ForwardSolver solver(sensor, mesh_for(sensor, options.linear_spacing_pixels));
    const auto s_ref = sensitivity::build_sensitivity(solver);
    const Eigen::MatrixXd s_fixed = pipeline::masked_sensitivity(s_ref);
    // Normalisation of row m is (eps_f - eps_e) / (C_f,m - C_e,m) (sensitivity_matrix.hpp): a row scale.
    const double eps_e = sensor.empty_permittivity;
    const Eigen::ArrayXd ref_scale = (sensor.full_permittivity() - eps_e) / (s_ref.pair_full - s_ref.pair_empty).array();
    Eigen::MatrixXd truth(grid.mask_count(), np);
    for (int j = 0; j < np; ++j) truth.col(j) = sim::truth_masked(options.phantoms[static_cast<std::size_t>(j)], grid);
    for (double contrast : options.linear_contrasts) {
      const double eps_h = contrast * eps_e;
      const auto ref = sim::fd_reference(solver, eps_e, eps_h);
      const Eigen::MatrixXd c = sim::fd_capacitances_batch(solver, options.phantoms, eps_e, eps_h);
      const Eigen::MatrixXd cn_fd = sim::normalised_capacitance(c, ref.c_low, ref.c_high);
      const Eigen::ArrayXd scale = (eps_h - eps_e) / (ref.c_high - ref.c_low).array();
      const Eigen::MatrixXd s_own = ((scale / ref_scale).matrix().asDiagonal() * s_fixed);
      const Eigen::MatrixXd cn_lin = s_own * truth;
      const Eigen::MatrixXd cn_fixed = s_fixed * truth;
      const rc::Reconstructor rec(s_own, options.linear_setting.options());
      Eigen::MatrixXd k_fd, k_lin;
      rec.reconstruct(cn_fd, k_fd);
      rec.reconstruct(cn_lin, k_lin);
      for (int j = 0; j < np; ++j) {
        LinearityPoint lp;
        lp.sensor_name = sensor.name;
        lp.contrast = contrast;
        lp.phantom = labels[static_cast<std::size_t>(j)];
        const Eigen::VectorXd d = cn_lin.col(j) - cn_fd.col(j);
        lp.rms_error = std::sqrt(d.squaredNorm() / static_cast<double>(d.size()));
        lp.max_error = d.cwiseAbs().maxCoeff();
        const Eigen::VectorXd df = cn_fixed.col(j) - cn_fd.col(j);
        lp.rms_error_fixed = std::sqrt(df.squaredNorm() / static_cast<double>(df.size()));
        lp.image_error_fd = metrics::relative_image_error(k_fd.col(j), truth.col(j));
        lp.image_error_linear = metrics::relative_image_error(k_lin.col(j), truth.col(j));
        result.linearity.push_back(lp);
      }
    }
  }
}

}  // namespace ect::studies::internal
