#pragma once
// Force terms as small composable pieces. Each term sees one fluid-fluid pair (a, b) through
// PairState, computed once per pair by the rate loop, and returns its contribution to a's
// rates. Terms hold only their own coefficients.
#include <cmath>

#include "sloshsph/types.hpp"

namespace sloshsph {

template <int Dim>
struct PairState {
  Vec<Dim> r_ab;    // x_a - x_b
  Vec<Dim> v_ab;    // v_a - v_b
  Vec<Dim> grad_w;  // grad_a W(r_ab)
  double r2;        // |r_ab|^2
  double rho_a, rho_b, p_a, p_b, m_b;
};

// Continuity: drho_a/dt = sum_b m_b v_ab . grad W.
struct ContinuityTerm {
  template <int Dim>
  double density_rate(const PairState<Dim>& p) const {
    return p.m_b * p.v_ab.dot(p.grad_w);
  }
};

// Symmetric pressure gradient: -m_b (P_a/rho_a^2 + P_b/rho_b^2) grad W.
struct PressureTerm {
  template <int Dim>
  Vec<Dim> acceleration(const PairState<Dim>& p) const {
    const double coefficient = p.p_a / (p.rho_a * p.rho_a) + p.p_b / (p.rho_b * p.rho_b);
    return (-p.m_b * coefficient) * p.grad_w;
  }
};

// Monaghan artificial viscosity Pi_ab, acting only on approaching pairs.
struct ArtificialViscosity {
  double alpha;
  double sound_speed;
  double h;
  template <int Dim>
  Vec<Dim> acceleration(const PairState<Dim>& p) const {
    const double vr = p.v_ab.dot(p.r_ab);
    if (vr >= 0.0 || alpha == 0.0) return Vec<Dim>::Zero();
    const double mu = h * vr / (p.r2 + 0.01 * h * h);
    const double pi_ab = -alpha * sound_speed * mu / (0.5 * (p.rho_a + p.rho_b));
    return (-p.m_b * pi_ab) * p.grad_w;
  }
};

// Morris et al. (1997) laminar viscosity with the fuel's dynamic viscosity mu.
struct LaminarViscosity {
  double mu;
  double h;
  template <int Dim>
  Vec<Dim> acceleration(const PairState<Dim>& p) const {
    if (mu == 0.0) return Vec<Dim>::Zero();
    const double coefficient =
        p.m_b * 2.0 * mu * p.r_ab.dot(p.grad_w) / (p.rho_a * p.rho_b * (p.r2 + 0.01 * h * h));
    return coefficient * p.v_ab;
  }
};

// Density diffusion (delta-SPH, Molteni & Colagrossi 2009): a Laplacian of density scaled by
// delta h c0. With hydrostatic_correction the hydrostatic density difference along the body
// force is removed first (Fourtakas et al. 2019), so still water does not drift.
struct DensityDiffusion {
  double delta;
  double h;
  double sound_speed;
  double rho0;
  template <int Dim>
  double density_rate(const PairState<Dim>& p, const Vec<Dim>& body_force, bool hydrostatic) const {
    double difference = p.rho_a - p.rho_b;
    if (hydrostatic) difference -= rho0 * body_force.dot(p.r_ab) / (sound_speed * sound_speed);
    const double volume_b = p.m_b / p.rho_b;
    return delta * h * sound_speed * 2.0 * difference * p.r_ab.dot(p.grad_w) /
           (p.r2 + 0.01 * h * h) * volume_b;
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

}  // namespace sloshsph
