#pragma once
// Per-particle lists of the neighbours within a radius, each with the kernel's gradient factor
// (dW/dr)/r, built once per step from a cell list and read by every pair loop of that step
// (and by the next step's density-rate loop, which sees the same positions). Each particle's
// neighbours are in the cell list's fixed order, so sums over them are reproducible.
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
    const Index* index;    // neighbour particle indices
    const double* factor;  // (dW/dr)/r for each, so grad_a W = factor * (x_a - x_b)
    std::uint32_t count;
  };

  // Lists, for every point a, the points b != a with |x_a - x_b| < radius. cells must be built
  // on these points with cell size >= radius. to_factors(values, count) turns count squared
  // distances into gradient factors in place (a whole chunk at a time, so it can vectorise).
  template <class FactorsFromR2>
  void build(const std::vector<VecD>& points, const CellList<Dim>& cells, double radius,
             const FactorsFromR2& to_factors);

  Neighbours of(std::size_t a) const {
    const Chunk& chunk = chunks_[a / chunk_size];
    return {chunk.index.data() + start_[a], chunk.factor.data() + start_[a], count_[a]};
  }
  std::size_t particle_count() const { return start_.size(); }
  // Listed pairs: each pair appears once from each side.
  std::uint64_t pair_count() const { return pair_count_; }

 private:
  struct Chunk {
    std::vector<Index> index;
    std::vector<double> factor;  // holds r^2 until the chunk's factors are computed
  };

  std::vector<Chunk> chunks_;
  std::vector<std::uint32_t> start_;  // first entry of each particle in its chunk's storage
  std::vector<std::uint32_t> count_;
  std::uint64_t pair_count_ = 0;
};

template <int Dim>
template <class FactorsFromR2>
void NeighbourList<Dim>::build(const std::vector<VecD>& points, const CellList<Dim>& cells,
                               double radius, const FactorsFromR2& to_factors) {
  const std::size_t n = points.size();
  const double radius2 = radius * radius;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  chunks_.resize(chunk_count);
  start_.resize(n);
  count_.resize(n);
  const Index* sorted = cells.sorted().data();
  const VecD* x = points.data();
  std::uint64_t pairs = 0;

#pragma omp parallel for schedule(static) reduction(+ : pairs)
  for (std::size_t c = 0; c < chunk_count; ++c) {
    Chunk& chunk = chunks_[c];
    std::size_t used = 0;
    const std::size_t last = std::min(n, (c + 1) * chunk_size);
    for (std::size_t a = c * chunk_size; a < last; ++a) {
      const VecD xa = x[a];
      start_[a] = static_cast<std::uint32_t>(used);
      cells.for_each_candidate_range(xa, [&](Index begin, Index end) {
        // Room for every candidate, so that the loop below can store before it tests.
        const std::size_t needed = used + (end - begin);
        if (needed > chunk.index.size()) {
          const std::size_t grown = needed + needed / 8 + 256;  // allocation only while growing
          chunk.index.resize(grown);
          chunk.factor.resize(grown);
        }
        Index* index = chunk.index.data();
        double* r2_of = chunk.factor.data();
        // Branch-free compaction: each candidate is written, and kept by advancing only when it
        // lies within the radius (the accept test is unpredictable, so a branch would stall).
        for (Index k = begin; k < end; ++k) {
          const Index b = sorted[k];
          const double r2 = (xa - x[b]).squaredNorm();
          index[used] = b;
          r2_of[used] = r2;
          used += static_cast<std::size_t>((r2 < radius2) & (b != a));
        }
      });
      count_[a] = static_cast<std::uint32_t>(used - start_[a]);
    }
    to_factors(chunk.factor.data(), used);
    pairs += used;
  }
  pair_count_ = pairs;
}

}  // namespace sloshsph
