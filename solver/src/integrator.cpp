#include "sloshsph/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace sloshsph {

template <int Dim>
Integrator<Dim>::Integrator(const ModelParameters& model, const TimeStepControl& control,
                            const BlowUpGuard<Dim>& guard, const PeriodicBox<Dim>& box)
    : model_(model),
      box_(box),
      control_(control),
      guard_(guard),
      eos_{model.rho0, model.c0},
      rates_(model, box),
      skin_over_h_(control.neighbour_skin_over_h),
      boundary_(model, TaitEos{model.rho0, model.c0}, box) {
  fluid_cells_.set_periodic(box);
  wall_cells_.set_periodic(box);
}

template <int Dim>
void Integrator<Dim>::update_pressure(ParticleSet<Dim>& fluid) const {
  const std::size_t n = fluid.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) fluid.pressure[i] = eos_.pressure(fluid.density[i]);
}

template <int Dim>
void Integrator<Dim>::rebuild_neighbours(SimulationState<Dim>& state) {
  if (!walls_indexed_) {
    // Walls never move. Cells as small as the wall force's range plus half the skin keep the
    // wall candidates of each fluid particle few, and let them serve as long as the fluid
    // neighbour candidates do.
    wall_cells_.build(state.walls.position,
                      rates_.wall_interaction_radius() + 0.5 * neighbour_skin());
    boundary_.index(state.boundary, boundary_reach());
    walls_indexed_ = true;
  }
  if (decomposition_) {
    // Ownership, migration, on reorder steps the same renumbering as below, and the halo of
    // every particle within the candidates' radius.
    decomposition_->redistribute(state.fluid, reorder_step(state), model_.support(),
                                 fluid_cells_per_support, halo_reach(state));
  } else if (reorder_step(state)) {
    // Particles that are close in space become close in memory: the pair loop then streams.
    // Cells of the support alone, so that the order (and with it every sum) is the same for
    // any skin.
    fluid_cells_.build(state.fluid.position, model_.support(), fluid_cells_per_support);
    state.fluid.permute(fluid_cells_.sorted(), scratch_);
    std::swap(state.fluid, scratch_);
  }
  fluid_cells_.build(state.fluid.position, model_.support() + neighbour_skin(),
                     fluid_cells_per_support);
  rates_.build_neighbours(state.fluid, fluid_cells_, neighbour_skin());
  // The boundary does not move: its pairs within the support stay among these candidates
  // while no fluid particle has moved half the skin, the fluid candidates' own condition.
  boundary_.build_pairs(state.fluid.position, state.boundary, boundary_reach());
  neighbours_step_ = state.step;
  neighbours_particles_ = state.fluid.size();
  neighbours_built_ = true;
  candidates_step_ = state.step;
}

template <int Dim>
void Integrator<Dim>::set_decomposition(SlabDecomposition<Dim>* decomposition) {
  const auto refuse = [](const char* key) {
    throw std::invalid_argument(std::string("a decomposed run does not yet support ") + key);
  };
  if (decomposition) {
    // Shifting keeps the centre of gravity by a sum over all particles, which ranks would add
    // in another order.
    if (model_.shifting) refuse("/physics/shifting");
    if (box_.any()) refuse("periodic axes");
  }
  decomposition_ = decomposition;
  // A halo copy's density rate and fluid-pair acceleration are its owner's (halo updates).
  rates_.set_owned_rows(decomposition ? &decomposition->owned() : nullptr);
  neighbours_built_ = false;
}

// The halo holds every particle that an owned particle's sums read, as the owner has it. The
// fluid pairs reach the candidates' radius (a particle moves under half the skin before the
// candidates are found anew). Each per-particle pass between them reaches one support farther:
// Adami dummies take their pressure (and no-slip velocity) from the fluid around each, and the
// kernel correction, Antuono's renormalised gradient and the viscous scale of a neighbour come
// from that neighbour's own pairs. Halo rows that far out compute those themselves, exactly as
// their owners do, so no further exchange is needed.
template <int Dim>
double Integrator<Dim>::halo_reach(const SimulationState<Dim>& state) const {
  const bool antuono = model_.density_diffusion && model_.diffusion_form == DiffusionForm::antuono;
  const bool per_particle_pass = model_.kernel_correction || model_.viscous_correction || antuono;
  const int passes = (state.boundary.size() > 0 ? 1 : 0) + (per_particle_pass ? 1 : 0);
  return model_.support() + neighbour_skin() + passes * model_.support();
}

template <int Dim>
void Integrator<Dim>::check_guard(SimulationState<Dim>& state, bool positions_only) const {
  if (!decomposition_) {
    positions_only ? guard_.check_positions(state) : guard_.check(state);
    return;
  }
  std::string stop, quantity;
  try {
    positions_only ? guard_.check_positions(state) : guard_.check(state);
  } catch (const BlowUp& e) {
    stop = e.what();
    quantity = e.quantity();
  }
  const SlabDecomposition<Dim>& comm = *decomposition_;
  if (!positions_only) {
    // Halo rows mirror other ranks' particles, so the maxima over the ranks are the run's.
    state.step_compression = comm.max(state.step_compression);
    state.step_speed = comm.max(state.step_speed);
    state.max_compression = comm.max(state.max_compression);
    state.max_speed = comm.max(state.max_speed);
  }
  if (!comm.any(!stop.empty())) return;
  // Every rank stops with the same message: the lowest rank's that saw an offender.
  std::vector<ByteBuffer> outgoing(static_cast<std::size_t>(comm.communicator().size()));
  const std::string mine = stop.empty() ? std::string() : quantity + '\n' + stop;
  for (ByteBuffer& to : outgoing) {
    to.resize(mine.size());
    std::memcpy(to.data(), mine.data(), mine.size());
  }
  for (const ByteBuffer& from : comm.exchange(std::move(outgoing))) {
    if (from.empty()) continue;
    const std::string text(reinterpret_cast<const char*>(from.data()), from.size());
    const std::size_t end_of_quantity = text.find('\n');
    throw BlowUp(text.substr(end_of_quantity + 1), text.substr(0, end_of_quantity));
  }
  throw std::logic_error("guard: a stop without a message");
}

template <int Dim>
void Integrator<Dim>::adapt_skin(std::uint64_t candidates_lasted, bool ran_out) {
  if (!control_.adaptive_skin || control_.neighbour_skin_over_h <= 0.0) return;
  double next = skin_over_h_;
  // Only candidates that ran out say the skin is short: a reorder ends them at any age.
  if (ran_out && candidates_lasted < short_lived_candidates) {
    next = std::min(max_skin_over_h, skin_over_h_ * skin_growth);
  } else if (candidates_lasted >= long_lived_candidates) {
    next = std::max(control_.neighbour_skin_over_h, skin_over_h_ / skin_growth);
  }
  if (next == skin_over_h_) return;
  skin_over_h_ = next;
  walls_indexed_ = false;  // the wall cells and the boundary's index reach half the skin
}

template <int Dim>
bool Integrator<Dim>::reorder_step(const SimulationState<Dim>& state) const {
  return control_.reorder_every > 0 &&
         state.step % static_cast<std::uint64_t>(control_.reorder_every) == 0;
}

// The viscous scales from the fluid pairs' moments (summed with the pair list) and the no-slip
// boundary's, once the boundary's densities (its volumes) are extrapolated for this state.
template <int Dim>
void Integrator<Dim>::update_viscous_correction(SimulationState<Dim>& state) {
  if (!model_.viscous_correction) return;
  boundary_.add_viscous_moments(state.fluid, state.boundary, rates_.viscous_moments());
  rates_.finish_viscous_correction();
}

template <int Dim>
void Integrator<Dim>::update_neighbours(SimulationState<Dim>& state) {
  const bool reorder = reorder_step(state);
  const auto need_rebuild = [&] {
    const bool here = rates_.neighbours_need_rebuild(state.fluid);
    return decomposition_ ? decomposition_->any(here) : here;
  };
  if (!walls_indexed_ || reorder || need_rebuild()) {
    if (walls_indexed_) adapt_skin(state.step - candidates_step_, !reorder);
    rebuild_neighbours(state);
    return;
  }
  rates_.refresh_neighbours(state.fluid);
  neighbours_step_ = state.step;
  neighbours_particles_ = state.fluid.size();
  neighbours_built_ = true;
}

template <int Dim>
void Integrator<Dim>::initialise(SimulationState<Dim>& state, const BodyForce<Dim>& body_force) {
  if (box_.any()) wrap_positions(state.fluid);
  update_pressure(state.fluid);
  check_guard(state, true);
  walls_indexed_ = false;  // the walls and boundary of this state
  rebuild_neighbours(state);
  const Vec<Dim> b = body_force.at(state.time);
  boundary_.extrapolate(state.boundary, state.fluid, b);
  update_viscous_correction(state);
  rates_.evaluate_acceleration(state.fluid, state.walls, wall_cells_, b);
  boundary_.add_acceleration(state.fluid, state.boundary, rates_.viscous_scales());
  if (decomposition_) decomposition_->update_halo_accelerations(state.fluid);
  rates_.evaluate_density_rate(state.fluid, b);
  boundary_.add_density_rate(state.fluid, state.boundary);
  check_guard(state, false);
}

template <int Dim>
double Integrator<Dim>::stable_dt(const SimulationState<Dim>& state) const {
  const auto& f = state.fluid;
  double max_speed2 = 0.0, max_acceleration2 = 0.0;
  const std::size_t n = f.size();
#pragma omp parallel for schedule(static) reduction(max : max_speed2, max_acceleration2)
  for (std::size_t i = 0; i < n; ++i) {
    max_speed2 = std::max(max_speed2, f.velocity[i].squaredNorm());
    max_acceleration2 = std::max(max_acceleration2, f.acceleration[i].squaredNorm());
  }
  if (decomposition_) {
    max_speed2 = decomposition_->max(max_speed2);
    max_acceleration2 = decomposition_->max(max_acceleration2);
  }
  const double h = model_.h;
  double dt = control_.cfl * h / (model_.c0 + std::sqrt(max_speed2));
  if (max_acceleration2 > 0.0) {
    dt = std::min(dt, control_.force_factor * std::sqrt(h / std::sqrt(max_acceleration2)));
  }
  if (model_.mu > 0.0) {
    dt = std::min(dt, control_.viscous_factor * h * h * model_.rho0 / model_.mu);
  }
  return std::min(dt, control_.max_dt);
}

template <int Dim>
void Integrator<Dim>::half_kick(ParticleSet<Dim>& fluid, double half_dt) const {
  const std::size_t n = fluid.size();
  // Exponential decay is stable for any dt/tau.
  const double decay = damping_time_ > 0.0 ? std::exp(-half_dt / damping_time_) : 1.0;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    fluid.velocity[i] = decay * (fluid.velocity[i] + half_dt * fluid.acceleration[i]);
  }
}

// Kick-drift-kick in which density drifts like position, with the mid-step velocity:
//   v+ = v + dt/2 a(x, rho);  drho = D(x, v+);  x' = x + dt v+;  rho' = rho + dt drho;
//   v' = v+ + dt/2 a(x', rho').
// Updating density and velocity from each other's newest values keeps the acoustic modes
// stable; taking both from the same half step instead amplifies them every step.
template <int Dim>
void Integrator<Dim>::drift(ParticleSet<Dim>& fluid, double dt) const {
  const std::size_t n = fluid.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    fluid.position[i] += dt * fluid.velocity[i];
    fluid.density[i] += dt * fluid.density_rate[i];
    fluid.pressure[i] = eos_.pressure(fluid.density[i]);
  }
  if (box_.any()) wrap_positions(fluid);
}

template <int Dim>
void Integrator<Dim>::wrap_positions(ParticleSet<Dim>& fluid) const {
  const std::size_t n = fluid.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) fluid.position[i] = box_.wrap(fluid.position[i]);
}

template <int Dim>
void Integrator<Dim>::step(SimulationState<Dim>& state, const BodyForce<Dim>& body_force,
                           double dt) {
  // The last step (or initialise) listed the neighbours at these positions; rebuild only if
  // the state has been changed since without initialise().
  if (!neighbours_built_ || neighbours_step_ != state.step ||
      neighbours_particles_ != state.fluid.size()) {
    rebuild_neighbours(state);
  }
  half_kick(state.fluid, 0.5 * dt);
  rates_.evaluate_density_rate(state.fluid, body_force.at(state.time + 0.5 * dt));
  boundary_.add_density_rate(state.fluid, state.boundary);
  drift(state.fluid, dt);
  // The halo's densities drifted with rates from incomplete supports: their owners' instead.
  if (decomposition_) decomposition_->update_halo_after_drift(state.fluid);
  state.time += dt;
  state.step += 1;
  check_guard(state, true);  // before any grid is sized by the positions
  update_neighbours(state);
  if (model_.shifting) {
    // delta+-SPH shifting on the drifted positions, then the pair list and corrections anew.
    rates_.shift_positions(state.fluid, dt);
    if (box_.any()) wrap_positions(state.fluid);
    update_pressure(state.fluid);
    check_guard(state, true);
    update_neighbours(state);
  }
  const Vec<Dim> b = body_force.at(state.time);
  boundary_.extrapolate(state.boundary, state.fluid, b);
  update_viscous_correction(state);
  rates_.evaluate_acceleration(state.fluid, state.walls, wall_cells_, b);
  boundary_.add_acceleration(state.fluid, state.boundary, rates_.viscous_scales());
  if (decomposition_) decomposition_->update_halo_accelerations(state.fluid);
  half_kick(state.fluid, 0.5 * dt);
  state.dt = dt;
  state.min_dt = state.min_dt > 0.0 ? std::min(state.min_dt, dt) : dt;
  check_guard(state, false);
}

template class Integrator<2>;
template class Integrator<3>;

}  // namespace sloshsph
