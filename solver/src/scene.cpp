#include "sloshsph/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace sloshsph {

std::vector<SkinSegment> upper_and_lower_skins(const std::vector<std::string>& names) {
  std::vector<SkinSegment> segments;
  for (std::size_t c = 0; c < names.size(); ++c) {
    for (const bool upper : {true, false}) {
      SkinSegment s;
      s.name = names[c] + (upper ? "_U" : "_L");
      s.compartment = static_cast<int>(c);
      s.upper = upper;
      segments.push_back(s);
    }
  }
  return segments;
}

std::vector<SkinSegment> skin_segments(const TankGeometry& geometry) {
  return upper_and_lower_skins(geometry.compartment_names);
}

void place_walls(const TankGeometry& geometry, double spacing, ParticleSet<2>& walls,
                 std::vector<SkinSegment>& segments, bool include_outline) {
  const Polyline2& outline = include_outline ? geometry.outline : Polyline2{};
  const double orientation = polygon_area(outline) >= 0.0 ? 1.0 : -1.0;
  Point2 corner_low, corner_high;
  geometry.bounds(corner_low, corner_high);
  for (std::size_t e = 0, n = outline.size(); e < n; ++e) {
    if (!geometry.is_wall_edge(e)) continue;  // a periodic end
    const Point2 a = outline[e];
    const Point2 b = outline[(e + 1) % n];
    const Point2 along = b - a;
    const double length = along.norm();
    // Inward normal of a counter-clockwise polygon: the edge direction turned left.
    const Point2 normal = orientation * Point2(-along.y(), along.x()) / length;
    const bool is_skin = std::abs(normal.y()) > std::abs(normal.x());
    const bool upper = normal.y() < 0.0;
    const int pieces = std::max(1, static_cast<int>(std::ceil(length / spacing - 1e-9)));
    const double share = length / pieces;
    for (int j = 0; j < pieces; ++j) {
      Point2 x = a + (static_cast<double>(j) / pieces) * along;
      // The period's upper end is its lower end: the wall line continues across the seam.
      if (geometry.periodic_x && x.x() >= corner_high.x()) x.x() = corner_low.x();
      if (geometry.periodic_y && x.y() >= corner_high.y()) x.y() = corner_low.y();
      int segment = -1;
      if (is_skin) {
        const int c = geometry.compartment_of(x);
        if (c >= 0) {
          segment = 2 * c + (upper ? 0 : 1);
          segments[static_cast<std::size_t>(segment)].length += share;
        }
      }
      add_wall_particle(walls, x, normal, segment);
    }
  }
  for (const auto& rib : geometry.ribs) {
    for (std::size_t e = 0; e + 1 < rib.size(); ++e) {
      const Point2 a = rib[e], b = rib[e + 1];
      const double length = (b - a).norm();
      const int pieces = std::max(1, static_cast<int>(std::ceil(length / spacing - 1e-9)));
      const bool last = e + 2 == rib.size();
      for (int j = 0; j <= pieces - (last ? 0 : 1); ++j) {
        add_wall_particle(walls, a + (static_cast<double>(j) / pieces) * (b - a), Point2::Zero(),
                          -1);
      }
    }
  }
}

void place_boundary_particles(const TankGeometry& geometry, double dx, double thickness,
                              double rho0, ParticleSet<2>& walls,
                              std::vector<SkinSegment>& segments) {
  Point2 lower, upper;
  geometry.bounds(lower, upper);
  const Polyline2& outline = geometry.outline;
  const double orientation = polygon_area(outline) >= 0.0 ? 1.0 : -1.0;
  const long margin = static_cast<long>(std::ceil(thickness / dx)) + 1;
  const long nx = static_cast<long>(std::ceil((upper.x() - lower.x()) / dx));
  const long ny = static_cast<long>(std::ceil((upper.y() - lower.y()) / dx));
  // Along a periodic axis the layers span the period once: the lattice continues across the seam.
  const long margin_x = geometry.periodic_x ? 0 : margin;
  const long margin_y = geometry.periodic_y ? 0 : margin;
  for (long j = -margin_y; j < ny + margin_y; ++j) {
    for (long i = -margin_x; i < nx + margin_x; ++i) {
      const Point2 p(lower.x() + (i + 0.5) * dx, lower.y() + (j + 0.5) * dx);
      // Nearest outline edge: its distance decides membership, its normal the orientation.
      double nearest = std::numeric_limits<double>::infinity();
      std::size_t edge = 0;
      for (std::size_t e = 0, n = outline.size(); e < n; ++e) {
        if (!geometry.is_wall_edge(e)) continue;
        const double d = segment_distance(p, outline[e], outline[(e + 1) % n]);
        if (d < nearest) nearest = d, edge = e;
      }
      // A point on the wall (to round-off) is the wall's whichever side inside() puts it on:
      // the fill leaves it too, so the 2-D section and the extruded 3-D box agree.
      if (geometry.inside(p) && nearest >= on_wall_tolerance * dx) continue;
      if (nearest > thickness) continue;
      const Point2 a = outline[edge], b = outline[(edge + 1) % outline.size()];
      const Point2 along = (b - a).normalized();
      const Point2 normal = orientation * Point2(-along.y(), along.x());
      int segment = -1;
      if (std::abs(normal.y()) > std::abs(normal.x())) {
        const int c = geometry.compartment_of(
            Point2(std::clamp(p.x(), geometry.stations.front(), geometry.stations.back()), p.y()));
        if (c >= 0) segment = 2 * c + (normal.y() < 0.0 ? 0 : 1);
      }
      const std::size_t k = add_wall_particle(walls, p, normal, segment, ParticleKind::boundary);
      walls.mass[k] = rho0 * dx * dx;
      walls.density[k] = rho0;
    }
  }
  // Skin lengths: the outline length inside each compartment's stations, as measured by the
  // pressure samplers (force per unit length).
  for (std::size_t e = 0, n = outline.size(); e < n; ++e) {
    if (!geometry.is_wall_edge(e)) continue;  // a periodic end is no skin
    const Point2 a = outline[e], b = outline[(e + 1) % n];
    const Point2 along = b - a;
    const Point2 normal = orientation * Point2(-along.y(), along.x()).normalized();
    if (!(std::abs(normal.y()) > std::abs(normal.x()))) continue;
    for (std::size_t c = 0; c < geometry.compartment_count(); ++c) {
      const double x0 = std::max(std::min(a.x(), b.x()), geometry.stations[c]);
      const double x1 = std::min(std::max(a.x(), b.x()), geometry.stations[c + 1]);
      if (x1 <= x0) continue;
      const double fraction = (x1 - x0) / std::abs(along.x());
      segments[2 * c + (normal.y() < 0.0 ? 0 : 1)].length += fraction * along.norm();
    }
  }
}

double fill_level(const TankGeometry& geometry, const Point2& up, double fraction) {
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const auto& p : geometry.outline) {
    low = std::min(low, up.dot(p));
    high = std::max(high, up.dot(p));
  }
  if (fraction >= 1.0) return high;
  const double target = fraction * geometry.area();
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double middle = 0.5 * (low + high);
    const double area = std::abs(polygon_area(clip_below(geometry.outline, up, middle)));
    (area < target ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

double compressed_depth(const TaitEos& eos, double gravity, double s) {
  const double a = eos.rho0 * gravity / eos.p0();
  if (a * s < 1e-12) return s;
  const double g = TaitEos::gamma;
  // int_0^s (1 + a u)^(-1/gamma) du
  return (std::pow(1.0 + a * s, (g - 1.0) / g) - 1.0) * g / ((g - 1.0) * a);
}

FillResult place_fluid(const TankGeometry& geometry, const FillSpec& spec, const Point2& gravity_up,
                       double gravity, const TaitEos& eos, ParticleSet<2>& fluid) {
  // The level surface is perpendicular to `up`; a slope tilts it (rising toward +x).
  const double tilt = std::atan(spec.surface_slope);
  const Point2 up(std::cos(tilt) * gravity_up.x() - std::sin(tilt) * gravity_up.y(),
                  std::sin(tilt) * gravity_up.x() + std::cos(tilt) * gravity_up.y());
  Point2 lower, upper;
  geometry.bounds(lower, upper);
  const double dx = spec.dx;
  const double level = spec.fraction ? fill_level(geometry, up, *spec.fraction)
                                     : std::numeric_limits<double>::infinity();
  auto in_blocks = [&](const Point2& p) { return spec.fraction || in_any_block(spec.blocks, p); };
  // The lowest sloshing mode's surface, cos(pi (x - x_min) / width), over the flat level.
  const double width = upper.x() - lower.x();
  auto mode = [&](double x) {
    return spec.surface_mode == 0.0
               ? 0.0
               : spec.surface_mode * std::cos(std::numbers::pi * (x - lower.x()) / width);
  };
  std::vector<Point2> points;
  std::vector<long> column;  // each point's lattice column
  const long nx = static_cast<long>(std::ceil((upper.x() - lower.x()) / dx));
  const long ny = static_cast<long>(std::ceil((upper.y() - lower.y()) / dx));
  for (long j = 0; j < ny; ++j) {
    for (long i = 0; i < nx; ++i) {
      const Point2 p(lower.x() + (i + 0.5) * dx, lower.y() + (j + 0.5) * dx);
      if (up.dot(p) > level + mode(p.x()) || !in_blocks(p) || !geometry.inside(p)) continue;
      if (!clear_of_walls(geometry, spec, p)) continue;
      points.push_back(p);
      column.push_back(i);
    }
  }
  FillResult result;
  result.particles = points.size();
  if (points.empty()) return result;
  const auto [bottom, top] = extent_along(points, up);
  // The free surface sits half a spacing above the top row (the top particles' volumes).
  const double surface = spec.fraction ? std::min(level, top + 0.5 * dx) : top + 0.5 * dx;
  result.level = surface;
  result.fluid_height = surface - (bottom - 0.5 * dx);
  // Depth below the surface on the uniform lattice: the weight of the lattice above sets the
  // pressure (rho0 g depth), wherever the compression then moves the particle.
  std::vector<double> lattice_depth(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    lattice_depth[k] = std::max(0.0, surface - up.dot(points[k]));
  }
  if (spec.surface_mode != 0.0) {
    // A wavy surface: each column's depth from its own top particle, half a spacing below it.
    std::vector<double> column_top(static_cast<std::size_t>(nx),
                                   -std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < points.size(); ++k) {
      double& t = column_top[static_cast<std::size_t>(column[k])];
      t = std::max(t, up.dot(points[k]));
    }
    for (std::size_t k = 0; k < points.size(); ++k) {
      lattice_depth[k] =
          column_top[static_cast<std::size_t>(column[k])] + 0.5 * dx - up.dot(points[k]);
    }
  }
  if (spec.compressed_lattice && gravity > 0.0) {
    // Keep each column's lowest particle where it is (its clearance from the floor) and move
    // the ones above it down along -up by how much the layer between them compresses.
    std::vector<double> deepest(static_cast<std::size_t>(nx), 0.0);
    for (std::size_t k = 0; k < points.size(); ++k) {
      double& d = deepest[static_cast<std::size_t>(column[k])];
      d = std::max(d, lattice_depth[k]);
    }
    for (std::size_t k = 0; k < points.size(); ++k) {
      const double s = lattice_depth[k];
      const double bottom_depth = deepest[static_cast<std::size_t>(column[k])];
      const double height = bottom_depth - s;
      const double compressed_height =
          compressed_depth(eos, gravity, bottom_depth) - compressed_depth(eos, gravity, s);
      points[k] -= (height - compressed_height) * up;
    }
  }
  const std::size_t first = fluid.size();
  fluid.resize(first + points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const std::size_t i = first + k;
    const double rho = eos.density(eos.rho0 * gravity * lattice_depth[k]);
    fluid.position[i] = points[k];
    fluid.density[i] = rho;
    fluid.pressure[i] = eos.pressure(rho);
    // The lattice cell's fuel at rest: the mass is rho0 dx^2, so the total mass is rho0 times
    // the filled area and a fill fraction reads as mass / (rho0 area), not biased by the mean
    // hydrostatic compression of the artificial equation of state.
    fluid.mass[i] = eos.rho0 * dx * dx;
    fluid.kind[i] = ParticleKind::fluid;
    fluid.origin[i] = geometry.compartment_of(points[k]);
    fluid.id[i] = static_cast<std::int64_t>(i);
  }
  return result;
}

Point2 TaylorGreenField::velocity(const Point2& x) const {
  const double k = 2.0 * std::numbers::pi / length;
  const Point2 r = x - lower;
  return amplitude * Point2(-std::cos(k * r.x()) * std::sin(k * r.y()),
                            std::sin(k * r.x()) * std::cos(k * r.y()));
}

double TaylorGreenField::pressure(const Point2& x, double rho0) const {
  const double k = 2.0 * std::numbers::pi / length;
  const Point2 r = x - lower;
  return -0.25 * rho0 * amplitude * amplitude *
         (std::cos(2.0 * k * r.x()) + std::cos(2.0 * k * r.y()));
}

void set_taylor_green(const TaylorGreenField& field, const TaitEos& eos, ParticleSet<2>& fluid) {
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    fluid.velocity[i] = field.velocity(fluid.position[i]);
    // The vortex's own pressure, through the equation of state as the hydrostatic fill does:
    // without it the first steps would launch the pressure field as an acoustic wave.
    fluid.density[i] = eos.density(field.pressure(fluid.position[i], eos.rho0));
    fluid.pressure[i] = eos.pressure(fluid.density[i]);
  }
}

}  // namespace sloshsph
