// The anchors' side of `ect dpm bench` without the anchors: the input scripts carry the shared
// benchmark's physics, and the log parser reads both runs' loop times and last thermo lines.
#include <gtest/gtest.h>

#include "ect/core/error.hpp"
#include "ect/sim/dpm/anchor_bench.hpp"

using namespace ect::sim::dpm;

namespace {

// The shape of a LAMMPS/LIGGGHTS screen log of the benchmark input (two runs, thermo every 5000
// steps); the numbers are made up for the parser, not measurements.
const char* const kLog = R"(LAMMPS (7 Jan 2022)
Reading data file ...
  20000 atoms
Step Atoms KinEng c_rke c_cnave c_zmax
       0    20000 2.4912e-06            0            0  0.0074785
    5000    20000 4.9501e-06 1.1e-07 1.25 0.0061
Loop time of 9.5 on 1 procs for 5000 steps with 20000 atoms

Performance: 0.086 days/ns
Step Atoms KinEng c_rke c_cnave c_zmax
    5000    20000 4.9501e-06 1.1e-07 1.25 0.0061
   25000    20000 9.6e-08 2.0e-09 2.93 0.00455
Loop time of 35.0 on 1 procs for 20000 steps with 20000 atoms
)";

}  // namespace

TEST(UnitAnchorBench, InputsCarryTheSharedPhysics) {
  for (const AnchorCode code : {AnchorCode::kLammps, AnchorCode::kLiggghts}) {
    const std::string in = anchor_input(code);
    for (const char* v : {"${NSETTLE}", "${NRUN}", "${DATA}", "1.9e-06", "nve/sphere", "processors      * * 1",
                          "erotate/sphere", "contact/atom"})
      EXPECT_NE(in.find(v), std::string::npos) << to_string(code) << ": " << v;
  }
  const std::string lmp = anchor_input(AnchorCode::kLammps);
  EXPECT_NE(lmp.find("gran/hooke/history 200.000000 NULL 11518.000000 NULL 0.100000 1"), std::string::npos);
  EXPECT_NE(lmp.find("zplane 0.0 0.1"), std::string::npos);
  const std::string lig = anchor_input(AnchorCode::kLiggghts);
  EXPECT_NE(lig.find("kt peratomtypepair 1 57.1428571428571"), std::string::npos);
  EXPECT_NE(lig.find("gammat peratomtypepair 1 5759"), std::string::npos);
  EXPECT_EQ(anchor_code_from_string(to_string(AnchorCode::kLiggghts)), AnchorCode::kLiggghts);
}

TEST(UnitAnchorBench, LogParserReadsBothRuns) {
  const AnchorRun r = parse_anchor_log(AnchorCode::kLammps, kLog, "log");
  EXPECT_EQ(r.settle.steps, 5000);
  EXPECT_EQ(r.settle.end_step, 5000);
  EXPECT_DOUBLE_EQ(r.settle.kinetic_energy_j, 4.9501e-06);
  EXPECT_DOUBLE_EQ(r.settle.particle_steps_per_s, 20000.0 * 5000 / 9.5);
  EXPECT_EQ(r.run.steps, 20000);
  EXPECT_EQ(r.run.end_step, 25000);
  EXPECT_EQ(r.run.procs, 1);
  EXPECT_DOUBLE_EQ(r.run.coordination, 2.93);
  EXPECT_DOUBLE_EQ(r.run.bed_top_m, 0.00455);
  EXPECT_DOUBLE_EQ(r.run.particle_steps_per_s, 20000.0 * 20000 / 35.0);
}

TEST(BadInputAnchorBench, TruncatedLogAndOptionsAreRefused) {
  const std::string log(kLog);
  const std::string cut = log.substr(0, log.find("Loop time of 35.0"));
  try {
    parse_anchor_log(AnchorCode::kLiggghts, cut, "out.liggghts_1p");
    ADD_FAILURE() << "accepted a log with one run";
  } catch (const ect::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("out.liggghts_1p"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 of the 2 runs"), std::string::npos) << e.what();
  }
  AnchorOptions o;
  EXPECT_THROW(o.validate(), ect::OptionError);  // no data file
  o.data_path = "d";
  o.work_dir = "w";
  o.ranks = 0;
  EXPECT_THROW(o.validate(), ect::OptionError);
}
