#include "sloshsph/rates.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <variant>

#include "sloshsph/forces.hpp"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define SLOSHSPH_AVX2_CLONES 1
#endif

#define SLOSHSPH_INLINE inline __attribute__((always_inline))

namespace sloshsph {
namespace {

// Pair sums run four pairs at a time in the lanes of GCC's generic vectors: the baseline x86-64
// build splits each into two SSE2 halves, the AVX2 copy of the loops (chosen at run time where
// the CPU has it) holds one in a register. Pair k of a particle goes to lane k % 4 and the lanes
// are added in a fixed order at the end, so sums are reproducible and the same in both copies:
// every operation is exactly rounded and neither copy contracts to FMA (AVX2 alone has none).
using Lanes = double __attribute__((vector_size(4 * sizeof(double))));
using HalfLanes = double __attribute__((vector_size(2 * sizeof(double))));
constexpr std::uint32_t lane_count = 4;
constexpr double tiny_q = std::numeric_limits<double>::min();

bool cpu_has_avx2() {
#ifdef SLOSHSPH_AVX2_CLONES
  // SLOSHSPH_NO_AVX2 forces the baseline copy (for comparisons on one machine).
  static const bool has = __builtin_cpu_supports("avx2") && !std::getenv("SLOSHSPH_NO_AVX2");
  return has;
#else
  return false;
#endif
}

// Kernel gradient factors (dW/dr)/r from squared distances, computed in the pair loops (the
// neighbour list holds indices only). The same values as the kernels' factor(r) up to
// round-off, without branches; one value at a time or in lanes, with the same operations.
// W(0) is each kernel's normalisation sigma.
struct CubicSplineFactor {
  double inverse_h;
  double scale;  // sigma / h^2
  template <int Dim>
  explicit CubicSplineFactor(const CubicSplineKernel<Dim>& k)
      : inverse_h(1.0 / k.h), scale(k.value(0.0) / (k.h * k.h)) {}
  // dW/dq = 3 max(1 - q, 0)^2 - 3/4 (2 - q)^2 over the whole support. At q = 0 (coincident
  // particles) dW/dq is exactly 0, and so is the factor.
  double operator()(double r2) const {
    const double q = std::sqrt(r2) * inverse_h;
    const double inner = std::max(1.0 - q, 0.0), outer = 2.0 - q;
    return scale * (3.0 * (inner * inner) - 0.75 * (outer * outer)) / std::max(q, tiny_q);
  }
};

struct WendlandC2Factor {
  double half_inverse_h;
  double scale;  // -5 sigma / h^2
  template <int Dim>
  explicit WendlandC2Factor(const WendlandC2Kernel<Dim>& k)
      : half_inverse_h(0.5 / k.h), scale(-5.0 * k.value(0.0) / (k.h * k.h)) {}
  double operator()(double r2) const {
    const double t = 1.0 - std::sqrt(r2) * half_inverse_h;  // 1 - q / 2, positive in the support
    return scale * t * t * t;
  }
};

template <int Dim>
CubicSplineFactor factor_for(const CubicSplineKernel<Dim>& k) {
  return CubicSplineFactor(k);
}
template <int Dim>
WendlandC2Factor factor_for(const WendlandC2Kernel<Dim>& k) {
  return WendlandC2Factor(k);
}

// The fluid arrays a pair loop reads, as plain pointers.
template <int Dim>
struct FluidArrays {
  const Vec<Dim>* x;
  const Vec<Dim>* v;
  const double* rho;
  const double* m;
  const double* pressure_over_rho2;
  const double* inverse_density;
};

// Coefficients of the acceleration's pair terms. Zero coefficients are compiled out, so the
// common inviscid or AV-free cases skip the work.
struct AccelerationCoefficients {
  double artificial;  // 2 alpha c0 h: Pi_ab m_b = -artificial m_b min(v.r, 0) /
                      // ((r2+eps)(rho_a+rho_b))
  double laminar;     // 2 mu
  double eps2;        // 0.01 h^2, keeps 1 / r^2 finite
};

struct DensityCoefficients {
  double diffusion;  // 2 delta h c0
  double eps2;
};

// Any dimension, one pair at a time: the sum over a's neighbours of the pressure,
// artificial-viscosity and laminar terms (forces.hpp has them one by one; these are the same
// formulas with the shared factors taken once). Periodic: pair vectors are minimum images on
// the box's periodic axes (periodic runs take these loops in 2-D too).
template <bool Artificial, bool Laminar, int Dim, bool Periodic = false, class Factor>
Vec<Dim> fluid_acceleration(std::size_t a, const typename NeighbourList<Dim>::Neighbours& list,
                            const FluidArrays<Dim>& f, const AccelerationCoefficients& c,
                            const Factor& kernel, Vec<Dim> acceleration,
                            const PeriodicBox<Dim>& box = PeriodicBox<Dim>{}) {
  using VecD = Vec<Dim>;
  const VecD xa = f.x[a];
  const VecD va = f.v[a];
  const double rho_a = f.rho[a];
  const double pressure_a = f.pressure_over_rho2[a];
  const double inverse_rho_a = f.inverse_density[a];
  for (std::uint32_t k = 0; k < list.count; ++k) {
    const Index b = list.index[k];
    const VecD r_ab = pair_vector<Periodic>(box, xa, f.x[b]);
    const VecD v_ab = va - f.v[b];
    const double r2 = r_ab.squaredNorm();
    const double factor = kernel(r2);  // grad_a W = factor r_ab
    const double m_b = f.m[b];
    double gradient_coefficient = -(pressure_a + f.pressure_over_rho2[b]);
    double velocity_coefficient = 0.0;
    if constexpr (Artificial || Laminar) {
      const double rho_sum = rho_a + f.rho[b];
      // One division serves both viscous terms: 1 / ((r2 + eps) (rho_a + rho_b)).
      const double inverse = 1.0 / ((r2 + c.eps2) * rho_sum);
      if constexpr (Artificial) {
        // Only approaching pairs (v.r < 0) feel artificial viscosity.
        const double approach = v_ab.dot(r_ab);
        gradient_coefficient += c.artificial * std::min(approach, 0.0) * inverse;
      }
      if constexpr (Laminar) {
        velocity_coefficient =
            c.laminar * factor * r2 * inverse * rho_sum * inverse_rho_a * f.inverse_density[b];
      }
    }
    acceleration += (m_b * gradient_coefficient * factor) * r_ab;
    if constexpr (Laminar) acceleration += (m_b * velocity_coefficient) * v_ab;
  }
  return acceleration;
}

template <bool Diffuse, int Dim, bool Periodic = false, class Factor>
double fluid_density_rate(std::size_t a, const typename NeighbourList<Dim>::Neighbours& list,
                          const FluidArrays<Dim>& f, const DensityCoefficients& c,
                          const Vec<Dim>& hydrostatic_gradient, const Factor& kernel,
                          const PeriodicBox<Dim>& box = PeriodicBox<Dim>{}) {
  using VecD = Vec<Dim>;
  const VecD xa = f.x[a];
  const VecD va = f.v[a];
  const double rho_a = f.rho[a];
  double rate = 0.0;
  for (std::uint32_t k = 0; k < list.count; ++k) {
    const Index b = list.index[k];
    const VecD r_ab = pair_vector<Periodic>(box, xa, f.x[b]);
    const VecD v_ab = va - f.v[b];
    const double r2 = r_ab.squaredNorm();
    const double factor = kernel(r2);
    // Continuity: m_b v_ab . grad W.
    rate += f.m[b] * factor * v_ab.dot(r_ab);
    if constexpr (Diffuse) {
      const double difference = rho_a - f.rho[b] - hydrostatic_gradient.dot(r_ab);
      rate += c.diffusion * difference * factor * r2 / (r2 + c.eps2) * (f.m[b] / f.rho[b]);
    }
  }
  return rate;
}

// 2-D, four pairs at a time: the same loops compiled twice, for the baseline target and for
// AVX2 (rates_lanes.inc); the AVX2 copy runs where the CPU has it.
// The packed per-particle rows the 2-D lane loops read: one 64-byte line per fluid particle.
using LaneMask = long long __attribute__((vector_size(4 * sizeof(long long))));
constexpr std::size_t packed_row = 8;
enum PackedField : std::size_t {
  packed_x,
  packed_y,
  packed_vx,
  packed_vy,
  packed_m,
  packed_rho,
  packed_pressure,  // P / rho^2
  packed_inverse_rho,
};

struct PairGroup {
  Index b[lane_count];
  Lanes keep;  // 1 for listed pairs, 0 for the padding of a particle's last group
};

namespace baseline {
#define SLOSHSPH_LANES_AVX2 0
#include "rates_lanes.inc"
#undef SLOSHSPH_LANES_AVX2
}  // namespace baseline

#ifdef SLOSHSPH_AVX2_CLONES
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
#define SLOSHSPH_LANES_AVX2 1
#include "rates_lanes.inc"
#undef SLOSHSPH_LANES_AVX2
}  // namespace avx2
#pragma GCC pop_options
#endif

template <bool Artificial, bool Laminar, class Factor>
void acceleration_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const double* packed, const AccelerationCoefficients& c,
                        const Factor& kernel, Vec<2>* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2()) {
    avx2::acceleration_range<Artificial, Laminar>(first, last, list, packed, c, kernel, out);
    return;
  }
#endif
  baseline::acceleration_range<Artificial, Laminar>(first, last, list, packed, c, kernel, out);
}

template <bool Diffuse, class Factor>
void density_rate_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const double* packed, const DensityCoefficients& c,
                        const Vec<2>& hydrostatic_gradient, const Factor& kernel, double* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2()) {
    avx2::density_rate_range<Diffuse>(first, last, list, packed, c, hydrostatic_gradient, kernel,
                                      out);
    return;
  }
#endif
  baseline::density_rate_range<Diffuse>(first, last, list, packed, c, hydrostatic_gradient, kernel,
                                        out);
}

// Fills the packed rows from fluid: positions, velocities, masses and densities, and with
// Pressures also P / rho^2 and 1 / rho. Returns the first row, aligned to 64 bytes.
template <bool Pressures>
double* pack_rows(const ParticleSet<2>& fluid, std::vector<double>& storage) {
  const std::size_t n = fluid.size();
  storage.resize(packed_row * (n + 1));  // one row more leaves room to align
  const std::size_t misalignment = reinterpret_cast<std::uintptr_t>(storage.data()) % 64;
  double* rows = storage.data() + (misalignment ? (64 - misalignment) / sizeof(double) : 0);
  const Vec<2>* x = fluid.position.data();
  const Vec<2>* v = fluid.velocity.data();
  const double* m = fluid.mass.data();
  const double* rho = fluid.density.data();
  const double* p = fluid.pressure.data();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    double* row = rows + packed_row * a;
    row[packed_x] = x[a][0];
    row[packed_y] = x[a][1];
    row[packed_vx] = v[a][0];
    row[packed_vy] = v[a][1];
    row[packed_m] = m[a];
    row[packed_rho] = rho[a];
    if constexpr (Pressures) {
      const double inverse = 1.0 / rho[a];
      row[packed_pressure] = p[a] * inverse * inverse;
      row[packed_inverse_rho] = inverse;
    } else {
      row[packed_pressure] = 0.0;
      row[packed_inverse_rho] = 0.0;
    }
  }
  return rows;
}

}  // namespace

template <int Dim>
void RateEvaluator<Dim>::build_neighbours(const ParticleSet<Dim>& fluid,
                                          const CellList<Dim>& fluid_cells, double skin) {
  if (!(skin >= 0.0)) throw std::invalid_argument("neighbour skin must be non-negative");
  skin_ = skin;
  neighbours_.build_candidates(fluid.position, fluid_cells, model_.support() + skin);
  refresh_neighbours(fluid);
}

template <int Dim>
void RateEvaluator<Dim>::refresh_neighbours(const ParticleSet<Dim>& fluid) {
  if (neighbours_.particle_count() != fluid.size())
    throw std::logic_error("neighbour refresh: candidates are stale");
#ifdef SLOSHSPH_AVX2_CLONES
  if constexpr (Dim == 2) {
    if (cpu_has_avx2()) {
      neighbours_.refresh(fluid.position, model_.support(), avx2::compact_candidates);
      return;
    }
  }
#endif
  neighbours_.refresh(fluid.position, model_.support());
}

template <int Dim>
void RateEvaluator<Dim>::evaluate_density_rate(ParticleSet<Dim>& fluid,
                                               const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  if (neighbours_.particle_count() != n)
    throw std::logic_error("density rate: neighbour list is stale");
  const bool diffuse = model_.density_diffusion;
  // delta h c0 2 (rho_a - rho_b - hydrostatic) (r . grad W) / (r2 + eps) m_b / rho_b.
  const DensityCoefficients coefficients{2.0 * model_.delta * model_.h * model_.c0,
                                         0.01 * model_.h * model_.h};
  // Hydrostatic density difference per unit r_ab (Fourtakas et al. 2019).
  const VecD hydrostatic_gradient = model_.hydrostatic_correction
                                        ? VecD(model_.rho0 * body_force / (model_.c0 * model_.c0))
                                        : VecD::Zero();
  const FluidArrays<Dim> arrays{fluid.position.data(),
                                fluid.velocity.data(),
                                fluid.density.data(),
                                fluid.mass.data(),
                                nullptr,
                                nullptr};
  double* density_rate = fluid.density_rate.data();
  const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  const Kernel<Dim> kernel_variant = make_kernel<Dim>(model_.kernel, model_.h);
  const bool periodic = box_.any();  // the one-pair-at-a-time loops, with minimum images

  const double* packed = nullptr;
  if constexpr (Dim == 2) packed = pack_rows<false>(fluid, packed_);
  std::visit(
      [&](const auto& k) {
        const auto kernel = factor_for(k);
#pragma omp parallel for schedule(static)
        for (std::size_t c = 0; c < chunk_count; ++c) {
          const std::size_t first = c * chunk_size, last = std::min(n, first + chunk_size);
          if (periodic) {
            for (std::size_t a = first; a < last; ++a) {
              density_rate[a] = diffuse ? fluid_density_rate<true, Dim, true>(
                                              a, neighbours_.of(a), arrays, coefficients,
                                              hydrostatic_gradient, kernel, box_)
                                        : fluid_density_rate<false, Dim, true>(
                                              a, neighbours_.of(a), arrays, coefficients,
                                              hydrostatic_gradient, kernel, box_);
            }
          } else if constexpr (Dim == 2) {
            if (diffuse) {
              density_rate_range<true>(first, last, neighbours_, packed, coefficients,
                                       hydrostatic_gradient, kernel, density_rate);
            } else {
              density_rate_range<false>(first, last, neighbours_, packed, coefficients,
                                        hydrostatic_gradient, kernel, density_rate);
            }
          } else {
            for (std::size_t a = first; a < last; ++a) {
              density_rate[a] =
                  diffuse
                      ? fluid_density_rate<true, Dim>(a, neighbours_.of(a), arrays, coefficients,
                                                      hydrostatic_gradient, kernel)
                      : fluid_density_rate<false, Dim>(a, neighbours_.of(a), arrays, coefficients,
                                                       hydrostatic_gradient, kernel);
            }
          }
        }
      },
      kernel_variant);
}

template <int Dim>
void RateEvaluator<Dim>::evaluate_acceleration(ParticleSet<Dim>& fluid, ParticleSet<Dim>& walls,
                                               const CellList<Dim>& wall_cells,
                                               const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  if (neighbours_.particle_count() != n)
    throw std::logic_error("acceleration: neighbour list is stale");
  const LennardJonesWall wall{model_.wall_strength, model_.wall_r0};
  const double wall_r0_2 = model_.wall_r0 * model_.wall_r0;
  const AccelerationCoefficients coefficients{2.0 * model_.alpha * model_.c0 * model_.h,
                                              2.0 * model_.mu, 0.01 * model_.h * model_.h};
  const bool artificial = model_.alpha != 0.0;
  const bool laminar = model_.mu != 0.0;

  const double* rho = fluid.density.data();
  const double* packed = nullptr;
  if constexpr (Dim == 2) {
    packed = pack_rows<true>(fluid, packed_);
  }
  if (Dim != 2 || box_.any()) {  // the one-pair-at-a-time loops (3-D, periodic) read these
    pressure_over_rho2_.resize(n);
    inverse_density_.resize(n);
    const double* p = fluid.pressure.data();
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) {
      inverse_density_[a] = 1.0 / rho[a];
      pressure_over_rho2_[a] = p[a] * inverse_density_[a] * inverse_density_[a];
    }
  }

  const FluidArrays<Dim> arrays{
      fluid.position.data(), fluid.velocity.data(),      rho,
      fluid.mass.data(),     pressure_over_rho2_.data(), inverse_density_.data()};
  const VecD* xw = walls.position.data();
  const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  wall_contacts_.resize(chunk_count);
  // The wall candidates of the neighbour list's build serve while it does: walls do not move,
  // and no fluid particle has moved half the skin since (the cells must reach that far).
  // Otherwise they are found anew, within the wall range, at the current positions.
  const double reuse_reach = model_.wall_r0 + 0.5 * skin_;
  const bool reuse_walls = skin_ > 0.0 && wall_cells.cell_size() >= reuse_reach;
  const bool rebuild_walls = !reuse_walls || wall_candidates_build_ != neighbours_.build_count() ||
                             wall_candidates_walls_ != walls.size() ||
                             wall_candidate_end_.size() != n;
  const double wall_reach = reuse_walls ? reuse_reach : model_.wall_r0;
  const double wall_reach2 = wall_reach * wall_reach;
  const VecD* from = reuse_walls ? neighbours_.reference_positions().data() : arrays.x;
  if (rebuild_walls) {
    wall_candidates_.resize(chunk_count);
    wall_candidate_end_.resize(n);
    wall_candidates_build_ = reuse_walls ? neighbours_.build_count() : 0;
    wall_candidates_walls_ = walls.size();
  }
  VecD* out = fluid.acceleration.data();
  const Kernel<Dim> kernel_variant = make_kernel<Dim>(model_.kernel, model_.h);
  const bool periodic = box_.any();  // the one-pair-at-a-time loops, with minimum images

  std::visit(
      [&](const auto& k) {
        const auto kernel = factor_for(k);
        auto periodic_acceleration = [&](std::size_t a) {
          const auto list = neighbours_.of(a);
          const VecD zero = VecD::Zero();
          if (artificial && laminar)
            return fluid_acceleration<true, true, Dim, true>(a, list, arrays, coefficients, kernel,
                                                             zero, box_);
          if (artificial)
            return fluid_acceleration<true, false, Dim, true>(a, list, arrays, coefficients, kernel,
                                                              zero, box_);
          if (laminar)
            return fluid_acceleration<false, true, Dim, true>(a, list, arrays, coefficients, kernel,
                                                              zero, box_);
          return fluid_acceleration<false, false, Dim, true>(a, list, arrays, coefficients, kernel,
                                                             zero, box_);
        };
    // The fluid pairs of each chunk first, then its walls; by chunks of the neighbour list,
    // so that each chunk's wall contacts come out in fluid order.
#pragma omp parallel for schedule(static)
        for (std::size_t c = 0; c < chunk_count; ++c) {
          const std::size_t first = c * chunk_size, last = std::min(n, first + chunk_size);
          if (periodic) {
            for (std::size_t a = first; a < last; ++a) out[a] = periodic_acceleration(a);
          } else if constexpr (Dim == 2) {
            if (artificial && laminar) {
              acceleration_range<true, true>(first, last, neighbours_, packed, coefficients, kernel,
                                             out);
            } else if (artificial) {
              acceleration_range<true, false>(first, last, neighbours_, packed, coefficients,
                                              kernel, out);
            } else if (laminar) {
              acceleration_range<false, true>(first, last, neighbours_, packed, coefficients,
                                              kernel, out);
            } else {
              acceleration_range<false, false>(first, last, neighbours_, packed, coefficients,
                                               kernel, out);
            }
          } else {
            const VecD zero = VecD::Zero();
            for (std::size_t a = first; a < last; ++a) {
              const auto list = neighbours_.of(a);
              if (artificial && laminar) {
                out[a] = fluid_acceleration<true, true, Dim>(a, list, arrays, coefficients, kernel,
                                                             zero);
              } else if (artificial) {
                out[a] = fluid_acceleration<true, false, Dim>(a, list, arrays, coefficients, kernel,
                                                              zero);
              } else if (laminar) {
                out[a] = fluid_acceleration<false, true, Dim>(a, list, arrays, coefficients, kernel,
                                                              zero);
              } else {
                out[a] = fluid_acceleration<false, false, Dim>(a, list, arrays, coefficients,
                                                               kernel, zero);
              }
            }
          }
          // Wall candidates: the walls within wall_reach of each particle at the positions
          // `from`, in ascending wall order (so that the sums do not depend on the cells).
          std::vector<Index>& candidates = wall_candidates_[c];
          if (rebuild_walls) {
            candidates.clear();
            for (std::size_t a = first; a < last; ++a) {
              const VecD xa = from[a];
              const std::size_t begin = candidates.size();
              wall_cells.for_each_candidate(xa, [&](Index w) {
                const VecD r_aw = periodic ? box_.displacement(xa, xw[w]) : VecD(xa - xw[w]);
                if (r_aw.squaredNorm() < wall_reach2) candidates.push_back(w);
              });
              std::sort(candidates.begin() + static_cast<std::ptrdiff_t>(begin), candidates.end());
              wall_candidate_end_[a] = static_cast<std::uint32_t>(candidates.size());
            }
          }
          auto& contacts = wall_contacts_[c];
          contacts.clear();
          std::uint32_t k = 0;
          for (std::size_t a = first; a < last; ++a) {
            VecD acceleration = body_force + out[a];
            const VecD xa = arrays.x[a];
            const double m_a = arrays.m[a];
            for (const std::uint32_t end = wall_candidate_end_[a]; k < end; ++k) {
              const Index w = candidates[k];
              const VecD r_aw = periodic ? box_.displacement(xa, xw[w]) : VecD(xa - xw[w]);
              const double r2 = r_aw.squaredNorm();
              if (r2 >= wall_r0_2 || r2 <= 0.0) continue;
              const VecD push = wall.acceleration(r_aw, r2);
              acceleration += push;
              contacts.push_back({w, -m_a * push});
            }
            out[a] = acceleration;
          }
        }
      },
      kernel_variant);

  // The same Lennard-Jones pairs seen from the wall side: the reaction on each wall particle,
  // summed serially in fluid order (few contacts; the order does not depend on the threads).
  std::fill(walls.wall_force.begin(), walls.wall_force.end(), VecD::Zero());
  for (const auto& contacts : wall_contacts_) {
    for (const WallContact& contact : contacts) walls.wall_force[contact.wall] += contact.force;
  }
}

template class RateEvaluator<2>;
template class RateEvaluator<3>;

}  // namespace sloshsph
