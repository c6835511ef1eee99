// Short regression runs of the wing-tank scene at reduced resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "test_support.hpp"

namespace sloshsph {
namespace {

TEST(WingTankRun, ReducedTankSurvivesTheGustWithFinitePressuresAndMass) {
  const CaseSpec spec = testing::parse(
      testing::load_case("cases/wingtank_30.json",
                         {"resolution.dx=0.02", "phases.0.duration=0.5", "phases.1.duration=0.3"}));
  const auto dir = testing::scratch_dir("wingtank");
  TankRun run(spec);
  attach_case_analyzers(run, dir);
  double initial_mass = 0.0;
  for (const double m : run.state().fluid.mass) initial_mass += m;
  ASSERT_TRUE(run.run());

  std::ifstream in(dir / "pressures.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.substr(0, 18), "t,C01_U,C01_L,C02_");
  EXPECT_NE(header.find("C10_L"), std::string::npos);
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) ASSERT_TRUE(std::isfinite(std::stod(cell))) << line;
  }
  EXPECT_GE(rows, 11);  // 0.3 s at 25 ms
  EXPECT_LE(rows, 13);

  const CompartmentTally t = tally_compartments(spec.geometry, run.state().fluid);
  double in_compartments = 0.0;
  for (const double m : t.mass) in_compartments += m;
  EXPECT_NEAR(in_compartments, initial_mass, 1e-9 * initial_mass);
  for (const auto& p : run.state().fluid.position) ASSERT_TRUE(spec.geometry.inside(p));

  const Json summary = run.summary();
  ASSERT_EQ(summary["phases"].size(), 2u);
  EXPECT_EQ(summary["phases"][0]["fill_fraction_at_end"].size(), 10u);
  EXPECT_TRUE(summary.contains("peak_skin_pressure"));
}

TEST(WingTankRun, FullCompartmentMatchesTheAnalyticSkinPressureDifference) {
  const CaseSpec spec = testing::parse(testing::load_case("cases/full_compartment.json"));
  const auto dir = testing::scratch_dir("full_compartment");
  TankRun run(spec);
  attach_case_analyzers(run, dir);
  ASSERT_TRUE(run.run());
  const double error = run.summary()["analytic_check"]["relative_l2_error"].get<double>();
  EXPECT_LT(error, 0.05);
  std::printf("full compartment: relative L2 error %.4f\n", error);
}

}  // namespace
}  // namespace sloshsph
