// The solver core in three dimensions (issue 17's unit tests; the kernels' 3-D integrals are in
// test_kernels.cpp): kernel sums and gradient moments on a lattice, the neighbour search against
// brute force, and momentum conservation of the pair forces and of the integrator. Until the 3-D
// scene exists these are the only runs of RateEvaluator<3> and Integrator<3>.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include "sloshsph/cell_list.hpp"
#include "sloshsph/eos.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/kernels.hpp"
#include "sloshsph/neighbour_list.hpp"
#include "sloshsph/rates.hpp"
#include "test_blocks.hpp"

namespace sloshsph {
namespace {

// Sum of W and moment M = sum_b V_b (x_b - x_a) (x) grad_a W_ab over a cubic lattice of
// spacing 1 (V_b = 1) around a point at `offset`.
struct LatticeSums {
  double kernel_sum = 0.0;
  Mat<3> moment = Mat<3>::Zero();
};

template <class KernelT>
LatticeSums lattice_sums(const KernelT& kernel, const Vec<3>& offset) {
  LatticeSums s;
  for (int i = -6; i <= 6; ++i) {
    for (int j = -6; j <= 6; ++j) {
      for (int k = -6; k <= 6; ++k) {
        const Vec<3> xb(i, j, k);
        const Vec<3> r_ab = offset - xb;  // x_a - x_b
        const double r = r_ab.norm();
        s.kernel_sum += kernel.value(r);
        s.moment += (xb - offset) * kernel.gradient(r_ab, r).transpose();
      }
    }
  }
  return s;
}

TEST(ThreeD, LatticeKernelSumAndGradientMoment) {
  // The cubic spline at h = 1.3 dx, as the cases use it: the kernel sum and the moment's
  // diagonal are near 1 (the 2-D lattice gives 1.0105 for the moment), the off-diagonal terms
  // vanish by symmetry at a lattice point.
  const CubicSplineKernel<3> kernel(1.3);
  const LatticeSums at_node = lattice_sums(kernel, Vec<3>::Zero());
  std::printf("3-D cubic lattice, h = 1.3 dx: kernel sum %.5f, gradient moment %.5f\n",
              at_node.kernel_sum, at_node.moment(0, 0));
  EXPECT_NEAR(at_node.kernel_sum, 1.0, 5e-3);
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(at_node.moment(d, d), 1.0, 0.05) << "axis " << d;
    EXPECT_NEAR(at_node.moment(d, d), at_node.moment(0, 0), 1e-12) << "cubic symmetry";
    for (int e = 0; e < 3; ++e) {
      if (e != d) {
        EXPECT_NEAR(at_node.moment(d, e), 0.0, 1e-12);
      }
    }
  }
  // Off the lattice points the sums stay near 1, and the kernel correction's L = M^-1 makes
  // the corrected moment the identity.
  ModelParameters model;
  model.h = 1.3;
  model.dx = 1.0;
  model.kernel_correction = true;
  const LatticeSums off = lattice_sums(kernel, Vec<3>(0.31, 0.17, 0.43));
  EXPECT_NEAR(off.kernel_sum, 1.0, 1e-2);
  const KernelCorrection<3> correction = kernel_correction_of<3>(off.moment, model);
  EXPECT_EQ(correction.weight, 1.0) << "a complete support";
  const Mat<3> corrected = off.moment * correction.matrix.transpose();
  EXPECT_LT((corrected - Mat<3>::Identity()).norm(), 1e-12);
}

TEST(ThreeD, NeighbourListMatchesBruteForce) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Vec<3>> points(1500);
  for (auto& p : points) p = Vec<3>(unit(random), 0.6 * unit(random), 0.4 * unit(random));
  const double support = 0.09, skin = 0.02;
  CellList<3> cells;
  cells.build(points, support + skin, 2);
  NeighbourList<3> list;
  list.build_candidates(points, cells, support + skin);
  // Move everything by less than half the skin: the refreshed list is still complete.
  std::uniform_real_distribution<double> jitter(-0.5 * skin / std::sqrt(3.0),
                                                0.5 * skin / std::sqrt(3.0));
  for (auto& p : points) p += Vec<3>(jitter(random), jitter(random), jitter(random));
  ASSERT_FALSE(list.needs_rebuild(points, skin));
  list.refresh(points, support);
  std::uint64_t pairs = 0;
  for (std::size_t a = 0; a < points.size(); ++a) {
    std::vector<Index> expected;
    for (std::size_t b = 0; b < points.size(); ++b) {
      if (b != a && (points[a] - points[b]).squaredNorm() < support * support)
        expected.push_back(static_cast<Index>(b));
    }
    const auto n = list.of(a);
    ASSERT_EQ(std::vector<Index>(n.index, n.index + n.count), expected) << "particle " << a;
    pairs += expected.size();
  }
  EXPECT_EQ(list.pair_count(), pairs);
  EXPECT_GT(pairs, 10 * points.size()) << "a dense enough cloud to test";
}

// dx 10 mm, h = 1.3 dx, water-like, Monaghan's alpha and laminar viscosity.
ModelParameters water_model() {
  return testing::block_model(KernelType::cubic_spline, false);
}

// A jittered cube of fluid with random velocities and densities, no walls.
SimulationState<3> jittered_cube(unsigned seed, const ModelParameters& model, int n) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), speed(-0.3, 0.3),
      density(995.0, 1010.0);
  const TaitEos eos{model.rho0, model.c0};
  SimulationState<3> s;
  s.fluid.resize(static_cast<std::size_t>(n * n * n));
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int l = 0; l < n; ++l, ++k) {
        s.fluid.position[k] =
            model.dx * Vec<3>(i + jitter(random), j + jitter(random), l + jitter(random));
        s.fluid.velocity[k] = Vec<3>(speed(random), speed(random), speed(random));
        s.fluid.density[k] = density(random);
        s.fluid.pressure[k] = eos.pressure(s.fluid.density[k]);
        s.fluid.mass[k] = model.rho0 * model.dx * model.dx * model.dx;
        s.fluid.id[k] = static_cast<std::int64_t>(k);
      }
    }
  }
  return s;
}

// The pair forces are equal and opposite: sum_a m_a dv_a/dt vanishes to round-off with
// Monaghan's and the Riemann dissipation (and laminar viscosity); the density rates, with
// diffusion, are finite.
TEST(ThreeD, PairForcesConserveMomentum) {
  for (const bool riemann : {false, true}) {
    ModelParameters model = water_model();
    model.riemann = riemann;
    model.density_diffusion = true;
    model.diffusion_form = DiffusionForm::molteni_colagrossi;
    SimulationState<3> s = jittered_cube(3, model, 10);
    RateEvaluator<3> rates(model);
    CellList<3> cells, wall_cells;
    cells.build(s.fluid.position, model.support() + 0.2 * model.h, 2);
    rates.build_neighbours(s.fluid, cells, 0.2 * model.h);
    EXPECT_GT(rates.last_pair_count(), 30 * s.fluid.size()) << "3-D supports hold ~40 pairs";
    rates.evaluate_acceleration(s.fluid, s.walls, wall_cells, Vec<3>::Zero());
    rates.evaluate_density_rate(s.fluid, Vec<3>::Zero());
    Vec<3> momentum_rate = Vec<3>::Zero();
    double scale = 0.0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a) {
      momentum_rate += s.fluid.mass[a] * s.fluid.acceleration[a];
      scale += s.fluid.mass[a] * s.fluid.acceleration[a].norm();
      ASSERT_TRUE(std::isfinite(s.fluid.density_rate[a]));
    }
    ASSERT_GT(scale, 0.0);
    EXPECT_LT(momentum_rate.norm(), 1e-12 * scale) << (riemann ? "riemann" : "monaghan");
  }
}

// Integrator<3> over 40 steps of a free cube under no body force: total momentum stays what it
// was to round-off, and the run is the same on 1 and 2 threads bit for bit.
TEST(ThreeD, IntegratorConservesMomentumAndIsThreadIndependent) {
  const ModelParameters model = water_model();
  const BodyForce<3> none(Vec<3>::Zero(),
                          {std::make_shared<ZeroSignal>(), std::make_shared<ZeroSignal>(),
                           std::make_shared<ZeroSignal>()});
  BlowUpGuard<3> guard;
  guard.rho0 = model.rho0;
  guard.max_density_deviation = 0.3;
  std::vector<SimulationState<3>> results;
  const int threads_before = omp_get_max_threads();
  for (const int threads : {1, 2}) {
    omp_set_num_threads(threads);
    SimulationState<3> s = jittered_cube(5, model, 9);
    auto momentum = [&] {
      Vec<3> p = Vec<3>::Zero();
      for (std::size_t a = 0; a < s.fluid.size(); ++a) p += s.fluid.mass[a] * s.fluid.velocity[a];
      return p;
    };
    double speed_scale = 0.0;
    for (std::size_t a = 0; a < s.fluid.size(); ++a)
      speed_scale += s.fluid.mass[a] * s.fluid.velocity[a].norm();
    const Vec<3> p0 = momentum();
    TimeStepControl control;
    control.reorder_every = 13;
    Integrator<3> integrator(model, control, guard);
    integrator.initialise(s, none);
    for (int step = 0; step < 40; ++step) integrator.step(s, none, integrator.stable_dt(s));
    EXPECT_LT((momentum() - p0).norm(), 1e-12 * speed_scale) << threads << " threads";
    EXPECT_GT(integrator.rates().neighbours().build_count(), 1u) << "reorders rebuilt the list";
    EXPECT_GT(s.time, 0.0);
    results.push_back(s);
  }
  omp_set_num_threads(threads_before);
  const auto& a = results[0].fluid;
  const auto& b = results[1].fluid;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    ASSERT_EQ(a.position[i], b.position[i]) << i;
    ASSERT_EQ(a.velocity[i], b.velocity[i]) << i;
    ASSERT_EQ(a.density[i], b.density[i]) << i;
  }
}

}  // namespace
}  // namespace sloshsph

namespace sloshsph {
namespace {

// A still column in 3-D: nx x ny x nz fluid particles on a lattice in a box of Adami dummy
// particles (three layers below and around, open at the top), hydrostatic densities to start,
// settled under gravity with velocity damping. The pressure against rho0 g (H - z) and the
// boundary's reaction against the fuel's weight: the 3-D wall model and its load bookkeeping.
TEST(ThreeD, AdamiColumnIsHydrostaticAndCarriesItsWeight) {
  ModelParameters model = water_model();
  model.wall_model = WallModel::adami;
  model.alpha = 0.1;
  const int nx = 8, ny = 8, nz = 16, layers = 3;
  const double dx = model.dx, height = nz * dx, g = 9.81;
  const TaitEos eos{model.rho0, model.c0};
  SimulationState<3> s;
  s.fluid.resize(static_cast<std::size_t>(nx * ny * nz));
  std::vector<Vec<3>> boundary;
  std::size_t k = 0;
  for (int i = -layers; i < nx + layers; ++i) {
    for (int j = -layers; j < ny + layers; ++j) {
      for (int l = -layers; l < nz; ++l) {
        const Vec<3> x = dx * Vec<3>(i + 0.5, j + 0.5, l + 0.5);
        if (i < 0 || i >= nx || j < 0 || j >= ny || l < 0) {
          boundary.push_back(x);
          continue;
        }
        s.fluid.position[k] = x;
        s.fluid.velocity[k] = Vec<3>::Zero();
        s.fluid.density[k] = eos.density(model.rho0 * g * (height - x.z()));
        s.fluid.pressure[k] = eos.pressure(s.fluid.density[k]);
        s.fluid.mass[k] = model.rho0 * dx * dx * dx;
        s.fluid.id[k] = static_cast<std::int64_t>(k);
        ++k;
      }
    }
  }
  s.boundary.resize(boundary.size());
  for (std::size_t w = 0; w < boundary.size(); ++w) {
    s.boundary.position[w] = boundary[w];
    s.boundary.kind[w] = ParticleKind::boundary;
    s.boundary.mass[w] = model.rho0 * dx * dx * dx;
    s.boundary.density[w] = model.rho0;
  }
  const BodyForce<3> gravity(Vec<3>(0.0, 0.0, -g),
                             {std::make_shared<ZeroSignal>(), std::make_shared<ZeroSignal>(),
                              std::make_shared<ZeroSignal>()});
  BlowUpGuard<3> guard;
  guard.rho0 = model.rho0;
  guard.max_density_deviation = 0.05;
  Integrator<3> integrator(model, TimeStepControl{}, guard);
  integrator.set_damping_time(0.05);
  integrator.initialise(s, gravity);
  while (s.time < 0.5) integrator.step(s, gravity, integrator.stable_dt(s));

  // Below the surface's kernel-deficient layer: p against rho0 g (H - z).
  double squared = 0.0, fuel_mass = 0.0;
  int counted = 0;
  for (std::size_t a = 0; a < s.fluid.size(); ++a) {
    fuel_mass += s.fluid.mass[a];
    const double z = s.fluid.position[a].z();
    if (z > height - 2.0 * model.h) continue;
    const double exact = model.rho0 * g * (height - z);
    squared += (s.fluid.pressure[a] - exact) * (s.fluid.pressure[a] - exact);
    ++counted;
  }
  const double foot = model.rho0 * g * height;
  const double rms_error = std::sqrt(squared / counted) / foot;
  Vec<3> reaction = Vec<3>::Zero();
  for (std::size_t w = 0; w < s.boundary.size(); ++w) reaction += s.boundary.wall_force[w];
  const double weight = fuel_mass * g;
  std::printf(
      "3-D Adami column (%zu fluid, %zu boundary particles): pressure RMS error %.4f of "
      "rho0 g H, boundary reaction %.4f of the weight\n",
      s.fluid.size(), s.boundary.size(), rms_error, -reaction.z() / weight);
  EXPECT_LT(rms_error, 0.03);
  EXPECT_NEAR(-reaction.z() / weight, 1.0, 0.03) << "the floor carries the fuel";
  EXPECT_LT(std::hypot(reaction.x(), reaction.y()), 1e-6 * weight) << "side walls balance";
}

}  // namespace
}  // namespace sloshsph
