// Terminal velocity of one particle in quiescent nitrogen, one-way coupled (design note 1.10.2):
// the DEM integrates m dv/dt = m g - V grad p + c (u_f - v) with u_f = 0, hydrostatic grad p =
// rho_g g, and the Koch-Hill coefficient c = 3 pi mu d F(phi = 0, Re_p) evaluated at the
// current velocity through the external-force hook (ect/sim/dpm/verification.hpp).
#include <gtest/gtest.h>

#include "ect/sim/dpm/verification.hpp"

using namespace ect::sim::dpm;

TEST(VerificationDpmTerminalVelocity, OneWayCoupledKochHillAt1And8And64Bar) {
  for (double bar : {1.0, 8.0, 64.0}) {
    const TerminalVelocityCase c = terminal_velocity(nitrogen_density(bar), kNitrogenViscosity);
    EXPECT_NEAR(c.measured_m_s / c.expected_m_s, 1.0, 0.005) << bar << " bar";
  }
}

TEST(KnownAnswerDpmTerminalVelocity, DesignNoteValues) {
  // Design note 1.10.2: 1.890 (1 bar), 0.734 (8 bar), 0.259 m/s (64 bar); Stokes check 0.1255 m/s
  // with mu = 1e-3 Pa s and rho_g = 1.15 kg/m^3.
  EXPECT_NEAR(terminal_velocity(nitrogen_density(1), kNitrogenViscosity).expected_m_s, 1.890, 0.0015);
  EXPECT_NEAR(terminal_velocity(nitrogen_density(8), kNitrogenViscosity).expected_m_s, 0.734, 0.0015);
  EXPECT_NEAR(terminal_velocity(nitrogen_density(64), kNitrogenViscosity).expected_m_s, 0.259, 0.0015);
  EXPECT_NEAR(terminal_velocity(1.15, 1e-3).measured_m_s / 0.1255, 1.0, 0.005);
}
