#pragma once
// 3-D tank geometry: the wing box. Axes as in 2-D, with the chord added: x along the span
// (0 at the root, positive outboard), y normal to the wing (up; the lower skin is y = 0), z
// along the chord (the front spar is z = 0, the rear spar z = chord(x)). The 2-D section is the
// plane z = const, so gravity tilted by the dihedral lies in the x-y plane in both.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "sloshsph/geometry.hpp"

namespace sloshsph {

using Point3 = Eigen::Vector3d;

// A solid block standing in the tank, its faces axis-aligned: an obstacle such as the box of the
// MARIN dam break (Kleefsman et al. 2005). Its faces are walls: Adami dummy particles fill it to
// the boundary thickness under each face that is not on the tank's own walls.
struct SolidBlock {
  Point3 lower = Point3::Zero(), upper = Point3::Zero();
  bool contains(const Point3& p) const {
    return (p.array() > lower.array()).all() && (p.array() < upper.array()).all();
  }
  double volume() const { return (upper - lower).prod(); }
};

// Corner k (0 to 7) of the axis-aligned box [lower, upper]: bit 0 takes x from upper, bit 1 y,
// bit 2 z.
inline Point3 box_corner(const Point3& lower, const Point3& upper, int k) {
  return Point3((k & 1) ? upper.x() : lower.x(), (k & 2) ? upper.y() : lower.y(),
                (k & 4) ? upper.z() : lower.z());
}

// The wing box of issue 17: height and chord tapering linearly from root to tip, flat spars
// and skins, ribs at equal span stations. Each rib has stringer castellation slots at both
// skins (the 3-D form of the 2-D skin gaps): rectangular cut-outs `slot_width` wide along the
// chord and `slot_fraction` of the local rib height high, one every `slot_pitch` of chord,
// centred in the chord. The `ribs_with_holes` outboard ribs also have `holes_per_rib`
// elliptical lightening holes at mid-height, evenly spread along the chord.
struct WingBoxSpec {
  double span = 9.0;
  double root_height = 0.60;
  double tip_height = 0.40;
  double root_chord = 1.6;
  double tip_chord = 1.0;
  int rib_count = 9;
  double slot_fraction = 0.06;  // slot height / local rib height
  double slot_pitch = 0.15;     // m of chord between slot centres
  double slot_width = 0.05;     // m of chord per slot
  int ribs_with_holes = 4;      // counted from the outboard end
  int holes_per_rib = 2;
  double hole_height_fraction = 0.3;  // the ellipse's height / local rib height
  double hole_width = 0.3;            // the ellipse's chordwise extent (m)
  // Unlike 2-D, the box may be open and periodic along the chord (z): a 3-D tank of short
  // chord that reproduces the 2-D section (the 2-D/3-D consistency case); then no spars.
  bool periodic_chord = false;
  // The ribs' openings: stringer slots and elliptical holes (false), or the 2-D section's
  // openings extruded along the chord (true): gaps slot_fraction of the rib height high at both
  // skins across the whole chord, and in the ribs_with_holes outboard ribs a slit across the
  // whole chord at mid-height, hole_height_fraction of the rib height high. With a periodic
  // chord the box is then the 2-D wing tank extruded (the 2-D/3-D consistency case).
  bool extruded_openings = false;
  // Solid blocks inside the box (none in a wing box; the 3-D `box` geometry's obstacles).
  std::vector<SolidBlock> obstacles;

  double height_at(double x) const { return root_height + (tip_height - root_height) * x / span; }
  double chord_at(double x) const { return root_chord + (tip_chord - root_chord) * x / span; }
};

// Which wall a point of the box's surface belongs to.
enum class BoxFace { lower_skin, upper_skin, front_spar, rear_spar, root, tip };

struct TankGeometry3 {
  WingBoxSpec box;
  std::vector<double> stations;  // compartment c spans stations[c] <= x < stations[c + 1]
  std::vector<std::string> compartment_names;

  std::size_t compartment_count() const { return stations.empty() ? 0 : stations.size() - 1; }
  double volume() const;
  double compartment_volume(std::size_t c) const;
  // The compartment's lower-skin area: what the analytic check m_c a_n / A divides by.
  double compartment_skin_area(std::size_t c) const;
  bool inside(const Point3& p) const;
  // Distance from p (inside) to the nearest wall: skins, spars, end walls or rib plates
  // (a slot or a hole is no wall).
  double distance_to_walls(const Point3& p) const;
  double distance_to_outline(const Point3& p) const;  // the box's faces only (nearest_face)
  double distance_to_ribs(const Point3& p) const;
  // Distance from p to the nearest obstacle's surface (from inside one: its depth below the
  // nearest face); infinity with none.
  double distance_to_obstacles(const Point3& p) const;
  // For p inside an obstacle: true, its depth below the nearest face that is not on the box's
  // own walls (that face holds fluid) and that face's outward normal; false elsewhere.
  bool obstacle_depth(const Point3& p, Point3& outward_normal, double& depth) const;
  // Whether the straight path from a to b crosses a rib where it is solid.
  bool rib_between(const Point3& a, const Point3& b) const;
  // Whether the rib plate at station index r (0 .. rib_count - 1) is solid at chord z and
  // height y (false in a slot or a hole, or outside the box's section).
  bool rib_solid(std::size_t r, double y, double z) const;
  // -1 outside the stations.
  int compartment_of(const Point3& p) const;
  double compartment_width(std::size_t c) const { return stations[c + 1] - stations[c]; }
  void bounds(Point3& lower, Point3& upper) const;
  // The face nearest to p (outside or inside) and its inward unit normal.
  BoxFace nearest_face(const Point3& p, Point3& inward_normal, double& distance) const;
  // Volume of the box below the plane up . p = level (up need not be in the x-y plane), without
  // obstacles (a fill fraction is refused where there are any).
  double volume_below(const Point3& up, double level) const;
};

TankGeometry3 make_wing_box(const WingBoxSpec& spec);

// A rectangular tank (the 3-D `box` geometry): length along x, height along y, width along z,
// one compartment "C01", no ribs, and the given obstacles (each inside the tank).
TankGeometry3 make_box_tank(double length, double height, double width,
                            std::vector<SolidBlock> obstacles);

// The planar quad of `face` between span stations x0 < x1 (the root and tip ignore them), as
// corners p00, p10, p11, p01 in order: p00 -> p10 runs along the span on the skins and spars,
// and (p10 - p00) x (p01 - p00) points into the box. Shared by the distances and the scene.
std::array<Point3, 4> face_corners(const WingBoxSpec& box, BoxFace face, double x0, double x1);

// The level (along up) below which `fraction` of the box's volume lies.
double fill_level(const TankGeometry3& geometry, const Point3& up, double fraction);

}  // namespace sloshsph
