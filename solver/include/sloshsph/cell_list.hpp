#pragma once
// Uniform-grid neighbour search over the bounding box of the particles it is built for.
// Building is a stable counting sort by cell: linear in the particle count, and the resulting
// order is deterministic, so pair sums are always taken in the same order.
#include "sloshsph/types.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace sloshsph {

template <int Dim>
class CellList {
 public:
  using VecD = Vec<Dim>;

  // cell_size must be at least the interaction radius; the grid spans the points' bounding box.
  void build(const std::vector<VecD>& points, double cell_size) {
    // Slightly larger cells so that rounding in floor() can never put two points closer than
    // the radius more than one cell apart.
    cell_size_ = cell_size * (1.0 + 1e-12);
    inverse_cell_size_ = 1.0 / cell_size_;
    const std::size_t n = points.size();
    VecD lo = VecD::Constant(0.0), hi = VecD::Constant(0.0);
    if (n > 0) {
      lo = points[0];
      hi = points[0];
      for (const auto& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
    origin_ = lo;
    std::size_t total = 1;
    for (int d = 0; d < Dim; ++d) {
      dims_[d] = static_cast<long>(std::floor((hi[d] - lo[d]) * inverse_cell_size_)) + 1;
      total *= static_cast<std::size_t>(dims_[d]);
    }
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) cell_of_[i] = static_cast<Index>(linear(coordinates(points[i])));
    cell_start_.assign(total + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
    for (std::size_t c = 0; c < total; ++c) cell_start_[c + 1] += cell_start_[c];
    sorted_.resize(n);
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) sorted_[fill_[cell_of_[i]]++] = static_cast<Index>(i);
  }

  // Particle indices ordered by cell (stable); after a reorder with this order it is 0..n-1.
  const std::vector<Index>& sorted() const { return sorted_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  double cell_size() const { return cell_size_; }

  // Calls visit(j) for every particle j in the cells around x (x's own cell and its neighbours).
  // x may lie outside the grid (e.g. a wall particle querying the fluid grid).
  template <class Visit>
  void for_each_candidate(const VecD& x, Visit&& visit) const {
    if (sorted_.empty()) return;
    std::array<long, Dim> c;
    for (int d = 0; d < Dim; ++d) c[d] = static_cast<long>(std::floor((x[d] - origin_[d]) * inverse_cell_size_));
    std::array<long, Dim> lo, hi;
    for (int d = 0; d < Dim; ++d) {
      lo[d] = std::max(c[d] - 1, 0L);
      hi[d] = std::min(c[d] + 1, dims_[d] - 1);
      if (lo[d] > hi[d]) return;
    }
    // Cells adjacent along axis 0 are consecutive, so each row is one contiguous range.
    if constexpr (Dim == 2) {
      for (long y = lo[1]; y <= hi[1]; ++y) {
        visit_range(y * dims_[0] + lo[0], y * dims_[0] + hi[0], visit);
      }
    } else {
      for (long z = lo[2]; z <= hi[2]; ++z) {
        for (long y = lo[1]; y <= hi[1]; ++y) {
          const long row = (z * dims_[1] + y) * dims_[0];
          visit_range(row + lo[0], row + hi[0], visit);
        }
      }
    }
  }

 private:
  template <class Visit>
  void visit_range(long first_cell, long last_cell, Visit& visit) const {
    const Index begin = cell_start_[static_cast<std::size_t>(first_cell)];
    const Index end = cell_start_[static_cast<std::size_t>(last_cell) + 1];
    for (Index k = begin; k < end; ++k) visit(sorted_[k]);
  }

  std::array<long, Dim> coordinates(const VecD& x) const {
    std::array<long, Dim> c;
    for (int d = 0; d < Dim; ++d) {
      c[d] = std::clamp(static_cast<long>(std::floor((x[d] - origin_[d]) * inverse_cell_size_)), 0L,
                        dims_[d] - 1);
    }
    return c;
  }
  long linear(const std::array<long, Dim>& c) const {
    long index = 0;
    for (int d = Dim - 1; d >= 0; --d) index = index * dims_[d] + c[d];
    return index;
  }

  double cell_size_ = 1.0;
  double inverse_cell_size_ = 1.0;
  VecD origin_ = VecD::Zero();
  std::array<long, Dim> dims_{};
  std::vector<Index> cell_of_;
  std::vector<Index> cell_start_;
  std::vector<Index> fill_;
  std::vector<Index> sorted_;
};

}  // namespace sloshsph
