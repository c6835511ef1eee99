// The optimised rate loops (neighbour list, shared pair factors, fused viscous terms, wall
// contacts) against a straightforward reference: all pairs by brute force, each force term from
// forces.hpp, the kernel's own factor(r). They must agree to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <variant>

#include "sloshsph/eos.hpp"
#include "sloshsph/forces.hpp"
#include "sloshsph/integrator.hpp"
#include "test_blocks.hpp"

namespace sloshsph {
namespace {

using testing::block_model;

// A jittered block of fluid in a box of wall particles, close enough that the particles next
// to the walls feel them.
SimulationState<2> block_with_walls(unsigned seed, const ModelParameters& model) {
  const int nx = 24, ny = 16;
  SimulationState<2> s = testing::jittered_block(seed, model, nx, ny, 0.4);
  testing::add_wall_box(s, model, nx, ny);
  return s;
}

// Reference rates, with for each particle the sum of the magnitudes of its terms: the scale
// against which round-off is judged.
struct ReferenceRates {
  std::vector<Vec<2>> acceleration, wall_force;
  std::vector<double> density_rate;
  std::vector<double> acceleration_scale, density_scale, wall_scale;
};

ReferenceRates reference_rates(const SimulationState<2>& s, const ModelParameters& model,
                               const Vec<2>& body_force) {
  const Kernel<2> kernel = make_kernel<2>(model.kernel, model.h);
  const double support2 = model.support() * model.support();
  const FluidMomentumTerms terms = momentum_terms(model);
  const ContinuityTerm continuity;
  const DensityDiffusion diffusion{2.0 * model.delta * model.h * model.c0,
                                   0.01 * model.h * model.h};
  const Vec<2> hydrostatic = model.hydrostatic_correction
                                 ? Vec<2>(model.rho0 * body_force / (model.c0 * model.c0))
                                 : Vec<2>::Zero();
  const LennardJonesWall wall{model.wall_strength, model.wall_r0};
  const auto& f = s.fluid;
  const std::size_t n = f.size(), nw = s.walls.size();
  ReferenceRates r;
  r.acceleration.assign(n, body_force);
  r.density_rate.assign(n, 0.0);
  r.acceleration_scale.assign(n, body_force.norm());
  r.density_scale.assign(n, 0.0);
  r.wall_force.assign(nw, Vec<2>::Zero());
  r.wall_scale.assign(nw, 0.0);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      const Vec<2> r_ab = f.position[a] - f.position[b];
      const Vec<2> v_ab = f.velocity[a] - f.velocity[b];
      PairScalars<double> p;
      p.r2 = r_ab.squaredNorm();
      if (b == a || p.r2 >= support2) continue;
      // The kernel's own factor, not the loops' branch-free one.
      p.factor = std::visit([&](const auto& k) { return k.factor(std::sqrt(p.r2)); }, kernel);
      p.v_dot_r = v_ab.dot(r_ab);
      p.rho_a = f.density[a];
      p.rho_b = f.density[b];
      p.pressure_a = f.pressure[a] / (p.rho_a * p.rho_a);
      p.pressure_b = f.pressure[b] / (p.rho_b * p.rho_b);
      p.inverse_rho_a = 1.0 / p.rho_a;
      p.inverse_rho_b = 1.0 / p.rho_b;
      p.m_b = f.mass[b];
      p.volume_b = p.m_b / p.rho_b;
      const auto c = terms.coefficients<Dissipation::monaghan, true>(p);
      for (const Vec<2>& term : {Vec<2>((p.m_b * c.pressure * p.factor) * r_ab),
                                 Vec<2>((p.m_b * c.artificial * p.factor) * r_ab),
                                 Vec<2>((p.m_b * c.velocity) * v_ab)}) {
        r.acceleration[a] += term;
        r.acceleration_scale[a] += term.norm();
      }
      double rate = continuity.density_rate(p);
      if (model.density_diffusion)
        rate += diffusion.density_rate(p, p.rho_a - p.rho_b - hydrostatic.dot(r_ab));
      r.density_rate[a] += rate;
      r.density_scale[a] += std::abs(rate);
    }
    for (std::size_t w = 0; w < nw; ++w) {
      const Vec<2> r_aw = f.position[a] - s.walls.position[w];
      const Vec<2> push = wall.acceleration(r_aw, r_aw.squaredNorm());
      r.acceleration[a] += push;
      r.acceleration_scale[a] += push.norm();
      r.wall_force[w] -= f.mass[a] * push;
      r.wall_scale[w] += f.mass[a] * push.norm();
    }
  }
  return r;
}

constexpr double kRoundOff = 1e-12;

void expect_matches_reference(const SimulationState<2>& s, const ReferenceRates& r,
                              const std::string& what) {
  std::size_t wall_contacts = 0;
  for (std::size_t a = 0; a < s.fluid.size(); ++a) {
    ASSERT_LE((s.fluid.acceleration[a] - r.acceleration[a]).norm(),
              kRoundOff * r.acceleration_scale[a])
        << what << ": acceleration of particle " << s.fluid.id[a];
    ASSERT_LE(std::abs(s.fluid.density_rate[a] - r.density_rate[a]), kRoundOff * r.density_scale[a])
        << what << ": density rate of particle " << s.fluid.id[a];
  }
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    if (r.wall_scale[w] > 0.0) ++wall_contacts;
    ASSERT_LE((s.walls.wall_force[w] - r.wall_force[w]).norm(), kRoundOff * r.wall_scale[w])
        << what << ": force on wall particle " << w;
  }
  EXPECT_GT(wall_contacts, 20u) << what << ": the block should press on the walls";
}

TEST(OptimisedRates, MatchTheStraightforwardLoopsToRoundOff) {
  for (const KernelType kernel : {KernelType::cubic_spline, KernelType::wendland_c2}) {
    for (const bool diffusion : {false, true}) {
      const ModelParameters model = block_model(kernel, diffusion);
      SimulationState<2> s = block_with_walls(11, model);
      const Vec<2> body_force(-0.8, -9.81);
      CellList<2> fluid_cells, wall_cells;
      fluid_cells.build(s.fluid.position, model.support(), Integrator<2>::fluid_cells_per_support);
      RateEvaluator<2> rates(model);
      wall_cells.build(s.walls.position, rates.wall_interaction_radius());
      rates.build_neighbours(s.fluid, fluid_cells);
      rates.evaluate_density_rate(s.fluid, body_force);
      rates.evaluate_acceleration(s.fluid, s.walls, wall_cells, body_force);
      const std::string what =
          std::string(kernel == KernelType::cubic_spline ? "cubic" : "wendland") +
          (diffusion ? " with diffusion" : "");
      expect_matches_reference(s, reference_rates(s, model, body_force), what);

      // Every pair within the support is listed once from each side.
      std::uint64_t pairs = 0;
      for (std::size_t a = 0; a < s.fluid.size(); ++a) {
        for (std::size_t b = 0; b < s.fluid.size(); ++b) {
          pairs += b != a && (s.fluid.position[a] - s.fluid.position[b]).squaredNorm() <
                                 model.support() * model.support();
        }
      }
      EXPECT_EQ(rates.last_pair_count(), pairs) << what;
    }
  }
}

TEST(OptimisedRates, IntegratorRatesMatchTheReferenceAfterReorderingAndSteps) {
  const ModelParameters model = block_model(KernelType::cubic_spline, true);
  SimulationState<2> s = block_with_walls(12, model);
  TimeStepControl control;
  control.reorder_every = 3;  // reorders inside the steps below
  BlowUpGuard<2> lenient;     // the random block is far from equilibrium; only the numerics count
  lenient.max_density_deviation = 1.0;
  Integrator<2> integrator(model, control, lenient);
  const BodyForce<2> gravity(Vec<2>(0.0, -9.81),
                             {std::make_shared<ZeroSignal>(), std::make_shared<ZeroSignal>()});
  integrator.initialise(s, gravity);
  for (int step = 0; step < 7; ++step) integrator.step(s, gravity, integrator.stable_dt(s));
  // initialise() evaluates both rates at the current state, as the reference does.
  integrator.initialise(s, gravity);
  expect_matches_reference(s, reference_rates(s, model, gravity.at(s.time)), "integrator");
}

TEST(OptimisedRates, ViscosityFreeModelsSkipTheTermsAndStillMatch) {
  ModelParameters model = block_model(KernelType::cubic_spline, false);
  model.alpha = 0.0;
  model.mu = 0.0;
  SimulationState<2> s = block_with_walls(13, model);
  CellList<2> fluid_cells, wall_cells;
  fluid_cells.build(s.fluid.position, model.support(), Integrator<2>::fluid_cells_per_support);
  RateEvaluator<2> rates(model);
  wall_cells.build(s.walls.position, rates.wall_interaction_radius());
  rates.build_neighbours(s.fluid, fluid_cells);
  rates.evaluate_density_rate(s.fluid, Vec<2>::Zero());
  rates.evaluate_acceleration(s.fluid, s.walls, wall_cells, Vec<2>::Zero());
  expect_matches_reference(s, reference_rates(s, model, Vec<2>::Zero()), "inviscid");
}

// Antuono's renormalised diffusion in the 2-D lane loops against the same terms summed over
// all pairs by brute force, with the evaluator's own renormalised gradients and support
// weights: to round-off.
TEST(OptimisedRates, AntuonoDiffusionLanesMatchTheStraightforwardSum) {
  ModelParameters model = block_model(KernelType::cubic_spline, true);
  model.diffusion_form = DiffusionForm::antuono;
  SimulationState<2> s = block_with_walls(14, model);
  CellList<2> fluid_cells;
  fluid_cells.build(s.fluid.position, model.support(), Integrator<2>::fluid_cells_per_support);
  RateEvaluator<2> rates(model);
  rates.build_neighbours(s.fluid, fluid_cells);
  rates.evaluate_density_rate(s.fluid, Vec<2>(0.0, -9.81));
  const auto& gradient = rates.density_gradients();
  const auto& weight = rates.support_weights();
  ASSERT_EQ(gradient.size(), s.fluid.size());
  const CubicSplineKernel<2> kernel(model.h);
  const ContinuityTerm continuity;
  const DensityDiffusion diffusion{2.0 * model.delta * model.h * model.c0,
                                   0.01 * model.h * model.h};
  const auto& f = s.fluid;
  std::size_t weighted = 0, cut = 0;
  for (std::size_t a = 0; a < f.size(); ++a) {
    double rate = 0.0, scale = 0.0;
    for (std::size_t b = 0; b < f.size(); ++b) {
      const Vec<2> r_ab = f.position[a] - f.position[b];
      PairScalars<double> p{};
      p.r2 = r_ab.squaredNorm();
      if (b == a || p.r2 >= model.support() * model.support()) continue;
      p.factor = kernel.factor(std::sqrt(p.r2));
      p.v_dot_r = (f.velocity[a] - f.velocity[b]).dot(r_ab);
      p.m_b = f.mass[b];
      p.rho_b = f.density[b];
      p.volume_b = p.m_b / p.rho_b;
      const double difference =
          f.density[a] - p.rho_b - 0.5 * (gradient[a] + gradient[b]).dot(r_ab);
      const double term = continuity.density_rate(p) +
                          std::min(weight[a], weight[b]) * diffusion.density_rate(p, difference);
      rate += term;
      scale +=
          std::abs(continuity.density_rate(p)) + std::abs(diffusion.density_rate(p, difference));
    }
    ASSERT_LE(std::abs(f.density_rate[a] - rate), kRoundOff * scale) << "particle " << f.id[a];
    weighted += weight[a] == 1.0;
    cut += weight[a] == 0.0;
  }
  EXPECT_GT(weighted, 100u) << "complete supports inside the block";
  EXPECT_GT(cut, 20u) << "cut supports at its edges";
}

// The density rate reads the kernel factors the acceleration wrote at the same positions
// (PairFactorCache): bit for bit what it computes itself, with new velocities as after a half
// kick; and once the positions move and the list is refreshed, the factors are computed anew.
TEST(OptimisedRates, DensityRateReusesTheAccelerationsKernelFactorsBitForBit) {
  for (const DiffusionForm form : {DiffusionForm::molteni_colagrossi, DiffusionForm::antuono}) {
    ModelParameters model = block_model(KernelType::cubic_spline, true);
    model.diffusion_form = form;
    SimulationState<2> s = block_with_walls(15, model);
    const Vec<2> body_force(-0.8, -9.81);
    const double skin = 0.2 * model.h;
    CellList<2> fluid_cells, wall_cells;
    fluid_cells.build(s.fluid.position, model.support() + skin,
                      Integrator<2>::fluid_cells_per_support);
    RateEvaluator<2> rates(model);
    wall_cells.build(s.walls.position, rates.wall_interaction_radius());
    rates.build_neighbours(s.fluid, fluid_cells, skin);

    // The density rate of a fresh evaluator on the same state: its own factors.
    auto fresh_density_rates = [&](SimulationState<2> copy) {
      CellList<2> cells;
      cells.build(copy.fluid.position, model.support(), Integrator<2>::fluid_cells_per_support);
      RateEvaluator<2> own(model);
      own.build_neighbours(copy.fluid, cells);
      own.evaluate_density_rate(copy.fluid, body_force);
      return copy.fluid.density_rate;
    };
    const char* what = form == DiffusionForm::antuono ? "antuono" : "molteni-colagrossi";

    rates.evaluate_acceleration(s.fluid, s.walls, wall_cells, body_force);
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      s.fluid.velocity[a] += 1e-3 * s.fluid.acceleration[a];
    }
    rates.evaluate_density_rate(s.fluid, body_force);
    const std::vector<double> expected = fresh_density_rates(s);
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      ASSERT_EQ(s.fluid.density_rate[a], expected[a]) << what << ": particle " << s.fluid.id[a];
    }

    // Moved (well within the skin) and refreshed: the old factors must not be used.
    const double shift = 0.02 * model.h;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      s.fluid.position[a] += Vec<2>(shift * std::sin(3.0 * a), shift * std::cos(5.0 * a));
    }
    ASSERT_FALSE(rates.neighbours_need_rebuild(s.fluid));
    rates.refresh_neighbours(s.fluid);
    rates.evaluate_density_rate(s.fluid, body_force);
    const std::vector<double> moved = fresh_density_rates(s);
    std::size_t changed = 0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      ASSERT_EQ(s.fluid.density_rate[a], moved[a]) << what << ": moved particle " << s.fluid.id[a];
      changed += moved[a] != expected[a];
    }
    EXPECT_GT(changed, s.fluid.size() / 2) << what << ": the move should change the rates";
  }
}

}  // namespace
}  // namespace sloshsph
