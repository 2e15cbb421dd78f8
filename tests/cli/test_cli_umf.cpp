// `ect umf` = library: presets with their eps_mf, the --eps-mf override keeps the thesis
// columns, the DPM series (u_mf + 0.177 m/s, thesis Table 4.2), bad presets.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ect/analysis/fluidization.hpp"
#include "support/support.hpp"

namespace fs = std::filesystem;
namespace ea = ect::analysis;

namespace {

ect::test::CommandResult run_umf(const std::string& args) { return ect::test::run_ect("umf " + args); }

double library_ergun(ea::Particles particles, double eps_mf, double pressure_pa) {
  particles.voidage_mf = eps_mf;
  return ea::minimum_fluidization(particles, ea::nitrogen(), pressure_pa, ea::UmfCorrelation::kErgun).u_mf_m_s;
}

}  // namespace

TEST(InvariantCliUmf, PresetVoidageAndOverrideKeepTheThesisColumns) {
  const auto preset = run_umf("--particles lldpe --json");
  ASSERT_EQ(preset.code, 0) << preset.err;
  const auto j = nlohmann::json::parse(preset.out);
  EXPECT_EQ(j["particles"]["voidage_mf"].get<double>(), 0.42);
  EXPECT_EQ(j["correlation"].get<std::string>(), "ergun");
  ASSERT_EQ(j["rows"].size(), ea::kThesisTable61Lldpe.size());
  for (std::size_t i = 0; i < j["rows"].size(); ++i) {
    const auto& row = j["rows"][i];
    EXPECT_DOUBLE_EQ(row["u_mf_ergun_m_s"].get<double>(),
                     library_ergun(ea::lldpe_particles(), 0.42, ea::kThesisTable61Lldpe[i].pressure_bar * 1e5));
    EXPECT_DOUBLE_EQ(row["u_dpm_excess_m_s"].get<double>(), row["u_mf_m_s"].get<double>() + 0.177);
    ASSERT_TRUE(row.contains("thesis"));
    EXPECT_EQ(row["thesis"]["table"].get<std::string>(), "6.1");
    EXPECT_EQ(row["thesis"]["u_mf_m_s"].get<double>(), ea::kThesisTable61Lldpe[i].u_mf_m_s);
  }
  // Overriding eps_mf changes the closure and keeps the comparison columns.
  const auto over = run_umf("--particles lldpe --eps-mf 0.40 --json");
  ASSERT_EQ(over.code, 0) << over.err;
  const auto k = nlohmann::json::parse(over.out);
  EXPECT_EQ(k["particles"]["voidage_mf"].get<double>(), 0.40);
  EXPECT_DOUBLE_EQ(k["rows"][0]["u_mf_ergun_m_s"].get<double>(), library_ergun(ea::lldpe_particles(), 0.40, 1e5));
  EXPECT_TRUE(k["rows"][0].contains("thesis"));
  // Other particles (a changed diameter) have no thesis table.
  const auto other = run_umf("--particles lldpe --diameter-m 1e-3 --json");
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_FALSE(nlohmann::json::parse(other.out)["rows"][0].contains("thesis"));
}

TEST(InvariantCliUmf, DpmPresetComparesWithTable42) {
  const auto r = run_umf("--particles dpm-lldpe --pressures 1,64");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("umf+0.177"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Table 4.2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0.265"), std::string::npos) << r.out;  // Table 4.2 u_sup at 1 bar
  EXPECT_EQ(r.out.find("measured"), std::string::npos) << r.out;
}

TEST(BadInputCliUmf, UnknownPresetGivesOneLineAndExitCode2) {
  const auto r = run_umf("--particles polystyrene");
  EXPECT_EQ(r.code, 2);  // a usage error: the name is not one of the presets
  EXPECT_NE(r.err.find("dpm-lldpe"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}
