#pragma once
// Force terms as small composable pieces, each written once. A term holds only its own
// coefficients and turns the scalars of one pair (a, b), PairScalars<T>, into coefficients of
// a's rates. T is the loop's arithmetic type: double in the one-pair-at-a-time loops (any
// dimension, periodic, boundary particles) and four-lane SIMD vectors in the 2-D lane loops,
// so every loop instantiates the same formulas. The loops form the pair geometry (r_ab, v_ab,
// the kernel factor) in their own representation and apply the coefficients:
//   grad_a W_ab = factor r_ab; acceleration += m_b (gradient factor r_ab + velocity v_ab).
// Selects use `x < y ? x : y`, which GCC evaluates lane by lane on vectors; operations are
// exactly rounded and never contracted, so each copy gives the same bits.
#include <cmath>
#include <vector>

#include "sloshsph/model.hpp"
#include "sloshsph/types.hpp"

#define SLOSHSPH_TERM inline __attribute__((always_inline))

namespace sloshsph {

template <class T>
struct PairScalars {
  T r2;         // |x_a - x_b|^2
  T r;          // |x_a - x_b| (momentum terms only)
  T inverse_r;  // 1 / max(r, 1e-300), shared by the kernel factor and the Riemann term
  T factor;     // (dW/dr) / r: grad_a W_ab = factor r_ab
  T v_dot_r;    // (v_a - v_b) . (x_a - x_b)
  T m_b, rho_a, rho_b;
  T volume_b;                // m_b / rho_b (density terms only)
  T pressure_a, pressure_b;  // P / rho^2 (momentum terms only)
  T inverse_rho_a, inverse_rho_b;
};

// 1 / r, finite at r = 0 (coincident particles, where every term it enters has a zero factor).
template <class T>
SLOSHSPH_TERM T inverse_distance(const T& r) {
  const T tiny = T{} + 1e-300;
  return 1.0 / (r > tiny ? r : tiny);
}

template <class T>
SLOSHSPH_TERM T negative_part(const T& x) {
  const T zero{};
  return x < zero ? x : zero;
}

// Continuity (Monaghan 1994): drho_a/dt = sum_b m_b v_ab . grad W.
// With the continuity correction (model.continuity_correction) the loops hand it v_dot_r =
// (v_a - v_b) . (L r_ab) with a corrected gradient's matrix L (corrected_approach), the
// gradient renormalised as in the pressure term (Oger, Doring, Alessandrini & Ferrant 2007,
// J. Comput. Phys. 225, 1472-1492):
// - consistent: L = L_a, so a linear velocity field gives exactly its divergence wherever
//   L_a = M_a^-1. The plain sum's first-moment error has a mean on particles that a strain
//   has ordered: in a periodic Taylor-Green vortex the total volume sum m / rho drifted by
//   0.25 % and the background pressure it set drained the vortex, a 0.4 % fast decay at
//   every resolution (README). It is not the pressure term's conjugate, so the pair's energy
//   exchange is not exact.
// - conjugate: L = (L_a + L_b) / 2 with the mean pressure form, L_b with the reverse one
//   (CorrectedPressure): the gradient for which sum_a m_a v_a . a_a (pressure) equals
//   -sum_a m_a P_a / rho_a^2 drho_a/dt, so kinetic and elastic energy trade exactly, as in
//   plain SPH; a linear field's divergence is exact only where L varies linearly.
struct ContinuityTerm {
  ContinuityCorrection correction = ContinuityCorrection::none;
  CorrectionForm form = CorrectionForm::mean;  // the pressure term's, for conjugate
  template <class T>
  SLOSHSPH_TERM T density_rate(const PairScalars<T>& p) const {
    return p.m_b * p.factor * p.v_dot_r;
  }
};
// The conjugate correction's matrix for the pair, elementwise on either loop's type (a whole
// Mat<Dim>, or one entry at a time): (L_a + L_b) / 2 with the mean form, L_b with the reverse.
template <class A, class B>
SLOSHSPH_TERM B conjugate_matrix(CorrectionForm form, const A& la, const B& lb) {
  return form == CorrectionForm::mean ? B(0.5 * (la + lb)) : lb;
}
// (v_a - v_b) . (L r_ab), L = (l00, l01; l10, l11), for ContinuityTerm.
template <class T, class M>
SLOSHSPH_TERM T corrected_approach(const M& l00, const M& l10, const M& l01, const M& l11,
                                   const T& vx, const T& vy, const T& rx, const T& ry) {
  return vx * (l00 * rx + l01 * ry) + vy * (l10 * rx + l11 * ry);
}

// Symmetric pressure gradient (Monaghan 1994): -m_b (P_a/rho_a^2 + P_b/rho_b^2) grad W. The
// coefficient multiplies m_b times the pair's gradient (with kernel correction, the corrected
// one, KernelCorrection).
struct PressureTerm {
  template <class T>
  SLOSHSPH_TERM T gradient(const PairScalars<T>& p) const {
    return -(p.pressure_a + p.pressure_b);
  }
};

// A vector of the loop's number type for terms that act along other directions than r_ab:
// Eigen's Vec<Dim> in the one-pair loops, two lanes in the 2-D lane loops.
template <class T>
struct LaneVector2 {
  T x, y;
};
template <class T>
SLOSHSPH_TERM LaneVector2<T> operator+(const LaneVector2<T>& a, const LaneVector2<T>& b) {
  return {a.x + b.x, a.y + b.y};
}
template <class T>
SLOSHSPH_TERM LaneVector2<T> operator*(const LaneVector2<T>& a, const T& s) {
  return {a.x * s, a.y * s};
}

// The kernel-corrected pressure acceleration of one pair, from the corrected directions
// lr_a = L_a r_ab and lr_b = L_b r_ab (L the blended correction matrices, KernelCorrection),
// so that grad_a W corrected by L is factor L r_ab. Both forms are antisymmetric in (a, b): the
// pair forces stay equal and opposite.
// - mean: -(P_a / rho_a^2 + P_b / rho_b^2) (L_a + L_b) / 2 grad W. Neither its zero- nor its
//   first-order part is exact on disordered particles.
// - reverse: -(P_a / rho_a^2 L_b + P_b / rho_b^2 L_a) grad W, the reverse kernel gradient
//   correction of Zhang, Adams & Hu (2025, Comput. Methods Appl. Mech. Eng., "Towards high-order
//   consistency and convergence of conservative SPH approximations", arXiv:2406.02576). A
//   linear field P_b = P_a + G . (x_b - x_a) leaves P_a sum_b V_b (L_a + L_b) grad W + L_a M_a G:
//   the gradient term is exact (L_a M_a = I) and the rest, the zero-order residue, vanishes on
//   particles relaxed to it.
struct CorrectedPressure {
  CorrectionForm form;
  template <class T, class V>
  SLOSHSPH_TERM V acceleration(const PairScalars<T>& p, const V& lr_a, const V& lr_b) const {
    if (form == CorrectionForm::reverse)
      return V(lr_b * p.pressure_a + lr_a * p.pressure_b) * T(-p.m_b * p.factor);
    return V(lr_a + lr_b) * T(0.5 * p.factor * p.m_b * PressureTerm{}.gradient(p));
  }
};

// Both viscous terms divide by (r^2 + eps^2) (rho_a + rho_b); one division serves both.
struct ViscousDenominator {
  double eps2;  // 0.01 h^2, keeps 1 / r^2 finite
  template <class T>
  SLOSHSPH_TERM T inverse(const PairScalars<T>& p, const T& rho_sum) const {
    return 1.0 / ((p.r2 + eps2) * rho_sum);
  }
};

// Monaghan (1992) artificial viscosity Pi_ab = -alpha c0 mu_ab / rho_avg, mu_ab = h v.r /
// (r^2 + eps^2), on approaching pairs only. With `coefficient` = 2 alpha c0 h this is
// m_b Pi_ab = -coefficient m_b min(v.r, 0) / ((r^2 + eps^2)(rho_a + rho_b)), added to the
// pair's gradient coefficient (it acts along grad W, never corrected).
struct ArtificialViscosity {
  double coefficient;  // 2 alpha c0 h
  template <class T>
  SLOSHSPH_TERM T gradient(const PairScalars<T>& p, const T& inverse) const {
    return coefficient * negative_part(p.v_dot_r) * inverse;
  }
};

// Riemann-solver dissipation (Zhang, Hu & Adams 2017, J. Comput. Phys. 335, 605-620): the
// linearised acoustic Riemann problem between a and b along e_ab = (x_b - x_a) / r gives the
// interface pressure P* = (P_a + P_b) / 2 + beta rho_avg (U_L - U_R) / 2, with
// U_L - U_R = v_ab . e_ab = -(v_ab . r_ab) / r (positive when the pair approaches). Their
// low-dissipation limiter beta = min(eta max(U_L - U_R, 0), c0), eta = 3, acts only under
// compression and vanishes quadratically with the approach speed. Its dissipative part, in the
// momentum equation's form -2 m_b (P* / (rho_a rho_b)) grad W, adds the coefficient of m_b grad W
//   -beta rho_avg (U_L - U_R) / (rho_a rho_b) = -beta (U_L - U_R) rho_sum / 2 / rho_a / rho_b,
// an alternative to Monaghan's Pi_ab; the pressure part stays the symmetric PressureTerm.
struct RiemannDissipation {
  double sound_speed;
  double limiter;  // eta
  template <class T>
  SLOSHSPH_TERM T gradient(const PairScalars<T>& p, const T& rho_sum) const {
    const T zero{};
    // max(U_L - U_R, 0)
    const T approach = -negative_part(p.v_dot_r) * p.inverse_r;
    T beta = limiter * approach;
    const T c0 = zero + sound_speed;
    beta = beta < c0 ? beta : c0;
    return -0.5 * beta * approach * rho_sum * p.inverse_rho_a * p.inverse_rho_b;
  }
};

// Morris et al. (1997) laminar viscosity: m_b 2 mu (r . grad W) / (rho_a rho_b (r^2 + eps^2))
// v_ab; written with the shared denominator, (rho_a + rho_b) / (rho_a rho_b) =
// rho_sum / rho_a / rho_b. The coefficient multiplies m_b v_ab.
struct LaminarViscosity {
  double two_mu;
  template <class T>
  SLOSHSPH_TERM T velocity(const PairScalars<T>& p, const T& inverse, const T& rho_sum) const {
    return two_mu * p.factor * p.r2 * inverse * rho_sum * p.inverse_rho_a * p.inverse_rho_b;
  }
};

// Renormalised laminar viscosity: Morris's operator 2 sum_b V_b (f_a - f_b) (r . grad W) /
// (r^2 + eps^2) is exact for quadratic fields only when the discrete moment
//   m_a = sum_b V_b (-r_ab . grad_a W_ab) r_ab^2 / (r_ab^2 + eps^2)
// (what it returns for f = |x|^2 / 2) equals the dimension. It does not in general: on the
// square lattice the cubic spline gives 0.99984 Dim at h = 1.3 dx (the eps^2 term and the
// lattice sum nearly cancel) but 0.9952 Dim at h = 1.5 dx, and on the disordered particles of a
// shifted Taylor-Green vortex the decay comes out 0.73 % fast, in proportion to nu, at every
// resolution (test_corrections.cpp, README). Dividing by m_a / Dim, the isotropic part of
// the second-derivative normalisation of Fatehi & Manzari (2011, Comput. Math. Appl. 61,
// 482-498), removes that floor where the support is complete; the pair takes the mean of its
// particles' scales, so pair forces stay equal and opposite. weight blends to Morris's operator
// (scale 1) where the support is cut, where no scalar makes a one-sided sum a Laplacian.
struct ViscousCorrection {
  double eps2;  // the viscous terms' 0.01 h^2
  // Neighbour b's share of m_a (factor: (dW/dr) / r, so -r . grad W = -factor r^2).
  template <class T>
  SLOSHSPH_TERM T moment(const T& factor, const T& r2, const T& volume_b) const {
    return -volume_b * factor * r2 * (r2 / (r2 + eps2));
  }
  static double scale(double moment, double weight, int dimension) {
    return moment > 0.0 ? 1.0 + weight * (dimension / moment - 1.0) : 1.0;
  }
  template <class T>
  SLOSHSPH_TERM static T pair_scale(const T& scale_a, const T& scale_b) {
    return 0.5 * (scale_a + scale_b);
  }
};

// Per fluid particle, the sums over every particle its viscous term sees (fluid neighbours, and
// no-slip boundary particles): the moment matrix sum_b V_b (x_b - x_a) (x) grad W (whose
// smallest eigenvalue says whether the support is complete) and ViscousCorrection's m_a.
template <int Dim>
struct ViscousMoments {
  std::vector<Mat<Dim>> matrix;
  std::vector<double> laplacian;
};

// Density diffusion (delta-SPH): delta h c0 2 D_ab (r . grad W) / (r^2 + eps^2) V_b, a
// Laplacian of density. D_ab is the density difference less the part a smooth field explains:
// - Molteni & Colagrossi (2009) with the hydrostatic part removed (Fourtakas et al. 2019,
//   Comput. Fluids 190): D_ab = rho_a - rho_b - rho0 (g . r_ab) / c0^2;
// - Antuono et al. (2010, Comput. Phys. Commun. 181, 532-549), the delta-SPH scheme:
//   D_ab = rho_a - rho_b - (<grad rho>_a^L + <grad rho>_b^L) . r_ab / 2, with the renormalised
//   density gradients of KernelCorrection, which removes any linear density field, the
//   hydrostatic one included, and needs no body force.
struct DensityDiffusion {
  double coefficient;  // 2 delta h c0
  double eps2;
  template <class T>
  SLOSHSPH_TERM T density_rate(const PairScalars<T>& p, const T& difference) const {
    return coefficient * difference * p.factor * p.r2 / (p.r2 + eps2) * p.volume_b;
  }
};

// Lennard-Jones repulsive wall force per unit mass (Monaghan 1994), exponents 12 and 4,
// acting within r0: f = D ((r0/r)^12 - (r0/r)^4) r_vec / r^2, with r_vec from wall to fluid.
struct LennardJonesWall {
  double strength;  // D, a squared velocity
  double r0;
  template <int Dim>
  Vec<Dim> acceleration(const Vec<Dim>& r_fluid_minus_wall, double r2) const {
    if (r2 >= r0 * r0 || r2 <= 0.0) return Vec<Dim>::Zero();
    const double s2 = r0 * r0 / r2;
    const double s4 = s2 * s2;
    const double s12 = s4 * s4 * s4;
    return (strength * (s12 - s4) / r2) * r_fluid_minus_wall;
  }
};

// The fluid-fluid momentum terms of one pair together: the coefficient of m_b factor r_ab
// (pressure and, when enabled, artificial viscosity) and of m_b v_ab (laminar viscosity).
// Pressure apart, for kernel-corrected gradients.
template <class T>
struct MomentumCoefficients {
  T pressure, artificial, velocity;
};

// Damping (model.hpp, Dissipation) picks the dissipation; its coefficient is
// MomentumCoefficients::artificial.
struct FluidMomentumTerms {
  PressureTerm pressure;
  CorrectedPressure corrected_pressure;
  ArtificialViscosity artificial;
  LaminarViscosity laminar;
  ViscousDenominator denominator;
  RiemannDissipation riemann;
  template <Dissipation Damping, bool Laminar, class T>
  SLOSHSPH_TERM MomentumCoefficients<T> coefficients(const PairScalars<T>& p) const {
    MomentumCoefficients<T> c{pressure.gradient(p), T{}, T{}};
    if constexpr (Damping != Dissipation::none || Laminar) {
      const T rho_sum = p.rho_a + p.rho_b;
      if constexpr (Damping == Dissipation::riemann) c.artificial = riemann.gradient(p, rho_sum);
      if constexpr (Damping == Dissipation::monaghan || Laminar) {
        const T inverse = denominator.inverse(p, rho_sum);
        if constexpr (Damping == Dissipation::monaghan)
          c.artificial = artificial.gradient(p, inverse);
        if constexpr (Laminar) c.velocity = laminar.velocity(p, inverse, rho_sum);
      }
    }
    return c;
  }
};

// The momentum terms with the model's coefficients.
inline FluidMomentumTerms momentum_terms(const ModelParameters& m) {
  return {PressureTerm{},
          CorrectedPressure{m.correction_form},
          ArtificialViscosity{2.0 * m.alpha * m.c0 * m.h},
          LaminarViscosity{2.0 * m.mu},
          ViscousDenominator{0.01 * m.h * m.h},
          RiemannDissipation{m.c0, m.riemann_limiter}};
}

}  // namespace sloshsph
