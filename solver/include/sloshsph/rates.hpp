#pragma once
// The compute that evaluates every particle's rates (acceleration, density rate) and the force
// each wall particle receives. Loops gather over neighbours (no atomics, no scatter), each
// particle's sum in the cell list's fixed order, so results do not depend on the thread count.
//
// The fluid pairs are listed once per set of positions (refresh_neighbours, from Verlet
// candidates that build_neighbours finds within the support plus a skin) and kept with their
// kernel gradient factors; both evaluations read that list. The integrator refreshes it after
// the drift, so the acceleration of step n and the density rate of step n + 1, which see the
// same positions, share one list; the candidates serve many steps.
#include <cstdint>
#include <string>
#include <vector>

#include "sloshsph/cell_list.hpp"
#include "sloshsph/forces.hpp"
#include "sloshsph/model.hpp"
#include "sloshsph/neighbour_list.hpp"
#include "sloshsph/particles.hpp"
#include "sloshsph/periodic.hpp"

namespace sloshsph {

// The 2-D lane loops' kernel factors (dW/dr) / r of every listed pair, in each particle's
// padded groups of four (slots from a multiple of four). The acceleration writes them; the
// density rate that follows at the same positions and list (the next step's, in the
// integrator's kick-drift-kick) reads them instead of a square root, a division and the
// kernel's polynomial per pair: the same numbers, so the same results bit for bit.
class PairFactorCache {
 public:
  // The list has changed: its slots are to be laid out again, and no factor is current.
  void invalidate() { slots_current_ = current = false; }
  // Slots for each particle's listed pairs, padded to whole groups, unless laid out since the
  // last invalidate().
  void prepare(const NeighbourList<2>& list);
  double* of(std::size_t a) { return base_ + start_[a]; }
  const double* of(std::size_t a) const { return base_ + start_[a]; }
  // True once the factors of the current list's pairs have been written.
  bool current = false;

 private:
  bool slots_current_ = false;
  std::vector<double> storage_;
  std::vector<std::size_t> start_;
  double* base_ = nullptr;  // storage_ aligned to 32 bytes
};

template <int Dim>
class RateEvaluator {
 public:
  // box: periodic axes (none by default); periodic runs take the scalar pair loops with the
  // minimum image, all others the unchanged (SIMD) loops.
  explicit RateEvaluator(const ModelParameters& model, const PeriodicBox<Dim>& box = {})
      : model_(model), box_(box) {}

  // Finds the candidates within model.support() + skin on fluid's current positions, then lists
  // the pairs within the support (refresh_neighbours). fluid_cells must be built on those
  // positions with a radius >= model.support() + skin. Call again whenever the order of the
  // fluid particles changes, or when neighbours_need_rebuild says so.
  void build_neighbours(const ParticleSet<Dim>& fluid, const CellList<Dim>& fluid_cells,
                        double skin = 0.0);
  // Whether the candidates may miss a pair within the support on fluid's current positions
  // (a particle has moved half the skin of their build since, or none were built).
  bool neighbours_need_rebuild(const ParticleSet<Dim>& fluid) const {
    return neighbours_.needs_rebuild(fluid.position, skin_);
  }
  // Lists the pairs within the support on fluid's current positions from the candidates; the
  // list is the same as a fresh build's (same pairs, same order, same factors).
  void refresh_neighbours(const ParticleSet<Dim>& fluid);

  // Decomposed (issue 18): per row, 1 where this rank owns the particle, 0 for a halo copy,
  // whose density rate and fluid-pair acceleration its owner computes and the halo update
  // brings (the vector is the decomposition's, current at every evaluation; null: every row).
  // Halo rows still take their wall pairs (their reactions belong to this rank's walls) and
  // every per-particle pass (corrections, gradients) their neighbours read.
  void set_owned_rows(const std::vector<std::uint8_t>* owned) { owned_ = owned; }

  // Fills fluid.density_rate (continuity and, if enabled, density diffusion) from the listed
  // pairs. Kept apart from the accelerations so that the integrator can drift density with the
  // mid-step velocity, which keeps the density-velocity coupling symplectic (stable).
  void evaluate_density_rate(ParticleSet<Dim>& fluid, const Vec<Dim>& body_force);
  // Fills fluid.acceleration and walls.wall_force from the listed pairs. wall_cells must be
  // built on the wall positions with cell size >= wall_interaction_radius().
  void evaluate_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& walls,
                             const CellList<Dim>& wall_cells, const Vec<Dim>& body_force);

  // The range of the wall force: the smallest cell size the wall cell list may have. With
  // cells of wall_interaction_radius() + skin / 2 (skin of build_neighbours), the walls near each
  // fluid particle are found once per neighbour build instead of in every evaluation.
  double wall_interaction_radius() const { return model_.wall_r0; }
  // Fluid-fluid pairs within the support in the last neighbour list (each pair counted from both
  // sides); every evaluation visits exactly these.
  std::uint64_t last_pair_count() const { return neighbours_.pair_count(); }
  const NeighbourList<Dim>& neighbours() const { return neighbours_; }
  // Kernel correction (physics.kernel_correction) and Antuono diffusion read, per particle,
  // the blended correction matrix L_a and the renormalised density gradient, found with the
  // pair list on the same positions and densities (empty when neither is enabled).
  bool uses_corrections() const;
  const std::vector<Mat<Dim>>& corrections() const { return correction_; }
  const std::vector<Vec<Dim>>& density_gradients() const { return density_gradient_; }
  const std::vector<double>& support_weights() const { return support_weight_; }
  // Renormalised viscosity (physics.viscous_correction): each pair-list refresh sums the fluid
  // pairs' moments; a no-slip boundary adds its own (BoundaryModel::add_viscous_moments), then
  // finish_viscous_correction() turns them into the per-particle scales the accelerations read
  // (empty unless enabled).
  ViscousMoments<Dim>& viscous_moments() { return viscous_moments_; }
  void finish_viscous_correction();
  const std::vector<double>& viscous_scales() const { return viscous_scale_; }
  const ModelParameters& model() const { return model_; }

 private:
  // A wall particle's reaction from one fluid particle, kept in fluid order.
  struct WallContact {
    Index wall;
    Vec<Dim> force;
  };

  void update_corrections(const ParticleSet<Dim>& fluid);

 public:
  // Particle shifting (model.shifting): moves fluid positions by the delta+-SPH shift computed
  // from the current pair list and corrections, corrects each density to its new position
  // (rho += <grad rho> . dr), leaves masses alone and velocities too unless
  // model.shifting_corrects_velocity (then v += (grad v) . dr less its mass-weighted mean, so
  // the momentum is unchanged either way), and takes out the mass-weighted mean shift (the
  // centre of gravity does not move). The
  // pair list must be refreshed afterwards. Returns the largest shift.
  double shift_positions(ParticleSet<Dim>& fluid, double dt);

 private:
  ModelParameters model_;
  const std::vector<std::uint8_t>* owned_ = nullptr;  // set_owned_rows
  PeriodicBox<Dim> box_;
  NeighbourList<Dim> neighbours_;
  double skin_ = 0.0;  // of the last candidate build
  // 2-D: one 64-byte row per fluid particle (x, v, m, rho, P / rho^2, 1 / rho), so that the
  // lane loops read each neighbour with two loads. 3-D: P / rho^2 and 1 / rho arrays.
  std::vector<double> packed_;
  PairFactorCache pair_factors_;
  std::vector<double> moment_sums_;  // 2-D correction pass: six sums per particle
  std::vector<double> pressure_over_rho2_;
  std::vector<double> inverse_density_;
  std::vector<Mat<Dim>> correction_;
  std::vector<double> support_weight_;   // KernelCorrection::weight
  std::vector<double> smallest_moment_;  // smallest eigenvalue of M (free-surface detection)
  std::vector<Vec<Dim>> shift_;
  std::vector<Mat<Dim>> velocity_gradient_;  // shifting's velocity correction
  std::vector<Vec<Dim>> density_gradient_;
  ViscousMoments<Dim> viscous_moments_;
  std::vector<double> viscous_scale_;
  bool viscous_scales_current_ = false;  // finished since the moments were last summed
  std::vector<std::vector<WallContact>> wall_contacts_;  // per neighbour-list chunk
  // Walls within reach of each fluid particle, ascending, per chunk (each particle's end in its
  // chunk's list), and the neighbour-list build (0: none) and wall count they belong to.
  std::vector<std::vector<Index>> wall_candidates_;
  std::vector<std::uint32_t> wall_candidate_end_;
  std::uint64_t wall_candidates_build_ = 0;
  std::size_t wall_candidates_walls_ = 0;
};

// The kernel-correction matrix L of a particle from its moment matrix M = sum_b V_b (x_b - x_a)
// (x) grad_a W_ab: M^-1 where M is well conditioned, blended to the identity where the support
// is cut (model.correction_none_below / correction_full_above: smallest eigenvalue of M).
template <int Dim>
struct KernelCorrection {
  Mat<Dim> matrix;             // L
  Mat<Dim> inverse;            // M^-1 where weight > 0, else I
  double weight;               // 0 (L = I, cut support) to 1 (L = M^-1)
  double smallest_eigenvalue;  // of M
};
template <int Dim>
KernelCorrection<Dim> kernel_correction_of(const Mat<Dim>& moment, const ModelParameters& model);

extern template class RateEvaluator<2>;
extern template class RateEvaluator<3>;

// The pair loops' compiled SIMD copies and the one this process uses, in words
// ("4 lanes: baseline (SSE2) and AVX2; AVX2 in use"), for --version and run records.
std::string pair_loop_copies();

}  // namespace sloshsph
