#pragma once
// The compute that evaluates every particle's rates (acceleration, density rate) and the force
// each wall particle receives. Loops gather over neighbours (no atomics, no scatter), each
// particle's sum in the cell list's fixed order, so results do not depend on the thread count.
#include "sloshsph/cell_list.hpp"
#include "sloshsph/model.hpp"
#include "sloshsph/particles.hpp"

#include <cstdint>

namespace sloshsph {

template <int Dim>
class RateEvaluator {
 public:
  explicit RateEvaluator(const ModelParameters& model) : model_(model) {}

  // Fills fluid.density_rate (continuity and, if enabled, density diffusion). Kept apart
  // from the accelerations so that the integrator can drift density with the mid-step
  // velocity, which keeps the density-velocity coupling symplectic (stable).
  void evaluate_density_rate(ParticleSet<Dim>& fluid, const CellList<Dim>& fluid_cells,
                             const Vec<Dim>& body_force);
  // Fills fluid.acceleration and walls.wall_force. The cell lists must be built on the
  // current positions with cell size >= model.support().
  void evaluate_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& walls,
                             const CellList<Dim>& fluid_cells, const CellList<Dim>& wall_cells,
                             const Vec<Dim>& body_force);

  // Fluid-fluid pairs within the support in the last evaluation (each pair counted from both sides).
  std::uint64_t last_pair_count() const { return pair_count_; }
  const ModelParameters& model() const { return model_; }

 private:
  template <class KernelT>
  void density_rate_with(const KernelT& kernel, ParticleSet<Dim>& fluid,
                         const CellList<Dim>& fluid_cells, const Vec<Dim>& body_force);
  template <class KernelT>
  void acceleration_with(const KernelT& kernel, ParticleSet<Dim>& fluid, ParticleSet<Dim>& walls,
                         const CellList<Dim>& fluid_cells, const CellList<Dim>& wall_cells,
                         const Vec<Dim>& body_force);

  ModelParameters model_;
  std::uint64_t pair_count_ = 0;
};

extern template class RateEvaluator<2>;
extern template class RateEvaluator<3>;

}  // namespace sloshsph
