// u_mf presets against the thesis tables: Ergun with the presets' eps_mf, Wen & Yu, and
// the DPM series of Table 4.2. Bounds are the deviations measured with the closure
// (nitrogen at 293.15 K, phi = 1); docs/analysis.md lists them row by row.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "ect/analysis/fluidization.hpp"
#include "ect/core/error.hpp"

namespace ea = ect::analysis;

namespace {

template <std::size_t N>
ea::UmfSeriesOptions options_for(const ea::Particles& particles, const std::array<double, N>& pressures_bar,
                                 ea::UmfCorrelation correlation) {
  ea::UmfSeriesOptions o;
  o.particles = particles;
  o.correlation = correlation;
  o.pressures_pa.clear();
  for (double p : pressures_bar) o.pressures_pa.push_back(p * ea::kPascalPerBar);
  return o;
}

template <class Table>
std::array<double, std::tuple_size_v<Table>> pressures_of(const Table& table) {
  std::array<double, std::tuple_size_v<Table>> p{};
  for (std::size_t i = 0; i < table.size(); ++i) p[i] = table[i].pressure_bar;
  return p;
}

}  // namespace

TEST(UnitUmfPresets, NamesRoundTripAndCarryTheirVoidage) {
  for (const auto& [preset, name] : ea::kParticlePresetNames) {
    EXPECT_EQ(ea::particle_preset_from_string(name), preset);
    EXPECT_EQ(ea::preset_particles(preset).name, name);
  }
  EXPECT_EQ(ea::lldpe_particles().voidage_mf, 0.42);
  EXPECT_EQ(ea::glass_particles().voidage_mf, 0.40);
  const ea::Particles dpm = ea::dpm_lldpe_particles();  // thesis Table 4.1
  EXPECT_EQ(dpm.diameter_m, 0.5e-3);
  EXPECT_EQ(dpm.density_kg_m3, 925.0);
  EXPECT_EQ(dpm.voidage_mf, 0.40);
  EXPECT_THROW(ea::particle_preset_from_string("polystyrene"), ect::OptionError);
}

// Table 6.1 (LLDPE): Ergun with eps_mf = 0.42 is within 0.5 % at 1-4 bar and 4.6 % at
// 8-20 bar (worst: +4.6 % at 16 bar, 0.115 vs 0.11); the constant-excess column within
// 2.2 %, the 3 u_mf column within 4.2 %.
TEST(KnownAnswerUmf, ErgunWithPresetVoidageReproducesTable61) {
  const auto& table = ea::kThesisTable61Lldpe;
  const auto s = ea::velocity_series(options_for(ea::lldpe_particles(), pressures_of(table), ea::UmfCorrelation::kErgun));
  ASSERT_EQ(s.rows.size(), table.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto& r = s.rows[i];
    const double dev = r.u_mf_m_s / table[i].u_mf_m_s - 1.0;
    worst = std::max(worst, std::abs(dev));
    if (table[i].pressure_bar <= 4) EXPECT_LT(std::abs(dev), 0.005) << table[i].pressure_bar;
    EXPECT_LT(std::abs(dev), 0.047) << table[i].pressure_bar;
    EXPECT_LT(std::abs(r.u_constant_excess_m_s / table[i].u_constant_excess_m_s - 1.0), 0.023) << table[i].pressure_bar;
    EXPECT_LT(std::abs(r.u_multiple_m_s / table[i].u_three_umf_m_s - 1.0), 0.043) << table[i].pressure_bar;
  }
  EXPECT_GT(worst, 0.04);  // the 3 % of a closer fit is not reached at 16-20 bar
}

// Table 6.2 (glass): Ergun with eps_mf = 0.40 is 2.4-6.0 % high (worst at 20 bar).
TEST(KnownAnswerUmf, ErgunWithPresetVoidageAgainstTable62) {
  const auto& table = ea::kThesisTable62Glass;
  const auto s = ea::velocity_series(options_for(ea::glass_particles(), pressures_of(table), ea::UmfCorrelation::kErgun));
  ASSERT_EQ(s.rows.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    const double dev = s.rows[i].u_mf_m_s / table[i].u_mf_m_s - 1.0;
    EXPECT_GT(dev, 0.02) << table[i].pressure_bar;
    EXPECT_LT(dev, 0.061) << table[i].pressure_bar;
  }
}

// Wen & Yu cannot reproduce the rig tables: 18.7 % low for LLDPE at 1 bar, 6.8 % for glass.
TEST(KnownAnswerUmf, WenYuIsLowAtOneBar) {
  const auto lldpe = ea::minimum_fluidization(ea::lldpe_particles(), ea::nitrogen(), 1e5, ea::UmfCorrelation::kWenYu);
  EXPECT_NEAR(lldpe.u_mf_m_s / ea::kThesisTable61Lldpe[0].u_mf_m_s - 1.0, -0.187, 0.002);
  const auto glass = ea::minimum_fluidization(ea::glass_particles(), ea::nitrogen(), 1e5, ea::UmfCorrelation::kWenYu);
  EXPECT_NEAR(glass.u_mf_m_s / ea::kThesisTable62Glass[0].u_mf_m_s - 1.0, -0.068, 0.002);
}

// Table 4.2 (DPM, 0.5 mm, 925 kg/m^3): Ergun with eps_mf = 0.40 is within 2.0 % at
// 1-16 bar, 4.0 % at 32 bar and 5.9 % at 64 bar; the DPM series is u_mf + 0.177 m/s.
TEST(KnownAnswerUmf, DpmSeriesAgainstTable42) {
  const auto& table = ea::kThesisTable42Dpm;
  const auto s =
      ea::velocity_series(options_for(ea::dpm_lldpe_particles(), pressures_of(table), ea::UmfCorrelation::kErgun));
  ASSERT_EQ(s.rows.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto& r = s.rows[i];
    const double dev = r.u_mf_m_s / table[i].u_mf_m_s - 1.0;
    EXPECT_LT(std::abs(dev), table[i].pressure_bar <= 16 ? 0.021 : 0.060) << table[i].pressure_bar;
    EXPECT_DOUBLE_EQ(r.u_dpm_excess_m_s, r.u_mf_m_s + 0.177);
    EXPECT_LT(std::abs(r.u_dpm_excess_m_s - table[i].u_superficial_m_s), 0.0025) << table[i].pressure_bar;
  }
}

TEST(UnitUmf, Table42IsUmfPlusTheDpmExcessVelocity) {
  for (const auto& r : ea::kThesisTable42Dpm)
    EXPECT_NEAR(r.u_superficial_m_s - r.u_mf_m_s, 0.177, 0.0011) << r.pressure_bar;  // rounded to 0.001
  ea::UmfSeriesOptions o;
  o.dpm_excess_m_s = -0.1;
  EXPECT_THROW(o.validate(), ect::OptionError);
}
