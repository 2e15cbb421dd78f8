#pragma once
// Every output of one method-study run, as `ect bench` writes them: the CSV tables
// (study_tables.hpp), the figures (study_charts.hpp) and the report (study_report.hpp).
#include <string>
#include <vector>

#include "ect/plot/heatmap.hpp"
#include "ect/studies/method_study.hpp"

namespace ect::studies {

struct StudyWriteOptions {
  std::string output_dir;   // CSV tables, and figures under <output_dir>/figures/
  std::string report_path;  // markdown report ("" = none); figure links are relative to it
  std::string command;      // the command line, quoted in the report
  // docs/method-study.md (any path valid from the working directory; "" or a missing
  // file = the report names it without a link).
  std::string method_doc;
  plot::ColourMap colour_map = plot::ColourMap::kGrey;  // of the image grids
};

// Writes the tables into output_dir, the figures into output_dir/figures (directories
// created) and the report if report_path is set. Returns every path written. Throws
// OptionError for an empty output_dir, Error if a file cannot be written.
std::vector<std::string> write_study(const StudyResult& result, const StudyWriteOptions& options);

}  // namespace ect::studies
