#pragma once
// Small synthetic particle sets for the rate, neighbour-list and periodic tests: a jittered
// lattice of fluid with random velocities, densities and masses, optionally boxed in walls.
#include <cstdint>
#include <random>
#include <vector>

#include "sloshsph/eos.hpp"
#include "sloshsph/model.hpp"
#include "sloshsph/state.hpp"

namespace sloshsph::testing {

// dx 10 mm, h = 1.3 dx, water-like, with artificial and laminar viscosity and a weak LJ wall.
inline ModelParameters block_model(KernelType kernel, bool density_diffusion) {
  ModelParameters m;
  m.kernel = kernel;
  m.dx = 0.01;
  m.h = 0.013;
  m.rho0 = 1000.0;
  m.c0 = 20.0;
  m.alpha = 0.05;
  m.mu = 1e-3;
  m.density_diffusion = density_diffusion;
  // The 2-D lane loops' diffusion (Antuono's runs one pair at a time: test_corrections.cpp).
  m.diffusion_form = DiffusionForm::molteni_colagrossi;
  m.wall_strength = 2.0;
  m.wall_r0 = 0.005;
  return m;
}

// nx x ny particles at (i + offset + jitter) dx, (j + offset + jitter) dx; velocities uniform
// in +-speed_amplitude, densities in [995, 1010], pressures from the model's Tait EOS.
inline SimulationState<2> jittered_block(unsigned seed, const ModelParameters& model, int nx,
                                         int ny, double offset, double speed_amplitude = 0.5) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2),
      speed(-speed_amplitude, speed_amplitude), density(995.0, 1010.0);
  SimulationState<2> s;
  s.fluid.resize(static_cast<std::size_t>(nx * ny));
  const TaitEos eos{model.rho0, model.c0};
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const std::size_t k = static_cast<std::size_t>(i * ny + j);
      s.fluid.position[k] = Vec<2>((i + offset + jitter(random)) * model.dx,
                                   (j + offset + jitter(random)) * model.dx);
      s.fluid.velocity[k] = Vec<2>(speed(random), speed(random));
      s.fluid.density[k] = density(random);
      s.fluid.pressure[k] = eos.pressure(s.fluid.density[k]);
      s.fluid.mass[k] = 0.1 * (1.0 + 0.1 * jitter(random));
      s.fluid.id[k] = static_cast<std::int64_t>(k);
    }
  }
  return s;
}

// Lines of wall particles (spacing dx / 4) around [0, nx dx] x [0, ny dx].
inline void add_wall_box(SimulationState<2>& s, const ModelParameters& model, int nx, int ny) {
  std::vector<Vec<2>> walls;
  const double spacing = 0.25 * model.dx, width = nx * model.dx, height = ny * model.dx;
  for (double x = 0.0; x <= width; x += spacing) {
    walls.emplace_back(x, 0.0);
    walls.emplace_back(x, height);
  }
  for (double y = spacing; y < height; y += spacing) {
    walls.emplace_back(0.0, y);
    walls.emplace_back(width, y);
  }
  s.walls.resize(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) {
    s.walls.position[w] = walls[w];
    s.walls.kind[w] = ParticleKind::wall;
  }
}

// `layers` rows of dummy boundary particles (spacing dx, masses rho0 dx^2) outside
// [0, nx dx] x [0, ny dx], as the scene places them for Adami walls.
inline void add_boundary_box(SimulationState<2>& s, const ModelParameters& model, int nx, int ny,
                             int layers) {
  std::vector<Vec<2>> points;
  for (int i = -layers; i < nx + layers; ++i) {
    for (int j = -layers; j < ny + layers; ++j) {
      if (i >= 0 && i < nx && j >= 0 && j < ny) continue;
      points.emplace_back((i + 0.5) * model.dx, (j + 0.5) * model.dx);
    }
  }
  s.boundary.resize(points.size());
  for (std::size_t w = 0; w < points.size(); ++w) {
    s.boundary.position[w] = points[w];
    s.boundary.kind[w] = ParticleKind::boundary;
    s.boundary.mass[w] = model.rho0 * model.dx * model.dx;
    s.boundary.density[w] = model.rho0;
  }
}

}  // namespace sloshsph::testing
