#pragma once
// Uniform-grid neighbour search over the bounding box of the particles it is built for.
// Building is a stable counting sort by cell: linear in the particle count, and the resulting
// order is deterministic, so pair sums are always taken in the same order. The sort runs in
// parallel over contiguous blocks of particles; being stable, its result does not depend on
// the number of blocks (threads).
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sloshsph/periodic.hpp"
#include "sloshsph/types.hpp"

namespace sloshsph {

// floor() as an integer without a libm call (baseline x86-64 has no rounding instruction).
inline long floor_to_long(double value) {
  const long truncated = static_cast<long>(value);
  return truncated - static_cast<long>(value < static_cast<double>(truncated));
}

template <int Dim>
class CellList {
 public:
  using VecD = Vec<Dim>;

  // Cells of radius / cells_per_radius over the points' bounding box; queries visit the cells
  // within cells_per_radius of the query's cell, so they see every point within radius. Smaller
  // cells (2 per radius) cut the candidates per query from 9 r^2 to 6.25 r^2 in 2-D.
  // Periodic axes: there the grid spans the period (cells of at least the asked-for size tile
  // it) and queries wrap around it. Points must lie wrapped in the box. Set before build().
  void set_periodic(const PeriodicBox<Dim>& box) {
    box_ = box;
    periodic_ = box.any();
  }
  const PeriodicBox<Dim>& box() const { return box_; }

  // Slightly larger cells than radius / cells_per_radius, so that rounding in floor() can never
  // put two points closer than the radius more than cells_per_radius cells apart.
  static double cell_size_for(double radius, int cells_per_radius) {
    return radius / std::max(1, cells_per_radius) * (1.0 + 1e-12);
  }

  // A point's cell on a grid of dims cells from origin (clamped into it), and a cell's place in
  // the order the cells are stored in (axis 0 fastest): what a decomposed run needs to number
  // its particles as this sort does.
  static std::array<long, Dim> grid_coordinates(const VecD& x, const VecD& origin,
                                                double inverse_cell_size,
                                                const std::array<long, Dim>& dims) {
    std::array<long, Dim> c;
    for (int d = 0; d < Dim; ++d) {
      c[d] = std::clamp(floor_to_long((x[d] - origin[d]) * inverse_cell_size), 0L, dims[d] - 1);
    }
    return c;
  }
  static long linear_index(const std::array<long, Dim>& c, const std::array<long, Dim>& dims) {
    long index = 0;
    for (int d = Dim - 1; d >= 0; --d) index = index * dims[d] + c[d];
    return index;
  }
  // The number of cells along each axis over [lower, upper] (non-periodic axes).
  static std::array<long, Dim> grid_dims(const VecD& lower, const VecD& upper,
                                         double inverse_cell_size) {
    std::array<long, Dim> dims;
    for (int d = 0; d < Dim; ++d)
      dims[d] = floor_to_long((upper[d] - lower[d]) * inverse_cell_size) + 1;
    return dims;
  }

  void build(const std::vector<VecD>& points, double radius, int cells_per_radius = 1) {
    reach_ = std::max(1, cells_per_radius);
    cell_size_ = cell_size_for(radius, cells_per_radius);
    inverse_cell_size_ = 1.0 / cell_size_;
    const std::size_t n = points.size();
    set_grid(points);
    cell_of_.resize(n);
    sorted_.resize(n);
    const std::size_t total = cell_count_from_dims();
    cell_start_.assign(total + 1, 0);

    // Each block of particles counts its cells; a particle's slot is then the cell's start plus
    // the particles of that cell in earlier blocks and earlier in its own block.
    const std::size_t blocks = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
    block_fill_.assign(blocks * total, 0);
#pragma omp parallel num_threads(static_cast <int>(blocks))
    {
      const std::size_t block = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
      // With fewer threads than asked for, the last blocks stay empty, which is still correct.
      const std::size_t first = n * block / team, last = n * (block + 1) / team;
      Index* counts = block_fill_.data() + block * total;
      for (std::size_t i = first; i < last; ++i) {
        const Index cell = static_cast<Index>(linear(coordinates(points[i])));
        cell_of_[i] = cell;
        ++counts[cell];
      }
#pragma omp barrier
#pragma omp single
      {
        // Exclusive prefix over cells, then over blocks within each cell.
        Index running = 0;
        for (std::size_t c = 0; c < total; ++c) {
          cell_start_[c] = running;
          for (std::size_t b = 0; b < blocks; ++b) {
            const Index count = block_fill_[b * total + c];
            block_fill_[b * total + c] = running;
            running += count;
          }
        }
        cell_start_[total] = running;
      }
      for (std::size_t i = first; i < last; ++i)
        sorted_[counts[cell_of_[i]]++] = static_cast<Index>(i);
    }
  }

  // Particle indices ordered by cell (stable); after a reorder with this order it is 0..n-1.
  const std::vector<Index>& sorted() const {
    return sorted_;
  }
  std::size_t cell_count() const {
    return cell_start_.empty() ? 0 : cell_start_.size() - 1;
  }
  double cell_size() const {
    return cell_size_;
  }

  // Calls visit(j) for every particle j in the cells around x (x's own cell and those within
  // cells_per_radius of it).
  // x may lie outside the grid (e.g. a wall particle querying the fluid grid).
  template <class Visit>
  void for_each_candidate(const VecD& x, Visit&& visit) const {
    for_each_candidate_range(x, [&](Index begin, Index end) {
      for (Index k = begin; k < end; ++k) visit(sorted_[k]);
    });
  }

  // Calls visit(begin, end) for each contiguous range [begin, end) of sorted() that holds the
  // candidates around x: one range per row of neighbouring cells, so that loops can stream.
  template <class VisitRange>
  void for_each_candidate_range(const VecD& x, VisitRange&& visit) const {
    if (sorted_.empty()) return;
    if (periodic_) return for_each_candidate_range_periodic(x, visit);
    std::array<long, Dim> lo, hi;
    for (int d = 0; d < Dim; ++d) {
      const long c = floor_to_long((x[d] - origin_[d]) * inverse_cell_size_);
      lo[d] = std::max(c - reach_, 0L);
      hi[d] = std::min(c + reach_, dims_[d] - 1);
      if (lo[d] > hi[d]) return;
    }
    // Cells adjacent along axis 0 are consecutive, so each row is one contiguous range.
    if constexpr (Dim == 2) {
      for (long y = lo[1]; y <= hi[1]; ++y)
        visit_row(y * dims_[0] + lo[0], y * dims_[0] + hi[0], visit);
    } else {
      for (long z = lo[2]; z <= hi[2]; ++z) {
        for (long y = lo[1]; y <= hi[1]; ++y) {
          const long row = (z * dims_[1] + y) * dims_[0];
          visit_row(row + lo[0], row + hi[0], visit);
        }
      }
    }
  }

 private:
  template <class VisitRange>
  void visit_row(long first_cell, long last_cell, VisitRange& visit) const {
    visit(cell_start_[static_cast<std::size_t>(first_cell)],
          cell_start_[static_cast<std::size_t>(last_cell) + 1]);
  }

  void set_grid(const std::vector<VecD>& points) {
    const std::size_t n = points.size();
    std::array<double, Dim> lo, hi;
    lo.fill(0.0);
    hi.fill(0.0);
    bool finite = true;
    if (n > 0) {
      // min and max are exact, so the parallel reduction is the same for any thread count.
      for (int d = 0; d < Dim; ++d) {
        double low = points[0][d], high = points[0][d];
#pragma omp parallel for schedule(static) reduction(min : low) reduction(max : high) \
    reduction(&& : finite)
        for (std::size_t i = 0; i < n; ++i) {
          low = std::min(low, points[i][d]);
          high = std::max(high, points[i][d]);
          finite = finite && std::isfinite(points[i][d]);
        }
        lo[d] = low;
        hi[d] = high;
      }
    }
    if (!finite) throw std::domain_error("cell list: a point has a non-finite coordinate");
    // A backstop behind the blow-up guard's position check: a dense grid over points flung far
    // apart would take more memory than the points themselves by orders of magnitude.
    double cells = 1.0;
    for (int d = 0; d < Dim; ++d) {
      if (!(periodic_ && box_.is_periodic(d))) cells *= (hi[d] - lo[d]) * inverse_cell_size_ + 1.0;
    }
    // Cell ids and starts are Index values: the grid must also stay below Index's range.
    const double most = std::min(64.0 * static_cast<double>(n) + double(1 << 22),
                                 double(std::numeric_limits<Index>::max()) - 1.0);
    if (cells > most) {
      throw std::length_error("cell list: the points span " + std::to_string(cells) + " cells of " +
                              std::to_string(cell_size_) + " m, over " + std::to_string(most) +
                              " for " + std::to_string(n) +
                              " points: some are far from the others");
    }
    for (int d = 0; d < Dim; ++d) origin_[d] = lo[d];
    dims_ = grid_dims(origin_, VecD(Eigen::Map<const VecD>(hi.data())), inverse_cell_size_);
    if (periodic_) set_periodic_grid();
  }

  // On a periodic axis the grid starts at the box's lower corner and has floor(length / cell)
  // cells; the last one takes the remainder of the period (it is larger, never smaller, so
  // two points in cells more than cells_per_radius apart, across the seam or not, are still
  // farther apart than the radius).
  void set_periodic_grid() {
    for (int d = 0; d < Dim; ++d) {
      if (!box_.is_periodic(d)) continue;
      origin_[d] = box_.lower[d];
      dims_[d] = std::max(1L, floor_to_long(box_.length[d] * inverse_cell_size_));
    }
  }

  // Cell intervals [first, last] along one axis around cell c, at most two (split at the seam
  // of a periodic axis); none when the query lies beyond a non-periodic axis's grid.
  int axis_spans(int d, long c, std::array<long, 4>& span) const {
    const long dims = dims_[d];
    if (!box_.is_periodic(d)) {
      span[0] = std::max(c - reach_, 0L);
      span[1] = std::min(c + reach_, dims - 1);
      return span[0] <= span[1] ? 1 : 0;
    }
    if (2 * reach_ + 1 >= dims) {  // the whole period, each cell once
      span[0] = 0, span[1] = dims - 1;
      return 1;
    }
    c = std::clamp(c, 0L, dims - 1);
    const long lo = c - reach_, hi = c + reach_;
    if (lo < 0) {
      span[0] = lo + dims, span[1] = dims - 1, span[2] = 0, span[3] = hi;
      return 2;
    }
    if (hi >= dims) {
      span[0] = lo, span[1] = dims - 1, span[2] = 0, span[3] = hi - dims;
      return 2;
    }
    span[0] = lo, span[1] = hi;
    return 1;
  }

  // for_each_candidate_range with periodic axes: the query's cell is taken from its wrapped
  // position, and the neighbouring cells wrap around each periodic axis.
  template <class VisitRange>
  void for_each_candidate_range_periodic(const VecD& x, VisitRange& visit) const {
    const VecD xw = box_.wrap(x);
    std::array<std::array<long, 4>, Dim> spans;
    std::array<int, Dim> count;
    for (int d = 0; d < Dim; ++d) {
      const long c = floor_to_long((xw[d] - origin_[d]) * inverse_cell_size_);
      count[d] = axis_spans(d, c, spans[d]);
      if (count[d] == 0) return;
    }
    auto visit_rows = [&](long row_base) {  // every x-span of one row of cells
      for (int s = 0; s < count[0]; ++s)
        visit_row(row_base + spans[0][2 * s], row_base + spans[0][2 * s + 1], visit);
    };
    if constexpr (Dim == 1) {
      visit_rows(0);
    } else if constexpr (Dim == 2) {
      for (int sy = 0; sy < count[1]; ++sy) {
        for (long y = spans[1][2 * sy]; y <= spans[1][2 * sy + 1]; ++y) visit_rows(y * dims_[0]);
      }
    } else {
      for (int sz = 0; sz < count[2]; ++sz) {
        for (long z = spans[2][2 * sz]; z <= spans[2][2 * sz + 1]; ++z) {
          for (int sy = 0; sy < count[1]; ++sy) {
            for (long y = spans[1][2 * sy]; y <= spans[1][2 * sy + 1]; ++y)
              visit_rows((z * dims_[1] + y) * dims_[0]);
          }
        }
      }
    }
  }
  std::size_t cell_count_from_dims() const {
    std::size_t total = 1;
    for (int d = 0; d < Dim; ++d) total *= static_cast<std::size_t>(dims_[d]);
    return total;
  }

  std::array<long, Dim> coordinates(const VecD& x) const {
    return grid_coordinates(x, origin_, inverse_cell_size_, dims_);
  }
  long linear(const std::array<long, Dim>& c) const {
    return linear_index(c, dims_);
  }

  PeriodicBox<Dim> box_;
  bool periodic_ = false;
  long reach_ = 1;  // cells per radius
  double cell_size_ = 1.0;
  double inverse_cell_size_ = 1.0;
  VecD origin_ = VecD::Zero();
  std::array<long, Dim> dims_{};
  std::vector<Index> cell_of_;
  std::vector<Index> cell_start_;
  std::vector<Index> block_fill_;  // per block and cell: counts, then the next free slot
  std::vector<Index> sorted_;
};

}  // namespace sloshsph
