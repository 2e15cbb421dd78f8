#pragma once
// Internal parts of the method study computation (method_study.hpp), one per stage:
// case data (case_data.cpp), parameter sweeps (sweeps.cpp), the follow-up studies on
// the swept points (discrepancy.cpp, image_grid.cpp, concentration_models.cpp), the
// linear-model sweep (linear_model.cpp) and the run environment (environment.cpp).
#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "ect/forward/solver.hpp"
#include "ect/geometry/pixel_grid.hpp"
#include "ect/geometry/sensor.hpp"
#include "ect/studies/method_study.hpp"

namespace ect::studies::internal {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ilbp and projected Landweber: cost grows with the update count (the others are one
// compiled matrix whatever their parameter).
inline bool iterative(reconstruct::Method m) {
  return m == reconstruct::Method::kIlbp || m == reconstruct::Method::kProjectedLandweber;
}
// Methods with a product form (prior = lbp, secant rows): tikhonov and landweber.
inline bool has_product_form(reconstruct::Method m) {
  return m == reconstruct::Method::kTikhonov || m == reconstruct::Method::kLandweber;
}

// The parameters that matter for the setting's method are equal (the others are unused defaults).
bool same_setting(const MethodSetting& a, const MethodSetting& b);
// Every setting of the sweep (study_settings without validation).
std::vector<MethodSetting> build_settings(const StudyOptions& o);

// FD mesh with spacing `spacing_pixels` pixel sizes of the sensor's grid.
forward::MeshOptions mesh_for(const geometry::Sensor& s, double spacing_pixels);

// Everything the sweeps and follow-up studies need for one case.
struct CaseData {
  CaseInfo info;
  geometry::Sensor sensor;
  Eigen::MatrixXd s;         // masked normalised sensitivity as stored (tangent rows), M x N
  Eigen::MatrixXd s_secant;  // the same with secant row scaling (only if a product form is swept)
  // The matrix a setting reconstructs with.
  const Eigen::MatrixXd& s_for(const MethodSetting& st) const { return st.secant_rows() ? s_secant : s; }
  std::unique_ptr<const forward::ForwardSolver> data_solver;  // FD solver on the data mesh
  Eigen::MatrixXd c_clean;  // FD capacitances, M x P [F]
  sim::FdReference reference;
  std::vector<Eigen::VectorXd> truth;  // masked X per phantom
  std::vector<Eigen::MatrixXd> cn;     // per noise level: M x (P * R), column j*R + r
  std::vector<int> realisations;       // R per noise level
};

using StageReport = std::function<void(double fraction_of_case, const std::string& stage)>;

// Sensitivity matrix on its mesh, FD data of every phantom and the references on the
// data mesh, truths, and the noisy normalised frames of every noise level (case ci).
CaseData prepare_case(const StudyOptions& options, std::size_t ci, const std::vector<MethodSetting>& settings,
                      const StageReport& report);

// Frame-level measures of one reconstruction K against its truth T (method_study.hpp).
struct FrameMeasures {
  double relative_error = kNaN, truncated_error = kNaN, correlation = kNaN, mean_porosity_error = kNaN,
         pdf_l1 = kNaN;
};
FrameMeasures measure_frame(const Eigen::VectorXd& k, const Eigen::VectorXd& truth, double alpha, double bin_width);

// Every setting on every noise level of the case: appends MethodPoints and their
// PhantomPoints to `result`, fills the sigma values of cd.info, marks the Pareto fronts.
void sweep_case(const StudyOptions& options, const std::vector<MethodSetting>& settings, CaseData& cd,
                StudyResult& result, const StageReport& report);

// Discrepancy principle against the best fixed count of the sweep (points of this case
// from `first_point` on).
void discrepancy_study(const StudyOptions& options, const CaseData& cd, std::size_t first_point, StudyResult& result);

// Figure 3.10 panels: truth and the most accurate setting of every family.
void image_grid(const StudyOptions& options, const std::vector<std::string>& families, const CaseData& cd,
                StudyResult& result);

// Concentration models on noise-free reconstructions (adds the FD solves of the
// partial-fraction phantoms to cd.info.data_solves).
void concentration_study(const StudyOptions& options, CaseData& cd, StudyResult& result);

// Linear model S K against the FD solver, one sweep per distinct sensor file.
void linear_model_study(const StudyOptions& options, StudyResult& result,
                        const std::function<void(double fraction, const std::string& stage)>& report);

StudyEnvironment collect_environment();

}  // namespace ect::studies::internal
