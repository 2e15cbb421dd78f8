// Panels of the methods x phantoms image grid (thesis Figure 3.10), first noise
// realisation of every phantom (study_internal.hpp).
#include "study_internal.hpp"

namespace ect::studies::internal {
namespace rc = reconstruct;

void image_grid(const StudyOptions& options, const std::vector<std::string>& families, const CaseData& cd,
                StudyResult& result) {
  const geometry::PixelGrid grid(cd.sensor);
  const auto labels = phantom_labels(options.phantoms);
  const int np = static_cast<int>(options.phantoms.size());
  // Figure 3.10 grid: truth and the most accurate setting of every family (textbook and
  // product forms are separate rows), first realisation.
  for (std::size_t ni = 0; ni < options.noise_levels.size(); ++ni) {
    const double level = options.noise_levels[ni];
    const int r = cd.realisations[ni];
    Eigen::MatrixXd first(cd.cn[ni].rows(), np);
    for (int j = 0; j < np; ++j) first.col(j) = cd.cn[ni].col(j * r);
    for (int j = 0; j < np; ++j) {
      GridPanel g;
      g.case_name = cd.info.name;
      g.noise = level;
      g.row = "truth";
      g.truth = true;
      g.phantom = labels[static_cast<std::size_t>(j)];
      g.image = sim::truth_on_grid(options.phantoms[static_cast<std::size_t>(j)], grid);
      g.relative_error = 0;
      g.correlation = 1;
      result.grid.push_back(g);
    }
    for (const auto& family : families) {
      const long b = result.best_point_of_family(cd.info.name, level, family);
      if (b < 0) continue;
      const MethodSetting st = result.points[static_cast<std::size_t>(b)].setting;
      const rc::Method method = st.method;
      const rc::Reconstructor rec(cd.s_for(st), st.options());
      Eigen::MatrixXd k;
      rec.reconstruct(first, k);
      for (int j = 0; j < np; ++j) {
        GridPanel g;
        g.case_name = cd.info.name;
        g.noise = level;
        g.row = st.label();
        g.method = method;
        g.phantom = labels[static_cast<std::size_t>(j)];
        g.image = Eigen::VectorXd::Constant(grid.pixel_count(), kNaN);
        const auto& px = grid.masked_pixels();
        for (int q = 0; q < grid.mask_count(); ++q) g.image[px[static_cast<std::size_t>(q)]] = k(q, j);
        const auto m = measure_frame(k.col(j), cd.truth[static_cast<std::size_t>(j)], cd.info.packing_fraction,
                                     options.pdf_bin_width);
        g.relative_error = m.relative_error;
        g.truncated_error = m.truncated_error;
        g.correlation = m.correlation;
        result.grid.push_back(g);
      }
    }
  }
}

}  // namespace ect::studies::internal
