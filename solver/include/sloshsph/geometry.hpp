#pragma once
// 2-D tank geometry: a closed outline polygon, internal ribs, and the span stations that
// split the tank into compartments. Generators build the standard shapes from a few numbers.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace sloshsph {

using Point2 = Eigen::Vector2d;
using Polyline2 = std::vector<Point2>;

struct TankGeometry {
  Polyline2 outline;             // closed polygon, counter-clockwise, last vertex != first
  std::vector<Polyline2> ribs;   // internal wall pieces, open polylines
  std::vector<double> stations;  // compartment c spans stations[c] <= x < stations[c + 1]
  std::vector<std::string> compartment_names;
  // Open and periodic along x (a channel) or y: the outline's edges at its lowest and highest
  // x (or y) are the period's ends, not walls. Both: a doubly periodic box with no walls.
  bool periodic_x = false;
  bool periodic_y = false;
  bool periodic(int axis) const { return axis == 0 ? periodic_x : periodic_y; }

  // Whether outline edge e (from vertex e to e + 1) is a wall (false for a periodic end).
  bool is_wall_edge(std::size_t e) const;

  std::size_t compartment_count() const { return stations.empty() ? 0 : stations.size() - 1; }
  double area() const;
  bool inside(const Point2& p) const;
  // Distance from p to the nearest wall (outline edge or rib).
  double distance_to_walls(const Point2& p) const;
  double distance_to_outline(const Point2& p) const;  // the outline's wall edges only
  double distance_to_ribs(const Point2& p) const;
  // Whether the straight path from a to b crosses a rib (a thin plate: what lies behind it is
  // on its other face).
  bool rib_between(const Point2& a, const Point2& b) const;
  // -1 outside the stations.
  int compartment_of(const Point2& p) const;
  double compartment_width(std::size_t c) const { return stations[c + 1] - stations[c]; }
  // The compartment's polygon: the outline clipped to its station interval.
  Polyline2 compartment_outline(std::size_t c) const;
  void bounds(Point2& lower, Point2& upper) const;
};

// A channel between two plates, y = 0 and y = height, open and periodic along x with period
// [0, length): Poiseuille flow.
struct ChannelSpec {
  double length = 1.0;
  double height = 1.0;
};
TankGeometry make_channel(const ChannelSpec& spec);

// A square [0, length)^2, periodic along x and y, with no walls at all: the Taylor-Green vortex.
TankGeometry make_periodic_box(double length);

struct BoxTankSpec {
  double width = 1.0;
  double height = 1.0;
};
TankGeometry make_box_tank(const BoxTankSpec& spec);

// The study's wing-tank section: straight lower skin, upper skin tapering linearly, ribs
// equally spaced with gaps at both skins, lightening holes at mid-height in the outboard ribs.
struct WingTankSpec {
  double length = 9.0;
  double root_height = 0.60;  // inboard end (x = 0)
  double tip_height = 0.40;   // outboard end (x = length)
  int rib_count = 9;
  std::vector<double> gap_fractions;  // per rib, of the local rib height; empty: default_gap
  double default_gap = 0.06;
  int ribs_with_holes = 4;      // counted from the outboard end
  double hole_fraction = 0.06;  // hole height as a fraction of the local rib height
  double height_at(double x) const { return root_height + (tip_height - root_height) * x / length; }
};
TankGeometry make_wing_tank(const WingTankSpec& spec);

// Polygon helpers.
double polygon_area(const Polyline2& polygon);  // signed, positive when counter-clockwise
// The part of polygon where direction . p <= level (Sutherland-Hodgman against one half-plane).
Polyline2 clip_below(const Polyline2& polygon, const Point2& direction, double level);
double segment_distance(const Point2& p, const Point2& a, const Point2& b);

// Compartment names "C01", "C02", ...: shared by the 2-D tanks and the 3-D wing box.
std::vector<std::string> numbered_names(std::size_t count);

}  // namespace sloshsph
