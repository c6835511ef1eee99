#pragma once
// The second wall model: dummy boundary particles (Adami, Hu & Adams 2012) in layers outside
// the tank outline. Each step their pressure is extrapolated from the fluid (a Shepard sum
// plus the hydrostatic part of the body force), and they enter the fluid's continuity and
// pressure sums like fluid neighbours. Free-slip by default: they take no part in the viscous
// terms. With model.no_slip they take the velocity -v~ (the wall at rest minus the Shepard
// average of the fluid velocity) and enter the laminar viscous term; with Lennard-Jones walls
// and no-slip they do only that (viscous layers behind the LJ lines: no pressure, no
// continuity). Their pressure field is smooth, so skin pressures come out less noisy than
// from the Lennard-Jones force.
//
// The fluid-boundary pairs come from Verlet candidates like the fluid's own: built with the
// neighbour list (boundary particles within the support plus half the skin of each fluid
// particle, and the same pairs seen from the boundary side), and tested against the support
// on the current positions in every loop. The boundary does not move, so they serve as long
// as the fluid candidates do, and no fluid cell list is needed between rebuilds. Both sides
// are kept in ascending index order: every sum is the same for any thread count and skin.
#include <cstdint>
#include <vector>

#include "sloshsph/cell_list.hpp"
#include "sloshsph/eos.hpp"
#include "sloshsph/forces.hpp"
#include "sloshsph/model.hpp"
#include "sloshsph/particles.hpp"
#include "sloshsph/periodic.hpp"

namespace sloshsph {

template <int Dim>
class BoundaryModel {
 public:
  BoundaryModel(const ModelParameters& model, const TaitEos& eos, const PeriodicBox<Dim>& box = {})
      : model_(model), eos_(eos), box_(box) {}

  // The boundary never moves: its grid is built once, with cells of at least `reach` (the
  // radius build_pairs is then called with).
  void index(const ParticleSet<Dim>& boundary, double reach);
  bool empty() const { return empty_; }
  // The pair candidates: for each fluid particle at `fluid_positions`, the boundary particles
  // within `reach` (ascending), and for each boundary particle the fluid ones (ascending).
  // Pairs within the support are complete while no fluid particle has moved reach - support.
  void build_pairs(const std::vector<Vec<Dim>>& fluid_positions, const ParticleSet<Dim>& boundary,
                   double reach);
  // Candidate pairs of the last build (each counted once).
  std::size_t candidate_pair_count() const { return fluid_pairs_.size(); }

  // Boundary pressure and density (and, no-slip, velocity) from the fluid around each
  // boundary particle.
  void extrapolate(ParticleSet<Dim>& boundary, const ParticleSet<Dim>& fluid,
                   const Vec<Dim>& body_force) const;
  // Adds the boundary's share of each fluid particle's continuity sum.
  void add_density_rate(ParticleSet<Dim>& fluid, const ParticleSet<Dim>& boundary) const;
  // Adds the boundary's pressure (and, no-slip, viscous) force to each fluid particle, and
  // stores the reaction on every boundary particle in boundary.wall_force. viscous_scale: the
  // fluid particles' ViscousCorrection scales (empty: Morris's operator), each applied to its
  // particle's boundary pairs.
  void add_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& boundary,
                        const std::vector<double>& viscous_scale = {}) const;
  // No-slip: adds the boundary particles' shares to each fluid particle's viscous moments (they
  // complete the support next to the wall, as they do in the viscous sum).
  void add_viscous_moments(const ParticleSet<Dim>& fluid, const ParticleSet<Dim>& boundary,
                           ViscousMoments<Dim>& moments) const;

 private:
  // Adami pressure coupling (walls.model = adami); otherwise the layers are viscous only.
  bool pressure_coupled() const { return model_.wall_model == WallModel::adami; }
  bool viscous() const { return model_.no_slip && model_.mu > 0.0; }
  // The loops, per kernel K and periodicity P (boundary.cpp).
  template <bool P>
  void build_pairs_with(const std::vector<Vec<Dim>>& fluid_positions,
                        const ParticleSet<Dim>& boundary, double reach);
  template <bool P, class K>
  void extrapolate_with(const K& k, ParticleSet<Dim>& boundary, const ParticleSet<Dim>& fluid,
                        const Vec<Dim>& body_force) const;
  template <bool P, class K>
  void add_density_rate_with(const K& k, ParticleSet<Dim>& fluid,
                             const ParticleSet<Dim>& boundary) const;
  template <bool P, class K>
  void add_acceleration_with(const K& k, ParticleSet<Dim>& fluid, ParticleSet<Dim>& boundary,
                             const double* viscous_scale) const;
  template <bool P, class K>
  void add_viscous_moments_with(const K& k, const ParticleSet<Dim>& fluid,
                                const ParticleSet<Dim>& boundary,
                                ViscousMoments<Dim>& moments) const;
  // Calls f(kernel, periodic flag) with the model's kernel and std::bool_constant periodicity.
  template <class F>
  void with_kernel(F&& f) const;
  // Throws std::logic_error unless the pairs were built for these particle counts.
  void check_pairs(std::size_t fluid_count, std::size_t boundary_count) const;

  ModelParameters model_;
  TaitEos eos_;
  PeriodicBox<Dim> box_;
  CellList<Dim> cells_;
  bool empty_ = true;
  // Compressed rows: fluid a's boundary candidates are fluid_pairs_[fluid_start_[a], ..
  // fluid_start_[a + 1]); boundary w's fluid candidates likewise in boundary_pairs_.
  std::vector<std::uint32_t> fluid_start_;
  std::vector<Index> fluid_pairs_;
  std::vector<std::uint32_t> boundary_start_;
  std::vector<Index> boundary_pairs_;
};

extern template class BoundaryModel<2>;
extern template class BoundaryModel<3>;

}  // namespace sloshsph
