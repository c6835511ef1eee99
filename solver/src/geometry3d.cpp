#include "sloshsph/geometry3d.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sloshsph {

namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();
constexpr BoxFace all_faces[] = {BoxFace::lower_skin, BoxFace::upper_skin, BoxFace::front_spar,
                                 BoxFace::rear_spar,  BoxFace::root,       BoxFace::tip};

double square(double v) {
  return v * v;
}

bool is_spar(BoxFace f) {
  return f == BoxFace::front_spar || f == BoxFace::rear_spar;
}

double segment_distance3(const Point3& p, const Point3& a, const Point3& b) {
  const Point3 ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

Point3 quad_normal(const std::array<Point3, 4>& q) {
  return (q[1] - q[0]).cross(q[3] - q[0]).normalized();
}

// Distance from p to a planar convex quad (not its plane): the plane's distance where p projects
// inside the quad, else the nearest edge's, so that points beyond an edge or corner see the edge.
double quad_distance(const Point3& p, const std::array<Point3, 4>& q, const Point3& normal) {
  const double height = (p - q[0]).dot(normal);
  const Point3 projected = p - height * normal;
  bool within = true;
  for (int i = 0; i < 4 && within; ++i) {
    const Point3& a = q[static_cast<std::size_t>(i)];
    const Point3& b = q[static_cast<std::size_t>((i + 1) % 4)];
    // The corners run counter-clockwise about the normal: inside is left of every edge.
    within = (b - a).cross(projected - a).dot(normal) >= 0.0;
  }
  if (within) return std::abs(height);
  double d = infinity;
  for (std::size_t i = 0; i < 4; ++i) d = std::min(d, segment_distance3(p, q[i], q[(i + 1) % 4]));
  return d;
}

// Distance from (u, v) to the curve (u / a)^2 + (v / b)^2 = 1. The nearest point of a quadrant
// is x = (a^2 u / (t + a^2), b^2 v / (t + b^2)) for the one root t of the constraint on t > -b^2
// (a >= b), found by bisection; the axes are the special cases where that root degenerates.
double ellipse_distance(double u, double v, double a, double b) {
  u = std::abs(u);
  v = std::abs(v);
  if (a < b) {
    std::swap(u, v);
    std::swap(a, b);
  }
  if (v > 0.0) {
    if (u == 0.0) return std::abs(v - b);
    const double z0 = u / a, z1 = v / b;
    const double g = z0 * z0 + z1 * z1 - 1.0;
    if (g == 0.0) return 0.0;
    const double r0 = square(a / b);
    const double n0 = r0 * z0;
    // With s = t / b^2, F(s) = (n0 / (s + r0))^2 + (z1 / (s + 1))^2 - 1 decreases on s > -1:
    // F(z1 - 1) > 0, and F < 0 at 0 (inside) or at |(n0, z1)| - 1 (outside).
    double low = z1 - 1.0, high = g < 0.0 ? 0.0 : std::hypot(n0, z1) - 1.0;
    double s = 0.5 * (low + high);
    for (int i = 0; i < 200; ++i) {
      s = 0.5 * (low + high);
      if (s == low || s == high) break;
      const double f = square(n0 / (s + r0)) + square(z1 / (s + 1.0)) - 1.0;
      if (f > 0.0) {
        low = s;
      } else if (f < 0.0) {
        high = s;
      } else {
        break;
      }
    }
    return std::hypot(r0 * u / (s + r0) - u, v / (s + 1.0) - v);
  }
  // On the major axis: the nearest point leaves the axis unless u is beyond the evolute's cusp.
  const double numerator = a * u, denominator = a * a - b * b;
  if (numerator < denominator) {
    const double xa = numerator / denominator;
    return std::hypot(a * xa - u, b * std::sqrt(1.0 - xa * xa));
  }
  return std::abs(u - a);
}

// One rib's cut-outs, derived from the spec at its station.
struct RibLayout {
  double x = 0.0, height = 0.0, chord = 0.0;
  int slots = 0;
  double slot_height = 0.0, slot_half_width = 0.0, first_slot = 0.0, pitch = 0.0;
  int holes = 0;
  double hole_half_width = 0.0, hole_half_height = 0.0;
  bool extruded = false;  // full-chord gaps (slot_height) and slit (hole_half_height)

  double slot_centre(int k) const { return first_slot + k * pitch; }
  double hole_centre(int k) const { return chord * (k + 0.5) / holes; }
};

// Whole slots that fit in a chord: the pattern's extent (n - 1) pitch + width.
int slot_count(const WingBoxSpec& box, double chord) {
  if (chord < box.slot_width) return 0;
  return static_cast<int>(std::floor((chord - box.slot_width) / box.slot_pitch + 1e-9)) + 1;
}

RibLayout rib_layout(const TankGeometry3& g, std::size_t r) {
  const WingBoxSpec& box = g.box;
  if (r >= static_cast<std::size_t>(box.rib_count)) {
    throw std::out_of_range("wing box: rib " + std::to_string(r) + " of " +
                            std::to_string(box.rib_count));
  }
  RibLayout rib;
  rib.x = g.stations[r + 1];
  rib.height = box.height_at(rib.x);
  rib.chord = box.chord_at(rib.x);
  rib.extruded = box.extruded_openings;
  rib.slots = rib.extruded ? 0 : slot_count(box, rib.chord);
  rib.slot_height = box.slot_fraction * rib.height;
  rib.slot_half_width = 0.5 * box.slot_width;
  rib.pitch = box.slot_pitch;
  rib.first_slot = 0.5 * rib.chord - 0.5 * (rib.slots - 1) * box.slot_pitch;
  if (static_cast<int>(r) >= box.rib_count - box.ribs_with_holes) {
    rib.holes = rib.extruded ? 0 : box.holes_per_rib;
    rib.hole_half_width = 0.5 * box.hole_width;
    rib.hole_half_height = 0.5 * box.hole_height_fraction * rib.height;
  }
  return rib;
}

double wrap(double z, double period) {
  return z - period * std::floor(z / period);
}

bool solid_at(const RibLayout& rib, bool periodic, double y, double z) {
  const double h = rib.height, c = rib.chord;
  const double slack = 1e-12 * (h + c);  // grid points computed on the section's edges count
  if (periodic) z = wrap(z, c);
  if (y < -slack || y > h + slack || (!periodic && (z < -slack || z > c + slack))) return false;
  if (rib.extruded) {
    return y >= rib.slot_height && y <= h - rib.slot_height &&
           std::abs(y - 0.5 * h) >= rib.hole_half_height;
  }
  if (rib.slots > 0 && (y < rib.slot_height || y > h - rib.slot_height)) {
    const int k = std::clamp(static_cast<int>(std::lround((z - rib.first_slot) / rib.pitch)), 0,
                             rib.slots - 1);
    if (std::abs(z - rib.slot_centre(k)) < rib.slot_half_width) return false;
  }
  if (rib.holes > 0) {
    // The holes do not overlap (make_wing_box checks), so only the one of z's share can hold it.
    const int k = std::clamp(static_cast<int>(std::floor(z * rib.holes / c)), 0, rib.holes - 1);
    if (square((z - rib.hole_centre(k)) / rib.hole_half_width) +
            square((y - 0.5 * h) / rib.hole_half_height) <
        1.0) {
      return false;
    }
  }
  return true;
}

// Distance within the rib's plane from (y, z) to its solid part: zero on it, else the distance
// to the nearest piece of its boundary (skin edges between slots, slot sides, spar edges,
// hole ellipses). Across a periodic chord the neighbouring periods' pieces count too.
double section_distance(const RibLayout& rib, bool periodic, double y, double z) {
  if (solid_at(rib, periodic, y, z)) return 0.0;
  const double h = rib.height, c = rib.chord;
  if (periodic) z = wrap(z, c);
  const double shifts[] = {0.0, -c, c};
  const int images = periodic ? 3 : 1;
  double d = infinity;
  auto piece = [&](double y0, double z0, double y1, double z1) {
    for (int i = 0; i < images; ++i) {
      const Point2 q(y, z + shifts[i]);
      d = std::min(d, segment_distance(q, Point2(y0, z0), Point2(y1, z1)));
    }
  };
  if (rib.extruded) {
    // The gaps' and the slit's edges run across the whole chord.
    for (const double edge : {rib.slot_height, h - rib.slot_height}) piece(edge, 0.0, edge, c);
    if (rib.hole_half_height > 0.0) {
      for (const double edge : {0.5 * h - rib.hole_half_height, 0.5 * h + rib.hole_half_height})
        piece(edge, 0.0, edge, c);
    }
  }
  for (const double skin : {0.0, h}) {
    // The slot's end, slot_height from the skin, toward the section's middle.
    const double end = skin == 0.0 ? rib.slot_height : h - rib.slot_height;
    double start = 0.0;
    for (int k = 0; k < rib.slots; ++k) {
      const double left = rib.slot_centre(k) - rib.slot_half_width;
      const double right = rib.slot_centre(k) + rib.slot_half_width;
      if (left > start) piece(skin, start, skin, left);
      piece(skin, left, end, left);
      piece(skin, right, end, right);
      piece(end, left, end, right);
      start = right;
    }
    if (c > start) piece(skin, start, skin, c);
  }
  if (!periodic) {
    piece(0.0, 0.0, h, 0.0);
    piece(0.0, c, h, c);
  }
  for (int k = 0; k < rib.holes; ++k) {
    for (int i = 0; i < images; ++i) {
      d = std::min(d, ellipse_distance(z + shifts[i] - rib.hole_centre(k), y - 0.5 * h,
                                       rib.hole_half_width, rib.hole_half_height));
    }
  }
  return d;
}

// Section area h(x) c(x) is quadratic in x: Simpson's rule is exact on any interval.
double section_volume(const WingBoxSpec& box, double x0, double x1) {
  auto area = [&](double x) { return box.height_at(x) * box.chord_at(x); };
  return (x1 - x0) / 6.0 * (area(x0) + 4.0 * area(0.5 * (x0 + x1)) + area(x1));
}

void require(bool condition, const char* field, const char* what) {
  if (!condition) throw std::invalid_argument(std::string("wing box: ") + field + " " + what);
}

}  // namespace

std::array<Point3, 4> face_corners(const WingBoxSpec& box, BoxFace face, double x0, double x1) {
  const double h0 = box.height_at(x0), h1 = box.height_at(x1);
  const double c0 = box.chord_at(x0), c1 = box.chord_at(x1);
  switch (face) {
    case BoxFace::lower_skin:  // rear to front across the chord: the normal points up
      return {Point3(x0, 0, c0), Point3(x1, 0, c1), Point3(x1, 0, 0), Point3(x0, 0, 0)};
    case BoxFace::upper_skin:
      return {Point3(x0, h0, 0), Point3(x1, h1, 0), Point3(x1, h1, c1), Point3(x0, h0, c0)};
    case BoxFace::front_spar:
      return {Point3(x0, 0, 0), Point3(x1, 0, 0), Point3(x1, h1, 0), Point3(x0, h0, 0)};
    case BoxFace::rear_spar:  // top to bottom: the normal points forward
      return {Point3(x0, h0, c0), Point3(x1, h1, c1), Point3(x1, 0, c1), Point3(x0, 0, c0)};
    case BoxFace::root: {
      const double h = box.root_height, c = box.root_chord;
      return {Point3(0, 0, 0), Point3(0, h, 0), Point3(0, h, c), Point3(0, 0, c)};
    }
    case BoxFace::tip: {
      const double h = box.tip_height, c = box.tip_chord, x = box.span;
      return {Point3(x, 0, 0), Point3(x, 0, c), Point3(x, h, c), Point3(x, h, 0)};
    }
  }
  throw std::invalid_argument("face_corners: unknown face");
}

TankGeometry3 make_wing_box(const WingBoxSpec& spec) {
  require(spec.span > 0.0, "span", "must be positive");
  require(spec.root_height > 0.0, "root_height", "must be positive");
  require(spec.tip_height > 0.0, "tip_height", "must be positive");
  require(spec.root_chord > 0.0, "root_chord", "must be positive");
  require(spec.tip_chord > 0.0, "tip_chord", "must be positive");
  require(spec.rib_count >= 0, "rib_count", "must not be negative");
  require(spec.slot_fraction > 0.0 && spec.slot_fraction < 0.5, "slot_fraction",
          "must be in (0, 0.5)");
  require(spec.slot_pitch > 0.0, "slot_pitch", "must be positive");
  require(spec.slot_width > 0.0 && spec.slot_width < spec.slot_pitch, "slot_width",
          "must be in (0, slot_pitch)");
  require(spec.ribs_with_holes >= 0 && spec.ribs_with_holes <= spec.rib_count, "ribs_with_holes",
          "must be in [0, rib_count]");
  require(spec.holes_per_rib >= 0, "holes_per_rib", "must not be negative");
  if (spec.ribs_with_holes > 0 && spec.extruded_openings) {
    require(spec.hole_height_fraction > 0.0 &&
                spec.hole_height_fraction < 1.0 - 2.0 * spec.slot_fraction,
            "hole_height_fraction", "must be in (0, 1 - 2 slot_fraction)");
  } else if (spec.ribs_with_holes > 0 && spec.holes_per_rib > 0) {
    // A hole must stay clear of the slots and of its neighbours: its own share of the chord.
    require(spec.hole_height_fraction > 0.0 &&
                spec.hole_height_fraction < 1.0 - 2.0 * spec.slot_fraction,
            "hole_height_fraction", "must be in (0, 1 - 2 slot_fraction)");
    require(spec.hole_width > 0.0 &&
                spec.hole_width * spec.holes_per_rib <= std::min(spec.root_chord, spec.tip_chord),
            "hole_width", "must be positive, and holes_per_rib of them must fit in the chord");
  }
  require(!spec.periodic_chord || spec.root_chord == spec.tip_chord, "periodic_chord",
          "needs root_chord == tip_chord (the period)");
  for (const SolidBlock& o : spec.obstacles) {
    require((o.upper.array() > o.lower.array()).all(), "obstacles",
            "need upper > lower on every axis");
    require(o.lower.x() >= 0.0 && o.upper.x() <= spec.span && o.lower.y() >= 0.0 &&
                o.lower.z() >= 0.0 &&
                o.upper.y() <= std::min(spec.height_at(o.lower.x()), spec.height_at(o.upper.x())) &&
                o.upper.z() <= std::min(spec.chord_at(o.lower.x()), spec.chord_at(o.upper.x())),
            "obstacles", "must lie inside the box");
  }
  TankGeometry3 g;
  g.box = spec;
  const int compartments = spec.rib_count + 1;
  for (int c = 0; c <= compartments; ++c) g.stations.push_back(spec.span * c / compartments);
  g.compartment_names = numbered_names(static_cast<std::size_t>(compartments));
  return g;
}

TankGeometry3 make_box_tank(double length, double height, double width,
                            std::vector<SolidBlock> obstacles) {
  WingBoxSpec spec;
  spec.span = length;
  spec.root_height = spec.tip_height = height;
  spec.root_chord = spec.tip_chord = width;
  spec.rib_count = 0;
  spec.ribs_with_holes = 0;
  spec.obstacles = std::move(obstacles);
  return make_wing_box(spec);
}

double TankGeometry3::volume() const {
  double v = section_volume(box, 0.0, box.span);
  for (const SolidBlock& o : box.obstacles) v -= o.volume();
  return v;
}

double TankGeometry3::compartment_volume(std::size_t c) const {
  const double x0 = stations[c], x1 = stations[c + 1];
  double v = section_volume(box, x0, x1);
  for (const SolidBlock& o : box.obstacles) {
    const double overlap = std::min(x1, o.upper.x()) - std::max(x0, o.lower.x());
    if (overlap > 0.0) v -= o.volume() * overlap / (o.upper.x() - o.lower.x());
  }
  return v;
}

double TankGeometry3::compartment_skin_area(std::size_t c) const {
  const double x0 = stations[c], x1 = stations[c + 1];
  return (x1 - x0) * 0.5 * (box.chord_at(x0) + box.chord_at(x1));
}

bool TankGeometry3::inside(const Point3& p) const {
  if (!(p.x() > 0.0 && p.x() < box.span && p.y() > 0.0 && p.y() < box.height_at(p.x())))
    return false;
  if (!box.periodic_chord && !(p.z() > 0.0 && p.z() < box.chord_at(p.x()))) return false;
  for (const SolidBlock& o : box.obstacles) {
    if (o.contains(p)) return false;
  }
  return true;
}

double TankGeometry3::distance_to_obstacles(const Point3& p) const {
  double d = infinity;
  for (const SolidBlock& o : box.obstacles) {
    if (o.contains(p)) {
      d = std::min(d, (p - o.lower).cwiseMin(o.upper - p).minCoeff());
    } else {
      d = std::min(d, (o.lower - p).cwiseMax(p - o.upper).cwiseMax(0.0).norm());
    }
  }
  return d;
}

bool TankGeometry3::obstacle_depth(const Point3& p, Point3& outward_normal, double& depth) const {
  Point3 lower, upper;
  bounds(lower, upper);
  for (const SolidBlock& o : box.obstacles) {
    if (!o.contains(p)) continue;
    depth = infinity;
    for (int axis = 0; axis < 3; ++axis) {
      // A face on the tank's own wall (the floor under a block standing on it) holds no fluid.
      const bool low_exposed = o.lower[axis] > lower[axis] + 1e-12;
      const bool high_exposed = o.upper[axis] < upper[axis] - 1e-12;
      if (low_exposed && p[axis] - o.lower[axis] < depth) {
        depth = p[axis] - o.lower[axis];
        outward_normal = -Point3::Unit(axis);
      }
      if (high_exposed && o.upper[axis] - p[axis] < depth) {
        depth = o.upper[axis] - p[axis];
        outward_normal = Point3::Unit(axis);
      }
    }
    return true;
  }
  return false;
}

BoxFace TankGeometry3::nearest_face(const Point3& p, Point3& inward_normal,
                                    double& distance) const {
  Point3 q = p;
  // Periodic along the chord, the remaining faces are prisms along z: any z inside will do.
  if (box.periodic_chord) q.z() = 0.5 * box.root_chord;
  BoxFace nearest = BoxFace::lower_skin;
  distance = infinity;
  for (const BoxFace f : all_faces) {
    if (box.periodic_chord && is_spar(f)) continue;
    const std::array<Point3, 4> corners = face_corners(box, f, 0.0, box.span);
    const Point3 normal = quad_normal(corners);
    const double d = quad_distance(q, corners, normal);
    if (d < distance) {
      distance = d;
      nearest = f;
      inward_normal = normal;
    }
  }
  return nearest;
}

double TankGeometry3::distance_to_walls(const Point3& p) const {
  return std::min({distance_to_outline(p), distance_to_ribs(p), distance_to_obstacles(p)});
}

double TankGeometry3::distance_to_outline(const Point3& p) const {
  Point3 normal;
  double d = infinity;
  nearest_face(p, normal, d);
  return d;
}

double TankGeometry3::distance_to_ribs(const Point3& p) const {
  double d = infinity;
  for (std::size_t r = 0; r < static_cast<std::size_t>(box.rib_count); ++r) {
    const double across = std::abs(p.x() - stations[r + 1]);
    if (across >= d) continue;  // the plate is no nearer than its plane
    const RibLayout rib = rib_layout(*this, r);
    d = std::min(d, std::hypot(across, section_distance(rib, box.periodic_chord, p.y(), p.z())));
  }
  return d;
}

bool TankGeometry3::rib_between(const Point3& a, const Point3& b) const {
  for (std::size_t r = 0; r < static_cast<std::size_t>(box.rib_count); ++r) {
    const double x = stations[r + 1];
    // Proper crossings only, as in 2-D: a path ending on the plate does not cross it.
    if (!((a.x() - x) * (b.x() - x) < 0.0)) continue;
    const Point3 q = a + (x - a.x()) / (b.x() - a.x()) * (b - a);
    if (rib_solid(r, q.y(), q.z())) return true;
  }
  return false;
}

bool TankGeometry3::rib_solid(std::size_t r, double y, double z) const {
  return solid_at(rib_layout(*this, r), box.periodic_chord, y, z);
}

int TankGeometry3::compartment_of(const Point3& p) const {
  if (stations.size() < 2 || p.x() < stations.front() || p.x() > stations.back()) return -1;
  const auto upper = std::upper_bound(stations.begin(), stations.end(), p.x());
  const int c = static_cast<int>(upper - stations.begin()) - 1;
  return std::min(c, static_cast<int>(compartment_count()) - 1);
}

void TankGeometry3::bounds(Point3& lower, Point3& upper) const {
  lower = Point3::Zero();
  upper = Point3(box.span, std::max(box.root_height, box.tip_height),
                 std::max(box.root_chord, box.tip_chord));
}

double TankGeometry3::volume_below(const Point3& up, double level) const {
  const double span = box.span;
  const Point2 direction(up.y(), up.z());
  auto section = [&](double x) {
    const double h = box.height_at(x), c = box.chord_at(x);
    const Polyline2 rectangle = {Point2(0, 0), Point2(h, 0), Point2(h, c), Point2(0, c)};
    return std::abs(polygon_area(clip_below(rectangle, direction, level - up.x() * x)));
  };
  // The clipped section's vertices move linearly in x, so its area is quadratic in x between
  // the stations where the plane passes a corner of the section: integrate piece by piece.
  std::vector<double> breaks = {0.0, span};
  for (const double corner_y : {0.0, 1.0}) {
    for (const double corner_z : {0.0, 1.0}) {
      auto f = [&](double x) {
        return up.x() * x + up.y() * corner_y * box.height_at(x) +
               up.z() * corner_z * box.chord_at(x) - level;
      };
      const double f0 = f(0.0), f1 = f(span);
      if ((f0 < 0.0 && f1 > 0.0) || (f0 > 0.0 && f1 < 0.0)) breaks.push_back(span * f0 / (f0 - f1));
    }
  }
  std::sort(breaks.begin(), breaks.end());
  // Three-point Gauss-Legendre: exact for the quadratic pieces, and it never samples a piece's
  // ends, where the area may jump (a plane normal to x).
  const double node = std::sqrt(0.6);
  double volume = 0.0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double middle = 0.5 * (breaks[i] + breaks[i + 1]);
    const double half = 0.5 * (breaks[i + 1] - breaks[i]);
    if (half <= 0.0) continue;
    volume += half *
              (5.0 * section(middle - node * half) + 8.0 * section(middle) +
               5.0 * section(middle + node * half)) /
              9.0;
  }
  return volume;
}

double fill_level(const TankGeometry3& geometry, const Point3& up, double fraction) {
  const WingBoxSpec& box = geometry.box;
  double low = infinity, high = -infinity;
  for (const double x : {0.0, box.span}) {
    for (const double y : {0.0, box.height_at(x)}) {
      for (const double z : {0.0, box.chord_at(x)}) {
        low = std::min(low, up.dot(Point3(x, y, z)));
        high = std::max(high, up.dot(Point3(x, y, z)));
      }
    }
  }
  if (fraction >= 1.0) return high;
  if (fraction <= 0.0) return low;
  const double target = fraction * geometry.volume();
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double middle = 0.5 * (low + high);
    if (middle == low || middle == high) break;
    (geometry.volume_below(up, middle) < target ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

}  // namespace sloshsph
