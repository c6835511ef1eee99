// Verlet neighbour candidates with a skin: a list refreshed from reused candidates is the list
// a fresh search gives (same pairs, same order, hence the same rates, bit for bit), the rebuild
// trigger fires exactly when a particle has moved half the skin, and a run does not depend on the
// skin.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sloshsph/eos.hpp"
#include "sloshsph/integrator.hpp"
#include "test_blocks.hpp"

namespace sloshsph {
namespace {

ModelParameters block_model(KernelType kernel) {
  return testing::block_model(kernel, /*density_diffusion=*/true);
}

// A jittered block of fluid in a box of wall particles.
SimulationState<2> jittered_block(unsigned seed, const ModelParameters& model) {
  const int nx = 30, ny = 20;
  SimulationState<2> s = testing::jittered_block(seed, model, nx, ny, 0.5);
  testing::add_wall_box(s, model, nx, ny);
  return s;
}

void build_fresh(RateEvaluator<2>& rates, const ParticleSet<2>& fluid, double skin) {
  CellList<2> cells;
  cells.build(fluid.position, rates.model().support() + skin,
              Integrator<2>::fluid_cells_per_support);
  rates.build_neighbours(fluid, cells, skin);
}

void expect_same_lists(const NeighbourList<2>& a, const NeighbourList<2>& b, const char* what) {
  ASSERT_EQ(a.particle_count(), b.particle_count()) << what;
  ASSERT_EQ(a.pair_count(), b.pair_count()) << what;
  for (std::size_t i = 0; i < a.particle_count(); ++i) {
    const auto la = a.of(i), lb = b.of(i);
    ASSERT_EQ(la.count, lb.count) << what << ": particle " << i;
    for (std::uint32_t k = 0; k < la.count; ++k) {
      ASSERT_EQ(la.index[k], lb.index[k]) << what << ": particle " << i;
      if (k > 0) {
        ASSERT_LT(la.index[k - 1], la.index[k]) << what << ": ascending";
      }
    }
  }
}

// Moves every particle by a random displacement of length below `largest`, and one particle
// by exactly `largest`.
void displace(ParticleSet<2>& fluid, double largest, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), fraction(0.0, 1.0);
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const double phi = angle(random);
    const double length = i == fluid.size() / 2 ? largest : largest * fraction(random);
    fluid.position[i] += length * Vec<2>(std::cos(phi), std::sin(phi));
  }
}

TEST(VerletList, RefreshedListEqualsAFreshSearchBitForBit) {
  for (const KernelType kernel : {KernelType::cubic_spline, KernelType::wendland_c2}) {
    const ModelParameters model = block_model(kernel);
    SimulationState<2> s = jittered_block(21, model);
    const double skin = 0.3 * model.h;
    RateEvaluator<2> reused(model), fresh(model);
    build_fresh(reused, s.fluid, skin);
    EXPECT_GT(reused.neighbours().candidate_count(), reused.neighbours().pair_count());
    // Wall cells half a skin larger let the reused evaluator keep its wall candidates too; the
    // fresh one searches the walls at every evaluation.
    CellList<2> wall_cells, wider_wall_cells;
    wall_cells.build(s.walls.position, reused.wall_interaction_radius());
    wider_wall_cells.build(s.walls.position, reused.wall_interaction_radius() + 0.5 * skin);
    const Vec<2> body_force(-0.8, -9.81);
    for (unsigned round = 0; round < 4; ++round) {
      // Just under half the skin: many pairs cross the support, none is missed.
      displace(s.fluid, 0.4999 * skin, 100 + round);
      ASSERT_FALSE(reused.neighbours_need_rebuild(s.fluid)) << "round " << round;
      // Displacements add up from the build, so undo this round's before the next one.
      reused.refresh_neighbours(s.fluid);
      build_fresh(fresh, s.fluid, 0.0);
      expect_same_lists(reused.neighbours(), fresh.neighbours(), "refreshed vs fresh");

      ParticleSet<2> fluid_a = s.fluid, fluid_b = s.fluid;
      ParticleSet<2> walls_a = s.walls, walls_b = s.walls;
      reused.evaluate_density_rate(fluid_a, body_force);
      reused.evaluate_acceleration(fluid_a, walls_a, wider_wall_cells, body_force);
      fresh.evaluate_density_rate(fluid_b, body_force);
      fresh.evaluate_acceleration(fluid_b, walls_b, wall_cells, body_force);
      for (std::size_t i = 0; i < s.fluid.size(); ++i) {
        ASSERT_EQ(fluid_a.density_rate[i], fluid_b.density_rate[i]) << i;
        ASSERT_EQ(fluid_a.acceleration[i], fluid_b.acceleration[i]) << i;
      }
      std::size_t pressed = 0;
      for (std::size_t w = 0; w < s.walls.size(); ++w) {
        ASSERT_EQ(walls_a.wall_force[w], walls_b.wall_force[w]) << w;
        pressed += walls_a.wall_force[w].squaredNorm() > 0.0;
      }
      EXPECT_GT(pressed, 20u) << "the block should press on the walls";
      // Back to the build's positions (up to round-off far below the margin kept in the test).
      displace(s.fluid, -0.4999 * skin, 100 + round);
    }
  }
}

TEST(VerletList, RebuildTriggerFiresAtHalfTheSkin) {
  const ModelParameters model = block_model(KernelType::cubic_spline);
  SimulationState<2> s = jittered_block(22, model);
  const double skin = 0.2 * model.h;
  RateEvaluator<2> rates(model);
  EXPECT_TRUE(rates.neighbours_need_rebuild(s.fluid)) << "nothing built yet";
  build_fresh(rates, s.fluid, skin);
  EXPECT_FALSE(rates.neighbours_need_rebuild(s.fluid));
  const std::size_t mover = 123;
  const Vec<2> start = s.fluid.position[mover];
  s.fluid.position[mover] = start + Vec<2>(0.49 * skin, 0.0);
  EXPECT_FALSE(rates.neighbours_need_rebuild(s.fluid));
  s.fluid.position[mover] = start + Vec<2>(0.0, -0.5 * skin);
  EXPECT_TRUE(rates.neighbours_need_rebuild(s.fluid)) << "half the skin";
  s.fluid.position[mover] = start + Vec<2>(0.4 * skin, 0.4 * skin);  // 0.57 skin diagonally
  EXPECT_TRUE(rates.neighbours_need_rebuild(s.fluid));
  s.fluid.position[mover] = start;
  EXPECT_FALSE(rates.neighbours_need_rebuild(s.fluid));

  // Two particles 0.98 skin beyond the support (candidates, not neighbours) approach head on,
  // each by 0.49 skin: the trigger stays quiet, and the pair, now within the support, is listed.
  SimulationState<2> two;
  two.fluid.resize(2);
  for (std::size_t i = 0; i < 2; ++i) {
    two.fluid.density[i] = model.rho0;
    two.fluid.mass[i] = 0.1;
  }
  const double gap = model.support() + 0.98 * skin;
  two.fluid.position[0] = Vec<2>(0.0, 0.0);
  two.fluid.position[1] = Vec<2>(gap, 0.0);
  RateEvaluator<2> pair(model);
  build_fresh(pair, two.fluid, skin);
  EXPECT_EQ(pair.last_pair_count(), 0u);
  two.fluid.position[0] = Vec<2>(0.49 * skin, 0.0);
  two.fluid.position[1] = Vec<2>(gap - 0.49 * skin, 0.0);
  ASSERT_FALSE(pair.neighbours_need_rebuild(two.fluid));
  pair.refresh_neighbours(two.fluid);
  EXPECT_EQ(pair.last_pair_count(), 2u) << "the approaching pair is listed from both sides";

  // A changed particle count, or no skin, always asks for a rebuild.
  ParticleSet<2> fewer = s.fluid;
  fewer.resize(s.fluid.size() - 1);
  EXPECT_TRUE(rates.neighbours_need_rebuild(fewer));
  RateEvaluator<2> no_skin(model);
  build_fresh(no_skin, s.fluid, 0.0);
  EXPECT_TRUE(no_skin.neighbours_need_rebuild(s.fluid));
}

// Every run's fluid and Lennard-Jones wall forces the same as the first's, bit for bit.
void expect_runs_identical(const std::vector<SimulationState<2>>& results) {
  for (std::size_t r = 1; r < results.size(); ++r) {
    const auto& a = results[0].fluid;
    const auto& b = results[r].fluid;
    ASSERT_EQ(results[0].time, results[r].time);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a.id[i], b.id[i]) << "run " << r;
      ASSERT_EQ(a.position[i], b.position[i]) << "run " << r;
      ASSERT_EQ(a.velocity[i], b.velocity[i]) << "run " << r;
      ASSERT_EQ(a.density[i], b.density[i]) << "run " << r;
    }
    for (std::size_t w = 0; w < results[0].walls.size(); ++w)
      ASSERT_EQ(results[0].walls.wall_force[w], results[r].walls.wall_force[w]);
  }
}

// 30 steps of the state `make_state()` gives under gravity at each skin (0.1 h and 0.3 h after
// a search in every step; the adaptive skin, the default, starts from each), reordered every
// 11 steps: the final states and the builds.
struct SkinRuns {
  std::vector<SimulationState<2>> results;
  std::vector<std::uint64_t> builds;
};

template <class MakeState>
SkinRuns run_at_each_skin(const ModelParameters& model, const MakeState& make_state) {
  const BodyForce<2> gravity(Vec<2>(0.0, -9.81),
                             {std::make_shared<ZeroSignal>(), std::make_shared<ZeroSignal>()});
  BlowUpGuard<2> lenient;
  lenient.max_density_deviation = 1.0;
  SkinRuns runs;
  for (const double skin_over_h : {0.0, 0.1, 0.3}) {
    TimeStepControl control;
    control.reorder_every = 11;
    control.neighbour_skin_over_h = skin_over_h;
    SimulationState<2> s = make_state();
    Integrator<2> integrator(model, control, lenient);
    integrator.initialise(s, gravity);
    for (int step = 0; step < 30; ++step) integrator.step(s, gravity, integrator.stable_dt(s));
    runs.results.push_back(s);
    runs.builds.push_back(integrator.rates().neighbours().build_count());
  }
  return runs;
}

// Steps with reused candidates give the run that a search in every step gives, bit for bit,
// across reorders, and reuse does happen.
TEST(VerletList, RunsDoNotDependOnTheSkin) {
  const ModelParameters model = block_model(KernelType::cubic_spline);
  const SkinRuns runs = run_at_each_skin(model, [&] { return jittered_block(23, model); });
  const auto& results = runs.results;
  const auto& builds = runs.builds;
  EXPECT_EQ(builds[0], 31u) << "no skin: a search in every step";
  EXPECT_LE(builds[2], builds[1]);
  EXPECT_LT(builds[2], 10u);
  EXPECT_LT(builds[1], builds[0]);
  expect_runs_identical(results);
}

// The same with Adami dummy boundary particles (no-slip, so that every boundary term runs): the
// fluid-boundary pairs come from candidates built with the fluid's, and the run is the same
// bit for bit whether they are found in every step or reused.
TEST(VerletList, AdamiBoundaryRunsDoNotDependOnTheSkin) {
  ModelParameters model = block_model(KernelType::cubic_spline);
  model.wall_model = WallModel::adami;
  model.no_slip = true;
  const SkinRuns runs = run_at_each_skin(model, [&] {
    SimulationState<2> s = testing::jittered_block(29, model, 30, 20, 0.5);
    testing::add_boundary_box(s, model, 30, 20, 3);
    return s;
  });
  const auto& results = runs.results;
  const auto& builds = runs.builds;
  EXPECT_EQ(builds[0], 31u);
  EXPECT_LT(builds[2], 10u);
  double largest_force = 0.0;
  for (std::size_t r = 1; r < results.size(); ++r) {
    const auto& a = results[0];
    const auto& b = results[r];
    for (std::size_t i = 0; i < a.fluid.size(); ++i) {
      ASSERT_EQ(a.fluid.position[i], b.fluid.position[i]) << "skin " << r;
      ASSERT_EQ(a.fluid.velocity[i], b.fluid.velocity[i]) << "skin " << r;
      ASSERT_EQ(a.fluid.density[i], b.fluid.density[i]) << "skin " << r;
    }
    for (std::size_t w = 0; w < a.boundary.size(); ++w) {
      ASSERT_EQ(a.boundary.pressure[w], b.boundary.pressure[w]);
      ASSERT_EQ(a.boundary.velocity[w], b.boundary.velocity[w]);
      ASSERT_EQ(a.boundary.wall_force[w], b.boundary.wall_force[w]);
      largest_force = std::max(largest_force, a.boundary.wall_force[w].norm());
    }
  }
  EXPECT_GT(largest_force, 0.0) << "the boundary took part";
}

// The adaptive skin (the default) grows where the candidates last under
// Integrator::short_lived_candidates steps, here in a block stirred at c0 / 16 and stepped at
// cfl 0.8 (particles move up to 0.05 h a step), and the run stays the one a search in every
// step gives, bit for bit, with fewer searches than the fixed skin's; once the block is still,
// the skin shrinks back.
TEST(VerletList, AdaptiveSkinGrowsWhereCandidatesAreShortLivedAndChangesNoResult) {
  const ModelParameters model = block_model(KernelType::cubic_spline);
  const BodyForce<2> gravity(Vec<2>(0.0, -9.81),
                             {std::make_shared<ZeroSignal>(), std::make_shared<ZeroSignal>()});
  BlowUpGuard<2> lenient;
  lenient.max_density_deviation = 1.0;
  lenient.max_density_deficit = 1.0;
  struct Variant {
    double skin_over_h;
    bool adaptive;
  };
  std::vector<SimulationState<2>> results;
  std::vector<std::uint64_t> builds;
  std::vector<double> skins;
  for (const Variant v : {Variant{0.0, false}, Variant{0.1, false}, Variant{0.1, true}}) {
    TimeStepControl control;
    control.cfl = 0.8;
    control.reorder_every = 25;
    control.neighbour_skin_over_h = v.skin_over_h;
    control.adaptive_skin = v.adaptive;
    SimulationState<2> s = testing::jittered_block(31, model, 30, 20, 0.5, model.c0 / 16.0);
    testing::add_wall_box(s, model, 30, 20);
    Integrator<2> integrator(model, control, lenient);
    integrator.initialise(s, gravity);
    for (int step = 0; step < 40; ++step) integrator.step(s, gravity, integrator.stable_dt(s));
    results.push_back(s);
    builds.push_back(integrator.rates().neighbours().build_count());
    skins.push_back(integrator.neighbour_skin_over_h());
    if (v.adaptive) {
      // Still: damped hard, the candidates outlast the reorder interval and the skin shrinks.
      integrator.set_damping_time(1e-6);
      for (int step = 0; step < 60; ++step) integrator.step(s, gravity, integrator.stable_dt(s));
      EXPECT_LT(integrator.neighbour_skin_over_h(), skins.back()) << "shrinks once still";
      EXPECT_GE(integrator.neighbour_skin_over_h(), v.skin_over_h);
    }
  }
  EXPECT_EQ(skins[1], 0.1) << "a fixed skin stays";
  EXPECT_EQ(skins[2], Integrator<2>::max_skin_over_h) << "grown to the largest skin";
  EXPECT_EQ(builds[0], 41u) << "no skin: a search in every step";
  EXPECT_GE(builds[1], 30u) << "0.1 h lasts about a step here";
  EXPECT_LE(builds[2], builds[1] / 2) << "the grown skin searches far less often";
  expect_runs_identical(results);
}

}  // namespace
}  // namespace sloshsph
