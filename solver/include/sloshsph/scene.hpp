#pragma once
// Turning a tank geometry into particles: wall particles along every wall line, and fluid
// particles on a lattice filling the tank to a level or in given blocks.
#include <algorithm>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "sloshsph/eos.hpp"
#include "sloshsph/geometry.hpp"
#include "sloshsph/particles.hpp"

namespace sloshsph {

// A stretch of skin whose pressure is measured: the upper or lower skin of one compartment.
// Wall particle segment ids index this list: 2 c for the upper skin, 2 c + 1 for the lower.
struct SkinSegment {
  std::string name;  // "C01_U"
  int compartment = 0;
  bool upper = false;
  double length = 0.0;  // wall length the segment's particles represent
};

// Each compartment's upper (2 c) and lower (2 c + 1) skin, in 2-D and 3-D alike.
std::vector<SkinSegment> upper_and_lower_skins(const std::vector<std::string>& names);
std::vector<SkinSegment> skin_segments(const TankGeometry& geometry);

// Samples every outline edge and rib at about `spacing`, giving each outline particle its
// inward normal and its skin segment (outline edges facing mostly up or down are skins).
// Adds each particle's share of wall length to its segment's length.
void place_walls(const TankGeometry& geometry, double spacing, ParticleSet<2>& walls,
                 std::vector<SkinSegment>& segments, bool include_outline = true);

// Dummy wall particles for the Adami et al. (2012) boundary: lattice points of spacing dx
// (aligned with the fluid lattice) outside the outline polygon, within `thickness` of it, so
// that every fluid particle near a wall sees a full kernel support. Each gets the inward
// normal of its nearest outline edge and, on a skin, that skin's segment. Ribs stay
// Lennard-Jones lines (they are thinner than the support).
void place_boundary_particles(const TankGeometry& geometry, double dx, double thickness,
                              double rho0, ParticleSet<2>& walls,
                              std::vector<SkinSegment>& segments);

struct Block {
  Point2 lower, upper;
};
// A 3-D case's fill block (the dam break's water column).
struct Block3 {
  Eigen::Vector3d lower, upper;
};

// Whether p lies in any of the blocks (their faces included).
template <class Blocks, class Point>
bool in_any_block(const Blocks& blocks, const Point& p) {
  for (const auto& b : blocks) {
    if ((p.array() >= b.lower.array()).all() && (p.array() <= b.upper.array()).all()) return true;
  }
  return false;
}

// The Taylor & Green (1937) vortex of a square periodic box [lower, lower + length)^2, k = 2 pi
// / length: u = -U cos(k x) sin(k y), v = U sin(k x) cos(k y), p = -rho0 U^2 / 4 (cos(2 k x) +
// cos(2 k y)), a solution of the Navier-Stokes equations that decays as exp(-2 nu k^2 t) (its
// kinetic energy as exp(-16 pi^2 nu t / length^2)).
struct TaylorGreenField {
  double amplitude = 0.0;  // U
  Point2 lower = Point2::Zero();
  double length = 1.0;
  Point2 velocity(const Point2& x) const;
  double pressure(const Point2& x, double rho0) const;
};

// Gives every fluid particle the vortex's velocity, and the density whose Tait pressure is the
// vortex's pressure.
void set_taylor_green(const TaylorGreenField& field, const TaitEos& eos, ParticleSet<2>& fluid);

struct FillSpec {
  double dx = 0.01;
  double clearance = 0.005;  // minimum distance from the walls (see outline_clearance)
  // False where the outline (and any obstacle) is dummy particles on this same lattice (Adami
  // walls): each lattice point is then fluid inside and dummy outside, and the clearance keeps
  // the fluid off the Lennard-Jones lines (the ribs) only. A clearance from the dummies' wall
  // would leave the lattice points between it and the wall empty, a gap of up to 2 dx where
  // the wall falls between lattice planes; without it the first fluid layer is one spacing
  // from the dummies wherever the wall lies, and the fill's area is the lattice's.
  bool outline_clearance = true;
  std::optional<double> fraction;  // fill the tank to this fraction of its area...
  std::vector<Block> blocks;       // ...or fill these rectangles
  std::vector<Block3> blocks3;     // ...or, in 3-D, these boxes
  // Initial free surface tilted from level by this slope (rise per unit length toward +x),
  // e.g. to start a sloshing mode; fraction fills only.
  double surface_slope = 0.0;
  // Or the lowest sloshing mode's surface, level + A cos(pi (x - x_min) / width), of this
  // amplitude A (m): a pure mode excites no higher ones (a slope also feeds modes 3, 5, ...).
  double surface_mode = 0.0;
  // Rows a uniform dx apart (false: the reference's lattice), or moved down so that each
  // particle's volume m / rho = rho0 dx^2 / rho matches its hydrostatic density: the lattice
  // then carries the compression, and the pressure at each actual depth is the Tait one.
  bool compressed_lattice = false;
  // fill.initial_velocity "taylor_green" (periodic boxes only); none: the fill starts at rest.
  std::optional<TaylorGreenField> taylor_green;
};

// A lattice point closer than this many dx to the outline lies on it (round-off decides which
// side inside() puts it on): it is never fluid, and with dummy walls it is a dummy
// (place_boundary_particles measures the same outline distance).
inline constexpr double on_wall_tolerance = 1e-9;

// Whether a lattice point inside the tank may hold fluid: `clearance` from the walls (from the
// ribs only without `outline_clearance`), and never on the outline.
template <class Geometry, class Point>
bool clear_of_walls(const Geometry& geometry, const FillSpec& spec, const Point& p) {
  if (geometry.distance_to_outline(p) < on_wall_tolerance * spec.dx) return false;
  const double held_from =
      spec.outline_clearance ? geometry.distance_to_walls(p) : geometry.distance_to_ribs(p);
  return held_from >= spec.clearance * (1.0 - 1e-9);
}

struct FillResult {
  std::size_t particles = 0;
  double level = 0.0;         // free-surface level along `up`
  double fluid_height = 0.0;  // extent of the fluid along `up`
};

// Lattice of spacing dx (cell centres), inside the tank, at least `clearance` from walls
// (from the ribs only without `outline_clearance`), below the level. Densities start
// hydrostatic for gravity `g` along -up; masses are rho0 dx^2 (the fill's mass is rho0 times
// its lattice area, whatever c0 compresses it by). With `compressed_lattice` each lattice
// column is compressed toward its lowest particle.
FillResult place_fluid(const TankGeometry& geometry, const FillSpec& spec, const Point2& up,
                       double gravity, const TaitEos& eos, ParticleSet<2>& fluid);

// Appends one wall (or dummy boundary) particle and returns its index: the 2-D and 3-D
// placements' one way of adding it.
template <int Dim>
std::size_t add_wall_particle(ParticleSet<Dim>& walls, const std::type_identity_t<Vec<Dim>>& x,
                              const std::type_identity_t<Vec<Dim>>& normal, int segment,
                              ParticleKind kind = ParticleKind::wall) {
  const std::size_t i = walls.size();
  walls.resize(i + 1);
  walls.position[i] = x;
  walls.normal[i] = normal;
  walls.kind[i] = kind;
  walls.segment[i] = segment;
  walls.id[i] = static_cast<std::int64_t>(i);
  return i;
}

// The lowest and highest up . p over the points (the fill's rows, in 2-D and 3-D).
template <class Point>
std::pair<double, double> extent_along(const std::vector<Point>& points, const Point& up) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const auto& p : points) {
    low = std::min(low, up.dot(p));
    high = std::max(high, up.dot(p));
  }
  return {low, high};
}

// The level (along up) below which `fraction` of the tank's area lies.
double fill_level(const TankGeometry& geometry, const Point2& up, double fraction);

// Depth below the free surface, in a Tait fluid at rest, of the fluid whose uncompressed
// (rho0) depth is `lattice_depth`: the integral of rho0 / rho over the lattice depth, with
// P = rho0 g s (the weight of the lattice above).
double compressed_depth(const TaitEos& eos, double gravity, double lattice_depth);

}  // namespace sloshsph
