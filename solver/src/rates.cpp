#include "sloshsph/rates.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <variant>

#include "sloshsph/forces.hpp"

namespace sloshsph {
namespace {

// Kernel gradient factors (dW/dr)/r from squared distances, in place over an array. Same
// values as the kernels' factor(r) up to round-off, written without branches so that they
// vectorise (Eigen packets, or plain loops the compiler vectorises). W(0) is each kernel's
// normalisation sigma.
struct CubicSplineFactors {
  double inverse_h;
  double scale;  // sigma / h^2
  explicit CubicSplineFactors(const CubicSplineKernel<2>& k)
      : inverse_h(1.0 / k.h), scale(k.value(0.0) / (k.h * k.h)) {}
  explicit CubicSplineFactors(const CubicSplineKernel<3>& k)
      : inverse_h(1.0 / k.h), scale(k.value(0.0) / (k.h * k.h)) {}
  void operator()(double* values, std::size_t count) const {
    Eigen::Map<Eigen::ArrayXd> q(values, static_cast<Eigen::Index>(count));
    q = q.sqrt() * inverse_h;
    // dW/dq = 3 max(1 - q, 0)^2 - 3/4 (2 - q)^2 over the whole support, one expression without
    // branches, so Eigen evaluates it in SIMD packets. At q = 0 (coincident particles) dW/dq
    // is exactly 0, and so is the factor.
    constexpr double tiny = std::numeric_limits<double>::min();
    q = scale * (3.0 * (1.0 - q).max(0.0).square() - 0.75 * (2.0 - q).square()) / q.max(tiny);
  }
};

struct WendlandC2Factors {
  double half_inverse_h;
  double scale;  // -5 sigma / h^2
  explicit WendlandC2Factors(const WendlandC2Kernel<2>& k)
      : half_inverse_h(0.5 / k.h), scale(-5.0 * k.value(0.0) / (k.h * k.h)) {}
  explicit WendlandC2Factors(const WendlandC2Kernel<3>& k)
      : half_inverse_h(0.5 / k.h), scale(-5.0 * k.value(0.0) / (k.h * k.h)) {}
  void operator()(double* values, std::size_t count) const {
    Eigen::Map<Eigen::ArrayXd> r2(values, static_cast<Eigen::Index>(count));
    r2 = r2.sqrt() * half_inverse_h;  // now q / 2, below 1 for listed pairs
    for (std::size_t k = 0; k < count; ++k) {
      const double t = 1.0 - values[k];
      values[k] = scale * t * t * t;
    }
  }
};

template <int Dim>
auto factors_for(const CubicSplineKernel<Dim>& k) {
  return CubicSplineFactors(k);
}
template <int Dim>
auto factors_for(const WendlandC2Kernel<Dim>& k) {
  return WendlandC2Factors(k);
}

// The fluid arrays a pair loop reads, as plain pointers.
template <int Dim>
struct FluidArrays {
  const Vec<Dim>* x;
  const Vec<Dim>* v;
  const double* rho;
  const double* m;
  const double* pressure_over_rho2;
  const double* inverse_density;
};

// Coefficients of the acceleration's pair terms. Zero coefficients are compiled out, so the
// common inviscid or AV-free cases skip the work.
struct AccelerationCoefficients {
  double artificial;  // 2 alpha c0 h: Pi_ab m_b = -artificial m_b min(v.r, 0) /
                      // ((r2+eps)(rho_a+rho_b))
  double laminar;     // 2 mu
  double eps2;        // 0.01 h^2, keeps 1 / r^2 finite
};

// Sum over a's neighbours of the pressure, artificial-viscosity and laminar terms (forces.hpp
// has them one by one; these are the same formulas with the shared factors taken once).
template <bool Artificial, bool Laminar, int Dim>
Vec<Dim> fluid_acceleration(std::size_t a, const typename NeighbourList<Dim>::Neighbours& list,
                            const FluidArrays<Dim>& f, const AccelerationCoefficients& c,
                            Vec<Dim> acceleration) {
  using VecD = Vec<Dim>;
  const VecD xa = f.x[a];
  const VecD va = f.v[a];
  const double rho_a = f.rho[a];
  const double pressure_a = f.pressure_over_rho2[a];
  const double inverse_rho_a = f.inverse_density[a];
  for (std::uint32_t k = 0; k < list.count; ++k) {
    const Index b = list.index[k];
    const double factor = list.factor[k];  // grad_a W = factor r_ab
    const VecD r_ab = xa - f.x[b];
    const VecD v_ab = va - f.v[b];
    const double m_b = f.m[b];
    double gradient_coefficient = -(pressure_a + f.pressure_over_rho2[b]);
    double velocity_coefficient = 0.0;
    if constexpr (Artificial || Laminar) {
      const double r2 = r_ab.squaredNorm();
      const double rho_sum = rho_a + f.rho[b];
      // One division serves both viscous terms: 1 / ((r2 + eps) (rho_a + rho_b)).
      const double inverse = 1.0 / ((r2 + c.eps2) * rho_sum);
      if constexpr (Artificial) {
        // Only approaching pairs (v.r < 0) feel artificial viscosity; (v.r - |v.r|) / 2 is
        // min(v.r, 0) exactly, without a branch.
        const double approach = v_ab.dot(r_ab);
        gradient_coefficient += c.artificial * (0.5 * (approach - std::abs(approach))) * inverse;
      }
      if constexpr (Laminar) {
        velocity_coefficient =
            c.laminar * factor * r2 * inverse * rho_sum * inverse_rho_a * f.inverse_density[b];
      }
    }
    acceleration += (m_b * gradient_coefficient * factor) * r_ab;
    if constexpr (Laminar) acceleration += (m_b * velocity_coefficient) * v_ab;
  }
  return acceleration;
}

}  // namespace

template <int Dim>
void RateEvaluator<Dim>::build_neighbours(const ParticleSet<Dim>& fluid,
                                          const CellList<Dim>& fluid_cells, double skin) {
  if (!(skin >= 0.0)) throw std::invalid_argument("neighbour skin must be non-negative");
  skin_ = skin;
  neighbours_.build_candidates(fluid.position, fluid_cells, model_.support() + skin);
  refresh_neighbours(fluid);
}

template <int Dim>
void RateEvaluator<Dim>::refresh_neighbours(const ParticleSet<Dim>& fluid) {
  if (neighbours_.particle_count() != fluid.size())
    throw std::logic_error("neighbour refresh: candidates are stale");
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  std::visit(
      [&](const auto& k) { neighbours_.refresh(fluid.position, k.support(), factors_for(k)); },
      kernel);
}

template <int Dim>
void RateEvaluator<Dim>::evaluate_density_rate(ParticleSet<Dim>& fluid,
                                               const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  if (neighbours_.particle_count() != n)
    throw std::logic_error("density rate: neighbour list is stale");
  const bool diffuse = model_.density_diffusion;
  // delta h c0 2 (rho_a - rho_b - hydrostatic) (r . grad W) / (r2 + eps) m_b / rho_b.
  const double diffusion_coefficient = 2.0 * model_.delta * model_.h * model_.c0;
  const double eps2 = 0.01 * model_.h * model_.h;
  // Hydrostatic density difference per unit r_ab (Fourtakas et al. 2019).
  const VecD hydrostatic_gradient = model_.hydrostatic_correction
                                        ? VecD(model_.rho0 * body_force / (model_.c0 * model_.c0))
                                        : VecD::Zero();
  const VecD* x = fluid.position.data();
  const VecD* v = fluid.velocity.data();
  const double* rho = fluid.density.data();
  const double* m = fluid.mass.data();
  double* density_rate = fluid.density_rate.data();

#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const auto list = neighbours_.of(a);
    const VecD xa = x[a];
    const VecD va = v[a];
    const double rho_a = rho[a];
    double rate = 0.0;
    for (std::uint32_t k = 0; k < list.count; ++k) {
      const Index b = list.index[k];
      const double factor = list.factor[k];
      const VecD r_ab = xa - x[b];
      const VecD v_ab = va - v[b];
      // Continuity: m_b v_ab . grad W.
      rate += m[b] * factor * v_ab.dot(r_ab);
      if (diffuse) {
        const double r2 = r_ab.squaredNorm();
        const double difference = rho_a - rho[b] - hydrostatic_gradient.dot(r_ab);
        rate += diffusion_coefficient * difference * factor * r2 / (r2 + eps2) * (m[b] / rho[b]);
      }
    }
    density_rate[a] = rate;
  }
}

template <int Dim>
void RateEvaluator<Dim>::evaluate_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& walls,
                                               const CellList<Dim>& wall_cells,
                                               const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  if (neighbours_.particle_count() != n)
    throw std::logic_error("acceleration: neighbour list is stale");
  const LennardJonesWall wall{model_.wall_strength, model_.wall_r0};
  const double wall_r0_2 = model_.wall_r0 * model_.wall_r0;
  const AccelerationCoefficients coefficients{2.0 * model_.alpha * model_.c0 * model_.h,
                                              2.0 * model_.mu, 0.01 * model_.h * model_.h};
  const bool artificial = model_.alpha != 0.0;
  const bool laminar = model_.mu != 0.0;

  pressure_over_rho2_.resize(n);
  inverse_density_.resize(n);
  const double* rho = fluid.density.data();
  const double* p = fluid.pressure.data();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    inverse_density_[a] = 1.0 / rho[a];
    pressure_over_rho2_[a] = p[a] * inverse_density_[a] * inverse_density_[a];
  }

  const FluidArrays<Dim> arrays{
      fluid.position.data(), fluid.velocity.data(),      rho,
      fluid.mass.data(),     pressure_over_rho2_.data(), inverse_density_.data()};
  const VecD* xw = walls.position.data();
  const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  wall_contacts_.resize(chunk_count);

  // By chunks of the neighbour list, so that each chunk's wall contacts come out in fluid order.
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunk_count; ++c) {
    auto& contacts = wall_contacts_[c];
    contacts.clear();
    const std::size_t last = std::min(n, (c + 1) * chunk_size);
    for (std::size_t a = c * chunk_size; a < last; ++a) {
      const auto list = neighbours_.of(a);
      VecD acceleration = body_force;
      if (artificial && laminar) {
        acceleration =
            fluid_acceleration<true, true, Dim>(a, list, arrays, coefficients, acceleration);
      } else if (artificial) {
        acceleration =
            fluid_acceleration<true, false, Dim>(a, list, arrays, coefficients, acceleration);
      } else if (laminar) {
        acceleration =
            fluid_acceleration<false, true, Dim>(a, list, arrays, coefficients, acceleration);
      } else {
        acceleration =
            fluid_acceleration<false, false, Dim>(a, list, arrays, coefficients, acceleration);
      }
      const VecD xa = arrays.x[a];
      const double m_a = arrays.m[a];
      wall_cells.for_each_candidate(xa, [&](Index w) {
        const VecD r_aw = xa - xw[w];
        const double r2 = r_aw.squaredNorm();
        if (r2 >= wall_r0_2 || r2 <= 0.0) return;
        const VecD push = wall.acceleration(r_aw, r2);
        acceleration += push;
        contacts.push_back({w, -m_a * push});
      });
      fluid.acceleration[a] = acceleration;
    }
  }

  // The same Lennard-Jones pairs seen from the wall side: the reaction on each wall particle,
  // summed serially in fluid order (few contacts; the order does not depend on the threads).
  std::fill(walls.wall_force.begin(), walls.wall_force.end(), VecD::Zero());
  for (const auto& contacts : wall_contacts_) {
    for (const WallContact& contact : contacts) walls.wall_force[contact.wall] += contact.force;
  }
}

template class RateEvaluator<2>;
template class RateEvaluator<3>;

}  // namespace sloshsph
