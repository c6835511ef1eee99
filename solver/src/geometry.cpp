#include "sloshsph/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace sloshsph {

double polygon_area(const Polyline2& polygon) {
  double twice = 0.0;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[(i + 1) % n];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

Polyline2 clip_below(const Polyline2& polygon, const Point2& direction, double level) {
  Polyline2 out;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[(i + 1) % n];
    const double da = direction.dot(a) - level;
    const double db = direction.dot(b) - level;
    if (da <= 0.0) out.push_back(a);
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) {
      out.push_back(a + (da / (da - db)) * (b - a));
    }
  }
  return out;
}

double segment_distance(const Point2& p, const Point2& a, const Point2& b) {
  const Point2 ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double TankGeometry::area() const {
  return std::abs(polygon_area(outline));
}

bool TankGeometry::inside(const Point2& p) const {
  bool in = false;
  for (std::size_t i = 0, n = outline.size(), j = n - 1; i < n; j = i++) {
    const Point2& a = outline[i];
    const Point2& b = outline[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

bool TankGeometry::is_wall_edge(std::size_t e) const {
  if (!periodic_x && !periodic_y) return true;
  const Point2& a = outline[e];
  const Point2& b = outline[(e + 1) % outline.size()];
  Point2 lower, upper;
  bounds(lower, upper);
  // An edge across a periodic axis (constant along it) at either end of the period.
  for (int d = 0; d < 2; ++d) {
    if (periodic(d) && a[d] == b[d] && (a[d] == lower[d] || a[d] == upper[d])) return false;
  }
  return true;
}

double TankGeometry::distance_to_walls(const Point2& p) const {
  return std::min(distance_to_outline(p), distance_to_ribs(p));
}

double TankGeometry::distance_to_outline(const Point2& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, n = outline.size(); i < n; ++i) {
    if (!is_wall_edge(i)) continue;
    d = std::min(d, segment_distance(p, outline[i], outline[(i + 1) % n]));
  }
  return d;
}

double TankGeometry::distance_to_ribs(const Point2& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& rib : ribs) {
    for (std::size_t i = 0; i + 1 < rib.size(); ++i)
      d = std::min(d, segment_distance(p, rib[i], rib[i + 1]));
  }
  return d;
}

bool TankGeometry::rib_between(const Point2& a, const Point2& b) const {
  auto side = [](const Point2& o, const Point2& p, const Point2& q) {
    const double cross = (p - o).x() * (q - o).y() - (p - o).y() * (q - o).x();
    return (cross > 0.0) - (cross < 0.0);
  };
  for (const auto& rib : ribs) {
    for (std::size_t i = 0; i + 1 < rib.size(); ++i) {
      const Point2 &c = rib[i], &d = rib[i + 1];
      // Proper crossings only: touching an end of either segment does not block.
      if (side(a, b, c) * side(a, b, d) < 0 && side(c, d, a) * side(c, d, b) < 0) return true;
    }
  }
  return false;
}

int TankGeometry::compartment_of(const Point2& p) const {
  if (stations.size() < 2 || p.x() < stations.front() || p.x() > stations.back()) return -1;
  const auto upper = std::upper_bound(stations.begin(), stations.end(), p.x());
  const int c = static_cast<int>(upper - stations.begin()) - 1;
  return std::min(c, static_cast<int>(compartment_count()) - 1);
}

Polyline2 TankGeometry::compartment_outline(std::size_t c) const {
  const Polyline2 right_of_start = clip_below(outline, Point2(-1.0, 0.0), -stations[c]);
  return clip_below(right_of_start, Point2(1.0, 0.0), stations[c + 1]);
}

void TankGeometry::bounds(Point2& lower, Point2& upper) const {
  lower = upper = outline.front();
  for (const auto& p : outline) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
}

std::vector<std::string> numbered_names(std::size_t count) {
  std::vector<std::string> names;
  for (std::size_t c = 0; c < count; ++c) {
    char name[32];
    std::snprintf(name, sizeof name, "C%02zu", c + 1);
    names.emplace_back(name);
  }
  return names;
}

TankGeometry make_box_tank(const BoxTankSpec& spec) {
  TankGeometry g;
  g.outline = {Point2(0, 0), Point2(spec.width, 0), Point2(spec.width, spec.height),
               Point2(0, spec.height)};
  g.stations = {0.0, spec.width};
  g.compartment_names = numbered_names(1);
  return g;
}

TankGeometry make_channel(const ChannelSpec& spec) {
  TankGeometry g = make_box_tank({spec.length, spec.height});
  g.periodic_x = true;
  return g;
}

TankGeometry make_periodic_box(double length) {
  TankGeometry g = make_box_tank({length, length});
  g.periodic_x = g.periodic_y = true;
  return g;
}

TankGeometry make_wing_tank(const WingTankSpec& spec) {
  if (!spec.gap_fractions.empty() &&
      static_cast<int>(spec.gap_fractions.size()) != spec.rib_count) {
    throw std::invalid_argument("wing tank: one gap fraction per rib expected");
  }
  TankGeometry g;
  const double length = spec.length;
  g.outline = {Point2(0, 0), Point2(length, 0), Point2(length, spec.tip_height),
               Point2(0, spec.root_height)};
  const int compartments = spec.rib_count + 1;
  for (int c = 0; c <= compartments; ++c) g.stations.push_back(length * c / compartments);
  for (int r = 0; r < spec.rib_count; ++r) {
    const double x = g.stations[static_cast<std::size_t>(r) + 1];
    const double height = spec.height_at(x);
    const double gap =
        (spec.gap_fractions.empty() ? spec.default_gap
                                    : spec.gap_fractions[static_cast<std::size_t>(r)]) *
        height;
    const double bottom = gap, top = height - gap;
    const bool has_hole = r >= spec.rib_count - spec.ribs_with_holes;
    if (has_hole) {
      const double half_hole = 0.5 * spec.hole_fraction * height;
      const double middle = 0.5 * height;
      g.ribs.push_back({Point2(x, bottom), Point2(x, middle - half_hole)});
      g.ribs.push_back({Point2(x, middle + half_hole), Point2(x, top)});
    } else {
      g.ribs.push_back({Point2(x, bottom), Point2(x, top)});
    }
  }
  g.compartment_names = numbered_names(static_cast<std::size_t>(compartments));
  return g;
}

}  // namespace sloshsph
