#include "sloshsph/scene3d.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sloshsph {

namespace {

// The faces that run along the span (split at the stations into compartments) and the ends.
constexpr BoxFace span_faces[] = {BoxFace::lower_skin, BoxFace::upper_skin, BoxFace::front_spar,
                                  BoxFace::rear_spar};
constexpr BoxFace end_faces[] = {BoxFace::root, BoxFace::tip};

bool is_spar(BoxFace f) {
  return f == BoxFace::front_spar || f == BoxFace::rear_spar;
}

int pieces_for(double extent, double spacing) {
  return std::max(1, static_cast<int>(std::ceil(extent / spacing - 1e-9)));
}

// Whether `segments` carries the spars' entries too (4 n) or the skins' only (2 n).
bool segments_have_spars(const TankGeometry3& geometry, const std::vector<SkinSegment>& segments) {
  const std::size_t n = geometry.compartment_count();
  if (segments.size() != 2 * n && segments.size() != 4 * n) {
    throw std::invalid_argument("3-D scene: expected " + std::to_string(2 * n) + " or " +
                                std::to_string(4 * n) + " skin segments, got " +
                                std::to_string(segments.size()));
  }
  return segments.size() == 4 * n && !geometry.box.periodic_chord;
}

// The segment of compartment c's face, or -1 for the ends and for spars that are not measured.
int face_segment(BoxFace face, int c, std::size_t n, bool spars) {
  const int spar_base = 2 * static_cast<int>(n) + 2 * c;
  switch (face) {
    case BoxFace::upper_skin:
      return 2 * c;
    case BoxFace::lower_skin:
      return 2 * c + 1;
    case BoxFace::front_spar:
      return spars ? spar_base : -1;
    case BoxFace::rear_spar:
      return spars ? spar_base + 1 : -1;
    default:
      return -1;
  }
}

Point3 bilinear(const std::array<Point3, 4>& q, double a, double b) {
  return (1.0 - b) * ((1.0 - a) * q[0] + a * q[1]) + b * ((1.0 - a) * q[3] + a * q[2]);
}

// A planar quad's area from its diagonals.
double quad_area(const Point3& p00, const Point3& p10, const Point3& p11, const Point3& p01) {
  return 0.5 * (p11 - p00).cross(p01 - p10).norm();
}

// One particle at the centre of each cell of a grid of about `spacing` on the quad. Centres
// keep every particle off the quad's edges, so faces sharing an edge never place it twice, and
// each particle's share is its cell's exact area (the shares sum to the quad's area).
void sample_quad(const std::array<Point3, 4>& q, double spacing, int segment, ParticleSet<3>& walls,
                 std::vector<SkinSegment>& segments) {
  const Point3 normal = (q[1] - q[0]).cross(q[3] - q[0]).normalized();
  const int nu = pieces_for(std::max((q[1] - q[0]).norm(), (q[2] - q[3]).norm()), spacing);
  const int nv = pieces_for(std::max((q[3] - q[0]).norm(), (q[2] - q[1]).norm()), spacing);
  for (int j = 0; j < nv; ++j) {
    const double b0 = static_cast<double>(j) / nv, b1 = static_cast<double>(j + 1) / nv;
    for (int i = 0; i < nu; ++i) {
      const double a0 = static_cast<double>(i) / nu, a1 = static_cast<double>(i + 1) / nu;
      add_wall_particle(walls, bilinear(q, 0.5 * (a0 + a1), 0.5 * (b0 + b1)), normal, segment);
      if (segment >= 0) {
        segments[static_cast<std::size_t>(segment)].length += quad_area(
            bilinear(q, a0, b0), bilinear(q, a1, b0), bilinear(q, a1, b1), bilinear(q, a0, b1));
      }
    }
  }
}

// Lattices along a periodic chord must close on themselves at the seam.
void require_whole_period(const TankGeometry3& geometry, double dx, const char* where) {
  if (!geometry.box.periodic_chord) return;
  const double cells = geometry.box.root_chord / dx;
  if (std::abs(cells - std::round(cells)) > 1e-6 * std::max(1.0, cells)) {
    throw std::invalid_argument(std::string(where) +
                                ": a periodic chord must be a whole number of dx");
  }
}

}  // namespace

std::vector<SkinSegment> skin_segments(const TankGeometry3& geometry, bool spars) {
  if (spars && geometry.box.periodic_chord) {
    throw std::invalid_argument("skin_segments: a periodic_chord box has no spars");
  }
  std::vector<SkinSegment> segments = upper_and_lower_skins(geometry.compartment_names);
  const std::size_t n = geometry.compartment_count();
  if (!spars) return segments;
  for (std::size_t c = 0; c < n; ++c) {
    for (const bool rear : {false, true}) {
      SkinSegment s;
      s.name = geometry.compartment_names[c] + (rear ? "_R" : "_F");
      s.compartment = static_cast<int>(c);
      segments.push_back(s);
    }
  }
  return segments;
}

void place_walls(const TankGeometry3& geometry, double spacing, ParticleSet<3>& walls,
                 std::vector<SkinSegment>& segments, bool include_outline) {
  if (!(spacing > 0.0)) throw std::invalid_argument("place_walls: spacing must be positive");
  const WingBoxSpec& box = geometry.box;
  const std::size_t n = geometry.compartment_count();
  if (include_outline) {
    const bool spars = segments_have_spars(geometry, segments);
    for (const BoxFace face : span_faces) {
      if (box.periodic_chord && is_spar(face)) continue;  // the box is open along the chord
      // Split at the stations: no cell straddles two compartments, so each segment's area is
      // exactly its compartment's share of the face.
      for (std::size_t c = 0; c < n; ++c) {
        const auto corners =
            face_corners(box, face, geometry.stations[c], geometry.stations[c + 1]);
        sample_quad(corners, spacing, face_segment(face, static_cast<int>(c), n, spars), walls,
                    segments);
      }
    }
    for (const BoxFace face : end_faces) {
      sample_quad(face_corners(box, face, 0.0, box.span), spacing, -1, walls, segments);
    }
  }
  for (std::size_t r = 0; r < static_cast<std::size_t>(box.rib_count); ++r) {
    const double x = geometry.stations[r + 1];
    const double h = box.height_at(x), chord = box.chord_at(x);
    const int ny = pieces_for(h, spacing), nz = pieces_for(chord, spacing);
    // Nodes including the section's edges (the rib meets the skins and spars); along a periodic
    // chord the last column is the first one of the next period.
    const int last_z = box.periodic_chord ? nz - 1 : nz;
    for (int k = 0; k <= last_z; ++k) {
      const double z = chord * k / nz;
      for (int j = 0; j <= ny; ++j) {
        const double y = h * j / ny;
        if (geometry.rib_solid(r, y, z))
          add_wall_particle(walls, Point3(x, y, z), Point3::Zero(), -1);
      }
    }
  }
}

void place_boundary_particles(const TankGeometry3& geometry, double dx, double thickness,
                              double rho0, ParticleSet<3>& walls,
                              std::vector<SkinSegment>& segments) {
  if (!(dx > 0.0)) throw std::invalid_argument("place_boundary_particles: dx must be positive");
  require_whole_period(geometry, dx, "place_boundary_particles");
  const WingBoxSpec& box = geometry.box;
  const bool spars = segments_have_spars(geometry, segments);
  const std::size_t n = geometry.compartment_count();
  Point3 lower, upper;
  geometry.bounds(lower, upper);
  const long margin = static_cast<long>(std::ceil(thickness / dx)) + 1;
  const long nx = static_cast<long>(std::ceil((upper.x() - lower.x()) / dx - 1e-9));
  const long ny = static_cast<long>(std::ceil((upper.y() - lower.y()) / dx - 1e-9));
  const long nz = static_cast<long>(std::ceil((upper.z() - lower.z()) / dx - 1e-9));
  // Along a periodic chord the layers span the period once: the lattice continues across it.
  const long margin_z = box.periodic_chord ? 0 : margin;
  auto add_dummy = [&](const Point3& p, const Point3& normal, int segment) {
    const std::size_t w = add_wall_particle(walls, p, normal, segment, ParticleKind::boundary);
    walls.mass[w] = rho0 * dx * dx * dx;
    walls.density[w] = rho0;
  };
  for (long k = -margin_z; k < nz + margin_z; ++k) {
    for (long j = -margin; j < ny + margin; ++j) {
      for (long i = -margin; i < nx + margin; ++i) {
        const Point3 p = lower + dx * Point3(i + 0.5, j + 0.5, k + 0.5);
        const bool in_tank = geometry.inside(p);
        Point3 normal;
        double distance = 0.0;
        if (!in_tank && geometry.obstacle_depth(p, normal, distance)) {
          if (distance > thickness) continue;
          add_dummy(p, normal, -1);
          continue;
        }
        const BoxFace face = geometry.nearest_face(p, normal, distance);
        // A point on a face (to round-off) is the wall's, as in 2-D: the fill leaves it too.
        if (in_tank && distance >= on_wall_tolerance * dx) continue;
        if (distance > thickness) continue;
        // Beyond the root or tip a skin particle belongs to the end compartment, as in 2-D.
        const int c = geometry.compartment_of(Point3(
            std::clamp(p.x(), geometry.stations.front(), geometry.stations.back()), p.y(), p.z()));
        const int segment = c >= 0 ? face_segment(face, c, n, spars) : -1;
        add_dummy(p, normal, segment);
      }
    }
  }
  // The segments' areas: each face's area within the compartment's stations, as the pressure
  // samplers divide the force by it (not the particles' count, which depends on the lattice).
  for (std::size_t c = 0; c < n; ++c) {
    for (const BoxFace face : span_faces) {
      const int segment = face_segment(face, static_cast<int>(c), n, spars);
      if (segment < 0) continue;
      const auto q = face_corners(box, face, geometry.stations[c], geometry.stations[c + 1]);
      segments[static_cast<std::size_t>(segment)].length += quad_area(q[0], q[1], q[2], q[3]);
    }
  }
}

FillResult place_fluid(const TankGeometry3& geometry, const FillSpec& spec,
                       const Point3& gravity_up, double gravity, const TaitEos& eos,
                       ParticleSet<3>& fluid) {
  // The 2-D fill's extras have no 3-D form yet: refuse them rather than ignore them.
  auto refuse = [](const char* key) {
    throw std::invalid_argument(std::string("3-D fill: ") + key +
                                " is not supported in 3-D (fill fractions only)");
  };
  if (!spec.blocks.empty()) refuse("fill.blocks of two coordinates");
  if (spec.surface_slope != 0.0) refuse("fill.surface_slope");
  if (spec.surface_mode != 0.0) refuse("fill.surface_mode_amplitude");
  if (spec.compressed_lattice) refuse("fill.lattice \"compressed\"");
  if (spec.taylor_green) refuse("fill.initial_velocity");
  if (spec.fraction.has_value() == !spec.blocks3.empty())
    throw std::invalid_argument("3-D fill: expected exactly one of fill.fraction or fill.blocks");
  if (!(spec.dx > 0.0)) throw std::invalid_argument("3-D fill: resolution dx must be positive");
  if (!(gravity_up.norm() > 0.0)) throw std::invalid_argument("3-D fill: up must not be zero");
  const double dx = spec.dx;
  require_whole_period(geometry, dx, "3-D fill");
  const Point3 up = gravity_up.normalized();
  const double level = spec.fraction ? fill_level(geometry, up, *spec.fraction)
                                     : std::numeric_limits<double>::infinity();
  auto in_blocks = [&](const Point3& p) { return spec.fraction || in_any_block(spec.blocks3, p); };
  Point3 lower, upper;
  geometry.bounds(lower, upper);
  const long nx = static_cast<long>(std::ceil((upper.x() - lower.x()) / dx - 1e-9));
  const long ny = static_cast<long>(std::ceil((upper.y() - lower.y()) / dx - 1e-9));
  const long nz = static_cast<long>(std::ceil((upper.z() - lower.z()) / dx - 1e-9));
  std::vector<Point3> points;
  for (long k = 0; k < nz; ++k) {
    for (long j = 0; j < ny; ++j) {
      for (long i = 0; i < nx; ++i) {
        const Point3 p = lower + dx * Point3(i + 0.5, j + 0.5, k + 0.5);
        if (up.dot(p) > level || !in_blocks(p) || !geometry.inside(p)) continue;
        if (!clear_of_walls(geometry, spec, p)) continue;
        points.push_back(p);
      }
    }
  }
  FillResult result;
  result.particles = points.size();
  if (points.empty()) return result;
  const auto [bottom, top] = extent_along(points, up);
  // As in 2-D: the free surface sits (at most, for a fraction) half a spacing above the top row.
  const double surface = std::min(level, top + 0.5 * dx);
  result.level = surface;
  result.fluid_height = surface - (bottom - 0.5 * dx);
  const std::size_t first = fluid.size();
  fluid.resize(first + points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const std::size_t i = first + k;
    const double depth = std::max(0.0, surface - up.dot(points[k]));
    const double rho = eos.density(eos.rho0 * gravity * depth);
    fluid.position[i] = points[k];
    fluid.density[i] = rho;
    fluid.pressure[i] = eos.pressure(rho);
    // rho0 dx^3: the fill's mass is rho0 times its lattice volume, whatever c0 compresses it by.
    fluid.mass[i] = eos.rho0 * dx * dx * dx;
    fluid.kind[i] = ParticleKind::fluid;
    fluid.origin[i] = geometry.compartment_of(points[k]);
    fluid.id[i] = static_cast<std::int64_t>(i);
  }
  return result;
}

}  // namespace sloshsph
