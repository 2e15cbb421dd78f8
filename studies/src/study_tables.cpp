// CSV tables of the method study (study_tables.hpp).
#include "ect/studies/study_tables.hpp"

#include <filesystem>
#include <sstream>

#include "study_text.hpp"

namespace ect::studies {
namespace rc = reconstruct;
using text::csv_field;

std::string points_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,noise,method,family,product_form,label,iterations,relaxation,tikhonov_t,ilbp_gain,frames,relative_error,relative_error_max,"
        "truncated_error,correlation,mean_porosity_error,pdf_l1";
  for (int t : r.options.thread_counts) os << ",fps_" << t << "thread" << (t > 1 ? "s" : "");
  os << ",setup_s,noise_gain,iterations_mean,diverged,out_of_range_pixels,pareto,pareto_truncated\n";
  for (const auto& p : r.points) {
    const auto& s = p.setting;
    os << p.case_name << ',' << p.noise << ',' << rc::to_string(s.method) << ',' << s.family() << ','
       << (s.secant_rows() ? 1 : 0) << ',' << csv_field(s.label()) << ',' << s.iterations << ',' << s.relaxation << ',' << s.tikhonov_t << ',' << s.ilbp_gain << ',' << p.frames << ','
       << p.relative_error << ',' << p.relative_error_max << ',' << p.truncated_error << ',' << p.correlation << ','
       << p.mean_porosity_error << ',' << p.pdf_l1;
    for (double f : p.frames_per_second) os << ',' << f;
    os << ',' << p.setup_seconds << ',' << p.noise_gain << ',' << p.iterations_mean << ',' << (p.diverged ? 1 : 0)
       << ',' << p.out_of_range_pixels << ',' << (p.pareto ? 1 : 0) << ',' << (p.pareto_truncated ? 1 : 0) << '\n';
  }
  return os.str();
}

std::string phantoms_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,noise,family,label,phantom,relative_error,truncated_error,correlation,mean_porosity_error,pdf_l1\n";
  for (const auto& q : r.phantom_points) {
    const auto& p = r.points[q.point];
    os << p.case_name << ',' << p.noise << ',' << p.setting.family() << ',' << csv_field(p.setting.label()) << ','
       << q.phantom << ','
       << q.relative_error << ',' << q.truncated_error << ',' << q.correlation << ',' << q.mean_porosity_error << ','
       << q.pdf_l1 << '\n';
  }
  return os.str();
}

std::string discrepancy_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,noise,method,optimal_iterations,minimum_error,final_error,discrepancy_iterations_mean,"
        "discrepancy_iterations_min,discrepancy_iterations_max,discrepancy_error\n";
  for (const auto& d : r.discrepancy)
    os << d.case_name << ',' << d.noise << ',' << rc::to_string(d.method) << ',' << d.optimal_iterations << ','
       << d.minimum_error << ',' << d.final_error << ',' << d.iterations_mean << ',' << d.iterations_min << ','
       << d.iterations_max << ',' << d.error << '\n';
  return os.str();
}

std::string concentration_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,phantom,data_rule,model,mean_porosity_error,rms_porosity_error,out_of_range\n";
  for (const auto& c : r.concentration)
    os << c.case_name << ',' << c.phantom << ',' << c.data_rule << ',' << concentration::to_string(c.model) << ','
       << c.mean_porosity_error << ',' << c.rms_porosity_error << ',' << c.out_of_range << '\n';
  return os.str();
}

std::string linearity_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "sensor,contrast,phantom,rms_error,max_error,rms_error_fixed_s,image_error_fd,image_error_linear\n";
  for (const auto& l : r.linearity)
    os << l.sensor_name << ',' << l.contrast << ',' << l.phantom << ',' << l.rms_error << ',' << l.max_error << ','
       << l.rms_error_fixed << ',' << l.image_error_fd << ',' << l.image_error_linear << '\n';
  return os.str();
}

std::string cases_csv(const StudyResult& r) {
  std::ostringstream os;
  os.precision(8);
  os << "case,sensor,sensor_file,electrodes,pairs,pixels,eps_low,eps_high,packing_fraction,pixel_size_m,"
        "data_spacing_m,data_nodes,data_solves,data_seconds,sensitivity_spacing_m,sensitivity_nodes,"
        "sensitivity_seconds,sigma_max,sigma_min,condition_number\n";
  for (const auto& c : r.cases)
    os << c.name << ',' << c.sensor_name << ',' << csv_field(c.sensor_file) << ',' << c.electrodes << ',' << c.pairs
       << ',' << c.pixels << ',' << c.eps_low << ',' << c.eps_high << ',' << c.packing_fraction << ','
       << c.pixel_size_m << ',' << c.data_spacing_m << ',' << c.data_nodes << ',' << c.data_solves << ','
       << c.data_seconds << ',' << c.sensitivity_spacing_m << ',' << c.sensitivity_nodes << ','
       << c.sensitivity_seconds << ',' << c.sigma_max << ',' << c.sigma_min << ',' << c.condition_number << '\n';
  return os.str();
}

std::vector<std::string> write_study_tables(const StudyResult& r, const std::string& dir) {
  std::vector<std::string> written;
  auto table = [&](const std::string& name, const std::string& body) {
    const std::string p = (std::filesystem::path(dir) / name).string();
    text::write_file(p, body);
    written.push_back(p);
  };
  table("points.csv", points_csv(r));
  table("phantoms.csv", phantoms_csv(r));
  table("discrepancy.csv", discrepancy_csv(r));
  table("concentration.csv", concentration_csv(r));
  table("linearity.csv", linearity_csv(r));
  table("cases.csv", cases_csv(r));
  return written;
}

}  // namespace ect::studies
