#pragma once
// Turning the 3-D wing box into particles: the same roles as scene.hpp's 2-D functions, with
// areas where 2-D has lengths.
#include <vector>

#include "sloshsph/eos.hpp"
#include "sloshsph/geometry3d.hpp"
#include "sloshsph/particles.hpp"
#include "sloshsph/scene.hpp"

namespace sloshsph {

// Segment ids as in 2-D: 2 c the upper skin of compartment c, 2 c + 1 its lower skin; with
// `spars`, 2 n + 2 c its front spar and 2 n + 2 c + 1 its rear spar (n compartments), named
// "C01_F" and "C01_R". SkinSegment::length is the segment's area here.
std::vector<SkinSegment> skin_segments(const TankGeometry3& geometry, bool spars);

// Lennard-Jones wall particles on a square grid of about `spacing` on every face of the box
// (with include_outline) and on every rib plate where it is solid (slots and holes left open).
// Outline particles carry the inward normal and, on a measured skin or spar, its segment (the
// segment's area grows by each particle's share); rib particles have a zero normal and no
// segment, as in 2-D.
void place_walls(const TankGeometry3& geometry, double spacing, ParticleSet<3>& walls,
                 std::vector<SkinSegment>& segments, bool include_outline = true);

// Adami et al. (2012) dummy particles: lattice points of spacing dx (aligned with the fluid
// lattice) outside the box, within `thickness` of its nearest face, each with that face's
// inward normal and, on a measured skin or spar, its segment; masses rho0 dx^3. Inside an
// obstacle the points within `thickness` of its fluid faces, with no segment. The segments'
// areas are the faces' areas within each compartment's stations. Ribs stay Lennard-Jones
// plates (place_walls without the outline).
void place_boundary_particles(const TankGeometry3& geometry, double dx, double thickness,
                              double rho0, ParticleSet<3>& walls,
                              std::vector<SkinSegment>& segments);

// The lattice of spacing dx (cell centres) inside the box, at least `clearance` from every
// wall, rib and obstacle (from the ribs only without spec.outline_clearance), below the level that
// fills spec.fraction of the volume along `up` or inside spec.blocks3, with hydrostatic densities
// for gravity g along -up and masses rho0 dx^3. Sloped surfaces, compressed lattices and initial
// velocity fields are 2-D features (refused with std::invalid_argument).
FillResult place_fluid(const TankGeometry3& geometry, const FillSpec& spec, const Point3& up,
                       double gravity, const TaitEos& eos, ParticleSet<3>& fluid);

}  // namespace sloshsph
