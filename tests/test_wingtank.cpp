// Short regression runs of the wing-tank scene at reduced resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "sloshsph/validation.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

// The estimate a case is checked against before anything is placed follows the particles the
// scene then places (both wall models, a fraction fill and a block fill).
TEST(Resources, TheEstimateFollowsThePlacedParticles) {
  struct Case {
    const char* file;
    std::vector<std::string> overrides;
  };
  for (const Case& c :
       {Case{"cases/wingtank_80.json", {"resolution.dx=0.02"}},
        Case{"cases/wingtank_30.json", {"resolution.dx=0.02"}},
        Case{"cases/wingtank_30.json", {"resolution.dx=0.02", "walls={\"model\": \"adami\"}"}},
        Case{"cases/dam_break.json", {}}}) {
    const CaseSpec spec = testing::parse(testing::load_case(c.file, c.overrides));
    const ResourceEstimate e = estimate_resources(spec);
    const TankRun run(spec);
    const double fluid = static_cast<double>(run.state().fluid.size());
    const double walls =
        static_cast<double>(run.state().walls.size() + run.state().boundary.size());
    EXPECT_NEAR(e.fluid_particles / fluid, 1.0, 0.1) << c.file << " " << fluid;
    EXPECT_NEAR(e.wall_particles / walls, 1.0, 0.35) << c.file << " " << walls;
  }
}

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
  // Each phase's share of the run: its steps add up to the run's, its wall time to at most
  // the run's, and its cost per simulated second is wall time over duration.
  long long steps = 0;
  double wall = 0.0;
  for (const auto& phase : summary["phases"]) {
    steps += phase["steps"].get<long long>();
    wall += phase["wall_seconds"].get<double>();
    EXPECT_GT(phase["wall_seconds"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(
        phase["wall_seconds_per_simulated_second"].get<double>(),
        phase["wall_seconds"].get<double>() / phase["simulated_seconds"].get<double>());
  }
  EXPECT_EQ(steps, summary["steps"].get<long long>());
  EXPECT_LE(wall, summary["wall_seconds"].get<double>());

  // extremes.csv: window maxima whose largest, per phase, are at most the phase's extremes in
  // the summary; over all phases those are the run's largest speed and compression.
  std::ifstream extremes(dir / "extremes.csv");
  std::getline(extremes, header);
  EXPECT_EQ(header, "phase,t,max_speed,max_speed_over_c0,max_compression,min_dt");
  std::map<std::string, double> fastest, most_compressed;
  int extreme_rows = 0;
  while (std::getline(extremes, line)) {
    ++extreme_rows;
    std::stringstream s(line);
    std::string phase, cell;
    std::getline(s, phase, ',');
    std::vector<double> v;
    while (std::getline(s, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 5u) << line;
    for (const double x : v) ASSERT_TRUE(std::isfinite(x)) << line;
    const double c0 = summary["phases"][phase == "settle" ? 0 : 1]["c0"].get<double>();
    // The CSV holds 9 significant digits.
    EXPECT_NEAR(v[2], v[1] / c0, 1e-8 * v[1] / c0) << line;
    EXPECT_GT(v[4], 0.0) << line;
    fastest[phase] = std::max(fastest[phase], v[1]);
    most_compressed[phase] = std::max(most_compressed[phase], v[3]);
  }
  EXPECT_GE(extreme_rows, 30);  // 0.5 s + 0.3 s at 25 ms
  double run_fastest = 0.0, run_compressed = 0.0;
  for (const auto& phase : summary["phases"]) {
    const std::string name = phase["name"].get<std::string>();
    const Json& e = phase["extremes"];
    EXPECT_GE(e["max_speed"].get<double>() * (1.0 + 1e-8), fastest[name]) << name;
    EXPECT_GE(e["max_compression"].get<double>() * (1.0 + 1e-8), most_compressed[name]) << name;
    EXPECT_GT(fastest[name], 0.0) << name;
    run_fastest = std::max(run_fastest, e["max_speed"].get<double>());
    run_compressed = std::max(run_compressed, e["max_compression"].get<double>());
  }
  EXPECT_EQ(run_fastest, summary["max_speed"].get<double>());
  EXPECT_EQ(run_compressed, summary["max_compression"].get<double>());
}

// The gust runs at a higher c0 than the settle. At the change the densities are re-expressed
// in the new equation of state so that the pressures (hence the forces) stay where they were;
// keeping the densities instead would multiply every pressure by (c_gust / c_settle)^2.
TEST(WingTankRun, PhaseSoundSpeedChangeKeepsPressuresContinuous) {
  const auto dir = testing::scratch_dir("phase_c0");
  const std::vector<std::string> settle_only = {"resolution.dx=0.03", "phases.0.duration=0.2"};
  Json settle_doc = testing::load_case("cases/wingtank_30.json", settle_only);
  settle_doc["phases"].erase(1);
  settle_doc["phases"][0].erase("sound_speed");
  const CaseSpec settle_spec = testing::parse(settle_doc);
  TankRun settle(settle_spec);
  settle.set_checkpoint_plan({dir, 0.0, {}});
  ASSERT_TRUE(settle.run());
  const SimulationState<2> settled = settle.state();
  const double settle_c0 = settle_spec.model.c0;
  ASSERT_EQ(settled.sound_speed, settle_c0);

  Json gust_doc = testing::load_case("cases/wingtank_30.json", settle_only);
  gust_doc["phases"][0].erase("sound_speed");
  gust_doc["phases"][1]["sound_speed"] = {{"c0", 5.0 * settle_c0}};
  gust_doc["phases"][1]["duration"] = 1e-9;  // one step too short to move anything
  const CaseSpec gust_spec = testing::parse(gust_doc);
  ASSERT_EQ(gust_spec.phases[1].sound_speed, 5.0 * settle_c0);
  TankRun gust(gust_spec);
  gust.restore(read_checkpoint(dir / "settled.h5"));
  ASSERT_TRUE(gust.run());  // begins the gust (the change of c0) and takes one tiny step
  const SimulationState<2>& after = gust.state();
  EXPECT_EQ(after.sound_speed, 5.0 * settle_c0);
  ASSERT_EQ(after.fluid.id, settled.fluid.id);
  double largest = 0.0, worst_jump = 0.0, largest_compression = 0.0, compression_error = 0.0;
  for (std::size_t i = 0; i < settled.fluid.size(); ++i) {
    largest = std::max(largest, std::abs(settled.fluid.pressure[i]));
    worst_jump =
        std::max(worst_jump, std::abs(after.fluid.pressure[i] - settled.fluid.pressure[i]));
    const double before = settled.fluid.density[i] - settle_spec.model.rho0;
    const double now = after.fluid.density[i] - settle_spec.model.rho0;
    largest_compression = std::max(largest_compression, std::abs(before));
    // Small compressions scale with 1 / c0^2 at equal pressure.
    compression_error = std::max(compression_error, std::abs(now - before / 25.0));
  }
  ASSERT_GT(largest, 1000.0);  // the settled column holds hydrostatic pressure
  EXPECT_LT(worst_jump, 1e-4 * largest);
  EXPECT_LT(compression_error, 0.005 * largest_compression);
}

// Sees the fluid's densities as the first phase ends and as the second begins, i.e. either
// side of a change of c0.
struct DensitiesAcrossPhases final : Analyzer {
  std::vector<double> at_end, at_begin;
  void begin_phase(const PhaseSpec&, const SimulationState<2>& state) override {
    at_begin = state.fluid.density;
  }
  void after_step(const SimulationState<2>&, const Point2&) override {}
  void end_phase(const SimulationState<2>& state) override {
    if (at_end.empty()) at_end = state.fluid.density;
  }
};

// Lowering c0 re-expresses the densities at equal pressure. A tensile state deeper than the
// new equation of state reaches (P < -P0_new: rho/rho0 < 0.99812 at 350 -> 40 m/s) has no
// density, and one just short of it a density far past the guard's expansion bound: those are
// clamped at the new c0's pressure at half the guard's deficit. Milder tension and compression
// keep their pressure.
TEST(WingTankRun, LoweringTheSoundSpeedClampsTensionItCannotCarry) {
  Json doc = testing::load_case("cases/full_compartment.json", {"resolution.dx=0.05"});
  doc["phases"] =
      Json::array({{{"name", "fast"}, {"duration", 1e-7}, {"sound_speed", {{"c0", 350.0}}}},
                   {{"name", "slow"}, {"duration", 1e-7}, {"sound_speed", {{"c0", 40.0}}}}});
  doc["output"] = Json::object();
  const CaseSpec spec = testing::parse(doc);
  TankRun run(spec);
  auto probe = std::make_unique<DensitiesAcrossPhases>();
  const DensitiesAcrossPhases& seen = *probe;
  run.add_analyzer(std::move(probe));
  const double rho0 = spec.model.rho0;
  auto& fluid = run.state().fluid;
  const std::size_t n = fluid.size();
  ASSERT_GT(n, 100u);
  // Interior particles: beyond the new tensile limit, just short of it, mild tension,
  // compression.
  const std::vector<std::size_t> set = {n / 2, n / 2 + 2, n / 3, n / 4};
  const std::vector<double> ratio = {0.998, 0.99820, 0.99995, 1.0005};
  for (std::size_t k = 0; k < set.size(); ++k) fluid.density[set[k]] = ratio[k] * rho0;
  bool finished = false;
  ASSERT_NO_THROW(finished = run.run());
  ASSERT_TRUE(finished);

  const TaitEos fast{rho0, 350.0}, slow{rho0, 40.0};
  ASSERT_EQ(seen.at_end.size(), n);
  ASSERT_EQ(seen.at_begin.size(), n);
  const double clamped = rho0 * (1.0 - 0.5 * spec.max_density_deficit);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(std::isfinite(seen.at_begin[i])) << i;
    const double before = fast.pressure(seen.at_end[i]);
    const double floor = slow.pressure(clamped);
    if (before >= floor) {
      EXPECT_NEAR(slow.pressure(seen.at_begin[i]), before, 1e-6 * std::abs(floor)) << i;
    } else {
      EXPECT_NEAR(seen.at_begin[i], clamped, 1e-9 * rho0) << i;
    }
  }
  // The states set above: the first two clamped, the others at equal pressure.
  EXPECT_NEAR(seen.at_begin[set[0]], clamped, 1e-9 * rho0);
  EXPECT_NEAR(seen.at_begin[set[1]], clamped, 1e-9 * rho0);
  EXPECT_GT(seen.at_begin[set[2]], clamped + 0.1 * rho0);
  EXPECT_LT(seen.at_begin[set[2]], rho0);
  EXPECT_GT(seen.at_begin[set[3]], seen.at_end[set[3]]);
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

namespace sloshsph {
namespace {

// m_c a_n / w assumes the fluid moves with the tank, as it does only in a full compartment: a
// part-filled one is flagged (summary and analytic_check.csv carry its fill), and the
// full_compartment validation metric gives no error for it.
TEST(WingTankRun, AnalyticCheckFlagsACompartmentThatIsNotFull) {
  for (const double fraction : {1.0, 0.75}) {  // whole rows of dx = 0.05
    const CaseSpec spec = testing::parse(
        testing::load_case("cases/full_compartment.json",
                           {"resolution.dx=0.05", "phases.0.duration=0.05", "phases.1.duration=0.1",
                            "fill.fraction=" + std::to_string(fraction)}));
    const auto dir = testing::scratch_dir("analytic_fill_" + std::to_string(fraction));
    TankRun run(spec);
    attach_case_analyzers(run, dir);
    const Point2 start = centroid(run.state().fluid);
    ASSERT_TRUE(run.run());
    const Json check = run.summary()["analytic_check"];
    ASSERT_TRUE(check.contains("compartment_full")) << check.dump();
    const bool full = fraction == 1.0;
    EXPECT_EQ(check["compartment_full"].get<bool>(), full) << check.dump();
    EXPECT_NEAR(check["compartment_fill"].get<double>(), fraction, 1e-9) << check.dump();

    std::ifstream csv(dir / "analytic_check.csv");
    std::string header, row;
    std::getline(csv, header);
    EXPECT_EQ(header, "t,computed,analytic,fill");
    ASSERT_TRUE(std::getline(csv, row));
    EXPECT_NEAR(std::stod(row.substr(row.rfind(',') + 1)), fraction, 1e-8) << row;  // 9 digits

    const ValidationOutcome outcome = evaluate_validation("full_compartment", start, run, dir);
    EXPECT_EQ(std::isfinite(outcome.error), full) << outcome.detail;
  }
}

}  // namespace
}  // namespace sloshsph
