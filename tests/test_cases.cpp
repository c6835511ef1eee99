// Short regression runs of the reference cases.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "test_support.hpp"

namespace sloshsph {
namespace {

using testing::load_case;
using testing::parse;
using testing::scratch_dir;

std::vector<std::vector<double>> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// The wing-tank cases run the recommended scheme; cases/study keeps the study's method (the
// reference data in reference/wingtank_30 and _80 were made with it), bit for bit.
TEST(WingTankCases, DefaultsAreTheRecommendedSchemeAndTheStudyKeepsItsMethod) {
  for (const char* fill : {"30", "80"}) {
    const CaseSpec recommended = parse(load_case(std::string("cases/wingtank_") + fill + ".json"));
    EXPECT_EQ(recommended.model.wall_model, WallModel::adami) << fill;
    EXPECT_TRUE(recommended.model.riemann) << fill;
    EXPECT_TRUE(recommended.model.density_diffusion) << fill;
    EXPECT_EQ(recommended.model.diffusion_form, DiffusionForm::molteni_colagrossi) << fill;
    EXPECT_EQ(recommended.time.cfl, 0.8) << fill;
    const CaseSpec study = parse(load_case(std::string("cases/study/wingtank_") + fill + ".json"));
    EXPECT_EQ(study.model.wall_model, WallModel::lennard_jones) << fill;
    EXPECT_FALSE(study.model.riemann) << fill;
    EXPECT_EQ(study.model.alpha, 0.02) << fill;
    EXPECT_FALSE(study.model.density_diffusion) << fill;
    EXPECT_EQ(study.time.cfl, 0.2) << fill;
    EXPECT_EQ(study.phases[0].duration, 10.0) << fill;
    EXPECT_EQ(study.phases[1].sound_speed, 350.0) << fill;
    // The same tank, fill and resolution.
    EXPECT_EQ(study.model.dx, recommended.model.dx) << fill;
    EXPECT_EQ(*study.fill.fraction, *recommended.fill.fraction) << fill;
  }
  EXPECT_EQ(parse(load_case("cases/wingtank_80.json")).phases[1].sound_speed, 200.0);
  EXPECT_EQ(parse(load_case("cases/wingtank_30.json")).phases[1].sound_speed, 300.0);
}

// The wing-tank gusts lower c0 once the slams are over: every change must come after the
// peak of every loaded skin (25 ms mean at least 2 % of the largest) in the committed
// full-resolution run of the case as it stands, so that the peaks users read are those of the
// gust's high c0, bit for bit.
TEST(WingTankCases, SoundSpeedDropsComeAfterEveryLoadedSkinsPeak) {
  // Both runs with the off-lattice fill fix; the 30 % one at the gust's 300 m/s.
  for (const auto& [fill, run] :
       {std::pair{"30", "whole_c0_300"}, std::pair{"80", "whole_offlattice_fix"}}) {
    const CaseSpec spec = parse(load_case(std::string("cases/wingtank_") + fill + ".json"));
    const Json summary =
        load_json_file((testing::source_dir() / "reference" /
                        (std::string("wingtank_") + fill + "_adami") / run / "summary.json")
                           .string());
    ASSERT_EQ(summary.at("status"), "finished") << fill;
    double largest = 0.0;
    for (const auto& [skin, peak] : summary.at("peak_skin_pressure").items())
      largest = std::max(largest, std::abs(peak.at("peak_pressure_pa").get<double>()));
    double last_loaded_peak = 0.0;
    int loaded = 0;
    for (const auto& [skin, peak] : summary.at("peak_skin_pressure").items()) {
      if (std::abs(peak.at("peak_pressure_pa").get<double>()) < 0.02 * largest) continue;
      last_loaded_peak = std::max(last_loaded_peak, peak.at("time_s").get<double>());
      ++loaded;
    }
    EXPECT_GE(loaded, 9) << fill;
    const PhaseSpec& gust = spec.phases.at(1);
    // The run is of the case as it stands: the same gust c0 and changes.
    const Json resolved =
        load_json_file((testing::source_dir() / "reference" /
                        (std::string("wingtank_") + fill + "_adami") / run / "resolved.json")
                           .string());
    const Json& run_c0 = resolved.at("phases").at(1).at("sound_speed");
    EXPECT_EQ(run_c0.at("c0").get<double>(), gust.sound_speed) << fill;
    ASSERT_EQ(run_c0.at("changes").size(), gust.sound_speed_changes.size()) << fill;
    ASSERT_FALSE(gust.sound_speed_changes.empty()) << fill;
    for (const auto& change : gust.sound_speed_changes) {
      EXPECT_GT(change.at, last_loaded_peak) << fill;
      EXPECT_LT(change.sound_speed, gust.sound_speed) << fill;
    }
  }
}

TEST(HydrostaticCase, PressureFollowsRhoGDepthAfterSettling) {
  const CaseSpec spec = parse(load_case("cases/hydrostatic.json"));
  const auto dir = scratch_dir("hydrostatic");
  TankRun run(spec);
  attach_case_analyzers(run, dir);
  const std::size_t particles = run.state().fluid.size();
  ASSERT_TRUE(run.run());
  EXPECT_EQ(run.state().fluid.size(), particles);
  for (const auto& p : run.state().fluid.position) ASSERT_TRUE(spec.geometry.inside(p));

  const auto bins = pressure_profile(spec.geometry, run.state().fluid, spec.model.rho0,
                                     spec.gravity, spec.model.h, 10, run.state().sound_speed);
  int used = 0;
  for (const auto& b : bins) {
    if (b.count == 0) continue;
    ++used;
    EXPECT_NEAR(b.pressure, b.hydrostatic, 0.03 * b.hydrostatic) << "at y = " << b.y;
  }
  EXPECT_GE(used, 8);

  // Kinetic energy: the start-up transient has decayed to a small residue.
  const auto energy = run.summary()["energy"];
  const double peak = energy["max_kinetic_j"].get<double>();
  const double last = energy["final_kinetic_j"].get<double>();
  EXPECT_LT(last, 0.25 * peak);
  double mass = 0.0;
  for (const double m : run.state().fluid.mass) mass += m;
  EXPECT_LT(std::sqrt(2.0 * last / mass), 0.01) << "rms speed after settling (m/s)";
}

TEST(DamBreakCase, SurgeFrontAdvancesBetweenPhysicalBounds) {
  const CaseSpec spec = parse(load_case("cases/dam_break.json", {"phases.0.duration=0.3"}));
  const auto dir = scratch_dir("dam_break");
  TankRun run(spec);
  attach_case_analyzers(run, dir);
  ASSERT_TRUE(run.run());
  const auto rows = read_csv(dir / "front.csv");
  ASSERT_GT(rows.size(), 50u);
  const double a = 0.2;
  const double time_scale = std::sqrt(2.0 * spec.gravity / a);
  double previous = 0.0;
  for (const auto& row : rows) {
    const double T = row[0] * time_scale, Z = row[1] / a;
    EXPECT_GE(Z, previous - 0.05) << "front moved back at T = " << T;
    previous = Z;
    // Ritter's inviscid dry-bed front (1 + 2 T) bounds it from above; a front that has
    // not reached 1 + 0.4 (T - 0.5) by T > 1 would lag Martin & Moyce's measurements badly.
    EXPECT_LE(Z, 1.0 + 2.0 * T + 0.1) << "T = " << T;
    if (T > 1.0) {
      EXPECT_GE(Z, 1.0 + 0.4 * (T - 0.5)) << "T = " << T;
    }
  }
  EXPECT_GT(rows.back()[1], 2.5 * a);
  // The bulk stays within the weakly-compressible regime; particles sliding on the
  // Lennard-Jones floor spike higher (the run reports the largest value).
  std::vector<double> deviation;
  for (const double rho : run.state().fluid.density)
    deviation.push_back(std::abs(rho / spec.model.rho0 - 1.0));
  std::sort(deviation.begin(), deviation.end());
  EXPECT_LT(deviation[deviation.size() * 95 / 100], 0.01);
}

SimulationState<2> run_steps(const CaseSpec& spec, std::uint64_t steps) {
  TankRun run(spec);
  run.run({}, steps);
  return run.state();
}

void expect_identical(const ParticleSet<2>& a, const ParticleSet<2>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    ASSERT_EQ(a.position[i], b.position[i]) << "particle " << a.id[i];
    ASSERT_EQ(a.velocity[i], b.velocity[i]) << "particle " << a.id[i];
    ASSERT_EQ(a.density[i], b.density[i]) << "particle " << a.id[i];
    ASSERT_EQ(a.pressure[i], b.pressure[i]) << "particle " << a.id[i];
  }
}

TEST(Determinism, TwoRunsOfTheSameCaseAreBitIdentical) {
  const CaseSpec spec = parse(load_case("cases/dam_break.json"));
  const SimulationState<2> first = run_steps(spec, 400);
  const SimulationState<2> second = run_steps(spec, 400);
  EXPECT_EQ(first.step, 400u);
  EXPECT_EQ(first.time, second.time);
  expect_identical(first.fluid, second.fluid);
}

TEST(Determinism, ResultsDoNotDependOnTheThreadCount) {
  const CaseSpec spec = parse(load_case("cases/dam_break.json"));
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const SimulationState<2> serial = run_steps(spec, 200);
  omp_set_num_threads(2);
  const SimulationState<2> parallel = run_steps(spec, 200);
  omp_set_num_threads(threads);
  expect_identical(serial.fluid, parallel.fluid);
}

TEST(Guard, UnstableCaseStopsWithAClearMessage) {
  // A sound speed far too low for the dam break's speeds: compression passes the bound.
  const CaseSpec spec = parse(load_case("cases/dam_break.json", {"sound_speed.c0=2.0"}));
  TankRun run(spec);
  try {
    run.run();
    FAIL() << "expected a blow-up";
  } catch (const BlowUp& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("blow-up at step"), std::string::npos) << what;
    EXPECT_NE(what.find("particle id"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace sloshsph
