#pragma once
#include <cstdint>

#include "sloshsph/particles.hpp"

namespace sloshsph {

// Everything that defines where a run is. The integrator advances it; observers only read it.
template <int Dim>
struct SimulationState {
  ParticleSet<Dim> fluid;
  ParticleSet<Dim> walls;  // Lennard-Jones wall particles
  ParticleSet<Dim>
      boundary;       // dummy boundary particles (Adami wall model); static, rebuilt from the case
  double time = 0.0;  // time on the current phase's clock
  std::uint64_t step = 0;        // steps taken in the whole run
  double dt = 0.0;               // the last step's dt
  double max_compression = 0.0;  // largest |rho/rho0 - 1| seen so far
  double min_dt = 0.0;           // smallest dt taken so far (0: none yet)
  double max_speed = 0.0;        // largest fluid speed seen so far (check against c0 / 10)
  // The last step's largest |rho/rho0 - 1| and fluid speed (the guard's; not checkpointed:
  // every step sets them before anything reads them).
  double step_compression = 0.0;
  double step_speed = 0.0;
  // The c0 of the equation of state the fluid densities belong to (phases may change it).
  double sound_speed = 0.0;
};

}  // namespace sloshsph
