// The force terms (forces.hpp) return vectors of lanes by value. They are always inlined into
// this file's loops, so no call ever crosses between the baseline and AVX2 copies, and GCC's
// note that such returns differ in ABI between the two targets does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"

#include "sloshsph/rates.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include "sloshsph/forces.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif
// The AVX2 copy relies on GCC's target pragma inlining the target-less terms of forces.hpp;
// clang (the fuzz builds) compiles the baseline copy only, which gives the same bits.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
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
// round-off, without branches. of_distance is written once for a double or a vector of lanes
// (each loop takes the square root its own way). W(0) is each kernel's normalisation sigma.
struct CubicSplineFactor {
  double inverse_h;
  double scale;  // sigma / h, sigma = W(0): the factor (dW/dr) / r is scale dW/dq / r
  template <int Dim>
  explicit CubicSplineFactor(const CubicSplineKernel<Dim>& k)
      : inverse_h(1.0 / k.h), scale(k.value(0.0) / k.h) {}
  // dW/dq = 3 max(1 - q, 0)^2 - 3/4 (2 - q)^2 over the whole support, over r through the
  // pair's inverse distance (shared with the Riemann term: one division). At
  // q = 0 (coincident particles) dW/dq is exactly 0, and so is the factor.
  template <class T>
  SLOSHSPH_INLINE T of_distance(const T& r, const T& inverse_r) const {
    const T zero{};
    const T q = r * inverse_h;
    T inner = 1.0 - q;
    inner = inner > zero ? inner : zero;
    const T outer = 2.0 - q;
    return scale * (3.0 * (inner * inner) - 0.75 * (outer * outer)) * inverse_r;
  }
  double operator()(double r2) const {
    const double r = std::sqrt(r2);
    return of_distance(r, inverse_distance(r));
  }
};

struct WendlandC2Factor {
  double half_inverse_h;
  double scale;  // -5 sigma / h^2
  template <int Dim>
  explicit WendlandC2Factor(const WendlandC2Kernel<Dim>& k)
      : half_inverse_h(0.5 / k.h), scale(-5.0 * k.value(0.0) / (k.h * k.h)) {}
  template <class T>
  SLOSHSPH_INLINE T of_distance(const T& r, const T& /*inverse_r*/) const {
    const T t = 1.0 - r * half_inverse_h;  // 1 - q / 2, positive in the support
    return scale * t * t * t;
  }
  double operator()(double r2) const {
    const double r = std::sqrt(r2);
    return of_distance(r, r);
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
  const Mat<Dim>* correction;        // L_a (kernel correction), or null
  const Vec<Dim>* density_gradient;  // <grad rho>_a^L (Antuono diffusion), or null
  const double* support_weight;      // 1 for a complete kernel support, 0 for a cut one
  const double* viscous_scale;       // ViscousCorrection's per-particle scale, or null
};

// Which density-diffusion difference a density loop forms (forces.hpp, DensityDiffusion):
// none; rho_a - rho_b - g_h . r_ab (Fourtakas; g_h zero without the hydrostatic correction);
// rho_a - rho_b - (G_a + G_b) . r_ab / 2 (Antuono, renormalised gradients).
enum class DiffusionLoop { none, hydrostatic, renormalised };

struct DensityTerms {
  ContinuityTerm continuity;
  DensityDiffusion diffusion;
};

template <int Dim>
PairScalars<double> momentum_scalars(const FluidArrays<Dim>& f, std::size_t a, Index b,
                                     const Vec<Dim>& r_ab, const Vec<Dim>& v_ab, double r2,
                                     double r, double inverse_r, double factor) {
  PairScalars<double> p{};
  p.r2 = r2;
  p.r = r;
  p.inverse_r = inverse_r;
  p.factor = factor;
  p.v_dot_r = v_ab.dot(r_ab);
  p.m_b = f.m[b];
  p.rho_a = f.rho[a];
  p.rho_b = f.rho[b];
  p.pressure_a = f.pressure_over_rho2[a];
  p.pressure_b = f.pressure_over_rho2[b];
  p.inverse_rho_a = f.inverse_density[a];
  p.inverse_rho_b = f.inverse_density[b];
  return p;
}

// Any dimension, one pair at a time: the sum over a's neighbours of the momentum terms
// (forces.hpp). Periodic: pair vectors are minimum images on the box's periodic axes
// (periodic runs take these loops in 2-D too). Corrected: the pressure term is the
// kernel-corrected one of the case's form (forces.hpp, CorrectedPressure), which keeps the pair
// forces equal and opposite (momentum, and the wall loads taken from it, are conserved).
template <Dissipation Damping, bool Laminar, int Dim, bool Periodic = false, bool Corrected = false,
          class Factor>
Vec<Dim> fluid_acceleration(std::size_t a, const typename NeighbourList<Dim>::Neighbours& list,
                            const FluidArrays<Dim>& f, const FluidMomentumTerms& terms,
                            const Factor& kernel, Vec<Dim> acceleration,
                            const PeriodicBox<Dim>& box = PeriodicBox<Dim>{}) {
  using VecD = Vec<Dim>;
  const VecD xa = f.x[a];
  const VecD va = f.v[a];
  for (std::uint32_t k = 0; k < list.count; ++k) {
    const Index b = list.index[k];
    const VecD r_ab = pair_vector<Periodic>(box, xa, f.x[b]);
    const VecD v_ab = va - f.v[b];
    const double r2 = r_ab.squaredNorm();
    const double r = std::sqrt(r2);
    const double inverse_r = inverse_distance(r);
    const double factor = kernel.of_distance(r, inverse_r);  // grad_a W = factor r_ab
    const PairScalars<double> p = momentum_scalars(f, a, b, r_ab, v_ab, r2, r, inverse_r, factor);
    const MomentumCoefficients<double> c = terms.coefficients<Damping, Laminar>(p);
    if constexpr (Corrected) {
      const VecD lr_a = f.correction[a] * r_ab, lr_b = f.correction[b] * r_ab;
      acceleration += terms.corrected_pressure.acceleration(p, lr_a, lr_b);
      if constexpr (Damping != Dissipation::none)
        acceleration += (p.m_b * c.artificial * factor) * r_ab;
    } else {
      double gradient = c.pressure;
      if constexpr (Damping != Dissipation::none) gradient += c.artificial;
      acceleration += (p.m_b * gradient * factor) * r_ab;
    }
    if constexpr (Laminar) {
      double velocity = p.m_b * c.velocity;
      if (f.viscous_scale)
        velocity *= ViscousCorrection::pair_scale(f.viscous_scale[a], f.viscous_scale[b]);
      acceleration += velocity * v_ab;
    }
  }
  return acceleration;
}

template <DiffusionLoop Diffuse, int Dim, bool Periodic = false, class Factor>
double fluid_density_rate(std::size_t a, const typename NeighbourList<Dim>::Neighbours& list,
                          const FluidArrays<Dim>& f, const DensityTerms& terms,
                          const Vec<Dim>& hydrostatic_gradient, const Factor& kernel,
                          const PeriodicBox<Dim>& box = PeriodicBox<Dim>{}) {
  using VecD = Vec<Dim>;
  const VecD xa = f.x[a];
  const VecD va = f.v[a];
  double rate = 0.0;
  for (std::uint32_t k = 0; k < list.count; ++k) {
    const Index b = list.index[k];
    const VecD r_ab = pair_vector<Periodic>(box, xa, f.x[b]);
    const VecD v_ab = va - f.v[b];
    PairScalars<double> p{};
    p.r2 = r_ab.squaredNorm();
    p.factor = kernel(p.r2);
    p.v_dot_r = v_ab.dot(r_ab);
    if (f.correction) {  // the continuity correction: its gradient's matrix (ContinuityTerm)
      const Mat<Dim> l =
          terms.continuity.correction == ContinuityCorrection::conjugate
              ? conjugate_matrix(terms.continuity.form, f.correction[a], f.correction[b])
              : f.correction[a];
      p.v_dot_r = v_ab.dot(l * r_ab);
    }
    p.m_b = f.m[b];
    p.rho_b = f.rho[b];
    p.volume_b = p.m_b / p.rho_b;
    rate += terms.continuity.density_rate(p);
    if constexpr (Diffuse != DiffusionLoop::none) {
      double difference = f.rho[a] - p.rho_b;
      if constexpr (Diffuse == DiffusionLoop::hydrostatic) {
        difference = difference - hydrostatic_gradient.dot(r_ab);
        rate += terms.diffusion.density_rate(p, difference);
      } else {
        difference = difference - 0.5 * (f.density_gradient[a] + f.density_gradient[b]).dot(r_ab);
        const double weight = std::min(f.support_weight[a], f.support_weight[b]);
        rate += weight * terms.diffusion.density_rate(p, difference);
      }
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
  packed_pressure,     // P / rho^2 (momentum rows); m / rho (density rows)
  packed_inverse_rho,  // 1 / rho (momentum rows); the support weight (density rows)
};
constexpr std::size_t packed_volume = packed_pressure;
constexpr std::size_t packed_support_weight = packed_inverse_rho;

struct PairGroup {
  Index b[lane_count];
  Lanes keep;  // 1 for listed pairs, 0 for the padding of a particle's last group
};

// Per-particle arrays the corrected acceleration lanes read besides the packed rows.
struct LaneExtras {
  const double* correction = nullptr;     // Mat<2> per particle, 4 doubles (kernel correction)
  const double* viscous_scale = nullptr;  // ViscousCorrection's scale, or null
};

}  // namespace

void PairFactorCache::prepare(const NeighbourList<2>& list) {
  if (slots_current_) return;
  const std::size_t n = list.particle_count();
  start_.resize(n);
  std::size_t slots = 0;
  for (std::size_t a = 0; a < n; ++a) {
    start_[a] = slots;
    slots += (list.of(a).count + lane_count - 1) / lane_count * lane_count;
  }
  // Room to align; grown by an eighth at a time (resize alone would double the capacity).
  if (slots + lane_count > storage_.capacity()) storage_.reserve(slots + lane_count + slots / 8);
  storage_.resize(slots + lane_count);
  const std::size_t misalignment = reinterpret_cast<std::uintptr_t>(storage_.data()) % 32;
  base_ = storage_.data() + (misalignment ? (32 - misalignment) / sizeof(double) : 0);
  slots_current_ = true;
  current = false;
}

namespace {

// The runs of rows in [first, last) that a decomposed rank owns (all of them when owned is
// null): a halo copy's rates are its owner's, which the halo update brings.
class OwnedRuns {
 public:
  OwnedRuns(std::size_t first, std::size_t last, const std::vector<std::uint8_t>* owned)
      : at_(first), last_(last), owned_(owned) {}
  bool next(std::size_t& begin, std::size_t& end) {
    if (owned_) {
      while (at_ < last_ && !(*owned_)[at_]) ++at_;
    }
    if (at_ >= last_) return false;
    begin = at_;
    if (owned_) {
      while (at_ < last_ && (*owned_)[at_]) ++at_;
    } else {
      at_ = last_;
    }
    end = at_;
    return true;
  }

 private:
  std::size_t at_, last_;
  const std::vector<std::uint8_t>* owned_;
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

template <Dissipation Damping, bool Laminar, bool Corrected, class Factor>
void acceleration_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const double* packed, const LaneExtras& extras, const FluidMomentumTerms& c,
                        const Factor& kernel, PairFactorCache& factors, Vec<2>* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2()) {
    avx2::acceleration_range<Damping, Laminar, Corrected>(first, last, list, packed, extras, c,
                                                          kernel, factors, out);
    return;
  }
#endif
  baseline::acceleration_range<Damping, Laminar, Corrected>(first, last, list, packed, extras, c,
                                                            kernel, factors, out);
}

template <bool Viscous, class Factor>
void moment_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                  const double* packed, const ViscousCorrection& viscous, const Factor& kernel,
                  double* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2()) {
    avx2::moment_range<Viscous>(first, last, list, packed, viscous, kernel, out);
    return;
  }
#endif
  baseline::moment_range<Viscous>(first, last, list, packed, viscous, kernel, out);
}

template <DiffusionLoop Diffuse, bool Cached, bool Corrected, class Factor>
void density_rate_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const double* packed, const double* gradient, const DensityTerms& c,
                        const Vec<2>& hydrostatic_gradient, const Factor& kernel,
                        const PairFactorCache& factors, const double* matrices, double* out) {
#ifdef SLOSHSPH_AVX2_CLONES
  if (cpu_has_avx2()) {
    avx2::density_rate_range<Diffuse, Cached, Corrected>(first, last, list, packed, gradient, c,
                                                         hydrostatic_gradient, kernel, factors,
                                                         matrices, out);
    return;
  }
#endif
  baseline::density_rate_range<Diffuse, Cached, Corrected>(
      first, last, list, packed, gradient, c, hydrostatic_gradient, kernel, factors, matrices, out);
}

// The density-rate lane loop for a run's two switches, chosen at run time. A table rather than
// nested generic lambdas: clang 14 loses those lambdas' captures inside an OpenMP region.
template <DiffusionLoop Diffuse, class Factor>
auto density_rate_range_for(bool cached, bool corrected) {
  using Range = decltype(&density_rate_range<Diffuse, false, false, Factor>);
  constexpr Range table[2][2] = {{&density_rate_range<Diffuse, false, false, Factor>,
                                  &density_rate_range<Diffuse, false, true, Factor>},
                                 {&density_rate_range<Diffuse, true, false, Factor>,
                                  &density_rate_range<Diffuse, true, true, Factor>}};
  return table[cached ? 1 : 0][corrected ? 1 : 0];
}

// Fills the packed rows from fluid: positions, velocities, masses and densities, and with
// Pressures also P / rho^2 and 1 / rho (without, m / rho and the support weight, 0 when
// support_weight is null). Returns the first row, aligned to 64 bytes.
template <bool Pressures>
double* pack_rows(const ParticleSet<2>& fluid, std::vector<double>& storage,
                  const double* support_weight = nullptr) {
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
      row[packed_volume] = m[a] / rho[a];  // the diffusion's V_b, divided once per particle
      row[packed_support_weight] = support_weight ? support_weight[a] : 0.0;
    }
  }
  return rows;
}

// Calls f with std::true_type or std::false_type: a run-time switch becomes a template
// argument, so that each combination of terms is compiled once and disabled terms cost nothing.
template <class F>
void with_flag(bool flag, F&& f) {
  if (flag) {
    f(std::true_type{});
  } else {
    f(std::false_type{});
  }
}

template <class F>
void with_dissipation(Dissipation d, F&& f) {
  switch (d) {
    case Dissipation::none:
      f(std::integral_constant<Dissipation, Dissipation::none>{});
      break;
    case Dissipation::monaghan:
      f(std::integral_constant<Dissipation, Dissipation::monaghan>{});
      break;
    case Dissipation::riemann:
      f(std::integral_constant<Dissipation, Dissipation::riemann>{});
      break;
  }
}

}  // namespace

// 0 at or below none_below, 1 at or above full_above, a smoothstep between.
double blend_weight(double value, double none_below, double full_above) {
  if (!(value > none_below)) return 0.0;
  const double s = std::min(1.0, (value - none_below) / (full_above - none_below));
  return s * s * (3.0 - 2.0 * s);
}

// The kernel-correction matrix of Bonet & Lok (1999, Comput. Methods Appl. Mech. Eng. 180,
// 97-115), L = M^-1 with M = sum_b V_b (x_b - x_a) (x) grad_a W_ab, which makes the gradient
// of any linear field exact. Where the support is cut (free surface, Lennard-Jones walls, which
// have no particles) M loses rank and its inverse grows without bound, so L blends to the
// identity (the plain SPH gradient) by the smallest eigenvalue of M: full correction at or
// above correction_full_above, none at or below correction_none_below, a smoothstep between.
template <int Dim>
KernelCorrection<Dim> kernel_correction_of(const Mat<Dim>& moment, const ModelParameters& model) {
  const Mat<Dim> identity = Mat<Dim>::Identity();
  if (!moment.allFinite()) return {identity, identity, 0.0, 0.0};
  double smallest;
  if constexpr (Dim == 2) {
    // The symmetric 2 x 2 case in closed form (once per particle and step: Eigen's solver
    // cost more than the pair sums).
    const double half_trace = 0.5 * (moment(0, 0) + moment(1, 1));
    const double half_difference = 0.5 * (moment(0, 0) - moment(1, 1));
    smallest = half_trace - std::hypot(half_difference, moment(0, 1));
  } else {
    Eigen::SelfAdjointEigenSolver<Mat<Dim>> eigen;
    eigen.computeDirect(moment, Eigen::EigenvaluesOnly);
    smallest = eigen.eigenvalues()[0];
  }
  if (!(smallest > model.correction_none_below)) return {identity, identity, 0.0, smallest};
  const double weight =
      blend_weight(smallest, model.correction_none_below, model.correction_full_above);
  const Mat<Dim> inverse = moment.inverse();
  return {identity + weight * (inverse - identity), inverse, weight, smallest};
}

template KernelCorrection<2> kernel_correction_of<2>(const Mat<2>&, const ModelParameters&);
template KernelCorrection<3> kernel_correction_of<3>(const Mat<3>&, const ModelParameters&);

template <int Dim>
void RateEvaluator<Dim>::build_neighbours(const ParticleSet<Dim>& fluid,
                                          const CellList<Dim>& fluid_cells, double skin) {
  if (!(skin >= 0.0)) throw std::invalid_argument("neighbour skin must be non-negative");
  skin_ = skin;
#ifdef SLOSHSPH_AVX2_CLONES
  if constexpr (Dim == 2) {
    if (cpu_has_avx2()) {
      neighbours_.build_candidates(fluid.position, fluid_cells, model_.support() + skin,
                                   avx2::compact_candidates);
      refresh_neighbours(fluid);
      return;
    }
  }
#endif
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
      pair_factors_.invalidate();
      update_corrections(fluid);
      return;
    }
  }
#endif
  neighbours_.refresh(fluid.position, model_.support());
  pair_factors_.invalidate();
  update_corrections(fluid);
}

template <int Dim>
bool RateEvaluator<Dim>::uses_corrections() const {
  return model_.kernel_correction || model_.shifting || model_.viscous_correction ||
         (model_.density_diffusion && model_.diffusion_form == DiffusionForm::antuono);
}

// L_a and the renormalised density gradient <grad rho>_a^L = M_a^-1 sum_b V_b (rho_b - rho_a)
// grad_a W_ab (Antuono et al. 2010) from the listed pairs: they depend on positions, masses
// and densities only, which the pair list's refresh sees as the next evaluations will.
template <int Dim>
void RateEvaluator<Dim>::update_corrections(const ParticleSet<Dim>& fluid) {
  if (!uses_corrections()) {
    correction_.clear();
    support_weight_.clear();
    smallest_moment_.clear();
    density_gradient_.clear();
    viscous_moments_ = {};
    viscous_scale_.clear();
    return;
  }
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  correction_.resize(n);
  support_weight_.resize(n);
  smallest_moment_.resize(n);
  density_gradient_.resize(n);
  viscous_scales_current_ = false;
  if (model_.viscous_correction) {
    viscous_moments_.matrix.resize(n);
    viscous_moments_.laplacian.resize(n);
  } else {
    viscous_moments_ = {};
  }
  const ViscousCorrection viscous{momentum_terms(model_).denominator.eps2};
  const Kernel<Dim> kernel_variant = make_kernel<Dim>(model_.kernel, model_.h);
  const bool periodic = box_.any();
  // From a particle's sums to its correction, support weight and renormalised gradient.
  auto finish = [&](std::size_t a, const Mat<Dim>& moment, const VecD& gradient,
                    double viscous_moment) {
    const KernelCorrection<Dim> correction = kernel_correction_of<Dim>(moment, model_);
    correction_[a] = correction.matrix;
    support_weight_[a] = correction.weight;
    smallest_moment_[a] = correction.smallest_eigenvalue;
    // The full inverse, not the blend: wherever diffusion acts at all (weight > 0) its
    // difference then vanishes for a linear density field.
    density_gradient_[a] = correction.inverse * gradient;
    if (!viscous_moments_.laplacian.empty()) {
      viscous_moments_.matrix[a] = moment;
      viscous_moments_.laplacian[a] = viscous_moment;
    }
  };
  if constexpr (Dim == 2) {
    if (!periodic) {
      // The sums four pairs at a time (rates_lanes.inc), then each particle's matrix work.
      const double* packed = pack_rows<false>(fluid, packed_);
      moment_sums_.resize(6 * n);
      const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
      const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
      const bool viscous_sums = !viscous_moments_.laplacian.empty();
      std::visit(
          [&](const auto& k) {
            const auto kernel = factor_for(k);
#pragma omp parallel for schedule(dynamic)
            for (std::size_t c = 0; c < chunk_count; ++c) {
              const std::size_t first = c * chunk_size, last = std::min(n, first + chunk_size);
              if (viscous_sums) {
                moment_range<true>(first, last, neighbours_, packed, viscous, kernel,
                                   moment_sums_.data());
              } else {
                moment_range<false>(first, last, neighbours_, packed, viscous, kernel,
                                    moment_sums_.data());
              }
              for (std::size_t a = first; a < last; ++a) {
                const double* sum = moment_sums_.data() + 6 * a;
                Mat<2> moment;
                moment << sum[0], sum[1], sum[1], sum[2];
                finish(a, moment, VecD(sum[3], sum[4]), sum[5]);
              }
            }
          },
          kernel_variant);
      return;
    }
  }
  std::visit(
      [&](const auto& k) {
        const auto kernel = factor_for(k);
        with_flag(periodic, [&](auto periodic_flag) {
          constexpr bool Periodic = decltype(periodic_flag)::value;
#pragma omp parallel for schedule(static)
          for (std::size_t a = 0; a < n; ++a) {
            const auto list = neighbours_.of(a);
            const VecD xa = fluid.position[a];
            const double rho_a = fluid.density[a];
            Mat<Dim> moment = Mat<Dim>::Zero();
            VecD gradient = VecD::Zero();
            double viscous_moment = 0.0;
            for (std::uint32_t j = 0; j < list.count; ++j) {
              const Index b = list.index[j];
              const VecD r_ab = pair_vector<Periodic>(box_, xa, fluid.position[b]);
              const double r2 = r_ab.squaredNorm();
              const double volume = fluid.mass[b] / fluid.density[b];
              const double factor = kernel(r2);
              const double volume_factor = volume * factor;
              moment -= volume_factor * (r_ab * r_ab.transpose());  // (x_b - x_a) (x) grad W
              gradient += (volume_factor * (fluid.density[b] - rho_a)) * r_ab;
              viscous_moment += viscous.moment(factor, r2, volume);
            }
            finish(a, moment, gradient, viscous_moment);
          }
        });
      },
      kernel_variant);
}

template <int Dim>
void RateEvaluator<Dim>::finish_viscous_correction() {
  const std::size_t n = viscous_moments_.laplacian.size();
  viscous_scale_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const Mat<Dim>& moment = viscous_moments_.matrix[a];
    double weight = 0.0;
    if (moment.allFinite()) {
      Eigen::SelfAdjointEigenSolver<Mat<Dim>> eigen;
      eigen.computeDirect(moment, Eigen::EigenvaluesOnly);
      weight = blend_weight(eigen.eigenvalues()[0], model_.viscous_correction_none_below,
                            model_.viscous_correction_full_above);
    }
    viscous_scale_[a] = ViscousCorrection::scale(viscous_moments_.laplacian[a], weight, Dim);
  }
  viscous_scales_current_ = true;
}

template <int Dim>
double RateEvaluator<Dim>::shift_positions(ParticleSet<Dim>& fluid, double dt) {
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  if (correction_.size() != n) throw std::logic_error("shifting: kernel corrections are stale");
  // Free-surface detection by the smallest eigenvalue of M (Marrone et al. 2010): below
  // `isolated` the particle is spray and stays put; below the full-correction threshold its
  // support is cut (free surface or wall) and it moves only along the surface.
  constexpr double isolated = 0.2;
  const double surface = model_.correction_full_above;
  const double max_shift = model_.shifting_max_over_dx * model_.dx;
  // Shifting coefficient D_a = A h |v_a| dt (Lind et al. 2012): a particle at rest stays, so
  // still water keeps its lattice; the shift scales with the distance the flow moves it.
  const double scale = model_.shifting_coefficient * model_.h * dt;
  shift_.assign(n, VecD::Zero());
  const bool correct_velocity = model_.shifting_corrects_velocity;
  if (correct_velocity) velocity_gradient_.assign(n, Mat<Dim>::Zero());
  const Kernel<Dim> kernel_variant = make_kernel<Dim>(model_.kernel, model_.h);
  std::visit(
      [&](const auto& k) {
        const auto kernel = factor_for(k);
        const double w_dx = k.value(model_.dx);  // the kernel at the lattice spacing
        with_flag(box_.any(), [&](auto periodic_flag) {
          constexpr bool Periodic = decltype(periodic_flag)::value;
#pragma omp parallel for schedule(static)
          for (std::size_t a = 0; a < n; ++a) {
            if (!(smallest_moment_[a] > isolated)) continue;
            const auto list = neighbours_.of(a);
            VecD concentration = VecD::Zero(), plain = VecD::Zero();
            Mat<Dim> velocity_sum = Mat<Dim>::Zero();  // sum_b V_b (v_b - v_a) (x) grad W_ab
            // The free-surface region: a cut support here or at a neighbour (within 2h of the
            // surface, where the kernel sum's gradient would push particles outward).
            bool near_surface = smallest_moment_[a] < surface;
            for (std::uint32_t j = 0; j < list.count; ++j) {
              const Index b = list.index[j];
              near_surface = near_surface || smallest_moment_[b] < surface;
              const VecD r_ab = pair_vector<Periodic>(box_, fluid.position[a], fluid.position[b]);
              const double r2 = r_ab.squaredNorm();
              const double volume = fluid.mass[b] / fluid.density[b];
              const double ratio = k.value(std::sqrt(r2)) / w_dx;
              const VecD gradient = (volume * kernel(r2)) * r_ab;  // V_b grad_a W_ab
              const double ratio2 = ratio * ratio;
              concentration += (1.0 + 0.2 * ratio2 * ratio2) * gradient;
              plain += gradient;
              if (correct_velocity)
                velocity_sum += (fluid.velocity[b] - fluid.velocity[a]) * gradient.transpose();
            }
            if (correct_velocity) velocity_gradient_[a] = velocity_sum * correction_[a].transpose();
            VecD dr = -(scale * fluid.velocity[a].norm()) * concentration;
            if (near_surface) {
              // Outward normal: against the corrected gradient of the kernel sum.
              const VecD inward = correction_[a] * plain;
              const double length = inward.norm();
              if (length > 0.0) {
                const VecD normal = -inward / length;
                dr -= dr.dot(normal) * normal;
              }
            }
            const double length = dr.norm();
            if (length > max_shift) dr *= max_shift / length;
            shift_[a] = dr;
          }
        });
      },
      kernel_variant);
  // The centre of gravity stays: take out the mass-weighted mean shift of the particles that
  // moved, from those same particles (spray and, say, a corner particle that did not move stay
  // put), serially in particle order so the sum does not depend on the threads.
  VecD mean = VecD::Zero();
  double mass = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    if (shift_[a] == VecD::Zero()) continue;
    mean += fluid.mass[a] * shift_[a];
    mass += fluid.mass[a];
  }
  if (mass > 0.0) mean /= mass;
  double largest = 0.0;
  VecD momentum_change = VecD::Zero();
  for (std::size_t a = 0; a < n; ++a) {
    if (shift_[a] == VecD::Zero()) continue;
    const VecD dr = shift_[a] - mean;
    fluid.position[a] += dr;
    if (!density_gradient_.empty()) fluid.density[a] += density_gradient_[a].dot(dr);
    if (correct_velocity) {
      const VecD dv = velocity_gradient_[a] * dr;
      fluid.velocity[a] += dv;
      momentum_change += fluid.mass[a] * dv;
    }
    largest = std::max(largest, dr.norm());
  }
  if (correct_velocity && mass > 0.0) {
    // The Taylor terms do not sum to zero on disordered particles: the moved ones give back
    // their mean change, so the total momentum is the one before the shift.
    const VecD mean_change = momentum_change / mass;
    for (std::size_t a = 0; a < n; ++a) {
      if (shift_[a] != VecD::Zero()) fluid.velocity[a] -= mean_change;
    }
  }
  return largest;
}

template <int Dim>
void RateEvaluator<Dim>::evaluate_density_rate(ParticleSet<Dim>& fluid,
                                               const Vec<Dim>& body_force) {
  using VecD = Vec<Dim>;
  const std::size_t n = fluid.size();
  if (neighbours_.particle_count() != n)
    throw std::logic_error("density rate: neighbour list is stale");
  const bool renormalised =
      model_.density_diffusion && model_.diffusion_form == DiffusionForm::antuono;
  const DiffusionLoop loop = !model_.density_diffusion ? DiffusionLoop::none
                             : renormalised            ? DiffusionLoop::renormalised
                                                       : DiffusionLoop::hydrostatic;
  if (renormalised && density_gradient_.size() != n)
    throw std::logic_error("density rate: renormalised density gradients are stale");
  const bool corrected =
      model_.kernel_correction && model_.continuity_correction != ContinuityCorrection::none;
  if (corrected && correction_.size() != n)
    throw std::logic_error("density rate: kernel corrections are stale");
  const DensityTerms terms{
      ContinuityTerm{corrected ? model_.continuity_correction : ContinuityCorrection::none,
                     model_.correction_form},
      DensityDiffusion{2.0 * model_.delta * model_.h * model_.c0, 0.01 * model_.h * model_.h}};
  // Hydrostatic density difference per unit r_ab (Fourtakas et al. 2019).
  const VecD hydrostatic_gradient = model_.hydrostatic_correction && !renormalised
                                        ? VecD(model_.rho0 * body_force / (model_.c0 * model_.c0))
                                        : VecD::Zero();
  const FluidArrays<Dim> arrays{fluid.position.data(),
                                fluid.velocity.data(),
                                fluid.density.data(),
                                fluid.mass.data(),
                                nullptr,
                                nullptr,
                                corrected ? correction_.data() : nullptr,
                                density_gradient_.empty() ? nullptr : density_gradient_.data(),
                                support_weight_.empty() ? nullptr : support_weight_.data(),
                                nullptr};
  double* density_rate = fluid.density_rate.data();
  const std::size_t chunk_size = NeighbourList<Dim>::chunk_size;
  const std::size_t chunk_count = (n + chunk_size - 1) / chunk_size;
  const Kernel<Dim> kernel_variant = make_kernel<Dim>(model_.kernel, model_.h);
  const bool periodic = box_.any();  // the one-pair-at-a-time loops, with minimum images

  // 2-D plain runs take the lane loops; Antuono's term reads the support weight from the
  // rows and the renormalised gradients from their own array.
  const double* packed = nullptr;
  const double* gradient = nullptr;
  if constexpr (Dim == 2) {
    if (!periodic) {
      packed = pack_rows<false>(fluid, packed_, renormalised ? support_weight_.data() : nullptr);
      if (renormalised && n > 0) gradient = density_gradient_.front().data();
    }
  }
  // The acceleration's kernel factors, when it has run on this list (so at these positions).
  const bool cached = packed && pair_factors_.current;
  // The corrected continuity's matrices (4 doubles each, column-major), or null.
  const double* matrices = corrected && n > 0 ? correction_.front().data() : nullptr;

  auto run = [&]<DiffusionLoop Loop>(const auto& kernel) {
  // Chunks go to whichever thread is free: each writes only its own particles, so the
  // results do not depend on who takes which, and a core slowed by other work takes fewer.
#pragma omp parallel for schedule(dynamic)
    for (std::size_t c = 0; c < chunk_count; ++c) {
      OwnedRuns runs(c * chunk_size, std::min(n, (c + 1) * chunk_size), owned_);
      for (std::size_t first = 0, last = 0; runs.next(first, last);) {
        if (periodic) {
          for (std::size_t a = first; a < last; ++a) {
            density_rate[a] = fluid_density_rate<Loop, Dim, true>(
                a, neighbours_.of(a), arrays, terms, hydrostatic_gradient, kernel, box_);
          }
        } else if constexpr (Dim == 2) {
          const auto range =
              density_rate_range_for<Loop, std::decay_t<decltype(kernel)>>(cached, corrected);
          range(first, last, neighbours_, packed, gradient, terms, hydrostatic_gradient, kernel,
                pair_factors_, matrices, density_rate);
        } else {
          for (std::size_t a = first; a < last; ++a) {
            density_rate[a] = fluid_density_rate<Loop, Dim>(a, neighbours_.of(a), arrays, terms,
                                                            hydrostatic_gradient, kernel);
          }
        }
      }
    }
  };
  std::visit(
      [&](const auto& k) {
        const auto kernel = factor_for(k);
        switch (loop) {
          case DiffusionLoop::none:
            run.template operator()<DiffusionLoop::none>(kernel);
            break;
          case DiffusionLoop::hydrostatic:
            run.template operator()<DiffusionLoop::hydrostatic>(kernel);
            break;
          case DiffusionLoop::renormalised:
            run.template operator()<DiffusionLoop::renormalised>(kernel);
            break;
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
  const bool corrected = model_.kernel_correction;
  if (corrected && correction_.size() != n)
    throw std::logic_error("acceleration: kernel corrections are stale");
  const LennardJonesWall wall{model_.wall_strength, model_.wall_r0};
  const double wall_r0_2 = model_.wall_r0 * model_.wall_r0;
  const FluidMomentumTerms terms = momentum_terms(model_);
  const Dissipation damping = model_.riemann        ? Dissipation::riemann
                              : model_.alpha != 0.0 ? Dissipation::monaghan
                                                    : Dissipation::none;
  const bool laminar = model_.mu != 0.0;
  const bool viscous_corrected = laminar && model_.viscous_correction;
  if (viscous_corrected && (!viscous_scales_current_ || viscous_scale_.size() != n))
    throw std::logic_error("acceleration: viscous corrections are stale");
  // 2-D runs take the lane loops; periodic and 3-D runs the one-pair loops.
  const bool lanes = Dim == 2 && !box_.any();

  const double* rho = fluid.density.data();
  const double* packed = nullptr;
  if constexpr (Dim == 2) {
    if (lanes) {
      packed = pack_rows<true>(fluid, packed_);
      pair_factors_.prepare(neighbours_);
    }
  }
  if (!lanes) {  // the one-pair-at-a-time loops read these
    pressure_over_rho2_.resize(n);
    inverse_density_.resize(n);
    const double* p = fluid.pressure.data();
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) {
      inverse_density_[a] = 1.0 / rho[a];
      pressure_over_rho2_[a] = p[a] * inverse_density_[a] * inverse_density_[a];
    }
  }

  const FluidArrays<Dim> arrays{fluid.position.data(),
                                fluid.velocity.data(),
                                rho,
                                fluid.mass.data(),
                                pressure_over_rho2_.data(),
                                inverse_density_.data(),
                                corrected ? correction_.data() : nullptr,
                                nullptr,
                                nullptr,
                                viscous_corrected ? viscous_scale_.data() : nullptr};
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
  const bool periodic = box_.any();

  // Wall candidates (the walls within wall_reach of each particle at the positions `from`, in
  // ascending wall order, so that the sums do not depend on the cells), then the body force
  // and the Lennard-Jones pushes added to the chunk's fluid accelerations, with the reactions
  // kept in fluid order.
  auto add_walls = [&](std::size_t c, std::size_t first, std::size_t last) {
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
  };

  std::visit(
      [&](const auto& k) {
        const auto kernel = factor_for(k);
        with_dissipation(damping, [&](auto damping_tag) {
          with_flag(laminar, [&](auto laminar_flag) {
            constexpr Dissipation A = decltype(damping_tag)::value;
            constexpr bool L = decltype(laminar_flag)::value;
            // One pair at a time, with minimum images (P) and corrected gradients (C).
            auto one_pair_loop = [&]<bool P, bool C>(std::size_t first, std::size_t last) {
              for (std::size_t a = first; a < last; ++a) {
                out[a] = fluid_acceleration<A, L, Dim, P, C>(a, neighbours_.of(a), arrays, terms,
                                                             kernel, VecD::Zero(), box_);
              }
            };
        // The fluid pairs of each chunk first, then its walls; by chunks of the neighbour
        // list, so that each chunk's wall contacts come out in fluid order. Handed out
        // dynamically, as in the density loop.
#pragma omp parallel for schedule(dynamic)
            for (std::size_t c = 0; c < chunk_count; ++c) {
              const std::size_t chunk_first = c * chunk_size;
              const std::size_t chunk_last = std::min(n, chunk_first + chunk_size);
              OwnedRuns runs(chunk_first, chunk_last, owned_);
              for (std::size_t first = 0, last = 0; runs.next(first, last);) {
                if (lanes) {
                  if constexpr (Dim == 2) {
                    const LaneExtras extras{corrected ? correction_[0].data() : nullptr,
                                            viscous_corrected ? viscous_scale_.data() : nullptr};
                    if (corrected) {
                      acceleration_range<A, L, true>(first, last, neighbours_, packed, extras,
                                                     terms, kernel, pair_factors_, out);
                    } else {
                      acceleration_range<A, L, false>(first, last, neighbours_, packed, extras,
                                                      terms, kernel, pair_factors_, out);
                    }
                  }
                } else if (periodic) {
                  if (corrected) {
                    one_pair_loop.template operator()<true, true>(first, last);
                  } else {
                    one_pair_loop.template operator()<true, false>(first, last);
                  }
                } else if (corrected) {
                  one_pair_loop.template operator()<false, true>(first, last);
                } else {
                  one_pair_loop.template operator()<false, false>(first, last);
                }
              }
              add_walls(c, chunk_first, chunk_last);
            }
          });
        });
      },
      kernel_variant);
  pair_factors_.current = lanes;

  // The same Lennard-Jones pairs seen from the wall side: the reaction on each wall particle,
  // summed serially in fluid order (few contacts; the order does not depend on the threads).
  std::fill(walls.wall_force.begin(), walls.wall_force.end(), VecD::Zero());
  for (const auto& contacts : wall_contacts_) {
    for (const WallContact& contact : contacts) walls.wall_force[contact.wall] += contact.force;
  }
}

template class RateEvaluator<2>;
template class RateEvaluator<3>;

std::string pair_loop_copies() {
  std::string text = std::to_string(lane_count) + " lanes: baseline";
#if defined(__AVX2__)
  text += " (AVX2)";
#elif defined(__SSE2__)
  text += " (SSE2)";
#endif
#ifdef SLOSHSPH_AVX2_CLONES
  text += " and AVX2";
#endif
  return text + "; " + (cpu_has_avx2() ? "AVX2" : "baseline") + " in use";
}

}  // namespace sloshsph
