#pragma once
// Parameters of the discretised physics, resolved from the case (derived values filled in).
#include "sloshsph/kernels.hpp"

namespace sloshsph {

// lennard_jones: the reference method's repulsive wall lines; adami: dummy boundary particles
// (Adami et al. 2012) on the outline, Lennard-Jones lines for the ribs.
enum class WallModel { lennard_jones, adami };

// The density difference the diffusion term acts on (forces.hpp, DensityDiffusion):
// molteni_colagrossi (with hydrostatic_correction, Fourtakas et al. 2019) or antuono
// (delta-SPH, renormalised density gradients).
enum class DiffusionForm { molteni_colagrossi, antuono };

// The momentum equation's numerical dissipation (forces.hpp): Monaghan's artificial viscosity
// (alpha) or the low-dissipation Riemann solver of Zhang, Hu & Adams (2017); none when
// alpha is 0 with Monaghan's.
enum class Dissipation { none, monaghan, riemann };

// How the kernel-corrected pressure gradient pairs the correction matrices with the pressures
// (forces.hpp, CorrectedPressure); both keep the pair forces equal and opposite.
enum class CorrectionForm { mean, reverse };
// The continuity equation's gradient with the kernel correction (ContinuityTerm): plain;
// consistent, along L_a grad W; or conjugate, along the pressure term's own corrected gradient.
enum class ContinuityCorrection { none, consistent, conjugate };

struct ModelParameters {
  KernelType kernel = KernelType::wendland_c2;
  double dx = 0.01;      // initial particle spacing
  double h = 0.013;      // smoothing length
  double rho0 = 1000.0;  // reference density
  double c0 = 20.0;      // numerical speed of sound
  double alpha = 0.02;   // Monaghan artificial viscosity
  bool riemann = false;  // Riemann-solver dissipation instead of alpha
  double riemann_limiter = 3.0;
  double mu = 0.0;  // dynamic viscosity for the laminar term (Pa s)
  bool density_diffusion = false;
  double delta = 0.1;
  bool hydrostatic_correction = true;
  DiffusionForm diffusion_form = DiffusionForm::antuono;
  // Kernel-gradient correction (Bonet & Lok 1999) of the pressure gradient, blended to the
  // plain gradient where the smallest eigenvalue of the moment matrix falls from
  // correction_full_above to correction_none_below (cut supports).
  bool kernel_correction = false;
  CorrectionForm correction_form = CorrectionForm::mean;
  // With kernel_correction: the continuity equation's fluid pairs along a corrected gradient
  // too (ContinuityTerm).
  ContinuityCorrection continuity_correction = ContinuityCorrection::none;
  double correction_full_above = 0.75;
  double correction_none_below = 0.5;
  // Particle shifting: positions move down the gradient of the particle concentration,
  // dr_a = -A h |v_a| dt sum_b [1 + 0.2 (W_ab / W(dx))^4] grad W_ab V_b (Lind et al. 2012
  // coefficient, Sun et al. 2017 delta+-SPH anti-clustering term), at most shifting_max_over_dx
  // dx a step, tangentially within 2h of a cut support (free surface, walls), not at all for
  // isolated particles.
  bool shifting = false;
  double shifting_coefficient = 2.0;  // A
  double shifting_max_over_dx = 0.05;
  // Carry each shifted particle's velocity to its new position by the first-order Taylor term
  // v += (grad v) . dr with the corrected gradient (Lind et al. 2012): without it a particle
  // keeps the velocity of the place it left. The moved particles' mass-weighted mean change is
  // taken out so the momentum stays.
  bool shifting_corrects_velocity = false;
  // Renormalised laminar viscosity (forces.hpp, ViscousCorrection): full where the smallest
  // eigenvalue of the moment matrix M is at or above viscous_correction_full_above (a complete
  // support; 1.01 inside a lattice), Morris's operator at or below viscous_correction_none_below.
  bool viscous_correction = false;
  double viscous_correction_full_above = 0.95;
  double viscous_correction_none_below = 0.85;
  WallModel wall_model = WallModel::lennard_jones;
  double wall_strength = 1.0;  // Lennard-Jones D (m^2/s^2)
  double wall_r0 = 0.005;      // Lennard-Jones cut-off distance
  // No-slip walls: dummy particles outside the outline take the velocity 2 v_wall - v~
  // (Adami et al. 2012, v~ the Shepard average of the fluid around them, walls at rest) and
  // enter the laminar viscous term. With Lennard-Jones walls the dummy particles serve the
  // viscous term only (the LJ lines keep the normal force); false: free-slip walls.
  bool no_slip = false;
  // The Riemann dissipation on fluid-dummy pairs too (Adami walls with dissipation riemann):
  // the wall side's state mirrors the fluid's normal velocity, U_R = -U_L (walls at rest;
  // Zhang, Hu & Adams 2017), so an approaching particle meets the same impedance as in the
  // fluid. false: the walls act through pressure only.
  bool wall_riemann = false;
  double support() const { return 2.0 * h; }
};

}  // namespace sloshsph
