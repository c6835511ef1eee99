#include "sloshsph/rates.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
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

namespace sloshsph {
namespace {

// Kernel gradient factors (dW/dr)/r from squared distances, in place over an array. Same
// values as the kernels' factor(r) up to round-off, written without branches so that they
// vectorise (Eigen packets, or plain loops the compiler vectorises). W(0) is each kernel's
// normalisation sigma.
struct CubicSplineFactors {
  double inverse_h;
  double scale;  // sigma / h^2
  explicit CubicSplineFactors(const CubicSplineKernel<2>& k)
      : inverse_h(1.0 / k.h), scale(k.value(0.0) / (k.h * k.h)) {}
  explicit CubicSplineFactors(const CubicSplineKernel<3>& k)
      : inverse_h(1.0 / k.h), scale(k.value(0.0) / (k.h * k.h)) {}
  void operator()(double* values, std::size_t count) const;
};

// dW/dq = 3 max(1 - q, 0)^2 - 3/4 (2 - q)^2 over the whole support, one expression without
// branches, so that it runs in SIMD packets. At q = 0 (coincident particles) dW/dq is exactly
// 0, and so is the factor. Every operation is exactly rounded, so the Eigen packets (SSE2), the
// AVX2 lanes and the scalar tails give the same value for the same r^2.
constexpr double tiny_q = std::numeric_limits<double>::min();

void cubic_factors_baseline(double* values, std::size_t count, double inverse_h, double scale) {
  Eigen::Map<Eigen::ArrayXd> q(values, static_cast<Eigen::Index>(count));
  q = q.sqrt() * inverse_h;
  q = scale * (3.0 * (1.0 - q).max(0.0).square() - 0.75 * (2.0 - q).square()) / q.max(tiny_q);
}

#ifdef SLOSHSPH_AVX2_CLONES
__attribute__((target("avx2"))) void cubic_factors_avx2(double* values, std::size_t count,
                                                        double inverse_h, double scale) {
  const __m256d inv_h = _mm256_set1_pd(inverse_h), s = _mm256_set1_pd(scale);
  const __m256d one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0), three = _mm256_set1_pd(3.0),
                quarter3 = _mm256_set1_pd(0.75), zero = _mm256_setzero_pd(),
                tiny = _mm256_set1_pd(tiny_q);
  std::size_t k = 0;
  for (; k + 4 <= count; k += 4) {
    const __m256d q = _mm256_mul_pd(_mm256_sqrt_pd(_mm256_loadu_pd(values + k)), inv_h);
    const __m256d inner = _mm256_max_pd(_mm256_sub_pd(one, q), zero);
    const __m256d outer = _mm256_sub_pd(two, q);
    const __m256d dw = _mm256_sub_pd(_mm256_mul_pd(three, _mm256_mul_pd(inner, inner)),
                                     _mm256_mul_pd(quarter3, _mm256_mul_pd(outer, outer)));
    _mm256_storeu_pd(values + k, _mm256_div_pd(_mm256_mul_pd(s, dw), _mm256_max_pd(q, tiny)));
  }
  for (; k < count; ++k) {  // the same operations, one value at a time
    const double q = std::sqrt(values[k]) * inverse_h;
    const double inner = std::max(1.0 - q, 0.0), outer = 2.0 - q;
    values[k] = scale * (3.0 * (inner * inner) - 0.75 * (outer * outer)) / std::max(q, tiny_q);
  }
  // Clean upper halves before returning to SSE code: GCC leaves them dirty on a tail call, and
  // SSE code after dirty AVX state runs at half speed on some CPUs (seen on Zen 5).
  _mm256_zeroupper();
}
#endif

bool cpu_has_avx2() {
#ifdef SLOSHSPH_AVX2_CLONES
  static const bool has = __builtin_cpu_supports("avx2") && !std::getenv("SLOSHSPH_NO_AVX2");
  return has;
#else
  return false;
#endif
}

void CubicSplineFactors::operator()(double* values, std::size_t count) const {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2()) return cubic_factors_avx2(values, count, inverse_h, scale);
#endif
  cubic_factors_baseline(values, count, inverse_h, scale);
}

struct WendlandC2Factors {
  double half_inverse_h;
  double scale;  // -5 sigma / h^2
  explicit WendlandC2Factors(const WendlandC2Kernel<2>& k)
      : half_inverse_h(0.5 / k.h), scale(-5.0 * k.value(0.0) / (k.h * k.h)) {}
  explicit WendlandC2Factors(const WendlandC2Kernel<3>& k)
      : half_inverse_h(0.5 / k.h), scale(-5.0 * k.value(0.0) / (k.h * k.h)) {}
  void operator()(double* values, std::size_t count) const {
    Eigen::Map<Eigen::ArrayXd> r2(values, static_cast<Eigen::Index>(count));
    r2 = r2.sqrt() * half_inverse_h;  // now q / 2, below 1 for listed pairs
    for (std::size_t k = 0; k < count; ++k) {
      const double t = 1.0 - values[k];
      values[k] = scale * t * t * t;
    }
  }
};

template <int Dim>
auto factors_for(const CubicSplineKernel<Dim>& k) {
  return CubicSplineFactors(k);
}
template <int Dim>
auto factors_for(const WendlandC2Kernel<Dim>& k) {
  return WendlandC2Factors(k);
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

// Sum over a's neighbours of the pressure, artificial-viscosity and laminar terms (forces.hpp
// has them one by one; these are the same formulas with the shared factors taken once).
template <bool Artificial, bool Laminar, int Dim>
Vec<Dim> fluid_acceleration(std::size_t a, const typename NeighbourList<Dim>::Neighbours& list,
                            const FluidArrays<Dim>& f, const AccelerationCoefficients& c,
                            Vec<Dim> acceleration) {
  using VecD = Vec<Dim>;
  const VecD xa = f.x[a];
  const VecD va = f.v[a];
  const double rho_a = f.rho[a];
  const double pressure_a = f.pressure_over_rho2[a];
  const double inverse_rho_a = f.inverse_density[a];
  for (std::uint32_t k = 0; k < list.count; ++k) {
    const Index b = list.index[k];
    const double factor = list.factor[k];  // grad_a W = factor r_ab
    const VecD r_ab = xa - f.x[b];
    const VecD v_ab = va - f.v[b];
    const double m_b = f.m[b];
    double gradient_coefficient = -(pressure_a + f.pressure_over_rho2[b]);
    double velocity_coefficient = 0.0;
    if constexpr (Artificial || Laminar) {
      const double r2 = r_ab.squaredNorm();
      const double rho_sum = rho_a + f.rho[b];
      // One division serves both viscous terms: 1 / ((r2 + eps) (rho_a + rho_b)).
      const double inverse = 1.0 / ((r2 + c.eps2) * rho_sum);
      if constexpr (Artificial) {
        // Only approaching pairs (v.r < 0) feel artificial viscosity; (v.r - |v.r|) / 2 is
        // min(v.r, 0) exactly, without a branch.
        const double approach = v_ab.dot(r_ab);
        gradient_coefficient += c.artificial * (0.5 * (approach - std::abs(approach))) * inverse;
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

// 2-D pair sums four pairs at a time, in the lanes of GCC's generic vectors: the baseline
// x86-64 build splits each into two SSE2 halves, the AVX2 copy (chosen at run time where the CPU
// has it) holds one in a register. Pair k of a particle goes to lane k % 4 and the lanes are
// added in a fixed order at the end, so sums are reproducible and the same in both copies
// (no FMA contraction in either: AVX2 alone does not enable it). The last group is padded with
// the particle itself and a zero factor, which adds exactly zero.
using Lanes = double __attribute__((vector_size(4 * sizeof(double))));
constexpr std::uint32_t lane_count = 4;

#define SLOSHSPH_INLINE inline __attribute__((always_inline))

struct PairGroup {
  Index b[lane_count];
  Lanes factor;
};

SLOSHSPH_INLINE void load_group(const Index* index, const double* factor, std::uint32_t k,
                                std::uint32_t count, Index self, PairGroup& g) {
  if (k + lane_count <= count) {
    for (std::uint32_t j = 0; j < lane_count; ++j) g.b[j] = index[k + j];
    std::memcpy(&g.factor, factor + k, sizeof(Lanes));
  } else {
    double padded[lane_count];
    for (std::uint32_t j = 0; j < lane_count; ++j) {
      const bool listed = k + j < count;
      g.b[j] = listed ? index[k + j] : self;
      padded[j] = listed ? factor[k + j] : 0.0;
    }
    std::memcpy(&g.factor, padded, sizeof(Lanes));
  }
}

SLOSHSPH_INLINE void gather(const Vec<2>* v, const PairGroup& g, Lanes& x, Lanes& y) {
  const double* p0 = v[g.b[0]].data();
  const double* p1 = v[g.b[1]].data();
  const double* p2 = v[g.b[2]].data();
  const double* p3 = v[g.b[3]].data();
  x = Lanes{p0[0], p1[0], p2[0], p3[0]};
  y = Lanes{p0[1], p1[1], p2[1], p3[1]};
}

// Values are handed back through references: passing 32-byte vectors by value would change
// the calling convention between the two copies.
SLOSHSPH_INLINE void gather(const double* v, const PairGroup& g, Lanes& out) {
  out = Lanes{v[g.b[0]], v[g.b[1]], v[g.b[2]], v[g.b[3]]};
}

SLOSHSPH_INLINE double lane_sum(const Lanes& v) {  // in a fixed order
  return (v[0] + v[1]) + (v[2] + v[3]);
}

// The same terms as fluid_acceleration below, without the body force.
template <bool Artificial, bool Laminar>
SLOSHSPH_INLINE Vec<2> pair_acceleration_2d(std::size_t a, const Index* index, const double* factor,
                                            std::uint32_t count, const FluidArrays<2>& f,
                                            const AccelerationCoefficients& c) {
  const double xa = f.x[a][0], ya = f.x[a][1], vxa = f.v[a][0], vya = f.v[a][1];
  const double rho_a = f.rho[a], pressure_a = f.pressure_over_rho2[a];
  const double inverse_rho_a = f.inverse_density[a];
  Lanes ax = {}, ay = {};
  const Lanes zero = {};
  PairGroup g;
  for (std::uint32_t k = 0; k < count; k += lane_count) {
    load_group(index, factor, k, count, static_cast<Index>(a), g);
    Lanes xb, yb, vxb, vyb;
    gather(f.x, g, xb, yb);
    gather(f.v, g, vxb, vyb);
    const Lanes rx = xa - xb, ry = ya - yb;
    const Lanes vx = vxa - vxb, vy = vya - vyb;
    Lanes m_b, pressure_b;
    gather(f.m, g, m_b);
    gather(f.pressure_over_rho2, g, pressure_b);
    Lanes gradient_coefficient = -(pressure_a + pressure_b);
    Lanes velocity_coefficient = zero;
    if constexpr (Artificial || Laminar) {
      const Lanes r2 = rx * rx + ry * ry;
      Lanes rho_b;
      gather(f.rho, g, rho_b);
      const Lanes rho_sum = rho_a + rho_b;
      const Lanes inverse = 1.0 / ((r2 + c.eps2) * rho_sum);
      if constexpr (Artificial) {
        const Lanes approach = vx * rx + vy * ry;
        gradient_coefficient += c.artificial * (approach < zero ? approach : zero) * inverse;
      }
      if constexpr (Laminar) {
        Lanes inverse_rho_b;
        gather(f.inverse_density, g, inverse_rho_b);
        velocity_coefficient =
            c.laminar * g.factor * r2 * inverse * rho_sum * inverse_rho_a * inverse_rho_b;
      }
    }
    const Lanes radial = m_b * gradient_coefficient * g.factor;
    ax += radial * rx;
    ay += radial * ry;
    if constexpr (Laminar) {
      const Lanes tangential = m_b * velocity_coefficient;
      ax += tangential * vx;
      ay += tangential * vy;
    }
  }
  return Vec<2>(lane_sum(ax), lane_sum(ay));
}

struct DensityCoefficients {
  double diffusion;  // delta h c0 2
  double eps2;
  Vec<2> hydrostatic_gradient;
};

template <bool Diffuse>
SLOSHSPH_INLINE double pair_density_rate_2d(std::size_t a, const Index* index, const double* factor,
                                            std::uint32_t count, const Vec<2>* x, const Vec<2>* v,
                                            const double* rho, const double* m,
                                            const DensityCoefficients& c) {
  const double xa = x[a][0], ya = x[a][1], vxa = v[a][0], vya = v[a][1], rho_a = rho[a];
  const double gx = c.hydrostatic_gradient[0], gy = c.hydrostatic_gradient[1];
  Lanes rate = {};
  PairGroup g;
  for (std::uint32_t k = 0; k < count; k += lane_count) {
    load_group(index, factor, k, count, static_cast<Index>(a), g);
    Lanes xb, yb, vxb, vyb;
    gather(x, g, xb, yb);
    gather(v, g, vxb, vyb);
    const Lanes rx = xa - xb, ry = ya - yb;
    const Lanes vx = vxa - vxb, vy = vya - vyb;
    Lanes m_b;
    gather(m, g, m_b);
    rate += m_b * g.factor * (vx * rx + vy * ry);
    if constexpr (Diffuse) {
      Lanes rho_b;
      gather(rho, g, rho_b);
      const Lanes r2 = rx * rx + ry * ry;
      const Lanes difference = rho_a - rho_b - (gx * rx + gy * ry);
      rate += c.diffusion * difference * g.factor * r2 / (r2 + c.eps2) * (m_b / rho_b);
    }
  }
  return lane_sum(rate);
}

// One copy of each loop for the baseline target and one for AVX2; the hot pair sums are
// inlined into both.
template <bool Artificial, bool Laminar>
void acceleration_range_baseline(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                                 const FluidArrays<2>& f, const AccelerationCoefficients& c,
                                 Vec<2>* out) {
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    out[a] = pair_acceleration_2d<Artificial, Laminar>(a, n.index, n.factor, n.count, f, c);
  }
}
template <bool Diffuse>
void density_rate_range_baseline(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                                 const Vec<2>* x, const Vec<2>* v, const double* rho,
                                 const double* m, const DensityCoefficients& c, double* out) {
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    out[a] = pair_density_rate_2d<Diffuse>(a, n.index, n.factor, n.count, x, v, rho, m, c);
  }
}
#ifdef SLOSHSPH_AVX2_CLONES
template <bool Artificial, bool Laminar>
__attribute__((target("avx2"))) void acceleration_range_avx2(std::size_t first, std::size_t last,
                                                             const NeighbourList<2>& list,
                                                             const FluidArrays<2>& f,
                                                             const AccelerationCoefficients& c,
                                                             Vec<2>* out) {
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    out[a] = pair_acceleration_2d<Artificial, Laminar>(a, n.index, n.factor, n.count, f, c);
  }
}
template <bool Diffuse>
__attribute__((target("avx2"))) void density_rate_range_avx2(std::size_t first, std::size_t last,
                                                             const NeighbourList<2>& list,
                                                             const Vec<2>* x, const Vec<2>* v,
                                                             const double* rho, const double* m,
                                                             const DensityCoefficients& c,
                                                             double* out) {
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    out[a] = pair_density_rate_2d<Diffuse>(a, n.index, n.factor, n.count, x, v, rho, m, c);
  }
}
#endif

template <bool Artificial, bool Laminar>
void acceleration_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const FluidArrays<2>& f, const AccelerationCoefficients& c, Vec<2>* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2())
    return acceleration_range_avx2<Artificial, Laminar>(first, last, list, f, c, out);
#endif
  acceleration_range_baseline<Artificial, Laminar>(first, last, list, f, c, out);
}

template <bool Diffuse>
void density_rate_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const Vec<2>* x, const Vec<2>* v, const double* rho, const double* m,
                        const DensityCoefficients& c, double* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2())
    return density_rate_range_avx2<Diffuse>(first, last, list, x, v, rho, m, c, out);
#endif
  density_rate_range_baseline<Diffuse>(first, last, list, x, v, rho, m, c, out);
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
  const Kernel<Dim> kernel = make_kernel<Dim>(model_.kernel, model_.h);
  std::visit(
      [&](const auto& k) { neighbours_.refresh(fluid.position, k.support(), factors_for(k)); },
      kernel);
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
  const double diffusion_coefficient = 2.0 * model_.delta * model_.h * model_.c0;
  const double eps2 = 0.01 * model_.h * model_.h;
  // Hydrostatic density difference per unit r_ab (Fourtakas et al. 2019).
  const VecD hydrostatic_gradient = model_.hydrostatic_correction
                                        ? VecD(model_.rho0 * body_force / (model_.c0 * model_.c0))
                                        : VecD::Zero();
  const VecD* x = fluid.position.data();
  const VecD* v = fluid.velocity.data();
  const double* rho = fluid.density.data();
  const double* m = fluid.mass.data();
  double* density_rate = fluid.density_rate.data();

  if constexpr (Dim == 2) {
    const DensityCoefficients coefficients{diffusion_coefficient, eps2, hydrostatic_gradient};
    const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
    const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
#pragma omp parallel for schedule(static)
    for (std::size_t c = 0; c < chunk_count; ++c) {
      const std::size_t first = c * chunk_size, last = std::min(n, first + chunk_size);
      if (diffuse) {
        density_rate_range<true>(first, last, neighbours_, x, v, rho, m, coefficients,
                                 density_rate);
      } else {
        density_rate_range<false>(first, last, neighbours_, x, v, rho, m, coefficients,
                                  density_rate);
      }
    }
    return;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const auto list = neighbours_.of(a);
    const VecD xa = x[a];
    const VecD va = v[a];
    const double rho_a = rho[a];
    double rate = 0.0;
    for (std::uint32_t k = 0; k < list.count; ++k) {
      const Index b = list.index[k];
      const double factor = list.factor[k];
      const VecD r_ab = xa - x[b];
      const VecD v_ab = va - v[b];
      // Continuity: m_b v_ab . grad W.
      rate += m[b] * factor * v_ab.dot(r_ab);
      if (diffuse) {
        const double r2 = r_ab.squaredNorm();
        const double difference = rho_a - rho[b] - hydrostatic_gradient.dot(r_ab);
        rate += diffusion_coefficient * difference * factor * r2 / (r2 + eps2) * (m[b] / rho[b]);
      }
    }
    density_rate[a] = rate;
  }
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

  pressure_over_rho2_.resize(n);
  inverse_density_.resize(n);
  const double* rho = fluid.density.data();
  const double* p = fluid.pressure.data();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    inverse_density_[a] = 1.0 / rho[a];
    pressure_over_rho2_[a] = p[a] * inverse_density_[a] * inverse_density_[a];
  }

  const FluidArrays<Dim> arrays{
      fluid.position.data(), fluid.velocity.data(),      rho,
      fluid.mass.data(),     pressure_over_rho2_.data(), inverse_density_.data()};
  const VecD* xw = walls.position.data();
  const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  wall_contacts_.resize(chunk_count);

  // By chunks of the neighbour list, so that each chunk's wall contacts come out in fluid order.
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < chunk_count; ++c) {
    auto& contacts = wall_contacts_[c];
    contacts.clear();
    const std::size_t first = c * chunk_size, last = std::min(n, (c + 1) * chunk_size);
    if constexpr (Dim == 2) {
      // The fluid pairs of the whole chunk first (SIMD over pairs), then the walls.
      Vec<2>* out = fluid.acceleration.data();
      if (artificial && laminar) {
        acceleration_range<true, true>(first, last, neighbours_, arrays, coefficients, out);
      } else if (artificial) {
        acceleration_range<true, false>(first, last, neighbours_, arrays, coefficients, out);
      } else if (laminar) {
        acceleration_range<false, true>(first, last, neighbours_, arrays, coefficients, out);
      } else {
        acceleration_range<false, false>(first, last, neighbours_, arrays, coefficients, out);
      }
    }
    for (std::size_t a = first; a < last; ++a) {
      const auto list = neighbours_.of(a);
      VecD acceleration = body_force;
      if constexpr (Dim == 2) {
        acceleration += fluid.acceleration[a];
      } else if (artificial && laminar) {
        acceleration =
            fluid_acceleration<true, true, Dim>(a, list, arrays, coefficients, acceleration);
      } else if (artificial) {
        acceleration =
            fluid_acceleration<true, false, Dim>(a, list, arrays, coefficients, acceleration);
      } else if (laminar) {
        acceleration =
            fluid_acceleration<false, true, Dim>(a, list, arrays, coefficients, acceleration);
      } else {
        acceleration =
            fluid_acceleration<false, false, Dim>(a, list, arrays, coefficients, acceleration);
      }
      const VecD xa = arrays.x[a];
      const double m_a = arrays.m[a];
      wall_cells.for_each_candidate(xa, [&](Index w) {
        const VecD r_aw = xa - xw[w];
        const double r2 = r_aw.squaredNorm();
        if (r2 >= wall_r0_2 || r2 <= 0.0) return;
        const VecD push = wall.acceleration(r_aw, r2);
        acceleration += push;
        contacts.push_back({w, -m_a * push});
      });
      fluid.acceleration[a] = acceleration;
    }
  }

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
