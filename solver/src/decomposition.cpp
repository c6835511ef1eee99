#include "sloshsph/decomposition.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "sloshsph/cell_list.hpp"

namespace sloshsph {
namespace {

// A key is the cell's place in the cell order times this, plus the particle's rank in its
// cell: more particles than this in one cell of half the support cannot be a fluid.
constexpr std::int64_t keys_per_cell = std::int64_t{1} << 20;

template <class T>
void append_bytes(ByteBuffer& out, const T& value) {
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, static_cast<const void*>(&value), sizeof(T));
}

template <class T>
void read_bytes(const ByteBuffer& in, std::size_t& offset, T& value) {
  if (offset + sizeof(T) > in.size()) throw std::logic_error("decomposition: a short message");
  // Plain bytes of doubles and integers (Eigen's fixed vectors hold nothing else).
  std::memcpy(static_cast<void*>(&value), in.data() + offset, sizeof(T));
  offset += sizeof(T);
}

// A particle's row: its key, then every array of the set (for_each_array's order).
template <int Dim>
void append_row(ByteBuffer& out, const ParticleSet<Dim>& set, std::size_t i, std::int64_t key) {
  append_bytes(out, key);
  for_each_array([&](const auto& array) { append_bytes(out, array[i]); }, set);
}

template <int Dim>
void read_rows(const ByteBuffer& in, ParticleSet<Dim>& set, std::vector<std::int64_t>& keys) {
  std::size_t offset = 0;
  while (offset < in.size()) {
    std::int64_t key = 0;
    read_bytes(in, offset, key);
    keys.push_back(key);
    for_each_array(
        [&](auto& array) {
          array.emplace_back();
          read_bytes(in, offset, array.back());
        },
        set);
  }
}

// The order that sorts keys ascending (keys are unique).
std::vector<Index> ascending_order(const std::vector<std::int64_t>& keys) {
  std::vector<Index> order(keys.size());
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(), [&](Index a, Index b) { return keys[a] < keys[b]; });
  return order;
}

std::vector<std::int64_t> permuted(const std::vector<std::int64_t>& keys,
                                   const std::vector<Index>& order) {
  std::vector<std::int64_t> out(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) out[i] = keys[order[i]];
  return out;
}

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Runs a communicator call, adding its duration to the waits.
template <class Call>
auto timed(double& waiting, Call&& call) {
  const double start = seconds_now();
  auto result = call();
  waiting += seconds_now() - start;
  return result;
}

}  // namespace

template <int Dim>
void SlabDecomposition<Dim>::adopt(ParticleSet<Dim>& fluid) {
  const std::size_t n = comm_.rank() == 0 ? fluid.size() : 0;
  if (comm_.rank() != 0) fluid.resize(0);
  key_.resize(n);
  std::iota(key_.begin(), key_.end(), std::int64_t{0});
  owned_.assign(n, 1);
  owned_count_ = n;
  slabs_drawn_ = false;
  share_.clear();
  cost_.clear();
  owned_at_draw_ = 0;
  migrated_ = 0;
  sent_bytes_ = 0;
  waiting_seconds_ = 0.0;
  send_rows_.assign(static_cast<std::size_t>(comm_.size()), {});
  receive_rows_.assign(static_cast<std::size_t>(comm_.size()), {});
}

template <int Dim>
std::vector<ByteBuffer> SlabDecomposition<Dim>::exchange(std::vector<ByteBuffer> outgoing) const {
  for (std::size_t r = 0; r < outgoing.size(); ++r) {
    if (static_cast<int>(r) != comm_.rank()) sent_bytes_ += outgoing[r].size();
  }
  return timed(waiting_seconds_, [&] { return comm_.exchange(std::move(outgoing)); });
}

template <int Dim>
double SlabDecomposition<Dim>::max(double value) const {
  return timed(waiting_seconds_, [&] { return comm_.max(value); });
}

template <int Dim>
bool SlabDecomposition<Dim>::any(bool value) const {
  return timed(waiting_seconds_, [&] { return comm_.any(value); });
}

template <int Dim>
long SlabDecomposition<Dim>::column(const VecD& x) const {
  return floor_to_long((x[0] - origin_[0]) * inverse_cell_size_);
}

template <int Dim>
int SlabDecomposition<Dim>::owner_of_column(long c) const {
  const auto next = std::upper_bound(first_column_.begin() + 1, first_column_.end(), c);
  return static_cast<int>(next - (first_column_.begin() + 1));
}

// The reorder grid over all ranks' fluid (its lower corner and extent are exact reductions, so
// it is the grid the one-process reorder builds), and slabs of whole columns holding equal
// particle counts.
template <int Dim>
void SlabDecomposition<Dim>::draw_slabs(const ParticleSet<Dim>& owned, double reorder_radius,
                                        int cells_per_radius) {
  VecD lower = VecD::Constant(std::numeric_limits<double>::infinity());
  VecD upper = -lower;
  for (const VecD& x : owned.position) {
    lower = lower.cwiseMin(x);
    upper = upper.cwiseMax(x);
  }
  for (int d = 0; d < Dim; ++d) {
    lower[d] = comm_.min(lower[d]);
    upper[d] = comm_.max(upper[d]);
  }
  if (!(upper[0] >= lower[0])) lower = upper = VecD::Zero();  // no fluid anywhere
  origin_ = lower;
  inverse_cell_size_ = 1.0 / CellList<Dim>::cell_size_for(reorder_radius, cells_per_radius);
  dims_ = CellList<Dim>::grid_dims(lower, upper, inverse_cell_size_);

  std::vector<std::int64_t> count(static_cast<std::size_t>(dims_[0]), 0);
  for (const VecD& x : owned.position) {
    count[static_cast<std::size_t>(std::clamp(column(x), 0L, dims_[0] - 1))] += 1;
  }
  timed(waiting_seconds_, [&] {
    comm_.sum(count);
    return 0;
  });
  const std::int64_t total = std::accumulate(count.begin(), count.end(), std::int64_t{0});
  const int ranks = comm_.size();
  const auto rank_count = static_cast<std::size_t>(ranks);

  share_ = next_shares();
  first_column_.assign(rank_count, 0);
  std::int64_t below = 0;  // particles in the columns before c
  double aim = 0.0;        // the ranks' shares before r
  long c = 0;
  for (int r = 1; r < ranks; ++r) {
    aim += share_[static_cast<std::size_t>(r - 1)];
    const auto short_of_aim = [&] {
      if (balance_ == SlabBalance::particle_count) return below * ranks < total * r;  // exact
      return static_cast<double>(below) < aim * static_cast<double>(total);
    };
    while (c < dims_[0] && short_of_aim()) below += count[static_cast<std::size_t>(c++)];
    first_column_[static_cast<std::size_t>(r)] = c;
  }
  slabs_drawn_ = true;
  drawn_at_seconds_ = seconds_now();
  waiting_at_draw_ = waiting_seconds_;
}

// Measured cost: each rank's seconds of its own work per particle since the last draw, summed
// over the ranks as integer picoseconds (an exact reduction, so every rank draws the same
// slabs), averaged over the draws (weight 1/4 on the newest: one interval of 20 steps is noisy,
// a core's speed varies from one to the next) and shares in proportion to the speeds, kept
// within a factor 2 of equal.
template <int Dim>
std::vector<double> SlabDecomposition<Dim>::next_shares() {
  const auto rank_count = static_cast<std::size_t>(comm_.size());
  const std::vector<double> equal(rank_count, 1.0 / static_cast<double>(rank_count));
  if (balance_ == SlabBalance::particle_count || !slabs_drawn_) return equal;
  const double busy = (seconds_now() - drawn_at_seconds_) - (waiting_seconds_ - waiting_at_draw_);
  std::vector<std::int64_t> picoseconds(rank_count, 0);
  picoseconds[static_cast<std::size_t>(comm_.rank())] = std::max<std::int64_t>(
      1, std::llround(1e12 * std::max(busy, 0.0) /
                      static_cast<double>(std::max<std::size_t>(owned_at_draw_, 1))));
  timed(waiting_seconds_, [&] {
    comm_.sum(picoseconds);
    return 0;
  });
  const bool first = cost_.empty();
  cost_.resize(rank_count);
  double speeds = 0.0;
  for (std::size_t r = 0; r < rank_count; ++r) {
    const auto measured = static_cast<double>(picoseconds[r]);
    cost_[r] = first ? measured : 0.75 * cost_[r] + 0.25 * measured;
    speeds += 1.0 / cost_[r];
  }
  std::vector<double> shares(rank_count);
  double sum = 0.0;
  for (std::size_t r = 0; r < rank_count; ++r) {
    shares[r] = std::clamp(1.0 / cost_[r] / speeds, 0.5 * equal[r], 2.0 * equal[r]);
    sum += shares[r];
  }
  for (double& share : shares) share /= sum;
  return shares;
}

// The one-process reorder is a stable sort by cell: by cell, then by the old order. Every cell
// lies in one slab, so this rank holds all of its cells' particles and can number them.
template <int Dim>
void SlabDecomposition<Dim>::renumber_in_cell_order(ParticleSet<Dim>& owned) {
  const std::size_t n = owned.size();
  std::vector<std::int64_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = CellList<Dim>::linear_index(
        CellList<Dim>::grid_coordinates(owned.position[i], origin_, inverse_cell_size_, dims_),
        dims_);
    if (cell[i] >= std::numeric_limits<std::int64_t>::max() / keys_per_cell) {
      throw std::length_error("decomposition: too many cells to number");
    }
  }
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(), [&](Index a, Index b) {
    return cell[a] != cell[b] ? cell[a] < cell[b] : key_[a] < key_[b];
  });
  std::vector<std::int64_t> renumbered(n);
  for (std::size_t k = 0; k < n; ++k) {
    const bool same_cell = k > 0 && cell[order[k]] == cell[order[k - 1]];
    const std::int64_t place = same_cell ? renumbered[k - 1] % keys_per_cell + 1 : 0;
    if (place >= keys_per_cell) throw std::length_error("decomposition: a cell holds too many");
    renumbered[k] = cell[order[k]] * keys_per_cell + place;
  }
  ParticleSet<Dim> sorted;
  owned.permute(order, sorted);
  owned = std::move(sorted);
  key_ = std::move(renumbered);
}

template <int Dim>
void SlabDecomposition<Dim>::redistribute(ParticleSet<Dim>& fluid, bool reorder,
                                          double reorder_radius, int cells_per_radius,
                                          double halo_reach) {
  const int ranks = comm_.size(), me = comm_.rank();
  const auto rank_count = static_cast<std::size_t>(ranks);

  // The owned rows, in their (global) order.
  std::vector<Index> own_rows;
  std::vector<std::int64_t> own_keys;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    if (!owned_[i]) continue;
    own_rows.push_back(static_cast<Index>(i));
    own_keys.push_back(key_[i]);
  }
  ParticleSet<Dim> owned;
  fluid.permute(own_rows, owned);
  const bool drawing = reorder || !slabs_drawn_;
  if (drawing) draw_slabs(owned, reorder_radius, cells_per_radius);

  // Migration: each owned particle to the rank whose slab holds its column.
  std::vector<ByteBuffer> outgoing(rank_count);
  std::vector<Index> kept;
  std::vector<std::int64_t> kept_keys;
  for (std::size_t i = 0; i < owned.size(); ++i) {
    const int to = owner_of_column(column(owned.position[i]));
    if (to == me) {
      kept.push_back(static_cast<Index>(i));
      kept_keys.push_back(own_keys[i]);
    } else {
      append_row(outgoing[static_cast<std::size_t>(to)], owned, i, own_keys[i]);
    }
  }
  migrated_ += owned.size() - kept.size();
  ParticleSet<Dim> staying;
  owned.permute(kept, staying);
  const std::vector<ByteBuffer> arrived = exchange(std::move(outgoing));
  for (int r = 0; r < ranks; ++r) {
    if (r != me) read_rows(arrived[static_cast<std::size_t>(r)], staying, kept_keys);
  }
  {
    const std::vector<Index> order = ascending_order(kept_keys);
    staying.permute(order, owned);
    key_ = permuted(kept_keys, order);
  }
  if (reorder) renumber_in_cell_order(owned);
  if (drawing) owned_at_draw_ = key_.size();

  // The halo: every owned particle within halo_reach of another rank's slab goes there, in
  // global order. Whole columns: a particle within the reach lies at most this many columns
  // outside the slab.
  const long reach_columns = static_cast<long>(std::ceil(halo_reach * inverse_cell_size_)) + 1;
  outgoing.assign(rank_count, {});
  std::vector<std::vector<std::int64_t>> sent_keys(rank_count);
  for (std::size_t i = 0; i < owned.size(); ++i) {
    const long c = column(owned.position[i]);
    for (int r = 0; r < ranks; ++r) {
      if (r == me) continue;
      const auto slot = static_cast<std::size_t>(r);
      const long first = r == 0 ? std::numeric_limits<long>::min() / 2 : first_column_[slot];
      const long end =
          r + 1 == ranks ? std::numeric_limits<long>::max() / 2 : first_column_[slot + 1];
      if (c < first - reach_columns || c >= end + reach_columns) continue;
      append_row(outgoing[slot], owned, i, key_[i]);
      sent_keys[slot].push_back(key_[i]);
    }
  }
  const std::vector<ByteBuffer> halo = exchange(std::move(outgoing));

  // Owned and halo rows merged in global order.
  std::vector<std::int64_t> keys = key_;
  std::vector<std::uint8_t> is_owned(keys.size(), 1);
  std::vector<std::vector<std::int64_t>> received_keys(rank_count);
  for (int r = 0; r < ranks; ++r) {
    if (r == me) continue;
    const std::size_t before = keys.size();
    read_rows(halo[static_cast<std::size_t>(r)], owned, keys);
    received_keys[static_cast<std::size_t>(r)].assign(keys.begin() + static_cast<long>(before),
                                                      keys.end());
  }
  is_owned.resize(keys.size(), 0);
  owned_count_ = key_.size();
  const std::vector<Index> order = ascending_order(keys);
  owned.permute(order, fluid);
  key_ = permuted(keys, order);
  owned_.resize(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) owned_[i] = is_owned[order[i]];

  // Which local rows go to (come from) each rank in a halo update.
  const auto local_row = [&](std::int64_t key) {
    return static_cast<Index>(std::lower_bound(key_.begin(), key_.end(), key) - key_.begin());
  };
  send_rows_.assign(rank_count, {});
  receive_rows_.assign(rank_count, {});
  for (std::size_t r = 0; r < rank_count; ++r) {
    for (const std::int64_t k : sent_keys[r]) send_rows_[r].push_back(local_row(k));
    for (const std::int64_t k : received_keys[r]) receive_rows_[r].push_back(local_row(k));
  }
}

template <int Dim>
template <class... Arrays>
void SlabDecomposition<Dim>::update_halo(Arrays&... arrays) const {
  const auto rank_count = static_cast<std::size_t>(comm_.size());
  std::vector<ByteBuffer> outgoing(rank_count);
  for (std::size_t r = 0; r < rank_count; ++r) {
    for (const Index i : send_rows_[r]) (append_bytes(outgoing[r], arrays[i]), ...);
  }
  const std::vector<ByteBuffer> incoming = exchange(std::move(outgoing));
  for (std::size_t r = 0; r < rank_count; ++r) {
    if (static_cast<int>(r) == comm_.rank()) continue;
    std::size_t offset = 0;
    for (const Index i : receive_rows_[r]) (read_bytes(incoming[r], offset, arrays[i]), ...);
  }
}

template <int Dim>
void SlabDecomposition<Dim>::update_halo_after_drift(ParticleSet<Dim>& fluid) const {
  update_halo(fluid.position, fluid.velocity, fluid.density, fluid.density_rate, fluid.pressure);
}

template <int Dim>
void SlabDecomposition<Dim>::update_halo_accelerations(ParticleSet<Dim>& fluid) const {
  update_halo(fluid.acceleration);
}

template <int Dim>
std::size_t SlabDecomposition<Dim>::halo_update_bytes() const {
  std::size_t rows = 0;
  for (const auto& r : send_rows_) rows += r.size();
  return rows * (2 * sizeof(VecD) + 3 * sizeof(double));
}

template <int Dim>
ParticleSet<Dim> SlabDecomposition<Dim>::gather(const ParticleSet<Dim>& fluid, int root) const {
  std::vector<ByteBuffer> outgoing(static_cast<std::size_t>(comm_.size()));
  ByteBuffer& rows = outgoing[static_cast<std::size_t>(root)];
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    if (owned_[i]) append_row(rows, fluid, i, key_[i]);
  }
  const std::vector<ByteBuffer> incoming = exchange(std::move(outgoing));
  ParticleSet<Dim> all, sorted;
  if (comm_.rank() != root) return all;
  std::vector<std::int64_t> keys;
  for (const ByteBuffer& from : incoming) read_rows(from, all, keys);
  all.permute(ascending_order(keys), sorted);
  return sorted;
}

template <int Dim>
void SlabDecomposition<Dim>::gather_wall_forces(const ParticleSet<Dim>& walls,
                                                ParticleSet<Dim>& whole, int root) const {
  std::vector<ByteBuffer> outgoing(static_cast<std::size_t>(comm_.size()));
  ByteBuffer& rows = outgoing[static_cast<std::size_t>(root)];
  for (std::size_t w = 0; w < walls.size(); ++w) {
    if (slabs_drawn_ && owner_of_column(column(walls.position[w])) != comm_.rank()) continue;
    append_bytes(rows, static_cast<std::uint32_t>(w));
    append_bytes(rows, walls.wall_force[w]);
  }
  const std::vector<ByteBuffer> incoming = exchange(std::move(outgoing));
  if (comm_.rank() != root) return;
  whole.wall_force.resize(walls.size());
  for (const ByteBuffer& from : incoming) {
    std::size_t offset = 0;
    while (offset < from.size()) {
      std::uint32_t w = 0;
      read_bytes(from, offset, w);
      read_bytes(from, offset, whole.wall_force.at(w));
    }
  }
}

template <int Dim>
std::vector<typename SlabDecomposition<Dim>::RankLoad> SlabDecomposition<Dim>::loads(
    int root) const {
  std::vector<ByteBuffer> outgoing(static_cast<std::size_t>(comm_.size()));
  const RankLoad mine{owned_count_,
                      halo_count(),
                      migrated_,
                      halo_update_bytes(),
                      sent_bytes_,
                      waiting_seconds_,
                      share_.empty() ? 0.0 : share_[static_cast<std::size_t>(comm_.rank())]};
  append_bytes(outgoing[static_cast<std::size_t>(root)], mine);
  const std::vector<ByteBuffer> incoming = exchange(std::move(outgoing));
  std::vector<RankLoad> all;
  if (comm_.rank() != root) return all;
  for (const ByteBuffer& from : incoming) {
    std::size_t offset = 0;
    all.emplace_back();
    read_bytes(from, offset, all.back());
  }
  return all;
}

template class SlabDecomposition<2>;
template class SlabDecomposition<3>;

}  // namespace sloshsph
