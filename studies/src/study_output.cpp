// All outputs of one method-study run (study_output.hpp).
#include "ect/studies/study_output.hpp"

#include <filesystem>

#include "ect/core/error.hpp"
#include "ect/studies/study_charts.hpp"
#include "ect/studies/study_report.hpp"
#include "ect/studies/study_tables.hpp"
#include "study_text.hpp"

namespace ect::studies {

std::vector<std::string> write_study(const StudyResult& r, const StudyWriteOptions& o) {
  namespace fs = std::filesystem;
  require(!o.output_dir.empty(), "write_study", "output_dir", "''", "a directory");
  const fs::path dir(o.output_dir), figs = dir / "figures";
  fs::create_directories(figs);
  std::vector<std::string> written = write_study_tables(r, dir.string());
  const auto figures = write_study_figures(r, figs.string(), o.colour_map);
  written.insert(written.end(), figures.begin(), figures.end());
  if (!o.report_path.empty()) {
    const fs::path report(o.report_path);
    if (report.has_parent_path()) fs::create_directories(report.parent_path());
    const fs::path base = fs::absolute(report.has_parent_path() ? report.parent_path() : fs::path("."));
    const std::string prefix = fs::relative(fs::absolute(figs), base).generic_string();
    std::string doc_link;
    if (!o.method_doc.empty() && fs::exists(o.method_doc))
      doc_link = fs::relative(fs::absolute(o.method_doc), base).generic_string();
    text::write_file(o.report_path, study_report(r, o.command, prefix, doc_link));
    written.push_back(o.report_path);
  }
  return written;
}

}  // namespace ect::studies
