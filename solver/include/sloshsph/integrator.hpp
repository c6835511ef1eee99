#pragma once
// Kick-drift-kick (velocity Verlet) time integration with one rate evaluation per step and an
// adaptive time step. The integrator is the only code that advances time.
#include <limits>

#include "sloshsph/body_force.hpp"
#include "sloshsph/boundary.hpp"
#include "sloshsph/cell_list.hpp"
#include "sloshsph/decomposition.hpp"
#include "sloshsph/eos.hpp"
#include "sloshsph/guard.hpp"
#include "sloshsph/periodic.hpp"
#include "sloshsph/rates.hpp"
#include "sloshsph/state.hpp"

namespace sloshsph {

struct TimeStepControl {
  double cfl = 0.2;               // dt <= cfl h / (c0 + max |v|)
  double force_factor = 0.25;     // dt <= force_factor sqrt(h / max |a|)
  double viscous_factor = 0.125;  // dt <= viscous_factor h^2 / nu
  double max_dt = std::numeric_limits<double>::infinity();
  int reorder_every = 20;  // steps between re-sorting the fluid arrays by cell (0: never)
  // Verlet skin of the neighbour candidates over h: candidates are found within 2h + skin and
  // reused until a particle has moved half the skin (0: found anew every step). Results do
  // not depend on it; only the cost does.
  double neighbour_skin_over_h = 0.2;
  // Adapt the skin to how long the candidates last (Integrator::adapt_skin): from
  // neighbour_skin_over_h up to max_skin_over_h while they last under
  // short_lived_candidates steps, back down once they outlast long_lived_candidates.
  bool adaptive_skin = true;
};

template <int Dim>
class Integrator {
 public:
  // Half-support fluid cells: fewer neighbour candidates per particle than support-sized ones.
  static constexpr int fluid_cells_per_support = 2;

  // box: periodic axes (none by default); positions are wrapped into it after every drift.
  Integrator(const ModelParameters& model, const TimeStepControl& control,
             const BlowUpGuard<Dim>& guard, const PeriodicBox<Dim>& box = {});

  // Builds the neighbour grids, sets pressures and evaluates the rates at the current state.
  // Call it again after changing the state other than through step() (the neighbour list the
  // next step starts from belongs to the positions step() left).
  void initialise(SimulationState<Dim>& state, const BodyForce<Dim>& body_force);
  // The largest stable dt for the state's current rates.
  double stable_dt(const SimulationState<Dim>& state) const;
  // Advances the state by dt (time, step, particles), then runs the blow-up guard.
  void step(SimulationState<Dim>& state, const BodyForce<Dim>& body_force, double dt);

  // Runs the fluid decomposed over ranks (issue 18): the state's fluid is then this rank's
  // owned particles and halo copies, and every call above is collective. Set it before
  // initialise(), on a state whose fluid the decomposition has adopted. Shifting (whose
  // centre-of-gravity sum runs over all particles) and periodic axes are refused with
  // std::invalid_argument naming the case key.
  void set_decomposition(SlabDecomposition<Dim>* decomposition);

  // Velocity damping with time constant tau (0: none), an aid for settling phases only: it
  // removes the kinetic energy of start-up transients, and is not physics.
  void set_damping_time(double tau) { damping_time_ = tau; }

  const RateEvaluator<Dim>& rates() const { return rates_; }
  const TaitEos& eos() const { return eos_; }
  // Built on the positions of the last rebuild_neighbours.
  const CellList<Dim>& fluid_cells() const { return fluid_cells_; }

  // The stages of step(), public so that benchmarks can time them one by one.
  void half_kick(ParticleSet<Dim>& fluid, double half_dt) const;
  // x += dt v, rho += dt drho/dt, then P = P(rho).
  void drift(ParticleSet<Dim>& fluid, double dt) const;
  void update_pressure(ParticleSet<Dim>& fluid) const;
  // Positions on the periodic axes back into the box (drift calls it when there are any).
  void wrap_positions(ParticleSet<Dim>& fluid) const;
  const PeriodicBox<Dim>& periodic_box() const { return box_; }
  // Cell lists, the periodic reorder of the fluid by cell, the neighbour candidates and the
  // fluid neighbour list, all built anew.
  void rebuild_neighbours(SimulationState<Dim>& state);
  // What a step does after the drift: rebuild_neighbours on reorder steps and when a particle
  // has moved half the skin since the candidates were found; otherwise only the list is
  // refreshed from the candidates. The resulting list is the same either way.
  void update_neighbours(SimulationState<Dim>& state);
  // Renormalised viscosity: the scales from the moments of the fluid pairs and of the no-slip
  // boundary, before every acceleration.
  void update_viscous_correction(SimulationState<Dim>& state);
  double neighbour_skin() const { return skin_over_h_ * model_.h; }
  double neighbour_skin_over_h() const { return skin_over_h_; }
  // The adaptive skin's bounds and its targets for the candidates' lifetime, in steps. A
  // rebuild (cell list, candidate search, boundary pairs) costs about seven list refreshes
  // (bench/README.md); candidates that last 3 steps, as in the wing tanks' c0 = 40 m/s tails
  // (3 to 4 m/s flows at dt = 1.2e-4 s), spend a third of the step searching: there, from
  // the 80 % tank at t = 2 s of the gust, 2 threads, skins of 0.3 to 1 h (candidates lasting
  // 4.4 to 10 steps) all ran 5.9e6 to 6.0e6 particle-steps/s against 4.9e6 to 5.5e6 at
  // 0.2 h (3.2 steps). Growing by half while they last under 6 steps lands in that flat
  // optimum; a skin held past 20 steps finds more candidates than it needs.
  static constexpr double max_skin_over_h = 1.0;
  static constexpr std::uint64_t short_lived_candidates = 6;
  static constexpr std::uint64_t long_lived_candidates = 20;
  static constexpr double skin_growth = 1.5;
  // Radius of the fluid-boundary pair candidates: the support plus half the skin.
  double boundary_reach() const { return model_.support() + 0.5 * neighbour_skin(); }

 private:
  bool reorder_step(const SimulationState<Dim>& state) const;
  double halo_reach(const SimulationState<Dim>& state) const;
  // The guard on this rank's rows, then (decomposed) its figures reduced over the ranks and a
  // stop on one rank a stop on all.
  void check_guard(SimulationState<Dim>& state, bool positions_only) const;
  // At a rebuild: the skin for the new candidates, from how many steps the old ones lasted
  // and whether they ran out (a particle moved half the skin) or were ended by a reorder.
  // Only the cost depends on it (the list is exact), so any skin gives the same run.
  void adapt_skin(std::uint64_t candidates_lasted, bool ran_out);

  ModelParameters model_;
  PeriodicBox<Dim> box_;
  TimeStepControl control_;
  BlowUpGuard<Dim> guard_;
  TaitEos eos_;
  RateEvaluator<Dim> rates_;
  CellList<Dim> fluid_cells_;
  CellList<Dim> wall_cells_;
  ParticleSet<Dim> scratch_;
  bool walls_indexed_ = false;
  // The step and particle count the neighbour list was built for (a guard against a stale one).
  std::uint64_t neighbours_step_ = 0;
  std::size_t neighbours_particles_ = 0;
  bool neighbours_built_ = false;
  double skin_over_h_;                 // of the current candidates
  std::uint64_t candidates_step_ = 0;  // step at which they were found
  double damping_time_ = 0.0;
  BoundaryModel<Dim> boundary_;  // Adami dummy particles; inert when the case has none
  SlabDecomposition<Dim>* decomposition_ = nullptr;  // none: the whole fluid is here
};

extern template class Integrator<2>;
extern template class Integrator<3>;

}  // namespace sloshsph
