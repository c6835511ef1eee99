// Periodic boundaries: the box's minimum image and wrap, the cell list and the Verlet neighbour
// list with periodic axes against brute force with minimum images, momentum across the seam,
// and a periodic channel at rest staying at rest.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "sloshsph/cell_list.hpp"
#include "sloshsph/eos.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/neighbour_list.hpp"
#include "sloshsph/periodic.hpp"
#include "sloshsph/rates.hpp"
#include "sloshsph/validation.hpp"
#include "test_blocks.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

using Pairs = std::set<std::pair<Index, Index>>;

TEST(PeriodicBox, InertWithoutPeriodicAxes) {
  const PeriodicBox<2> box;
  EXPECT_FALSE(box.any());
  const Vec<2> a(5.0, -3.0), b(-7.0, 2.0);
  EXPECT_EQ(box.displacement(a, b), Vec<2>(a - b));
  EXPECT_EQ(box.wrap(a), a);
  EXPECT_EQ((pair_vector<false>(box, a, b)), Vec<2>(a - b));
}

TEST(PeriodicBox, MinimumImageAndWrap2D) {
  const auto box = PeriodicBox<2>::along(0, -1.0, 2.0);  // x in [-1, 1)
  EXPECT_TRUE(box.any());
  EXPECT_TRUE(box.is_periodic(0));
  EXPECT_FALSE(box.is_periodic(1));
  // Across the seam: 0.9 and -0.9 are 0.2 apart.
  const Vec<2> r = box.displacement(Vec<2>(0.9, 0.5), Vec<2>(-0.9, 0.0));
  EXPECT_NEAR(r.x(), -0.2, 1e-15);
  EXPECT_EQ(r.y(), 0.5);  // never shifted along a plain axis
  EXPECT_NEAR(box.displacement(Vec<2>(-0.9, 0.0), Vec<2>(0.9, 0.0)).x(), 0.2, 1e-15);
  EXPECT_NEAR(box.displacement(Vec<2>(0.3, 0.0), Vec<2>(-0.4, 0.0)).x(), 0.7, 1e-15);
  // Antisymmetric.
  const Vec<2> p(0.95, 0.1), q(-0.7, 3.0);
  EXPECT_EQ(box.displacement(p, q), Vec<2>(-box.displacement(q, p)));
  // Wrap: into [-1, 1) by whole periods; plain axes untouched.
  EXPECT_NEAR(box.wrap(Vec<2>(1.25, 7.0)).x(), -0.75, 1e-15);
  EXPECT_EQ(box.wrap(Vec<2>(1.25, 7.0)).y(), 7.0);
  EXPECT_NEAR(box.wrap(Vec<2>(-1.5, 0.0)).x(), 0.5, 1e-15);
  EXPECT_NEAR(box.wrap(Vec<2>(9.5, 0.0)).x(), -0.5, 1e-12);
  EXPECT_EQ(box.wrap(Vec<2>(1.0, 0.0)).x(), -1.0);  // the upper end is the lower end
  EXPECT_EQ(box.wrap(Vec<2>(-1.0, 0.0)).x(), -1.0);
  const double below = std::nextafter(-1.0, -2.0);  // round-off must not leave the period
  const double wrapped = box.wrap(Vec<2>(below, 0.0)).x();
  EXPECT_GE(wrapped, -1.0);
  EXPECT_LT(wrapped, 1.0);
  EXPECT_TRUE(std::isnan(box.wrap(Vec<2>(std::nan(""), 0.0)).x()));  // left to the guard
}

TEST(PeriodicBox, MinimumImage3DWithTwoPeriodicAxes) {
  PeriodicBox<3> box;
  box.periodic = {true, false, true};
  box.lower = Vec<3>(0.0, 0.0, 0.0);
  box.length = Vec<3>(1.0, 1.0, 0.5);
  const Vec<3> r = box.displacement(Vec<3>(0.05, 0.9, 0.45), Vec<3>(0.95, 0.05, 0.02));
  EXPECT_NEAR(r.x(), 0.1, 1e-15);
  EXPECT_NEAR(r.y(), 0.85, 1e-15);
  EXPECT_NEAR(r.z(), -0.07, 1e-15);
  const Vec<3> w = box.wrap(Vec<3>(-0.25, -0.25, 0.6));
  EXPECT_NEAR(w.x(), 0.75, 1e-15);
  EXPECT_EQ(w.y(), -0.25);
  EXPECT_NEAR(w.z(), 0.1, 1e-15);
}

template <int Dim>
Pairs brute_pairs(const std::vector<Vec<Dim>>& points, double radius, const PeriodicBox<Dim>& box) {
  Pairs pairs;
  for (Index a = 0; a < points.size(); ++a) {
    for (Index b = 0; b < points.size(); ++b) {
      if (b != a && box.displacement(points[a], points[b]).squaredNorm() < radius * radius)
        pairs.insert({a, b});
    }
  }
  return pairs;
}

template <int Dim>
Pairs cell_pairs(const std::vector<Vec<Dim>>& points, double radius, const PeriodicBox<Dim>& box,
                 int cells_per_radius) {
  CellList<Dim> cells;
  cells.set_periodic(box);
  cells.build(points, radius, cells_per_radius);
  Pairs pairs;
  for (Index a = 0; a < points.size(); ++a) {
    std::set<Index> seen;
    cells.for_each_candidate(points[a], [&](Index b) {
      EXPECT_TRUE(seen.insert(b).second) << "candidate " << b << " visited twice";
      if (b != a && box.displacement(points[a], points[b]).squaredNorm() < radius * radius)
        pairs.insert({a, b});
    });
  }
  return pairs;
}

// Pairs whose plain distance is beyond the radius: found only through the seam.
template <int Dim>
std::size_t seam_pairs(const Pairs& pairs, const std::vector<Vec<Dim>>& points, double radius) {
  std::size_t n = 0;
  for (const auto& [a, b] : pairs) n += (points[a] - points[b]).norm() >= radius ? 1 : 0;
  return n;
}

TEST(PeriodicCellList, EqualsBruteForceWithMinimumImage2D) {
  std::mt19937 random(11);
  const auto box = PeriodicBox<2>::along(0, -0.3, 1.7);
  std::uniform_real_distribution<double> x(-0.3, 1.4), y(0.0, 0.5);
  std::vector<Vec<2>> points(1200);
  for (auto& p : points) p = Vec<2>(x(random), y(random));
  // Small and large radii: the largest leaves fewer cells along x than a query spans.
  for (const double radius : {0.04, 0.13, 0.3, 0.8}) {
    for (const int per_radius : {1, 2}) {
      const Pairs expected = brute_pairs(points, radius, box);
      EXPECT_EQ(cell_pairs(points, radius, box, per_radius), expected)
          << "radius " << radius << ", " << per_radius << " cells per radius";
      EXPECT_GT(seam_pairs(expected, points, radius), 0u);
    }
  }
}

TEST(PeriodicCellList, EqualsBruteForceWithTwoPeriodicAxes3D) {
  std::mt19937 random(5);
  PeriodicBox<3> box;
  box.periodic = {true, false, true};
  box.lower = Vec<3>(0.0, 0.0, 0.0);
  box.length = Vec<3>(1.0, 1.0, 0.7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Vec<3>> points(700);
  for (auto& p : points) p = Vec<3>(unit(random), unit(random), 0.7 * unit(random));
  for (const double radius : {0.12, 0.3}) {
    const Pairs expected = brute_pairs(points, radius, box);
    EXPECT_EQ(cell_pairs(points, radius, box, 2), expected) << "radius " << radius;
    EXPECT_GT(seam_pairs(expected, points, radius), 0u);
  }
}

TEST(PeriodicCellList, LatticeAcrossTheSeamAndQueriesOutsideThePeriod) {
  // A lattice that continues across the seam: every point has the same neighbour count.
  const double dx = 0.1, radius = 0.26;
  const auto box = PeriodicBox<2>::along(0, 0.0, 1.0);
  std::vector<Vec<2>> points;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 12; ++j) points.emplace_back((i + 0.5) * dx, (j + 0.5) * dx);
  }
  const Pairs pairs = cell_pairs(points, radius, box, 2);
  EXPECT_EQ(pairs, brute_pairs(points, radius, box));
  std::vector<int> count(points.size(), 0);
  for (const auto& [a, b] : pairs) ++count[a];
  // Rows 3..8 are away from the plain (y) ends: 20 neighbours within 2.6 dx on a square lattice.
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (k % 12 >= 3 && k % 12 < 9) {
      EXPECT_EQ(count[k], 20) << "point " << k;
    }
  }
  // A query beyond the period (an unwrapped wall point at x = 1) sees the points near x = 0.
  CellList<2> cells;
  cells.set_periodic(box);
  cells.build(points, radius, 2);
  bool found_first_column = false;
  cells.for_each_candidate(
      Vec<2>(1.0, 0.55), [&](Index b) { found_first_column = found_first_column || b / 12 == 0; });
  EXPECT_TRUE(found_first_column);
}

TEST(PeriodicNeighbourList, EqualsBruteForceAndFollowsMovesAcrossTheSeam) {
  std::mt19937 random(3);
  const auto box = PeriodicBox<2>::along(0, 0.0, 0.5);
  std::uniform_real_distribution<double> x(0.0, 0.5), y(0.0, 0.3), step(-0.004, 0.004);
  std::vector<Vec<2>> points(600);
  for (auto& p : points) p = Vec<2>(x(random), y(random));
  const double support = 0.05, skin = 0.02;
  CellList<2> cells;
  cells.set_periodic(box);
  cells.build(points, support + skin, 2);
  NeighbourList<2> list;
  list.build_candidates(points, cells, support + skin);
  auto listed = [&]() {
    list.refresh(points, support);
    Pairs pairs;
    for (Index a = 0; a < points.size(); ++a) {
      const auto n = list.of(a);
      for (std::uint32_t k = 0; k < n.count; ++k) pairs.insert({a, n.index[k]});
    }
    return pairs;
  };
  EXPECT_EQ(listed(), brute_pairs(points, support, box));
  EXPECT_GT(seam_pairs(listed(), points, support), 0u);
  // Move by less than half the skin, wrapping: the candidates still hold every pair.
  for (int move = 0; move < 2; ++move) {
    for (auto& p : points) p = box.wrap(Vec<2>(p + Vec<2>(step(random), 0.25 * step(random))));
    ASSERT_FALSE(list.needs_rebuild(points, skin));  // seam crossings are short moves
    EXPECT_EQ(listed(), brute_pairs(points, support, box));
  }
}

ModelParameters periodic_model() {
  return testing::block_model(KernelType::cubic_spline, /*density_diffusion=*/true);
}

// A jittered lattice filling a box periodic along x and y, random velocities and densities.
SimulationState<2> periodic_block(unsigned seed, const ModelParameters& model, int nx, int ny,
                                  double speed_amplitude = 0.5) {
  return testing::jittered_block(seed, model, nx, ny, 0.5, speed_amplitude);
}

PeriodicBox<2> doubly_periodic(const ModelParameters& model, int nx, int ny) {
  PeriodicBox<2> box;
  box.periodic = {true, true};
  box.lower = Vec<2>::Zero();
  box.length = Vec<2>(nx * model.dx, ny * model.dx);
  return box;
}

Vec<2> momentum(const ParticleSet<2>& f) {
  Vec<2> p = Vec<2>::Zero();
  for (std::size_t i = 0; i < f.size(); ++i) p += f.mass[i] * f.velocity[i];
  return p;
}

TEST(PeriodicRates, PairForcesCancelAcrossTheSeam) {
  // Fully periodic: no walls, no body force. Every pair term is antisymmetric, so the total
  // force vanishes to round-off only if pairs across the seams are seen from both sides with
  // opposite minimum images.
  const ModelParameters model = periodic_model();
  const int nx = 20, ny = 12;
  SimulationState<2> s = periodic_block(9, model, nx, ny);
  const auto box = doubly_periodic(model, nx, ny);
  for (auto& p : s.fluid.position) p = box.wrap(p);
  CellList<2> cells, wall_cells;
  cells.set_periodic(box);
  wall_cells.set_periodic(box);
  const double skin = 0.2 * model.h;
  cells.build(s.fluid.position, model.support() + skin, 2);
  wall_cells.build(s.walls.position, model.wall_r0);
  RateEvaluator<2> rates(model, box);
  rates.build_neighbours(s.fluid, cells, skin);
  rates.evaluate_acceleration(s.fluid, s.walls, wall_cells, Vec<2>::Zero());
  rates.evaluate_density_rate(s.fluid, Vec<2>::Zero());
  Vec<2> force = Vec<2>::Zero();
  double scale = 0.0, mass_scale = 0.0;
  for (std::size_t i = 0; i < s.fluid.size(); ++i) {
    force += s.fluid.mass[i] * s.fluid.acceleration[i];
    scale += s.fluid.mass[i] * s.fluid.acceleration[i].norm();
    mass_scale += std::abs(s.fluid.density_rate[i]);
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LT(force.norm(), 1e-12 * scale);
  // Every particle has a full support: as many pairs as in the interior of a lattice.
  EXPECT_NEAR(static_cast<double>(rates.last_pair_count()) / s.fluid.size(), 20.0, 3.0);
  // Each particle sees the seam pairs: the pair count equals brute force with minimum image.
  EXPECT_EQ(rates.last_pair_count(), brute_pairs(s.fluid.position, model.support(), box).size());
  EXPECT_GT(mass_scale, 0.0);
}

TEST(PeriodicRates, PeriodicLoopsEqualThePlainLoopsAwayFromTheSeam) {
  // A period much longer than the fluid: no pair crosses the seam, so the periodic (scalar)
  // loops must give the plain (SIMD) loops' rates to round-off.
  const ModelParameters model = periodic_model();
  const int nx = 16, ny = 10;
  SimulationState<2> plain = periodic_block(4, model, nx, ny);
  for (auto& p : plain.fluid.position) p += Vec<2>(0.05, 0.0);
  SimulationState<2> periodic = plain;
  const auto box = PeriodicBox<2>::along(0, 0.0, 1.0);
  auto evaluate = [&](SimulationState<2>& s, const PeriodicBox<2>& b) {
    CellList<2> cells, wall_cells;
    cells.set_periodic(b);
    wall_cells.set_periodic(b);
    cells.build(s.fluid.position, model.support(), 2);
    wall_cells.build(s.walls.position, model.wall_r0);
    RateEvaluator<2> rates(model, b);
    rates.build_neighbours(s.fluid, cells, 0.0);
    rates.evaluate_acceleration(s.fluid, s.walls, wall_cells, Vec<2>(0.0, -9.81));
    rates.evaluate_density_rate(s.fluid, Vec<2>(0.0, -9.81));
  };
  evaluate(plain, PeriodicBox<2>{});
  evaluate(periodic, box);
  for (std::size_t i = 0; i < plain.fluid.size(); ++i) {
    const double a_scale = 1e-9 * (1.0 + plain.fluid.acceleration[i].norm());
    EXPECT_NEAR((plain.fluid.acceleration[i] - periodic.fluid.acceleration[i]).norm(), 0.0,
                a_scale);
    EXPECT_NEAR(plain.fluid.density_rate[i], periodic.fluid.density_rate[i],
                1e-9 * (1.0 + std::abs(plain.fluid.density_rate[i])));
  }
}

TEST(PeriodicIntegrator, MomentumConservedAcrossTheSeam) {
  ModelParameters model = periodic_model();
  const int nx = 8, ny = 10;
  SimulationState<2> s = periodic_block(21, model, nx, ny, 0.05);
  const auto box = doubly_periodic(model, nx, ny);
  // Everything drifts along +x so that particles cross the seam during the run.
  for (auto& v : s.fluid.velocity) v += Vec<2>(2.0, 0.0);
  BlowUpGuard<2> guard;
  guard.rho0 = model.rho0;
  TimeStepControl control;
  control.max_dt = 1e-3;
  Integrator<2> integrator(model, control, guard, box);
  const BodyForce<2> none;  // gravity zero, no tank motion
  integrator.initialise(s, none);
  const Vec<2> before = momentum(s.fluid);
  const double scale = [&] {
    double sum = 0.0;
    for (std::size_t i = 0; i < s.fluid.size(); ++i)
      sum += s.fluid.mass[i] * s.fluid.velocity[i].norm();
    return sum;
  }();
  double travelled = 0.0;
  for (int step = 0; step < 5000 && travelled < 1.2 * box.length.x(); ++step) {
    const double dt = integrator.stable_dt(s);
    integrator.step(s, none, dt);
    travelled += dt * 2.0;
  }
  ASSERT_GT(travelled, box.length.x());  // each particle crossed the seam at least once
  for (const auto& p : s.fluid.position) {
    EXPECT_GE(p.x(), 0.0);
    EXPECT_LT(p.x(), box.length.x());
    EXPECT_GE(p.y(), 0.0);
    EXPECT_LT(p.y(), box.length.y());
  }
  EXPECT_LT((momentum(s.fluid) - before).norm(), 1e-10 * scale);
}

// The Poiseuille case without its body force: fluid at rest between the plates must stay at
// rest (no force from the seam, the walls or the dummy layers).
void expect_channel_stays_at_rest(const std::string& file) {
  Json d = testing::load_case(file);
  d["phases"][0]["duration"] = 0.05;
  d["phases"][0]["tank_acceleration"]["span"]["amplitude_g"] = 0.0;
  const CaseSpec spec = testing::parse(d);
  TankRun run(spec);
  const std::size_t particles = run.state().fluid.size();
  ASSERT_EQ(particles, 100u);  // 10 x 10 lattice, seamless across the period
  ASSERT_TRUE(run.run());
  double fastest = 0.0;
  for (const auto& v : run.state().fluid.velocity) fastest = std::max(fastest, v.norm());
  EXPECT_LT(fastest, 1e-12) << file;  // u_centre of the driven case is 1e-3 m/s
  EXPECT_LT(run.state().max_compression, 1e-12) << file;
  EXPECT_EQ(particles_outside(spec.geometry, run.state().fluid), 0u);
}

TEST(PeriodicChannel, FluidAtRestStaysAtRestWithLennardJonesPlates) {
  expect_channel_stays_at_rest("cases/validation/poiseuille.json");
}

TEST(PeriodicChannel, FluidAtRestStaysAtRestWithAdamiPlates) {
  expect_channel_stays_at_rest("cases/validation/poiseuille_adami_dd.json");
}

TEST(PeriodicChannel, WallsAndLayersContinueAcrossTheSeam) {
  for (const char* file :
       {"cases/validation/poiseuille.json", "cases/validation/poiseuille_adami.json"}) {
    const CaseSpec spec = testing::parse(testing::load_case(file));
    TankRun run(spec);
    const auto& s = run.state();
    // Wall particles and dummy particles lie within the period, evenly spaced along x.
    for (const ParticleSet<2>* set : {&s.walls, &s.boundary}) {
      for (const auto& p : set->position) {
        EXPECT_GE(p.x(), 0.0);
        EXPECT_LT(p.x(), 1e-3);
      }
    }
    EXPECT_GT(s.boundary.size(), 0u);  // both models have layers (no-slip)
    // No dummy particle beyond the open ends, and none within the channel.
    for (const auto& p : s.boundary.position) EXPECT_TRUE(p.y() < 0.0 || p.y() > 1e-3);
  }
}

TEST(PeriodicChannel, LengthMustHoldWholeSpacings) {
  Json d = testing::load_case("cases/validation/poiseuille.json");
  d["geometry"]["length"] = 0.00105;
  try {
    testing::parse(d);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/geometry/length"), std::string::npos) << e.what();
  }
  d["geometry"]["length"] = 0.0003;  // 3 dx: shorter than three supports
  EXPECT_THROW(testing::parse(d), ConfigError);
  d["geometry"]["period"] = 1.0;  // unknown keys are rejected
  d["geometry"]["length"] = 0.001;
  EXPECT_THROW(testing::parse(d), ConfigError);
}

TEST(PoiseuilleReference, SeriesStartsAtRestAndApproachesTheParabola) {
  const double force = 0.02, nu = 2.7e-6, d = 1e-3;
  for (const double y : {0.1e-3, 0.37e-3, 0.5e-3, 0.9e-3}) {
    const double steady = force / (2.0 * nu) * y * (d - y);
    EXPECT_NEAR(poiseuille_velocity(y, 0.0, force, nu, d), 0.0, 1e-5 * steady);
    EXPECT_NEAR(poiseuille_velocity(y, 10.0, force, nu, d), steady, 1e-12 * steady);
    // One time constant d^2 / (pi^2 nu) in, the slowest mode has decayed by e.
    const double tau = d * d / (M_PI * M_PI * nu);
    const double u = poiseuille_velocity(y, 3.0 * tau, force, nu, d);
    EXPECT_GT(u, 0.0);
    EXPECT_LT(u, steady);
  }
  EXPECT_DOUBLE_EQ(poiseuille_velocity(0.0, 0.01, force, nu, d), 0.0);
}

}  // namespace
}  // namespace sloshsph
