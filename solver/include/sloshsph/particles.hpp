#pragma once
// Particle state as a structure of arrays. One array per quantity, all of the same length.
#include <cstddef>
#include <vector>

#include "sloshsph/types.hpp"
#include "sloshsph/view.hpp"

namespace sloshsph {

template <int Dim>
struct ParticleSet {
  using VecD = Vec<Dim>;

  // State that the integrator advances.
  std::vector<VecD> position;
  std::vector<VecD> velocity;
  std::vector<double> density;
  // Derived from density by the equation of state after each update.
  std::vector<double> pressure;
  std::vector<double> mass;
  std::vector<ParticleKind> kind;
  std::vector<std::int32_t> origin;   // compartment a fluid particle started in; -1 if none
  std::vector<std::int32_t> segment;  // wall segment a wall particle belongs to; -1 if none
  std::vector<std::int64_t> id;       // stable across reordering and restarts

  // Rates from the last force evaluation (also the integrator's carried state).
  std::vector<VecD> acceleration;
  std::vector<double> density_rate;
  // Force (per unit depth in 2-D) each wall particle received from the fluid in the last
  // evaluation; wall pressures are computed from it.
  std::vector<VecD> wall_force;
  // Wall-normal unit vector pointing into the fluid (wall particles only).
  std::vector<VecD> normal;

  std::size_t size() const { return position.size(); }

  void resize(std::size_t n) {
    position.resize(n, VecD::Zero());
    velocity.resize(n, VecD::Zero());
    density.resize(n, 0.0);
    pressure.resize(n, 0.0);
    mass.resize(n, 0.0);
    kind.resize(n, ParticleKind::fluid);
    origin.resize(n, -1);
    segment.resize(n, -1);
    id.resize(n, -1);
    acceleration.resize(n, VecD::Zero());
    density_rate.resize(n, 0.0);
    wall_force.resize(n, VecD::Zero());
    normal.resize(n, VecD::Zero());
  }

  // Reorder every array so that new index i holds old particle order[i].
  void permute(const std::vector<Index>& order, ParticleSet& scratch) const;

  ParticleView view() const {
    ParticleView v;
    v.dim = Dim;
    v.count = size();
    v.position = size() ? position.data()->data() : nullptr;
    v.velocity = size() ? velocity.data()->data() : nullptr;
    v.density = density.data();
    v.pressure = pressure.data();
    v.mass = mass.data();
    v.origin = origin.data();
    v.id = id.data();
    return v;
  }
};

// Calls f(set.array, others.array...) for every per-particle array of the sets, in one fixed
// order: the one list of fields that copying, permuting and packing particles all go through.
template <class F, class Set, class... Others>
void for_each_array(F&& f, Set& set, Others&... others) {
  f(set.position, others.position...);
  f(set.velocity, others.velocity...);
  f(set.density, others.density...);
  f(set.pressure, others.pressure...);
  f(set.mass, others.mass...);
  f(set.kind, others.kind...);
  f(set.origin, others.origin...);
  f(set.segment, others.segment...);
  f(set.id, others.id...);
  f(set.acceleration, others.acceleration...);
  f(set.density_rate, others.density_rate...);
  f(set.wall_force, others.wall_force...);
  f(set.normal, others.normal...);
}

template <int Dim>
void ParticleSet<Dim>::permute(const std::vector<Index>& order, ParticleSet& out) const {
  const std::size_t n = order.size();
  // A gather: every output slot is written once, so the copy parallelises without races.
  for_each_array(
      [&](auto& to, const auto& from) {
        to.resize(n);
#pragma omp parallel for schedule(static)
        for (std::size_t i = 0; i < n; ++i) to[i] = from[order[i]];
      },
      out, *this);
}

}  // namespace sloshsph
