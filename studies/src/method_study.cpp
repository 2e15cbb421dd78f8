// Reconstruction method study: the run, stage by stage (method_study.hpp). The stages
// are in case_data.cpp, sweeps.cpp, discrepancy.cpp, image_grid.cpp,
// concentration_models.cpp and linear_model.cpp; output in study_tables.cpp,
// study_charts.cpp, grid_figure.cpp and study_report.cpp.
#include "ect/studies/method_study.hpp"

#include <algorithm>

#include "study_internal.hpp"

namespace ect::studies {

StudyResult run_method_study(const StudyOptions& options, const StudyProgress& progress) {
  options.validate();
  const auto t_start = internal::Clock::now();
  StudyResult result;
  result.options = options;
  result.environment = internal::collect_environment();
  const auto settings = internal::build_settings(options);
  std::vector<std::string> families;
  for (const auto& st : settings)
    if (std::find(families.begin(), families.end(), st.family()) == families.end()) families.push_back(st.family());
  // Progress: the cases share 85%, the linear sweep the rest.
  auto report = [&](double f, const std::string& stage) {
    if (progress) progress(std::clamp(f, 0.0, 1.0), stage);
  };

  const std::size_t nc = options.cases.size();
  for (std::size_t ci = 0; ci < nc; ++ci) {
    const double base = 0.85 * static_cast<double>(ci) / static_cast<double>(nc);
    const double span = 0.85 / static_cast<double>(nc);
    const auto case_report = [&](double f, const std::string& stage) { report(base + f * span, stage); };
    auto cd = internal::prepare_case(options, ci, settings, case_report);
    result.grid_n = geometry::PixelGrid(cd.sensor).n();
    const std::size_t first_point = result.points.size();
    internal::sweep_case(options, settings, cd, result, case_report);
    case_report(0.78, cd.info.name + ": discrepancy principle");
    if (options.discrepancy) internal::discrepancy_study(options, cd, first_point, result);
    case_report(0.82, cd.info.name + ": image grid");
    internal::image_grid(options, families, cd, result);
    if (options.concentration_study) {
      case_report(0.86, cd.info.name + ": concentration models");
      internal::concentration_study(options, cd, result);
    }
    result.cases.push_back(cd.info);
  }
  internal::linear_model_study(options, result, report);
  report(1.0, "done");
  result.total_seconds = internal::seconds_since(t_start);
  return result;
}

}  // namespace ect::studies
