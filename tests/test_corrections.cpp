// Kernel-gradient correction (Bonet & Lok 1999) and the renormalised density gradient of the
// Antuono et al. (2010) diffusion: the matrix, its blend on cut supports, exactness for linear
// fields, the hydrostatic balance the plain gradient misses by about 1 %, and that the
// corrected pair forces still cancel.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <variant>

#include "sloshsph/eos.hpp"
#include "sloshsph/forces.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/rates.hpp"
#include "test_blocks.hpp"

namespace sloshsph {
namespace {

using testing::block_model;

ModelParameters corrected_model(bool kernel_correction, bool antuono) {
  ModelParameters m = block_model(KernelType::cubic_spline, antuono);
  m.kernel_correction = kernel_correction;
  m.diffusion_form = DiffusionForm::antuono;
  return m;
}

// Rates of s through the integrator's own set-up (neighbours, corrections, rates).
void evaluate(SimulationState<2>& s, const ModelParameters& model, const Vec<2>& gravity) {
  Integrator<2> integrator(model, TimeStepControl{}, BlowUpGuard<2>{});
  const std::array<std::shared_ptr<const Signal>, 2> still = {std::make_shared<ZeroSignal>(),
                                                              std::make_shared<ZeroSignal>()};
  integrator.initialise(s, BodyForce<2>(gravity, still));
}

// Whether particle a's support lies inside the block (no cut support anywhere near it).
bool deep_inside(const Vec<2>& x, const ModelParameters& m, int nx, int ny, double rows) {
  const double margin = rows * m.dx;
  return x.x() > margin && x.x() < nx * m.dx - margin && x.y() > margin &&
         x.y() < ny * m.dx - margin;
}

TEST(KernelCorrection, BlendsFromTheInverseToTheIdentityAsTheSupportIsCut) {
  ModelParameters m;  // full above 0.75, none below 0.5
  const Mat<2> identity = Mat<2>::Identity();
  const auto full = kernel_correction_of<2>(0.9 * identity, m);
  EXPECT_EQ(full.weight, 1.0);
  EXPECT_LT((full.matrix - identity / 0.9).norm(), 1e-15);
  const auto none = kernel_correction_of<2>(0.45 * identity, m);
  EXPECT_EQ(none.weight, 0.0);
  EXPECT_EQ(none.matrix, identity);
  // Half way (0.625): smoothstep 1/2, L = I + (1/0.625 - 1) I / 2 = 1.3 I.
  const auto half = kernel_correction_of<2>(0.625 * identity, m);
  EXPECT_DOUBLE_EQ(half.weight, 0.5);
  EXPECT_LT((half.matrix - 1.3 * identity).norm(), 1e-12);
  // The smallest eigenvalue decides: one cut direction is enough to blend.
  Mat<2> stretched;
  stretched << 1.0, 0.0, 0.0, 0.3;
  EXPECT_EQ(kernel_correction_of<2>(stretched, m).weight, 0.0);
  Mat<2> singular = Mat<2>::Zero();
  EXPECT_EQ(kernel_correction_of<2>(singular, m).matrix, identity);
}

TEST(KernelCorrection, IsTheInverseMomentInsideAndMakesLinearGradientsExact) {
  const ModelParameters model = corrected_model(false, true);
  const int nx = 24, ny = 20;
  SimulationState<2> s = testing::jittered_block(5, model, nx, ny, 0.5, 0.0);
  const Vec<2> slope(3.0, -7.0);  // kg/m^4
  for (std::size_t a = 0; a < s.fluid.size(); ++a)
    s.fluid.density[a] = 1000.0 + slope.dot(s.fluid.position[a]);
  RateEvaluator<2> rates(model);
  CellList<2> cells;
  cells.build(s.fluid.position, model.support());
  rates.build_neighbours(s.fluid, cells);
  const Kernel<2> kernel = make_kernel<2>(model.kernel, model.h);
  int inside = 0, full = 0;
  for (std::size_t a = 0; a < s.fluid.size(); ++a) {
    // The moment by brute force with the kernel's own gradient.
    Mat<2> moment = Mat<2>::Zero();
    for (std::size_t b = 0; b < s.fluid.size(); ++b) {
      const Vec<2> r_ab = s.fluid.position[a] - s.fluid.position[b];
      const double r = r_ab.norm();
      if (b == a || r >= model.support()) continue;
      const Vec<2> grad = std::visit([&](const auto& k) { return k.gradient(r_ab, r); }, kernel);
      moment -= (s.fluid.mass[b] / s.fluid.density[b]) * r_ab * grad.transpose();
    }
    const double weight = rates.support_weights()[a];
    if (deep_inside(s.fluid.position[a], model, nx, ny, 3.0)) {
      ++inside;
      EXPECT_EQ(weight, 1.0) << "particle " << a;
    }
    if (weight < 1.0) continue;
    ++full;
    EXPECT_LT((rates.corrections()[a] * moment - Mat<2>::Identity()).norm(), 1e-9);
    EXPECT_LT((rates.density_gradients()[a] - slope).norm(), 1e-8 * slope.norm());
  }
  EXPECT_GT(inside, 100);
  EXPECT_GT(full, inside);
}

TEST(AntuonoDiffusion, LeavesALinearDensityFieldAloneWhereThePlainLaplacianDoesNot) {
  const int nx = 24, ny = 20;
  for (const bool antuono : {true, false}) {
    ModelParameters model = corrected_model(false, true);
    if (!antuono) {
      model.diffusion_form = DiffusionForm::molteni_colagrossi;
      model.hydrostatic_correction = false;
    }
    SimulationState<2> s = testing::jittered_block(6, model, nx, ny, 0.5, 0.0);
    for (std::size_t a = 0; a < s.fluid.size(); ++a)
      s.fluid.density[a] = 1000.0 + 2.0 * s.fluid.position[a].x() - 5.0 * s.fluid.position[a].y();
    evaluate(s, model, Vec<2>::Zero());
    // At rest, continuity adds nothing: what is left is diffusion. Deep inside (all
    // neighbours fully corrected) Antuono's difference vanishes for a linear field.
    double largest = 0.0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      if (deep_inside(s.fluid.position[a], model, nx, ny, 6.0))
        largest = std::max(largest, std::abs(s.fluid.density_rate[a]));
    }
    // Scale: delta h c0 |grad rho| / h, the size of one pair's plain term.
    const double scale = model.delta * model.c0 * 5.4;
    if (antuono) {
      EXPECT_LT(largest, 1e-9 * scale);
    } else {
      EXPECT_GT(largest, 1e-3 * scale);  // the jittered lattice's plain Laplacian is not zero
    }
  }
}

// A lattice at rest under gravity with the exact hydrostatic pressure P = rho0 g (H - y) (and
// the Tait densities of it): the plain gradient's moment on the lattice (1.0105 for the cubic
// spline at h = 1.3 dx) leaves about 1 % of g unbalanced; the corrected one balances it.
TEST(KernelCorrection, BalancesTheHydrostaticPressureGradientThePlainGradientMisses) {
  const int nx = 36, ny = 36;
  for (const bool corrected : {false, true}) {
    ModelParameters model = corrected_model(corrected, false);
    model.alpha = 0.0;
    model.mu = 0.0;
    // At c0 = 400 m/s the weakly-compressible model's own error, of order g (H - y) / c0^2
    // (measured 0.18 % of g at 40 m/s, 1.8e-5 at 400), stays below what is tested here.
    model.c0 = 400.0;
    SimulationState<2> s = testing::jittered_block(7, model, nx, ny, 0.5, 0.0);
    const TaitEos eos{model.rho0, model.c0};
    const double g = 9.81, depth = ny * model.dx;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      s.fluid.position[a] = Vec<2>((a / ny + 0.5) * model.dx, (a % ny + 0.5) * model.dx);
      s.fluid.pressure[a] = model.rho0 * g * (depth - s.fluid.position[a].y());
      s.fluid.density[a] = eos.density(s.fluid.pressure[a]);
      // Mass rho dx^2: the lattice then carries the density field (V = dx^2), as a settled
      // column's compressed spacing does; with rho0 dx^2 the uniform lattice would contradict
      // the densities by g (H - y) / c0^2.
      s.fluid.mass[a] = s.fluid.density[a] * model.dx * model.dx;
    }
    evaluate(s, model, Vec<2>(0.0, -g));
    // Particles whose neighbours all have complete supports too.
    double largest = 0.0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      if (deep_inside(s.fluid.position[a], model, nx, ny, 6.0))
        largest = std::max(largest, s.fluid.acceleration[a].norm());
    }
    std::printf("%s gradient: largest residual acceleration %.3g g\n",
                corrected ? "corrected" : "plain", largest / g);
    if (corrected) {
      EXPECT_LT(largest, 1e-4 * g);
    } else {
      EXPECT_GT(largest, 8e-3 * g);  // measured 1.05 %
      EXPECT_LT(largest, 1.3e-2 * g);
    }
  }
}

TEST(KernelCorrection, CorrectedPairForcesStillCancel) {
  for (const CorrectionForm form : {CorrectionForm::mean, CorrectionForm::reverse}) {
    ModelParameters model = corrected_model(true, true);
    model.correction_form = form;
    SimulationState<2> s = testing::jittered_block(8, model, 24, 16, 0.4);
    evaluate(s, model, Vec<2>::Zero());
    Vec<2> force = Vec<2>::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < s.fluid.size(); ++i) {
      force += s.fluid.mass[i] * s.fluid.acceleration[i];
      scale += s.fluid.mass[i] * s.fluid.acceleration[i].norm();
    }
    EXPECT_GT(scale, 0.0);
    EXPECT_LT(force.norm(), 1e-12 * scale);
  }
}

// The reverse form (Zhang, Adams & Hu 2025) pairs each particle's pressure with the other's
// correction matrix, so on disordered particles its first-order part is exact: with P_a = 0 and
// P_b / rho_b^2 = G . (x_b - x_a) / rho_b, a fully corrected particle's pressure acceleration is
// -L_a M_a G = -G. The mean form's (L_a + L_b) / 2 misses by how much L varies across the
// support (measured: 11 % of |G| on this jittered lattice).
TEST(KernelCorrection, ReverseFormMakesTheFirstOrderPartExactOnDisorderedParticles) {
  const ModelParameters model = corrected_model(true, true);
  const int nx = 24, ny = 20;
  SimulationState<2> s = testing::jittered_block(9, model, nx, ny, 0.5, 0.0);
  RateEvaluator<2> rates(model);
  CellList<2> cells;
  cells.build(s.fluid.position, model.support());
  rates.build_neighbours(s.fluid, cells);
  const auto& corrections = rates.corrections();
  const Kernel<2> kernel = make_kernel<2>(model.kernel, model.h);
  const Vec<2> slope(40.0, -90.0);
  double worst_reverse = 0.0, worst_mean = 0.0;
  int tested = 0;
  for (std::size_t a = 0; a < s.fluid.size(); ++a) {
    if (!deep_inside(s.fluid.position[a], model, nx, ny, 6.0)) continue;
    ++tested;
    Vec<2> reverse = Vec<2>::Zero(), mean = Vec<2>::Zero();
    for (std::size_t b = 0; b < s.fluid.size(); ++b) {
      const Vec<2> r_ab = s.fluid.position[a] - s.fluid.position[b];
      const double r = r_ab.norm();
      if (b == a || r >= model.support()) continue;
      PairScalars<double> p{};
      p.m_b = s.fluid.mass[b];
      p.factor = std::visit([&](const auto& k) { return k.factor(r); }, kernel);
      p.pressure_a = 0.0;
      p.pressure_b = slope.dot(-r_ab) / s.fluid.density[b];
      const Vec<2> lr_a = corrections[a] * r_ab, lr_b = corrections[b] * r_ab;
      reverse += CorrectedPressure{CorrectionForm::reverse}.acceleration(p, lr_a, lr_b);
      mean += CorrectedPressure{CorrectionForm::mean}.acceleration(p, lr_a, lr_b);
    }
    worst_reverse = std::max(worst_reverse, (reverse + slope).norm() / slope.norm());
    worst_mean = std::max(worst_mean, (mean + slope).norm() / slope.norm());
  }
  std::printf("first-order part, largest relative error: reverse %.3g, mean %.3g\n", worst_reverse,
              worst_mean);
  EXPECT_GT(tested, 40);
  EXPECT_LT(worst_reverse, 1e-10);
  EXPECT_GT(worst_mean, 1e-3);
}

// The corrected terms in the 2-D lane loops (rates_lanes.inc) against the one-pair loops, which a
// periodic axis far wider than the block selects without changing any pair: both forms of the
// kernel correction, with and without the viscous correction, to round-off (the loops add the
// pairs in different orders). The correction pass's lane sums against its one-pair sums too.
TEST(KernelCorrection, LaneLoopsMatchTheOnePairLoops) {
  for (const CorrectionForm form : {CorrectionForm::mean, CorrectionForm::reverse}) {
    for (const bool viscous : {false, true}) {
      ModelParameters model = corrected_model(true, true);
      model.correction_form = form;
      model.viscous_correction = viscous;
      // Both continuity corrections, each with both forms.
      model.continuity_correction =
          viscous ? ContinuityCorrection::consistent : ContinuityCorrection::conjugate;
      model.mu = 1e-3;
      const int nx = 24, ny = 16;
      const SimulationState<2> start = testing::jittered_block(10, model, nx, ny, 0.5);
      SimulationState<2> lanes = start, one_pair = start;
      const std::array<std::shared_ptr<const Signal>, 2> still = {std::make_shared<ZeroSignal>(),
                                                                  std::make_shared<ZeroSignal>()};
      const BodyForce<2> gravity(Vec<2>(0.0, -9.81), still);
      Integrator<2>(model, TimeStepControl{}, BlowUpGuard<2>{}).initialise(lanes, gravity);
      const auto wide = PeriodicBox<2>::along(0, -100.0 * model.dx, 300.0 * model.dx);
      Integrator<2>(model, TimeStepControl{}, BlowUpGuard<2>{}, wide).initialise(one_pair, gravity);
      // The integrators may order the particles differently (reorder by cell): match by id.
      std::vector<std::size_t> where(start.fluid.size());
      for (std::size_t i = 0; i < one_pair.fluid.size(); ++i)
        where[static_cast<std::size_t>(one_pair.fluid.id[i])] = i;
      double worst = 0.0, scale = 0.0, worst_rate = 0.0, rate_scale = 0.0;
      for (std::size_t a = 0; a < lanes.fluid.size(); ++a) {
        const std::size_t b = where[static_cast<std::size_t>(lanes.fluid.id[a])];
        worst =
            std::max(worst, (lanes.fluid.acceleration[a] - one_pair.fluid.acceleration[b]).norm());
        scale = std::max(scale, one_pair.fluid.acceleration[b].norm());
        worst_rate = std::max(
            worst_rate, std::abs(lanes.fluid.density_rate[a] - one_pair.fluid.density_rate[b]));
        rate_scale = std::max(rate_scale, std::abs(one_pair.fluid.density_rate[b]));
      }
      EXPECT_GT(scale, 0.0);
      EXPECT_GT(rate_scale, 0.0);
      EXPECT_LT(worst, 1e-11 * scale) << (form == CorrectionForm::reverse ? "reverse" : "mean")
                                      << (viscous ? ", viscous correction" : "");
      EXPECT_LT(worst_rate, 1e-11 * rate_scale);
    }
  }
}

// The continuity correction (ContinuityTerm): with a linear velocity field v = A x on
// jittered particles of one density, the corrected density rate of every particle with a
// complete support is exactly -rho tr(A) (zero for a strain or a rotation), the plain one is
// off by the first-moment error; where the support is cut, the blend leaves the plain rate.
TEST(KernelCorrection, CorrectedContinuityGivesALinearFieldsExactDivergence) {
  Mat<2> strain, expansion;
  strain << 0.7, 0.4, -0.9, -0.7;  // trace 0
  expansion << 0.5, 0.2, 0.1, 0.3;
  const int nx = 24, ny = 20;
  for (const Mat<2>& gradient : {strain, expansion}) {
    double worst_corrected = 0.0, worst_plain = 0.0, worst_edge = 0.0;
    int tested = 0;
    for (const bool corrected : {true, false}) {
      ModelParameters model = corrected_model(true, false);
      model.density_diffusion = false;
      model.continuity_correction =
          corrected ? ContinuityCorrection::consistent : ContinuityCorrection::none;
      SimulationState<2> s = testing::jittered_block(21, model, nx, ny, 0.5, 0.0);
      for (std::size_t a = 0; a < s.fluid.size(); ++a) {
        s.fluid.density[a] = model.rho0;
        s.fluid.pressure[a] = 0.0;
        s.fluid.mass[a] = model.rho0 * model.dx * model.dx;
        s.fluid.velocity[a] = gradient * s.fluid.position[a];
      }
      evaluate(s, model, Vec<2>::Zero());
      const double exact = -model.rho0 * gradient.trace();
      const double scale = model.rho0 * gradient.norm();
      for (std::size_t a = 0; a < s.fluid.size(); ++a) {
        const double error = std::abs(s.fluid.density_rate[a] - exact) / scale;
        if (deep_inside(s.fluid.position[a], model, nx, ny, 3.0)) {
          if (corrected) {
            worst_corrected = std::max(worst_corrected, error);
            ++tested;
          } else {
            worst_plain = std::max(worst_plain, error);
          }
        }
        // The outermost row has the least complete support: there L is the identity.
        const Vec<2> x = s.fluid.position[a] / model.dx;
        if (corrected && (x.x() < 0.6 || x.y() < 0.6)) {
          worst_edge = std::max(worst_edge, error);
        }
      }
    }
    EXPECT_GT(tested, 100);
    EXPECT_LT(worst_corrected, 1e-10);
    EXPECT_GT(worst_plain, 1e-2);
    EXPECT_GT(worst_edge, 0.1) << "a cut support keeps the plain, inexact sum";
  }
}

// The conjugate continuity correction keeps plain SPH's exact energy exchange: with pressure
// forces only, sum_a m_a v_a . a_a + sum_a m_a P_a / rho_a^2 drho_a/dt = 0 to round-off, for
// both pressure forms; the consistent correction breaks it.
TEST(KernelCorrection, ConjugateContinuityTradesKineticAndElasticEnergyExactly) {
  for (const CorrectionForm form : {CorrectionForm::mean, CorrectionForm::reverse}) {
    for (const ContinuityCorrection continuity :
         {ContinuityCorrection::conjugate, ContinuityCorrection::consistent}) {
      ModelParameters model = corrected_model(true, false);
      model.density_diffusion = false;
      model.alpha = 0.0;
      model.mu = 0.0;
      model.correction_form = form;
      model.continuity_correction = continuity;
      SimulationState<2> s = testing::jittered_block(22, model, 20, 16, 0.5);
      evaluate(s, model, Vec<2>::Zero());
      double kinetic = 0.0, elastic = 0.0, scale = 0.0;
      for (std::size_t a = 0; a < s.fluid.size(); ++a) {
        const double m = s.fluid.mass[a], rho = s.fluid.density[a];
        const double work = m * s.fluid.velocity[a].dot(s.fluid.acceleration[a]);
        const double compression = m * s.fluid.pressure[a] / (rho * rho) * s.fluid.density_rate[a];
        kinetic += work;
        elastic += compression;
        scale += std::abs(work) + std::abs(compression);
      }
      const double imbalance = std::abs(kinetic + elastic) / scale;
      if (continuity == ContinuityCorrection::conjugate) {
        EXPECT_LT(imbalance, 1e-13) << (form == CorrectionForm::mean ? "mean" : "reverse");
      } else {
        EXPECT_GT(imbalance, 1e-4) << (form == CorrectionForm::mean ? "mean" : "reverse");
      }
    }
  }
}

// Particle shifting: a particle at rest does not move; a moving, disordered block moves by a
// bounded amount with its centre of gravity, velocities and masses unchanged, and each
// density carried to its new position along the renormalised gradient.
TEST(ParticleShifting, KeepsStillWaterAndTheCentreOfGravityAndBoundsTheShift) {
  ModelParameters model = corrected_model(false, true);
  model.shifting = true;
  const int nx = 24, ny = 20;
  for (const double speed : {0.0, 2.0}) {
    SimulationState<2> s = testing::jittered_block(9, model, nx, ny, 0.5, speed);
    RateEvaluator<2> rates(model);
    CellList<2> cells;
    cells.build(s.fluid.position, model.support());
    rates.build_neighbours(s.fluid, cells);
    const ParticleSet<2> before = s.fluid;
    const double dt = 1e-4;
    const double largest = rates.shift_positions(s.fluid, dt);
    Vec<2> centre_before = Vec<2>::Zero(), centre_after = Vec<2>::Zero();
    double moved = 0.0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      centre_before += before.mass[a] * before.position[a];
      centre_after += s.fluid.mass[a] * s.fluid.position[a];
      EXPECT_EQ(s.fluid.velocity[a], before.velocity[a]);
      EXPECT_EQ(s.fluid.mass[a], before.mass[a]);
      const Vec<2> dr = s.fluid.position[a] - before.position[a];
      moved = std::max(moved, dr.norm());
      EXPECT_NEAR(s.fluid.density[a] - before.density[a], rates.density_gradients()[a].dot(dr),
                  1e-9);
    }
    if (speed == 0.0) {
      EXPECT_EQ(largest, 0.0);
      EXPECT_EQ(moved, 0.0);
      continue;
    }
    EXPECT_GT(moved, 0.0);
    EXPECT_LE(moved, 2.0 * model.shifting_max_over_dx * model.dx);  // bound, plus the mean
    EXPECT_LT((centre_after - centre_before).norm(), 1e-12 * centre_before.norm());
  }
}

// With the velocity correction (Lind et al. 2012), a linear velocity field v = v0 + G x is
// carried to the shifted positions: inside the block, where the corrected gradient is exact,
// v - G x after the shift is one vector for every moved particle (v0 less the mean change
// that keeps the momentum), and the total momentum is the one before.
TEST(ParticleShifting, VelocityCorrectionCarriesALinearFieldAndKeepsTheMomentum) {
  ModelParameters model = corrected_model(false, true);
  model.shifting = true;
  model.shifting_corrects_velocity = true;
  const int nx = 24, ny = 20;
  SimulationState<2> s = testing::jittered_block(9, model, nx, ny, 0.5, 0.0);
  Mat<2> gradient;
  gradient << 3.0, -1.0, 2.0, 0.5;
  const Vec<2> v0(2.0, -1.0);
  for (std::size_t a = 0; a < s.fluid.size(); ++a)
    s.fluid.velocity[a] = v0 + gradient * s.fluid.position[a];
  RateEvaluator<2> rates(model);
  CellList<2> cells;
  cells.build(s.fluid.position, model.support());
  rates.build_neighbours(s.fluid, cells);
  const ParticleSet<2> before = s.fluid;
  rates.shift_positions(s.fluid, 1e-4);
  Vec<2> momentum_before = Vec<2>::Zero(), momentum_after = Vec<2>::Zero();
  std::vector<Vec<2>> offsets;  // v - G x of the moved particles deep inside
  for (std::size_t a = 0; a < s.fluid.size(); ++a) {
    momentum_before += before.mass[a] * before.velocity[a];
    momentum_after += s.fluid.mass[a] * s.fluid.velocity[a];
    const bool moved = s.fluid.position[a] != before.position[a];
    if (moved && deep_inside(before.position[a], model, nx, ny, 3.0))
      offsets.push_back(s.fluid.velocity[a] - gradient * s.fluid.position[a]);
  }
  ASSERT_GT(offsets.size(), 50u);  // moved: without the correction the spread is G dr
  double spread = 0.0;
  for (const Vec<2>& o : offsets) spread = std::max(spread, (o - offsets.front()).norm());
  EXPECT_LT(spread, 1e-10);
  EXPECT_LT((momentum_after - momentum_before).norm(), 1e-12 * momentum_before.norm());
}

// A square lattice at rest density (no pressure) moving with v = (y^2, x^2 + y^2), whose
// Laplacian is (2, 4): Morris's viscous operator returns nu (2, 4) times the lattice's moment
// m_a / 2 (0.99984 at h = 1.3 dx, 0.9952 at 1.5 dx), the renormalised one nu (2, 4) to
// round-off, with its pair forces still equal and opposite.
SimulationState<2> quadratic_shear_lattice(const ModelParameters& m, int nx, int ny) {
  SimulationState<2> s;
  s.fluid.resize(static_cast<std::size_t>(nx * ny));
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const std::size_t k = static_cast<std::size_t>(i * ny + j);
      const Vec<2> x((i + 0.5) * m.dx, (j + 0.5) * m.dx);
      s.fluid.position[k] = x;
      s.fluid.velocity[k] = Vec<2>(x.y() * x.y(), x.x() * x.x() + x.y() * x.y());
      s.fluid.density[k] = m.rho0;
      s.fluid.pressure[k] = 0.0;
      s.fluid.mass[k] = m.rho0 * m.dx * m.dx;
      s.fluid.id[k] = static_cast<std::int64_t>(k);
    }
  }
  return s;
}

TEST(ViscousCorrection, MakesMorrisViscosityExactForQuadraticFlowOnTheLattice) {
  const int nx = 30, ny = 30;
  for (const double h_over_dx : {1.3, 1.5}) {
    for (const bool renormalised : {false, true}) {
      ModelParameters model = block_model(KernelType::cubic_spline, false);
      model.h = h_over_dx * model.dx;
      model.alpha = 0.0;
      model.viscous_correction = renormalised;
      SimulationState<2> s = quadratic_shear_lattice(model, nx, ny);
      evaluate(s, model, Vec<2>::Zero());
      const double nu = model.mu / model.rho0;
      const Vec<2> exact(2.0 * nu, 4.0 * nu);
      double smallest = 1e300, largest = -1e300;
      Vec<2> momentum = Vec<2>::Zero();
      int inside = 0;
      for (std::size_t a = 0; a < s.fluid.size(); ++a) {
        momentum += s.fluid.mass[a] * s.fluid.acceleration[a];
        // Seven rows in: every neighbour's own support complete too.
        if (!deep_inside(s.fluid.position[a], model, nx, ny, 7.0)) continue;
        ++inside;
        for (int d = 0; d < 2; ++d) {
          const double ratio = s.fluid.acceleration[a][d] / exact[d];
          smallest = std::min(smallest, ratio);
          largest = std::max(largest, ratio);
        }
      }
      EXPECT_GT(inside, 200);
      // The pair forces cancel: the total is round-off of the largest pair force's size.
      EXPECT_LT(momentum.norm(), 1e-12 * model.mu * model.dx * model.dx * nx * ny);
      if (renormalised) {
        EXPECT_LT(std::max(largest - 1.0, 1.0 - smallest), 1e-10) << "h/dx " << h_over_dx;
      } else {
        // The plain operator's lattice moment: the same error on every interior particle.
        EXPECT_LT(largest - smallest, 1e-9);
        EXPECT_GT(std::abs(largest - 1.0), 1e-4) << "h/dx " << h_over_dx;
        std::printf("Morris's viscous operator at h = %.1f dx: %.6f nu Laplacian v\n", h_over_dx,
                    largest);
      }
    }
  }
}

// A lattice at rest inside three layers of Adami dummy particles on the same lattice: with
// no-slip walls the dummy particles complete every support, so every particle, corners
// included, gets the interior's scale; with free-slip walls (no dummy particles in the viscous
// sum) the particles next to the walls keep Morris's operator.
TEST(ViscousCorrection, NoSlipBoundaryCompletesTheSupportFreeSlipFallsBackToMorris) {
  const int nx = 16, ny = 14;
  for (const bool no_slip : {true, false}) {
    ModelParameters model = block_model(KernelType::cubic_spline, false);
    model.alpha = 0.0;
    model.wall_model = WallModel::adami;
    model.no_slip = no_slip;
    model.viscous_correction = true;
    SimulationState<2> s = quadratic_shear_lattice(model, nx, ny);
    testing::add_boundary_box(s, model, nx, ny, 3);
    Integrator<2> integrator(model, TimeStepControl{}, BlowUpGuard<2>{});
    const std::array<std::shared_ptr<const Signal>, 2> still = {std::make_shared<ZeroSignal>(),
                                                                std::make_shared<ZeroSignal>()};
    integrator.initialise(s, BodyForce<2>(Vec<2>::Zero(), still));
    const std::vector<double>& scale = integrator.rates().viscous_scales();
    ASSERT_EQ(scale.size(), s.fluid.size());
    const std::size_t centre = static_cast<std::size_t>((nx / 2) * ny + ny / 2);
    EXPECT_GT(std::abs(scale[centre] - 1.0), 1e-5);  // the lattice's own moment
    int unscaled = 0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      if (no_slip) {
        EXPECT_NEAR(scale[a], scale[centre], 1e-12) << "particle " << a;
      } else if (scale[a] == 1.0) {
        ++unscaled;
        EXPECT_FALSE(deep_inside(s.fluid.position[a], model, nx, ny, 2.0 * 1.3));
      }
    }
    if (!no_slip) {
      EXPECT_GE(unscaled, 2 * (nx + ny) - 4);  // at least the outer ring
    }
  }
}

TEST(ViscousCorrection, ScaleBlendsToMorrisWhereTheSupportIsCut) {
  EXPECT_EQ(ViscousCorrection::scale(2.0 * 1.0075, 0.0, 2), 1.0);
  EXPECT_DOUBLE_EQ(ViscousCorrection::scale(2.0 * 1.0075, 1.0, 2), 1.0 / 1.0075);
  EXPECT_DOUBLE_EQ(ViscousCorrection::scale(1.5, 0.5, 2), 1.0 + 0.5 * (2.0 / 1.5 - 1.0));
  EXPECT_EQ(ViscousCorrection::scale(0.0, 1.0, 2), 1.0);  // no neighbours
  EXPECT_EQ(ViscousCorrection::pair_scale(0.99, 1.01), 1.0);
}

}  // namespace
}  // namespace sloshsph
