// The lane test returns vectors by value from always-inlined terms; GCC's ABI note on such
// returns does not apply (as in rates.cpp).
#pragma GCC diagnostic ignored "-Wpsabi"

#include <gtest/gtest.h>

#include <array>
#include <random>

#include "sloshsph/analysis.hpp"
#include "sloshsph/body_force.hpp"
#include "sloshsph/eos.hpp"
#include "sloshsph/forces.hpp"
#include "sloshsph/geometry.hpp"
#include "sloshsph/integrator.hpp"
#include "test_blocks.hpp"

namespace sloshsph {
namespace {

// The shared block model (test_blocks.hpp); these tests have no walls and no diffusion.
ModelParameters test_model() {
  return testing::block_model(KernelType::cubic_spline, false);
}

// A jittered block of fluid with random velocities and densities, no walls.
SimulationState<2> random_block(unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), speed(-0.5, 0.5),
      density(995.0, 1010.0);
  SimulationState<2> s;
  s.fluid.resize(30 * 20);
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 20; ++j) {
      const std::size_t k = static_cast<std::size_t>(i * 20 + j);
      s.fluid.position[k] = Vec<2>((i + jitter(random)) * 0.01, (j + jitter(random)) * 0.01);
      s.fluid.velocity[k] = Vec<2>(speed(random), speed(random));
      s.fluid.density[k] = density(random);
      s.fluid.mass[k] = 0.1 * (1.0 + 0.1 * jitter(random));
      s.fluid.id[k] = static_cast<std::int64_t>(k);
    }
  }
  return s;
}

Vec<2> total_momentum(const ParticleSet<2>& f) {
  Vec<2> p = Vec<2>::Zero();
  for (std::size_t i = 0; i < f.size(); ++i) p += f.mass[i] * f.velocity[i];
  return p;
}

TEST(Forces, PairForcesSumToZeroWithoutWallsAndBodyForce) {
  for (const bool diffusion : {false, true}) {
    ModelParameters model = test_model();
    model.density_diffusion = diffusion;
    SimulationState<2> s = random_block(1);
    Integrator<2> integrator(model, TimeStepControl{}, BlowUpGuard<2>{});
    integrator.initialise(s, BodyForce<2>{});
    Vec<2> force = Vec<2>::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < s.fluid.size(); ++i) {
      force += s.fluid.mass[i] * s.fluid.acceleration[i];
      scale += s.fluid.mass[i] * s.fluid.acceleration[i].norm();
    }
    EXPECT_LT(force.norm(), 1e-12 * scale) << "diffusion " << diffusion;
  }
}

TEST(Forces, LinearMomentumIsConservedToRoundOff) {
  SimulationState<2> s = random_block(2);
  Integrator<2> integrator(test_model(), TimeStepControl{}, BlowUpGuard<2>{});
  const BodyForce<2> none;
  integrator.initialise(s, none);
  const Vec<2> before = total_momentum(s.fluid);
  double scale = 0.0;
  for (std::size_t i = 0; i < s.fluid.size(); ++i)
    scale += s.fluid.mass[i] * s.fluid.velocity[i].norm();
  for (int step = 0; step < 200; ++step) integrator.step(s, none, integrator.stable_dt(s));
  const Vec<2> after = total_momentum(s.fluid);
  EXPECT_LT((after - before).norm(), 1e-12 * scale);
}

TEST(Forces, ContinuityIsZeroForRigidTranslation) {
  SimulationState<2> s = random_block(3);
  for (auto& v : s.fluid.velocity) v = Vec<2>(0.3, -0.1);
  Integrator<2> integrator(test_model(), TimeStepControl{}, BlowUpGuard<2>{});
  integrator.initialise(s, BodyForce<2>{});
  for (const double rate : s.fluid.density_rate) EXPECT_EQ(rate, 0.0);
}

TEST(Forces, TaitEquationOfState) {
  const TaitEos eos{817.0, 30.0};
  EXPECT_DOUBLE_EQ(eos.p0(), 817.0 * 900.0 / 7.0);
  EXPECT_EQ(eos.pressure(817.0), 0.0);
  EXPECT_NEAR(eos.pressure(817.0 * 1.01), eos.p0() * (std::pow(1.01, 7) - 1.0), 1e-9 * eos.p0());
  EXPECT_NEAR(eos.density(eos.pressure(830.0)), 830.0, 1e-9);
}

TEST(Forces, SoundSpeedChangeKeepsPressureAndClampsTensionPastTheNewEos) {
  const TaitEos slow{817.0, 40.0}, fast{817.0, 350.0};
  // Raising c0: every state within the guard maps at equal pressure.
  for (const double r : {0.75, 0.99, 1.0, 1.02}) {
    const double rho = reexpressed_density(slow, fast, r * 817.0, 0.15);
    EXPECT_NEAR(fast.pressure(rho), slow.pressure(r * 817.0), 1e-7 * slow.p0()) << r;
  }
  // Lowering c0: compression and mild tension keep their pressure...
  for (const double r : {0.99995, 1.0, 1.001}) {
    const double rho = reexpressed_density(fast, slow, r * 817.0, 0.15);
    EXPECT_NEAR(slow.pressure(rho), fast.pressure(r * 817.0), 1e-7 * slow.p0()) << r;
  }
  // ...tension past -P0_slow (no density has it) or past what rho0 (1 - 0.15) carries is
  // clamped there.
  for (const double r : {0.99, 0.998, 0.9982}) {
    ASSERT_LT(fast.pressure(r * 817.0), slow.pressure(0.85 * 817.0)) << r;
    EXPECT_NEAR(reexpressed_density(fast, slow, r * 817.0, 0.15), 0.85 * 817.0, 1e-9) << r;
  }
}

TEST(Forces, TaitHydrostaticPressureSolvesDpDdEqualsRhoG) {
  const double rho0 = 1000.0, c0 = 31.3, g = 9.81;
  const TaitEos eos{rho0, c0};
  EXPECT_DOUBLE_EQ(tait_hydrostatic_pressure(rho0, 0.0, g, 0.4), rho0 * g * 0.4);
  // Central difference of P(d) against g rho(P(d)), and the excess g d / (2 c0^2) over rho0 g d.
  for (const double d : {0.05, 0.2, 0.46}) {
    const double step = 1e-4;
    const double slope = (tait_hydrostatic_pressure(rho0, c0, g, d + step) -
                          tait_hydrostatic_pressure(rho0, c0, g, d - step)) /
                         (2.0 * step);
    const double p = tait_hydrostatic_pressure(rho0, c0, g, d);
    EXPECT_NEAR(slope, g * eos.density(p), 1e-6 * slope) << d;
    EXPECT_NEAR(p / (rho0 * g * d) - 1.0, g * d / (2.0 * c0 * c0), 0.05 * g * d / (c0 * c0)) << d;
  }
}

// The profile's reference surface is the top row's mean height plus dx / 2: one particle of
// the top row of 40 lifted by 0.2 dx (a ripple's crest) moves the reference of an exactly
// hydrostatic lattice by rho0 g 0.2 dx / 40 (0.49 Pa), where the highest particle's height
// would move it by rho0 g 0.2 dx (19.6 Pa, 5 % of the top bin's pressure here).
TEST(Forces, HydrostaticProfileMeasuresDepthFromTheTopRowsMeanHeight) {
  const double rho0 = 1000.0, c0 = 31.3, g = 9.81, dx = 0.01, h = 1.3 * dx;
  BoxTankSpec box;
  box.width = 0.4;
  box.height = 0.6;
  const TankGeometry geometry = make_box_tank(box);
  const int nx = 40, ny = 50;
  const double surface = ny * dx;
  ParticleSet<2> fluid;
  fluid.resize(static_cast<std::size_t>(nx * ny));
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const std::size_t k = static_cast<std::size_t>(i * ny + j);
      fluid.position[k] = Vec<2>((i + 0.5) * dx, (j + 0.5) * dx);
      fluid.pressure[k] = tait_hydrostatic_pressure(rho0, c0, g, surface - fluid.position[k].y());
      fluid.mass[k] = rho0 * dx * dx;
      fluid.density[k] = rho0;
    }
  }
  fluid.position[static_cast<std::size_t>(20 * ny + ny - 1)].y() += 0.2 * dx;  // in the top row
  const auto bins = pressure_profile(geometry, fluid, rho0, g, h, 10, c0);
  int used = 0;
  for (const auto& b : bins) {
    if (b.count == 0) continue;
    ++used;
    EXPECT_NEAR(b.pressure, b.hydrostatic, 0.1 * rho0 * g * 0.2 * dx) << "at y = " << b.y;
  }
  EXPECT_GE(used, 8);
}

TEST(Forces, LennardJonesRepelsInsideR0Only) {
  const LennardJonesWall wall{2.0, 0.01};
  EXPECT_EQ(wall.acceleration(Vec<2>(0.0, 0.011), 0.011 * 0.011).norm(), 0.0);
  EXPECT_EQ(wall.acceleration(Vec<2>(0.0, 0.01), 1e-4).norm(), 0.0);
  const Vec<2> push = wall.acceleration(Vec<2>(0.0, 0.008), 0.008 * 0.008);
  EXPECT_GT(push.y(), 0.0);
  EXPECT_EQ(push.x(), 0.0);
  // D ((r0/r)^12 - (r0/r)^4) / r
  const double s = 0.01 / 0.008;
  EXPECT_NEAR(push.y(), 2.0 * (std::pow(s, 12) - std::pow(s, 4)) / 0.008, 1e-9);
}

TEST(Forces, ArtificialViscosityActsOnlyOnApproachingPairs) {
  // 2 alpha c0 h with alpha 0.1, c0 20 m/s, h 13 mm.
  const ArtificialViscosity av{2.0 * 0.1 * 20.0 * 0.013};
  PairScalars<double> p{};
  p.r2 = 1e-4;
  p.rho_a = p.rho_b = 1000.0;
  const double inverse = ViscousDenominator{0.01 * 0.013 * 0.013}.inverse(p, 2000.0);
  p.v_dot_r = 0.1 * 0.01;  // separating
  EXPECT_EQ(av.gradient(p, inverse), 0.0);
  // Approaching: the coefficient of m_b grad W is negative, so a is pushed away from b.
  p.v_dot_r = -0.1 * 0.01;
  const double mu = 0.013 * p.v_dot_r / (p.r2 + 0.01 * 0.013 * 0.013);
  const double pi_ab = -0.1 * 20.0 * mu / 1000.0;  // Monaghan (1992)
  EXPECT_NEAR(av.gradient(p, inverse), -pi_ab, 1e-12 * pi_ab);
}

TEST(Forces, RiemannDissipationActsOnlyUnderCompressionAndIsLowForSlowApproach) {
  const RiemannDissipation riemann{20.0, 3.0};  // c0 20 m/s, eta 3 (Zhang et al. 2017)
  PairScalars<double> p{};
  p.r2 = 1e-4;
  p.r = 0.01;
  p.inverse_r = 100.0;
  p.rho_a = p.rho_b = 1000.0;
  p.inverse_rho_a = p.inverse_rho_b = 1e-3;
  const double rho_sum = 2000.0;
  p.v_dot_r = 0.1 * 0.01;  // separating at 0.1 m/s
  EXPECT_EQ(riemann.gradient(p, rho_sum), 0.0);
  // Approaching at du = 0.1 m/s: beta = 3 du, coefficient -beta du / rho = -3 du^2 / rho,
  // quadratic in the approach speed (low dissipation).
  p.v_dot_r = -0.1 * 0.01;
  EXPECT_NEAR(riemann.gradient(p, rho_sum), -3.0 * 0.01 / 1000.0, 1e-15);
  // Approaching at 10 m/s: beta is capped at c0, the full acoustic dissipation rho c0 du.
  p.v_dot_r = -10.0 * 0.01;
  EXPECT_NEAR(riemann.gradient(p, rho_sum), -20.0 * 10.0 / 1000.0, 1e-12);
}

// walls.riemann: a lattice inside Adami dummies, all moving down at U. The wall Riemann term
// pushes the particles near the floor up harder (their pairs with the floor's dummies
// approach), leaves every particle without an approaching wall pair bit for bit alone, and
// its reaction on the dummies balances it, so the pair forces still cancel. At rest it is
// nothing at all.
TEST(Forces, WallRiemannTermResistsOnlyParticlesApproachingAWallAndItsReactionBalances) {
  const int nx = 12, ny = 10;
  const double speed = 2.0;
  for (const double u : {speed, 0.0}) {
    std::array<SimulationState<2>, 2> runs;
    for (const bool wall_riemann : {false, true}) {
      ModelParameters model = test_model();
      model.alpha = 0.0;
      model.riemann = true;
      model.wall_model = WallModel::adami;
      model.wall_riemann = wall_riemann;
      SimulationState<2> s;
      s.fluid.resize(static_cast<std::size_t>(nx * ny));
      for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < ny; ++j) {
          const auto k = static_cast<std::size_t>(i * ny + j);
          s.fluid.position[k] = Vec<2>((i + 0.5) * model.dx, (j + 0.5) * model.dx);
          s.fluid.velocity[k] = Vec<2>(0.0, -u);
          s.fluid.density[k] = model.rho0;
          s.fluid.mass[k] = model.rho0 * model.dx * model.dx;
          s.fluid.id[k] = static_cast<std::int64_t>(k);
        }
      }
      testing::add_boundary_box(s, model, nx, ny, 3);
      Integrator<2> integrator(model, TimeStepControl{}, BlowUpGuard<2>{});
      const std::array<std::shared_ptr<const Signal>, 2> still = {std::make_shared<ZeroSignal>(),
                                                                  std::make_shared<ZeroSignal>()};
      integrator.initialise(s, BodyForce<2>(Vec<2>::Zero(), still));
      runs[wall_riemann ? 1 : 0] = std::move(s);
    }
    const SimulationState<2>&plain = runs[0], &with = runs[1];
    const double support = 2.0 * 0.013;
    Vec<2> fluid_change = Vec<2>::Zero(), wall_change = Vec<2>::Zero();
    int pushed = 0;
    for (std::size_t a = 0; a < plain.fluid.size(); ++a) {
      const Vec<2> change = with.fluid.acceleration[a] - plain.fluid.acceleration[a];
      fluid_change += plain.fluid.mass[a] * change;
      // Moving down, a approaches the dummies below it within the support.
      const Vec<2> x = plain.fluid.position[a];
      bool approaches = false;
      for (const Vec<2>& w : plain.boundary.position)
        approaches |= (x - w).norm() < support && w.y() < x.y();
      if (u == 0.0 || !approaches) {
        EXPECT_EQ(with.fluid.acceleration[a], plain.fluid.acceleration[a]) << "particle " << a;
      } else {
        EXPECT_GT(change.y(), 0.0) << "particle " << a;
        ++pushed;
      }
    }
    for (std::size_t w = 0; w < plain.boundary.size(); ++w)
      wall_change += with.boundary.wall_force[w] - plain.boundary.wall_force[w];
    if (u > 0.0) {
      // The two rows within reach of the floor's dummies, and the columns by the side walls.
      EXPECT_GE(pushed, 2 * nx);
      EXPECT_LT(pushed, nx * ny / 2);
      EXPECT_GT(fluid_change.y(), 0.0);
    } else {
      EXPECT_EQ(pushed, 0);
    }
    EXPECT_NEAR((fluid_change + wall_change).norm(), 0.0, 1e-12 * (1.0 + fluid_change.norm()));
  }
}

// The lane type of the 2-D loops: the same term definitions give the same bits lane by lane.
using TestLanes = double __attribute__((vector_size(4 * sizeof(double))));

TEST(Forces, TermsGiveTheSameBitsOnLanesAsOnScalars) {
  const FluidMomentumTerms terms{PressureTerm{},
                                 CorrectedPressure{CorrectionForm::mean},
                                 ArtificialViscosity{0.0104},
                                 LaminarViscosity{2e-3},
                                 ViscousDenominator{1.69e-6},
                                 RiemannDissipation{20.0, 3.0}};
  const DensityDiffusion diffusion{0.052, 1.69e-6};
  std::mt19937 random(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PairScalars<TestLanes> lanes;
  std::array<PairScalars<double>, 4> scalars;
  for (int j = 0; j < 4; ++j) {
    PairScalars<double>& p = scalars[static_cast<std::size_t>(j)];
    const double r2 = 1e-4 * (1.0 + 0.5 * u(random));
    p = {};
    p.r2 = r2;
    p.r = std::sqrt(r2);
    p.inverse_r = 1.0 / p.r;
    p.factor = -3e5 * (1.0 + 0.5 * u(random));
    p.v_dot_r = 1e-3 * u(random);
    p.m_b = 0.1;
    p.rho_a = 1000.0 + 5.0 * u(random);
    p.rho_b = 1000.0 + 5.0 * u(random);
    p.volume_b = p.m_b / p.rho_b;
    p.pressure_a = 2e-3 * u(random);
    p.pressure_b = 2e-3 * u(random);
    p.inverse_rho_a = 1e-3;
    p.inverse_rho_b = 1e-3;
    lanes.r2[j] = p.r2;
    lanes.r[j] = p.r;
    lanes.inverse_r[j] = p.inverse_r;
    lanes.volume_b[j] = p.volume_b;
    lanes.factor[j] = p.factor;
    lanes.v_dot_r[j] = p.v_dot_r;
    lanes.m_b[j] = p.m_b;
    lanes.rho_a[j] = p.rho_a;
    lanes.rho_b[j] = p.rho_b;
    lanes.pressure_a[j] = p.pressure_a;
    lanes.pressure_b[j] = p.pressure_b;
    lanes.inverse_rho_a[j] = p.inverse_rho_a;
    lanes.inverse_rho_b[j] = p.inverse_rho_b;
  }
  const auto c = terms.coefficients<Dissipation::monaghan, true>(lanes);
  const auto riemann = terms.coefficients<Dissipation::riemann, false>(lanes);
  const TestLanes difference = lanes.rho_a - lanes.rho_b;
  const TestLanes rate = diffusion.density_rate(lanes, difference);
  for (int j = 0; j < 4; ++j) {
    const PairScalars<double>& p = scalars[static_cast<std::size_t>(j)];
    const auto s = terms.coefficients<Dissipation::monaghan, true>(p);
    EXPECT_EQ(riemann.artificial[j],
              (terms.coefficients<Dissipation::riemann, false>(p).artificial));
    EXPECT_EQ(c.pressure[j], s.pressure);
    EXPECT_EQ(c.artificial[j], s.artificial);
    EXPECT_EQ(c.velocity[j], s.velocity);
    EXPECT_EQ(rate[j], diffusion.density_rate(p, p.rho_a - p.rho_b));
  }
}

TEST(BodyForce, GravityMinusTankAcceleration) {
  const auto normal = std::make_shared<DecayingSinusoid>(-2.0 * 9.80665, 1.0, 1.0, 0.0, 1);
  const auto span = std::make_shared<DecayingSinusoid>(0.2 * 9.80665, 1.0, 1.0, 0.0, 2);
  const BodyForce<2> b(Vec<2>(0.0, -9.81), {span, normal});
  const double t = 0.25;  // sin = 1
  EXPECT_NEAR(b.at(t).y(), -9.81 + 2.0 * 9.80665 * std::exp(-0.25), 1e-12);
  EXPECT_NEAR(b.at(t).x(), -0.2 * 9.80665 * std::exp(-0.25), 1e-12);
  EXPECT_EQ(b.at(0.0).y(), -9.81);
  const TableSignal table({0.0, 1.0, 2.0}, {0.0, 10.0, 0.0});
  EXPECT_DOUBLE_EQ(table.value(0.5), 5.0);
  EXPECT_DOUBLE_EQ(table.value(1.75), 2.5);
  EXPECT_DOUBLE_EQ(table.value(3.0), 0.0);
}

TEST(Guard, NamesStepParticleAndQuantity) {
  SimulationState<2> s = random_block(4);
  s.step = 17;
  s.fluid.density[5] = 1200.0;
  BlowUpGuard<2> guard;
  guard.rho0 = 1000.0;
  guard.max_density_deviation = 0.05;
  try {
    guard.check(s);
    FAIL() << "expected a blow-up";
  } catch (const BlowUp& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("step 17"), std::string::npos) << what;
    EXPECT_NE(what.find("id 5"), std::string::npos) << what;
    EXPECT_NE(what.find("density"), std::string::npos) << what;
  }
  s.fluid.density[5] = 1000.0;
  s.fluid.velocity[9].x() = std::nan("");
  EXPECT_THROW(guard.check(s), BlowUp);
}

// A particle flung far away, or a NaN position, is a named blow-up from the step that made it,
// before any cell list is sized by the particles' bounding box (which would allocate a grid of
// 1e13 cells, or fail on the NaN).
TEST(Guard, AParticleFlungFarOrANaNPositionStopsTheStepBeforeAnyGridIsBuilt) {
  for (const bool nan_position : {false, true}) {
    SimulationState<2> s = random_block(5);
    BlowUpGuard<2> guard;
    guard.rho0 = 1000.0;
    guard.max_density_deviation = 1.0;
    guard.max_density_deficit = 1.0;
    guard.domain_lower = Vec<2>(-10.0, -10.0);
    guard.domain_upper = Vec<2>(10.0, 10.0);
    Integrator<2> integrator(test_model(), TimeStepControl{}, guard);
    integrator.initialise(s, BodyForce<2>{});
    const double dt = integrator.stable_dt(s);
    // The next drift takes one particle to 1e7 m (or to NaN).
    s.fluid.velocity[3] = nan_position ? Vec<2>(std::nan(""), 0.0) : Vec<2>(1e7 / dt, 0.0);
    const std::string id = "id " + std::to_string(s.fluid.id[3]) + " ";
    try {
      integrator.step(s, BodyForce<2>{}, dt);
      FAIL() << "expected a blow-up";
    } catch (const BlowUp& e) {
      EXPECT_EQ(e.quantity(), nan_position ? "non_finite" : "domain") << e.what();
      EXPECT_NE(std::string(e.what()).find(id), std::string::npos) << e.what();
    }
  }
  // The cell list's own backstop, for callers without a guard.
  CellList<2> cells;
  std::vector<Vec<2>> far = {Vec<2>(0.0, 0.0), Vec<2>(1e9, 1e9)};
  EXPECT_THROW(cells.build(far, 0.01), std::length_error);
  far[1] = Vec<2>(std::nan(""), 0.0);
  EXPECT_THROW(cells.build(far, 0.01), std::domain_error);
}

}  // namespace
}  // namespace sloshsph
