#include "sloshsph/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "sloshsph/forces.hpp"
#include "sloshsph/kernels.hpp"

namespace sloshsph {
namespace {

// std::true_type when the box has a periodic axis, else std::false_type, visited together
// with the kernel: the loops are compiled once for each, and plain runs form plain
// differences. One visit, not a visit inside a lambda: clang's OpenMP outlining cannot see
// through a parallel loop nested two generic lambdas deep.
using PeriodicFlag = std::variant<std::false_type, std::true_type>;

template <int Dim>
PeriodicFlag periodic_flag(const PeriodicBox<Dim>& box) {
  if (box.any()) return std::true_type{};
  return std::false_type{};
}

}  // namespace

template <int Dim>
template <class F>
void BoundaryModel<Dim>::with_kernel(F&& f) const {
  std::visit(f, make_kernel<Dim>(model_.kernel, model_.h), periodic_flag(box_));
}

template <int Dim>
void BoundaryModel<Dim>::index(const ParticleSet<Dim>& boundary, double reach) {
  empty_ = boundary.size() == 0;
  cells_.set_periodic(box_);
  cells_.build(boundary.position, reach);
}

template <int Dim>
void BoundaryModel<Dim>::build_pairs(const std::vector<Vec<Dim>>& fluid_positions,
                                     const ParticleSet<Dim>& boundary, double reach) {
  std::visit(
      [&](auto periodic) {
        build_pairs_with<decltype(periodic)::value>(fluid_positions, boundary, reach);
      },
      periodic_flag(box_));
}

template <int Dim>
template <bool P>
void BoundaryModel<Dim>::build_pairs_with(const std::vector<Vec<Dim>>& fluid_positions,
                                          const ParticleSet<Dim>& boundary, double reach) {
  const std::size_t n = fluid_positions.size();
  const std::size_t nw = boundary.size();
  const double reach2 = reach * reach;
  fluid_start_.assign(n + 1, 0);
  boundary_start_.assign(nw + 1, 0);
  fluid_pairs_.clear();
  boundary_pairs_.clear();
  if (empty_ || nw == 0) return;
  if (cells_.cell_size() < reach)
    throw std::logic_error("boundary pairs: cells smaller than the reach");
  const Vec<Dim>* x = fluid_positions.data();
  const Vec<Dim>* xw = boundary.position.data();
  auto for_each_pair = [&](std::size_t a, auto&& visit) {
    cells_.for_each_candidate(x[a], [&](Index w) {
      if (pair_vector<P>(box_, x[a], xw[w]).squaredNorm() < reach2) visit(w);
    });
  };
  // Count, place, then sort each (short) row: the order of the cells is not the index order.
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    std::uint32_t count = 0;
    for_each_pair(a, [&](Index) { ++count; });
    fluid_start_[a + 1] = count;
  }
  for (std::size_t a = 0; a < n; ++a) fluid_start_[a + 1] += fluid_start_[a];
  fluid_pairs_.resize(fluid_start_[n]);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    Index* row = fluid_pairs_.data() + fluid_start_[a];
    std::uint32_t used = 0;
    for_each_pair(a, [&](Index w) { row[used++] = w; });
    std::sort(row, row + used);
  }
  // The transpose, filled in ascending fluid order.
  for (const Index w : fluid_pairs_) ++boundary_start_[w + 1];
  for (std::size_t w = 0; w < nw; ++w) boundary_start_[w + 1] += boundary_start_[w];
  boundary_pairs_.resize(fluid_pairs_.size());
  std::vector<std::uint32_t> fill(boundary_start_.begin(), boundary_start_.end() - 1);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::uint32_t k = fluid_start_[a]; k < fluid_start_[a + 1]; ++k)
      boundary_pairs_[fill[fluid_pairs_[k]]++] = static_cast<Index>(a);
  }
}

template <int Dim>
void BoundaryModel<Dim>::check_pairs(std::size_t fluid_count, std::size_t boundary_count) const {
  if (fluid_start_.size() != fluid_count + 1 || boundary_start_.size() != boundary_count + 1)
    throw std::logic_error("boundary: the fluid-boundary pairs are stale");
}

template <int Dim>
void BoundaryModel<Dim>::extrapolate(ParticleSet<Dim>& boundary, const ParticleSet<Dim>& fluid,
                                     const Vec<Dim>& body_force) const {
  if (empty_) return;
  check_pairs(fluid.size(), boundary.size());
  with_kernel([&](const auto& k, auto periodic) {
    extrapolate_with<decltype(periodic)::value>(k, boundary, fluid, body_force);
  });
}

template <int Dim>
template <bool P, class K>
void BoundaryModel<Dim>::extrapolate_with(const K& k, ParticleSet<Dim>& boundary,
                                          const ParticleSet<Dim>& fluid,
                                          const Vec<Dim>& body_force) const {
  const double support2 = model_.support() * model_.support();
  const std::size_t n = boundary.size();
  const bool pressure_coupled = this->pressure_coupled();
  const bool viscous = this->viscous();
#pragma omp parallel for schedule(static)
  for (std::size_t w = 0; w < n; ++w) {
    const Vec<Dim> xw = boundary.position[w];
    double weight = 0.0, pressure = 0.0;
    Vec<Dim> velocity = Vec<Dim>::Zero();
    for (std::uint32_t j = boundary_start_[w]; j < boundary_start_[w + 1]; ++j) {
      const Index f = boundary_pairs_[j];
      const Vec<Dim> r_wf = pair_vector<P>(box_, xw, fluid.position[f]);
      const double r2 = r_wf.squaredNorm();
      if (r2 >= support2) continue;
      const double wf = k.value(std::sqrt(r2));
      weight += wf;
      pressure += (fluid.pressure[f] + fluid.density[f] * body_force.dot(r_wf)) * wf;
      if (viscous) velocity += wf * fluid.velocity[f];
    }
    if (pressure_coupled) {
      // No tension at a wall: fuel does not stick to the skins.
      const double p = weight > 0.0 ? std::max(0.0, pressure / weight) : 0.0;
      boundary.pressure[w] = p;
      boundary.density[w] = eos_.density(p);
    }
    // No-slip: the wall (at rest) is midway between the fluid and its image.
    if (viscous)
      boundary.velocity[w] = weight > 0.0 ? Vec<Dim>(-velocity / weight) : Vec<Dim>::Zero();
  }
}

template <int Dim>
void BoundaryModel<Dim>::add_density_rate(ParticleSet<Dim>& fluid,
                                          const ParticleSet<Dim>& boundary) const {
  if (empty_ || !pressure_coupled()) return;
  check_pairs(fluid.size(), boundary.size());
  with_kernel([&](const auto& k, auto periodic) {
    add_density_rate_with<decltype(periodic)::value>(k, fluid, boundary);
  });
}

template <int Dim>
template <bool P, class K>
void BoundaryModel<Dim>::add_density_rate_with(const K& k, ParticleSet<Dim>& fluid,
                                               const ParticleSet<Dim>& boundary) const {
  const double support2 = model_.support() * model_.support();
  const std::size_t n = fluid.size();
  const ContinuityTerm continuity;
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const Vec<Dim> xa = fluid.position[a];
    const Vec<Dim> va = fluid.velocity[a];
    const std::uint32_t begin = fluid_start_[a], end = fluid_start_[a + 1];
    if (begin == end) continue;
    double rate = 0.0;
    for (std::uint32_t j = begin; j < end; ++j) {
      const Index w = fluid_pairs_[j];
      const Vec<Dim> r_aw = pair_vector<P>(box_, xa, boundary.position[w]);
      PairScalars<double> p{};
      p.r2 = r_aw.squaredNorm();
      if (p.r2 >= support2) continue;
      p.factor = k.factor(std::sqrt(p.r2));
      p.v_dot_r = va.dot(r_aw);  // wall at rest
      p.m_b = boundary.mass[w];
      rate += continuity.density_rate(p);
    }
    fluid.density_rate[a] += rate;
  }
}

template <int Dim>
void BoundaryModel<Dim>::add_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& boundary,
                                          const std::vector<double>& viscous_scale) const {
  if (empty_) return;
  if (!pressure_coupled() && !viscous()) return;
  check_pairs(fluid.size(), boundary.size());
  if (!viscous_scale.empty() && viscous_scale.size() != fluid.size())
    throw std::logic_error("boundary acceleration: viscous scales are stale");
  const double* scale = viscous_scale.empty() ? nullptr : viscous_scale.data();
  with_kernel([&](const auto& k, auto periodic) {
    add_acceleration_with<decltype(periodic)::value>(k, fluid, boundary, scale);
  });
}

template <int Dim>
void BoundaryModel<Dim>::add_viscous_moments(const ParticleSet<Dim>& fluid,
                                             const ParticleSet<Dim>& boundary,
                                             ViscousMoments<Dim>& moments) const {
  if (empty_ || !viscous()) return;
  check_pairs(fluid.size(), boundary.size());
  if (moments.laplacian.size() != fluid.size() || moments.matrix.size() != fluid.size())
    throw std::logic_error("boundary viscous moments: the fluid's are not summed");
  with_kernel([&](const auto& k, auto periodic) {
    add_viscous_moments_with<decltype(periodic)::value>(k, fluid, boundary, moments);
  });
}

template <int Dim>
template <bool P, class K>
void BoundaryModel<Dim>::add_viscous_moments_with(const K& k, const ParticleSet<Dim>& fluid,
                                                  const ParticleSet<Dim>& boundary,
                                                  ViscousMoments<Dim>& moments) const {
  const double support2 = model_.support() * model_.support();
  const ViscousCorrection viscous{0.01 * model_.h * model_.h};
  const bool pressure_coupled = this->pressure_coupled();
  const std::size_t n = fluid.size();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const Vec<Dim> xa = fluid.position[a];
    for (std::uint32_t j = fluid_start_[a]; j < fluid_start_[a + 1]; ++j) {
      const Index w = fluid_pairs_[j];
      const Vec<Dim> r_aw = pair_vector<P>(box_, xa, boundary.position[w]);
      const double r2 = r_aw.squaredNorm();
      if (r2 >= support2) continue;
      const double factor = k.factor(std::sqrt(r2));
      // The volume the viscous term gives w (viscous-only layers carry rho0).
      const double volume =
          boundary.mass[w] / (pressure_coupled ? boundary.density[w] : model_.rho0);
      moments.matrix[a] -= (volume * factor) * (r_aw * r_aw.transpose());
      moments.laplacian[a] += viscous.moment(factor, r2, volume);
    }
  }
}

template <int Dim>
template <bool P, class K>
void BoundaryModel<Dim>::add_acceleration_with(const K& k, ParticleSet<Dim>& fluid,
                                               ParticleSet<Dim>& boundary,
                                               const double* viscous_scale) const {
  const bool pressure_coupled = this->pressure_coupled();
  const bool viscous = this->viscous();
  const double support2 = model_.support() * model_.support();
  const PressureTerm pressure;
  const RiemannDissipation riemann{model_.c0, model_.riemann_limiter};
  const bool wall_riemann = pressure_coupled && model_.wall_riemann;
  const LaminarViscosity laminar{2.0 * model_.mu};
  const ViscousDenominator denominator{0.01 * model_.h * model_.h};
  // Viscous-only layers (Lennard-Jones walls) carry the reference density.
  auto boundary_density = [&](std::size_t w) {
    return pressure_coupled ? boundary.density[w] : model_.rho0;
  };
  // The pair (fluid a, boundary w) through the fluid terms of forces.hpp: the pressure
  // coefficient of m_w grad W and the laminar (no-slip) one of m_w (v_a - v_w).
  struct Coefficients {
    double gradient, velocity;
  };
  auto coefficients = [&](std::size_t a, std::size_t w, const Vec<Dim>& r_aw, double r2,
                          double factor) {
    // With the viscous correction, the fluid particle's own scale (the boundary has none).
    PairScalars<double> p{};
    p.r2 = r2;
    p.factor = factor;
    p.rho_a = fluid.density[a];
    p.rho_b = boundary_density(w);
    p.inverse_rho_a = 1.0 / p.rho_a;
    p.inverse_rho_b = 1.0 / p.rho_b;
    Coefficients c{0.0, 0.0};
    if (pressure_coupled) {
      p.pressure_a = fluid.pressure[a] * p.inverse_rho_a * p.inverse_rho_a;
      p.pressure_b = boundary.pressure[w] * p.inverse_rho_b * p.inverse_rho_b;
      c.gradient = pressure.gradient(p);
      if (wall_riemann) {
        // The mirrored state: v_a - v_w = 2 v_a along r_aw (walls at rest).
        p.v_dot_r = 2.0 * fluid.velocity[a].dot(r_aw);
        p.inverse_r = inverse_distance(std::sqrt(r2));
        c.gradient += riemann.gradient(p, p.rho_a + p.rho_b);
      }
    }
    if (viscous) {
      const double rho_sum = p.rho_a + p.rho_b;
      c.velocity = laminar.velocity(p, denominator.inverse(p, rho_sum), rho_sum);
      if (viscous_scale) c.velocity *= viscous_scale[a];
    }
    return c;
  };
  const std::size_t n = fluid.size();
  const std::size_t nw = boundary.size();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t begin = fluid_start_[a], end = fluid_start_[a + 1];
    if (begin == end) continue;
    const Vec<Dim> xa = fluid.position[a];
    Vec<Dim> acceleration = Vec<Dim>::Zero();
    for (std::uint32_t j = begin; j < end; ++j) {
      const Index w = fluid_pairs_[j];
      const Vec<Dim> r_aw = pair_vector<P>(box_, xa, boundary.position[w]);
      const double r2 = r_aw.squaredNorm();
      if (r2 >= support2) continue;
      const double factor = k.factor(std::sqrt(r2));
      const Coefficients c = coefficients(a, w, r_aw, r2, factor);
      acceleration += (boundary.mass[w] * c.gradient * factor) * r_aw;
      if (viscous)
        acceleration +=
            (boundary.mass[w] * c.velocity) * (fluid.velocity[a] - boundary.velocity[w]);
    }
    fluid.acceleration[a] += acceleration;
  }
  // The same pairs from the boundary side (gather, no atomics): the reaction force.
#pragma omp parallel for schedule(static)
  for (std::size_t w = 0; w < nw; ++w) {
    const Vec<Dim> xw = boundary.position[w];
    Vec<Dim> force = Vec<Dim>::Zero();
    for (std::uint32_t j = boundary_start_[w]; j < boundary_start_[w + 1]; ++j) {
      const Index a = boundary_pairs_[j];
      const Vec<Dim> r_aw = pair_vector<P>(box_, fluid.position[a], xw);
      const double r2 = r_aw.squaredNorm();
      if (r2 >= support2) continue;
      const double factor = k.factor(std::sqrt(r2));
      const Coefficients c = coefficients(a, w, r_aw, r2, factor);
      // Minus the pair's contribution to a's momentum, times m_a.
      const double pair_mass = fluid.mass[a] * boundary.mass[w];
      force -= (pair_mass * c.gradient * factor) * r_aw;
      if (viscous) force -= (pair_mass * c.velocity) * (fluid.velocity[a] - boundary.velocity[w]);
    }
    boundary.wall_force[w] = force;
  }
}

template class BoundaryModel<2>;
template class BoundaryModel<3>;

}  // namespace sloshsph
