#pragma once
// Verlet neighbour lists with a skin. A candidate list (indices only) holds, for every particle,
// the particles within the support plus a skin; it is built from a cell list now and then and
// reused while no particle has moved more than half the skin since (then no pair can have come
// within the support unlisted). Every step, refresh() compacts the candidates into the pairs
// within the support (indices only: the pair loops compute the kernel factors themselves, which
// costs less than storing and streaming them), read by every pair loop of that step (and by the
// next step's density-rate loop, which sees the same positions).
//
// Each particle's candidates are kept in ascending index order and the support test is exact,
// so the refreshed list (and every sum over it) depends only on the current positions and
// order of the particles, never on when the candidates were built or how large the skin is:
// a run restored from a checkpoint sees the same lists as the uninterrupted run.
//
// On the periodic axes of the cell list's box, distances are minimum images; the list is
// otherwise the same (lists of periodic and plain runs are built by the same loops).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sloshsph/cell_list.hpp"
#include "sloshsph/types.hpp"

namespace sloshsph {

template <int Dim>
class NeighbourList {
 public:
  using VecD = Vec<Dim>;
  // Particles are grouped in fixed-size chunks, each with its own storage, so that chunks are
  // built in parallel without a second counting pass; the grouping ignores the thread count.
  static constexpr std::size_t chunk_size = 512;

  struct Neighbours {
    const Index* index;  // neighbour particle indices, ascending
    std::uint32_t count;
  };

  // Lists, for every point a, the candidates b != a with |x_a - x_b| < radius (the support plus
  // the skin), in ascending order of b, and remembers the points' positions. cells must be
  // built on these points with cell size >= radius / cells_per_radius of their build.
  void build_candidates(const std::vector<VecD>& points, const CellList<Dim>& cells,
                        double radius) {
    build_candidates(points, cells, radius, compact);
  }
  // The same with a compaction (as for refresh below) that tests each row of cells' points.
  template <class Compact>
  void build_candidates(const std::vector<VecD>& points, const CellList<Dim>& cells, double radius,
                        const Compact& compact);
  // Whether some pair within `support` of points may be missing from the candidates, which were
  // built with radius support + skin: true when a point has moved skin / 2 or more since the
  // build (two points then approach by at most the skin), when the point count has changed,
  // or when no candidates were built. Exact and conservative.
  bool needs_rebuild(const std::vector<VecD>& points, double skin) const;

  // From the candidates, lists the pairs with |x_a - x_b| < support on points (the candidates'
  // points, moved by less than half the skin).
  void refresh(const std::vector<VecD>& points, double support) {
    refresh(points, support,
            [](const VecD& xa, const Index* candidate, std::uint32_t count, const VecD* x,
               double support2,
               Index* out) { return compact(xa, candidate, count, x, support2, out); });
  }
  // The same with compact(xa, candidates, count, x, support2, out), which writes the candidates
  // b with |xa - x[b]|^2 < support2 to out in their order and returns how many; it may write up
  // to 4 entries past them (e.g. whole SIMD groups), and must decide with exactly that test.
  template <class Compact>
  void refresh(const std::vector<VecD>& points, double support, const Compact& compact);

  // Branch-free compaction: each candidate is written, and kept by advancing only when it lies
  // within the radius (the accept test is unpredictable, so a branch would stall).
  static std::uint32_t compact(const VecD& xa, const Index* candidate, std::uint32_t count,
                               const VecD* x, double support2, Index* out) {
    std::uint32_t used = 0;
    for (std::uint32_t k = 0; k < count; ++k) {
      const Index b = candidate[k];
      out[used] = b;
      used += static_cast<std::uint32_t>((xa - x[b]).squaredNorm() < support2);
    }
    return used;
  }

  Neighbours of(std::size_t a) const {
    const Chunk& chunk = chunks_[a / chunk_size];
    return {chunk.index.data() + start_[a], count_[a]};
  }
  std::size_t particle_count() const { return start_.size(); }
  // Listed pairs: each pair appears once from each side.
  std::uint64_t pair_count() const { return pair_count_; }
  // Candidate pairs (each from both sides) of the last build, and the number of builds so far.
  std::uint64_t candidate_count() const { return candidate_count_; }
  std::uint64_t build_count() const { return build_count_; }
  // The positions the candidates were built for.
  const std::vector<VecD>& reference_positions() const { return reference_; }

 private:
  // The same with the pair distance of one case: the minimum image when Periodic.
  template <bool Periodic, class Compact>
  void build_candidates_with(const std::vector<VecD>& points, const CellList<Dim>& cells,
                             double radius, const Compact& compact);
  // compact() with minimum-image distances on the box's periodic axes.
  std::uint32_t compact_periodic(const VecD& xa, const Index* candidate, std::uint32_t count,
                                 const VecD* x, double support2, Index* out) const {
    std::uint32_t used = 0;
    for (std::uint32_t k = 0; k < count; ++k) {
      const Index b = candidate[k];
      out[used] = b;
      used += static_cast<std::uint32_t>(box_.displacement(xa, x[b]).squaredNorm() < support2);
    }
    return used;
  }

  struct Chunk {
    std::vector<Index> candidate;  // each particle's candidates, ascending
    std::vector<Index> index;      // each particle's neighbours within the support
  };

  std::vector<Chunk> chunks_;
  PeriodicBox<Dim> box_;                        // of the cells the candidates were built from
  std::vector<VecD> reference_;                 // positions at the candidates' build
  std::vector<std::uint32_t> candidate_start_;  // first candidate of each particle in its chunk
  std::vector<std::uint32_t> candidate_end_;
  std::vector<std::uint32_t> start_;  // first listed neighbour of each particle in its chunk
  std::vector<std::uint32_t> count_;
  std::uint64_t pair_count_ = 0;
  std::uint64_t candidate_count_ = 0;
  std::uint64_t build_count_ = 0;
};

template <int Dim>
template <class Compact>
void NeighbourList<Dim>::build_candidates(const std::vector<VecD>& points,
                                          const CellList<Dim>& cells, double radius,
                                          const Compact& compact) {
  box_ = cells.box();
  if (box_.any()) return build_candidates_with<true>(points, cells, radius, compact);
  build_candidates_with<false>(points, cells, radius, compact);
}

template <int Dim>
template <bool Periodic, class Compact>
void NeighbourList<Dim>::build_candidates_with(const std::vector<VecD>& points,
                                               const CellList<Dim>& cells, double radius,
                                               const Compact& compact) {
  const std::size_t n = points.size();
  const double radius2 = radius * radius;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  chunks_.resize(chunk_count);
  candidate_start_.resize(n);
  candidate_end_.resize(n);
  start_.resize(n);
  count_.resize(n);
  reference_.resize(n);
  const Index* sorted = cells.sorted().data();
  const VecD* x = points.data();
  std::uint64_t candidates = 0;

  // Chunks are handed out dynamically (each has its own storage; the count is an integer sum),
  // so that a core slowed by other work takes fewer.
#pragma omp parallel for schedule(dynamic) reduction(+ : candidates)
  for (std::size_t c = 0; c < chunk_count; ++c) {
    std::vector<Index>& storage = chunks_[c].candidate;
    std::size_t used = 0;
    const std::size_t last = std::min(n, (c + 1) * chunk_size);
    for (std::size_t a = c * chunk_size; a < last; ++a) {
      const VecD xa = x[a];
      reference_[a] = xa;
      const std::size_t first = used;
      cells.for_each_candidate_range(xa, [&](Index begin, Index end) {
        // Room for every candidate and the 4 a SIMD compaction may write past them, so that
        // the loops below can store before they test.
        const std::size_t needed = used + (end - begin) + 4;
        if (needed > storage.size()) storage.resize(needed + needed / 8 + 256);  // while growing
        Index* out = storage.data();
        if constexpr (Periodic) {
          // Branch-free compaction with minimum images: each candidate is written, and kept by
          // advancing only when it lies within the radius (the test is unpredictable).
          for (Index k = begin; k < end; ++k) {
            const Index b = sorted[k];
            out[used] = b;
            const double r2 = pair_vector<true>(box_, xa, x[b]).squaredNorm();
            used += static_cast<std::size_t>(r2 < radius2);
          }
        } else {
          // The refresh's own compaction (four at a time with AVX2): the same exact test.
          used += compact(xa, sorted + begin, end - begin, x, radius2, out + used);
        }
      });
      Index* list = storage.data();
      // a itself was kept (at distance 0); it is no candidate of its own.
      for (std::size_t i = first; i < used; ++i) {
        if (list[i] == static_cast<Index>(a)) {
          std::copy(list + i + 1, list + used, list + i);
          --used;
          break;
        }
      }
      // Ascending order: an insertion sort, which is nearly linear here, because the particles
      // are stored by cell (reordered now and then), so the rows of cells come almost sorted.
      for (std::size_t i = first + 1; i < used; ++i) {
        const Index value = list[i];
        std::size_t j = i;
        for (; j > first && list[j - 1] > value; --j) list[j] = list[j - 1];
        list[j] = value;
      }
      candidate_start_[a] = static_cast<std::uint32_t>(first);
      candidate_end_[a] = static_cast<std::uint32_t>(used);
    }
    Chunk& chunk = chunks_[c];
    // Room for the refreshed pairs: at most every candidate, and 4 more that a SIMD compaction
    // may write past them (allocation only while growing).
    if (chunk.index.size() < used + 4) chunk.index.resize(used + used / 8 + 8);
    candidates += used;
  }
  candidate_count_ = candidates;
  ++build_count_;
}

template <int Dim>
bool NeighbourList<Dim>::needs_rebuild(const std::vector<VecD>& points, double skin) const {
  const std::size_t n = points.size();
  if (build_count_ == 0 || reference_.size() != n) return true;
  if (!(skin > 0.0)) return true;
  double largest2 = 0.0;
  const VecD* x = points.data();
  const VecD* x0 = reference_.data();
  // max is exact, so the reduction is the same for any thread count.
  // On periodic axes a particle that crossed the seam has moved by the minimum image.
  if (box_.any()) {
#pragma omp parallel for schedule(static) reduction(max : largest2)
    for (std::size_t i = 0; i < n; ++i)
      largest2 = std::max(largest2, box_.displacement(x[i], x0[i]).squaredNorm());
  } else {
#pragma omp parallel for schedule(static) reduction(max : largest2)
    for (std::size_t i = 0; i < n; ++i) largest2 = std::max(largest2, (x[i] - x0[i]).squaredNorm());
  }
  // Two points approach by at most 2 * largest; a pair within the support now was then within
  // support + 2 * largest < support + skin. The factor keeps the test clear of round-off.
  const double half_skin = 0.5 * skin * (1.0 - 1e-9);
  return !(largest2 < half_skin * half_skin);
}

template <int Dim>
template <class Compact>
void NeighbourList<Dim>::refresh(const std::vector<VecD>& points, double support,
                                 const Compact& compact) {
  const std::size_t n = points.size();
  const double support2 = support * support;
  const std::size_t chunk_count = chunks_.size();
  const bool periodic = box_.any();
  const VecD* x = points.data();
  std::uint64_t pairs = 0;

#pragma omp parallel for schedule(dynamic) reduction(+ : pairs)
  for (std::size_t c = 0; c < chunk_count; ++c) {
    Chunk& chunk = chunks_[c];
    const Index* candidate = chunk.candidate.data();
    Index* index = chunk.index.data();
    std::uint32_t used = 0;
    const std::size_t last = std::min(n, (c + 1) * chunk_size);
    for (std::size_t a = c * chunk_size; a < last; ++a) {
      start_[a] = used;
      const std::uint32_t first = candidate_start_[a];
      // Periodic runs: minimum images (the given compaction is for plain distances).
      const std::uint32_t kept =
          periodic ? compact_periodic(x[a], candidate + first, candidate_end_[a] - first, x,
                                      support2, index + used)
                   : compact(x[a], candidate + first, candidate_end_[a] - first, x, support2,
                             index + used);
      count_[a] = kept;
      used += kept;
    }
    pairs += used;
  }
  pair_count_ = pairs;
}

}  // namespace sloshsph
