#pragma once
// The markdown report of the method study (method_study.hpp): run provenance, the
// settings of the run, the measured tables, figure links and the conclusions computed
// from the numbers. Prose that does not depend on a run (how the study is built, the
// measures, limits and failure tests) is docs/method-study.md, which the report links.
#include <string>

#include "ect/studies/method_study.hpp"

namespace ect::studies {

// `command`: the command line quoted in the report ("" = "(library call)").
// `figure_prefix`: path of the figures directory relative to the report.
// `method_doc_link`: path of docs/method-study.md relative to the report ("" = the
// report names the repository path without a link).
std::string study_report(const StudyResult& result, const std::string& command, const std::string& figure_prefix,
                         const std::string& method_doc_link = "");

}  // namespace ect::studies
