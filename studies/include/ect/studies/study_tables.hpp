#pragma once
// CSV tables of the method study (method_study.hpp), one row per measured item, with
// 8 significant digits; column meanings in method_study.hpp (the struct of each row)
// and docs/method-study.md.
#include <string>
#include <vector>

#include "ect/studies/method_study.hpp"

namespace ect::studies {

// One row per MethodPoint: case, noise, setting, mean measures, frames/s per thread count,
// set-up time, noise gain, Pareto flags.
std::string points_csv(const StudyResult& r);
// One row per PhantomPoint (means over the noise realisations of one phantom).
std::string phantoms_csv(const StudyResult& r);
// One row per DiscrepancyPoint.
std::string discrepancy_csv(const StudyResult& r);
// One row per ConcentrationPoint.
std::string concentration_csv(const StudyResult& r);
// One row per LinearityPoint.
std::string linearity_csv(const StudyResult& r);
// One row per CaseInfo.
std::string cases_csv(const StudyResult& r);

// Writes points.csv, phantoms.csv, discrepancy.csv, concentration.csv, linearity.csv and
// cases.csv into `dir` (which must exist); returns the paths. Error if a file cannot be written.
std::vector<std::string> write_study_tables(const StudyResult& r, const std::string& dir);

}  // namespace ect::studies
