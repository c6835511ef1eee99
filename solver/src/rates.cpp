#include "sloshsph/rates.hpp"

#include "sloshsph/forces.hpp"

#include <cmath>
#include <variant>

namespace sloshsph {

template <int Dim>
void RateEvaluator<Dim>::evaluate_density_rate(ParticleSet<Dim>& fluid, const CellList<Dim>& fluid_cells,
                                               const Vec<Dim>& body_force) {
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  std::visit([&](const auto& k) { density_rate_with(k, fluid, fluid_cells, body_force); }, kernel);
}

template <int Dim>
void RateEvaluator<Dim>::evaluate_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& walls,
                                               const CellList<Dim>& fluid_cells,
                                               const CellList<Dim>& wall_cells, const Vec<Dim>& body_force) {
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  std::visit([&](const auto& k) { acceleration_with(k, fluid, walls, fluid_cells, wall_cells, body_force); },
             kernel);
}

template <int Dim>
template <class KernelT>
void RateEvaluator<Dim>::density_rate_with(const KernelT& kernel, ParticleSet<Dim>& fluid,
                                           const CellList<Dim>& fluid_cells, const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const double support2 = kernel.support() * kernel.support();
  const ContinuityTerm continuity;
  const DensityDiffusion diffusion{model_.delta, model_.h, model_.c0, model_.rho0};
  const bool diffuse = model_.density_diffusion;
  const bool hydrostatic = model_.hydrostatic_correction;
  const std::size_t n = fluid.size();
  const VecD* x = fluid.position.data();
  const VecD* v = fluid.velocity.data();
  const double* rho = fluid.density.data();
  const double* m = fluid.mass.data();

#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    double density_rate = 0.0;
    PairState<Dim> pair;
    pair.rho_a = rho[a];
    const VecD xa = x[a];
    const VecD va = v[a];
    fluid_cells.for_each_candidate(xa, [&](Index b) {
      const VecD r_ab = xa - x[b];
      const double r2 = r_ab.squaredNorm();
      if (r2 >= support2 || b == a) return;
      pair.r_ab = r_ab;
      pair.r2 = r2;
      pair.v_ab = va - v[b];
      pair.grad_w = kernel.factor(std::sqrt(r2)) * r_ab;
      pair.rho_b = rho[b];
      pair.m_b = m[b];
      density_rate += continuity.density_rate(pair);
      if (diffuse) density_rate += diffusion.density_rate(pair, body_force, hydrostatic);
    });
    fluid.density_rate[a] = density_rate;
  }
}

template <int Dim>
template <class KernelT>
void RateEvaluator<Dim>::acceleration_with(const KernelT& kernel, ParticleSet<Dim>& fluid,
                                           ParticleSet<Dim>& walls, const CellList<Dim>& fluid_cells,
                                           const CellList<Dim>& wall_cells, const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const double support2 = kernel.support() * kernel.support();
  const PressureTerm pressure;
  const ArtificialViscosity artificial{model_.alpha, model_.c0, model_.h};
  const LaminarViscosity laminar{model_.mu, model_.h};
  const LennardJonesWall wall{model_.wall_strength, model_.wall_r0};

  const std::size_t n = fluid.size();
  const VecD* x = fluid.position.data();
  const VecD* v = fluid.velocity.data();
  const double* rho = fluid.density.data();
  const double* p = fluid.pressure.data();
  const double* m = fluid.mass.data();
  const VecD* xw = walls.position.data();
  std::uint64_t pairs = 0;

#pragma omp parallel for schedule(static) reduction(+ : pairs)
  for (std::size_t a = 0; a < n; ++a) {
    VecD acceleration = body_force;
    PairState<Dim> pair;
    pair.rho_a = rho[a];
    pair.p_a = p[a];
    const VecD xa = x[a];
    const VecD va = v[a];
    fluid_cells.for_each_candidate(xa, [&](Index b) {
      const VecD r_ab = xa - x[b];
      const double r2 = r_ab.squaredNorm();
      if (r2 >= support2 || b == a) return;
      pair.r_ab = r_ab;
      pair.r2 = r2;
      pair.v_ab = va - v[b];
      pair.grad_w = kernel.factor(std::sqrt(r2)) * r_ab;
      pair.rho_b = rho[b];
      pair.p_b = p[b];
      pair.m_b = m[b];
      acceleration += pressure.acceleration(pair) + artificial.acceleration(pair) + laminar.acceleration(pair);
      ++pairs;
    });
    wall_cells.for_each_candidate(xa, [&](Index w) {
      const VecD r_aw = xa - xw[w];
      acceleration += wall.acceleration(r_aw, r_aw.squaredNorm());
    });
    fluid.acceleration[a] = acceleration;
  }
  pair_count_ = pairs;

  // The same Lennard-Jones pairs seen from the wall side: the reaction on each wall particle.
  const std::size_t nw = walls.size();
#pragma omp parallel for schedule(static)
  for (std::size_t w = 0; w < nw; ++w) {
    VecD force = VecD::Zero();
    const VecD xww = xw[w];
    fluid_cells.for_each_candidate(xww, [&](Index a) {
      const VecD r_aw = x[a] - xww;
      force -= m[a] * wall.acceleration(r_aw, r_aw.squaredNorm());
    });
    walls.wall_force[w] = force;
  }
}

template class RateEvaluator<2>;
template class RateEvaluator<3>;

}  // namespace sloshsph
