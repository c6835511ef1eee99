#include "sloshsph/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <variant>

#include "sloshsph/kernels.hpp"

namespace sloshsph {

template <int Dim>
void BoundaryModel<Dim>::index(const ParticleSet<Dim>& boundary) {
  empty_ = boundary.size() == 0;
  cells_.build(boundary.position, model_.support());
}

template <int Dim>
void BoundaryModel<Dim>::extrapolate(ParticleSet<Dim>& boundary, const ParticleSet<Dim>& fluid,
                                     const CellList<Dim>& fluid_cells,
                                     const Vec<Dim>& body_force) const {
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  const double support2 = model_.support() * model_.support();
  const std::size_t n = boundary.size();
  std::visit(
      [&](const auto& k) {
#pragma omp parallel for schedule(static)
        for (std::size_t w = 0; w < n; ++w) {
          const Vec<Dim> xw = boundary.position[w];
          double weight = 0.0, pressure = 0.0;
          fluid_cells.for_each_candidate(xw, [&](Index f) {
            const Vec<Dim> r_wf = xw - fluid.position[f];
            const double r2 = r_wf.squaredNorm();
            if (r2 >= support2) return;
            const double wf = k.value(std::sqrt(r2));
            weight += wf;
            pressure += (fluid.pressure[f] + fluid.density[f] * body_force.dot(r_wf)) * wf;
          });
          // No tension at a wall: fuel does not stick to the skins.
          const double p = weight > 0.0 ? std::max(0.0, pressure / weight) : 0.0;
          boundary.pressure[w] = p;
          boundary.density[w] = eos_.density(p);
        }
      },
      kernel);
}

template <int Dim>
void BoundaryModel<Dim>::add_density_rate(ParticleSet<Dim>& fluid,
                                          const ParticleSet<Dim>& boundary) const {
  if (empty_) return;
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  const double support2 = model_.support() * model_.support();
  const std::size_t n = fluid.size();
  std::visit(
      [&](const auto& k) {
#pragma omp parallel for schedule(static)
        for (std::size_t a = 0; a < n; ++a) {
          const Vec<Dim> xa = fluid.position[a];
          const Vec<Dim> va = fluid.velocity[a];
          double rate = 0.0;
          cells_.for_each_candidate(xa, [&](Index w) {
            const Vec<Dim> r_aw = xa - boundary.position[w];
            const double r2 = r_aw.squaredNorm();
            if (r2 >= support2) return;
            rate += boundary.mass[w] * va.dot(k.factor(std::sqrt(r2)) * r_aw);  // boundary at rest
          });
          fluid.density_rate[a] += rate;
        }
      },
      kernel);
}

template <int Dim>
void BoundaryModel<Dim>::add_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& boundary,
                                          const CellList<Dim>& fluid_cells) const {
  if (empty_) return;
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  const double support2 = model_.support() * model_.support();
  auto pressure_factor = [&](std::size_t a, std::size_t w) {
    return fluid.pressure[a] / (fluid.density[a] * fluid.density[a]) +
           boundary.pressure[w] / (boundary.density[w] * boundary.density[w]);
  };
  const std::size_t n = fluid.size();
  const std::size_t nw = boundary.size();
  std::visit(
      [&](const auto& k) {
#pragma omp parallel for schedule(static)
        for (std::size_t a = 0; a < n; ++a) {
          const Vec<Dim> xa = fluid.position[a];
          Vec<Dim> acceleration = Vec<Dim>::Zero();
          cells_.for_each_candidate(xa, [&](Index w) {
            const Vec<Dim> r_aw = xa - boundary.position[w];
            const double r2 = r_aw.squaredNorm();
            if (r2 >= support2) return;
            acceleration -=
                (boundary.mass[w] * pressure_factor(a, w) * k.factor(std::sqrt(r2))) * r_aw;
          });
          fluid.acceleration[a] += acceleration;
        }
    // The same pairs from the boundary side (gather, no atomics): the reaction force.
#pragma omp parallel for schedule(static)
        for (std::size_t w = 0; w < nw; ++w) {
          const Vec<Dim> xw = boundary.position[w];
          Vec<Dim> force = Vec<Dim>::Zero();
          fluid_cells.for_each_candidate(xw, [&](Index a) {
            const Vec<Dim> r_aw = fluid.position[a] - xw;
            const double r2 = r_aw.squaredNorm();
            if (r2 >= support2) return;
            force += (fluid.mass[a] * boundary.mass[w] * pressure_factor(a, w) *
                      k.factor(std::sqrt(r2))) *
                     r_aw;
          });
          boundary.wall_force[w] = force;
        }
      },
      kernel);
}

template class BoundaryModel<2>;
template class BoundaryModel<3>;

}  // namespace sloshsph
