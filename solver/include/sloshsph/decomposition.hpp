#pragma once
// Slab domain decomposition of the fluid along axis 0 (the tank's span), for runs on several
// ranks (issue 18). Each rank owns the fluid in a range of columns of the reorder grid and holds,
// besides, a halo: copies of the other ranks' particles within the Verlet candidates' radius of
// its slab. Every local array (owned and halo rows together) is kept in the global order, the
// order a one-process run holds its particles in: a key per particle (the particle's place in
// that order) travels with it, and every reorder by cell renumbers the keys exactly as the
// one-process stable sort by cell would (by cell, then by the old order). Since each particle's
// neighbours are listed in ascending local index and the halo holds all of them, every particle
// sums the same pairs in the same order on any rank count, and the run is the same bit for bit.
//
// The integrator calls it (Integrator::set_decomposition): redistribute() at each neighbour
// rebuild (ownership, migration, on reorder steps the load balance (SlabBalance) and the
// renumbering, then a new halo), the halo updates after the drift and after the accelerations,
// and the communicator's exact reductions for dt, the rebuild test and the guard.
#include <array>
#include <cstdint>
#include <vector>

#include "sloshsph/communicator.hpp"
#include "sloshsph/particles.hpp"

namespace sloshsph {

// How the slabs share the fluid when they are redrawn (every reorder). Neither changes a result:
// who holds which particle changes no sum.
enum class SlabBalance {
  particle_count,  // equal particle counts
  // Particle counts in proportion to each rank's measured speed: its own work between draws
  // (wall time less the waits in the communicator: pair loops, copies, and on rank 0 the
  // analyzers and outputs) per particle it owned, averaged over the draws.
  measured_cost,
};

template <int Dim>
class SlabDecomposition {
 public:
  using VecD = Vec<Dim>;

  explicit SlabDecomposition(const Communicator& communicator,
                             SlabBalance balance = SlabBalance::particle_count)
      : comm_(communicator), balance_(balance) {}
  const Communicator& communicator() const { return comm_; }

  // Takes over a fluid set that every rank holds whole and alike (the scene as built, or a
  // checkpoint read on every rank): its order is the global order. Rank 0 keeps it all, the
  // others none, until the first redistribute() spreads it over the slabs.
  void adopt(ParticleSet<Dim>& fluid);

  // At a neighbour rebuild, collectively: drops the halo; where reorder is set (or no slabs are
  // drawn yet) draws the slabs anew, as whole columns of the reorder grid (cells of
  // CellList::cell_size_for(reorder_radius, cells_per_radius) from the fluid's lower corner)
  // holding the balance's particle counts; moves each owned particle to the rank whose slab holds
  // its column; where reorder is set, renumbers the keys in the order of the one-process reorder;
  // then gathers the halo (every particle within halo_reach of the slab) and stores owned and
  // halo rows merged in global order.
  void redistribute(ParticleSet<Dim>& fluid, bool reorder, double reorder_radius,
                    int cells_per_radius, double halo_reach);

  // Halo rows overwritten with their owners' values, so that they mirror them exactly: the
  // state after the drift (position, velocity, density, its rate, pressure) and the
  // accelerations (before the second half kick).
  void update_halo_after_drift(ParticleSet<Dim>& fluid) const;
  void update_halo_accelerations(ParticleSet<Dim>& fluid) const;

  // The communicator's reductions and exchange, timed: their waits are not this rank's work.
  double max(double value) const;
  bool any(bool value) const;
  std::vector<ByteBuffer> exchange(std::vector<ByteBuffer> outgoing) const;

  // Every rank's owned particles on root, in global order (the arrays a one-process run holds
  // at the same step); empty on the other ranks. Collective.
  ParticleSet<Dim> gather(const ParticleSet<Dim>& fluid, int root = 0) const;

  // Every wall particle's force (walls: the same static set on every rank) into
  // whole.wall_force on root, each from the rank whose slab holds the wall's column: all the
  // fluid within its reach lies there, owned or in the halo, so the sum is the one-process one.
  // Collective.
  void gather_wall_forces(const ParticleSet<Dim>& walls, ParticleSet<Dim>& whole,
                          int root = 0) const;

  // What each rank holds and sends, gathered on root (empty elsewhere). Collective.
  struct RankLoad {
    std::uint64_t owned = 0, halo = 0, migrated = 0, halo_update_bytes = 0;
    std::uint64_t sent_bytes = 0;  // everything sent to other ranks since adopt()
    double waiting_seconds = 0.0;  // in the communicator's calls since adopt()
    double share = 0.0;            // of the fluid, as the last draw of the slabs aimed
  };
  std::vector<RankLoad> loads(int root = 0) const;

  // Per local row: 1 where this rank owns it, 0 for a halo copy.
  const std::vector<std::uint8_t>& owned() const { return owned_; }
  std::size_t owned_count() const { return owned_count_; }
  std::size_t halo_count() const { return owned_.size() - owned_count_; }
  // The first column of every rank's slab (rank 0's reaches down to any column, the last
  // rank's up to any).
  const std::vector<long>& first_columns() const { return first_column_; }
  // Particles this rank has sent to other ranks' slabs since adopt(), and the bytes it sends
  // in one halo update after the drift.
  std::size_t migrated() const { return migrated_; }
  std::size_t halo_update_bytes() const;

 private:
  long column(const VecD& x) const;
  int owner_of_column(long column) const;
  void draw_slabs(const ParticleSet<Dim>& owned, double reorder_radius, int cells_per_radius);
  void renumber_in_cell_order(ParticleSet<Dim>& owned);
  template <class... Arrays>
  void update_halo(Arrays&... arrays) const;

  // Each rank's share of the particles for the next draw (measured_cost: from the speeds).
  std::vector<double> next_shares();

  const Communicator& comm_;
  SlabBalance balance_;
  std::vector<double> share_;  // per rank, as the last draw aimed
  std::vector<double> cost_;   // measured_cost: per rank, picoseconds per particle, averaged
  // The measurement since the last draw: when it was, the waits then, the particles owned.
  double drawn_at_seconds_ = 0.0;
  double waiting_at_draw_ = 0.0;
  std::size_t owned_at_draw_ = 0;
  std::vector<std::int64_t> key_;  // per local row, ascending
  std::vector<std::uint8_t> owned_;
  std::size_t owned_count_ = 0;
  // The reorder grid of the last draw_slabs.
  bool slabs_drawn_ = false;
  VecD origin_ = VecD::Zero();
  std::array<long, Dim> dims_{};
  double inverse_cell_size_ = 1.0;
  std::vector<long> first_column_;
  // Halo bookkeeping: local rows this rank sends to each rank, and the local rows each rank's
  // rows land in.
  std::vector<std::vector<Index>> send_rows_, receive_rows_;
  std::size_t migrated_ = 0;
  mutable std::uint64_t sent_bytes_ = 0;
  mutable double waiting_seconds_ = 0.0;  // in the communicator since adopt()
};

extern template class SlabDecomposition<2>;
extern template class SlabDecomposition<3>;

}  // namespace sloshsph
