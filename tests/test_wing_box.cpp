// The 3-D wing box (issue 17): its volumes and fill levels against independent integrals, the
// rib cut-outs, the nearest faces, and the particles the scene places for it. A small box keeps
// every test well under a second.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "sloshsph/eos.hpp"
#include "sloshsph/geometry3d.hpp"
#include "sloshsph/scene3d.hpp"

namespace sloshsph {
namespace {

// Span 1, heights 0.3 / 0.2, chords 0.4 / 0.3, ribs at x = 0.25, 0.5, 0.75; the outboard rib
// has two holes.
WingBoxSpec small_box() {
  WingBoxSpec s;
  s.span = 1.0;
  s.root_height = 0.3;
  s.tip_height = 0.2;
  s.root_chord = 0.4;
  s.tip_chord = 0.3;
  s.rib_count = 3;
  s.slot_fraction = 0.1;
  s.slot_pitch = 0.1;
  s.slot_width = 0.03;
  s.ribs_with_holes = 1;
  s.holes_per_rib = 2;
  s.hole_height_fraction = 0.3;
  s.hole_width = 0.1;
  return s;
}

// A periodic slab of the small box's section: chord 0.2 (four dx of 0.05).
WingBoxSpec periodic_box() {
  WingBoxSpec s = small_box();
  s.root_chord = s.tip_chord = 0.2;
  s.ribs_with_holes = 0;
  s.periodic_chord = true;
  return s;
}

// int_x0^x1 h(x) c(x) dx with both linear, in closed form.
double prism_volume(const WingBoxSpec& s, double x0, double x1) {
  const double dh = (s.tip_height - s.root_height) / s.span;
  const double dc = (s.tip_chord - s.root_chord) / s.span;
  auto antiderivative = [&](double x) {
    return s.root_height * s.root_chord * x +
           0.5 * (s.root_height * dc + s.root_chord * dh) * x * x + dh * dc * x * x * x / 3.0;
  };
  return antiderivative(x1) - antiderivative(x0);
}

// Volume below up . p = level by the midpoint rule over (x, z): the fluid column at each point
// is y from 0 to min(h, (level - up.x x - up.z z) / up.y) (up.y > 0).
double column_volume(const WingBoxSpec& s, const Point3& up, double level, int n) {
  double v = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = s.span * (i + 0.5) / n;
    const double c = s.chord_at(x), h = s.height_at(x);
    for (int k = 0; k < n; ++k) {
      const double z = c * (k + 0.5) / n;
      const double y = (level - up.x() * x - up.z() * z) / up.y();
      v += std::clamp(y, 0.0, h) * (s.span / n) * (c / n);
    }
  }
  return v;
}

Point3 dihedral_up(double degrees) {
  const double a = degrees * std::numbers::pi / 180.0;
  return Point3(std::sin(a), std::cos(a), 0.0);
}

TEST(WingBox, VolumeMatchesTheTaperedPrismAndTheVolumeBelowEverything) {
  const TankGeometry3 g = make_wing_box(small_box());
  // 0.12 - 0.035 + 0.01 / 3 by hand.
  EXPECT_NEAR(g.volume(), 0.12 - 0.035 + 0.01 / 3.0, 1e-15);
  EXPECT_NEAR(g.volume(), prism_volume(g.box, 0.0, 1.0), 1e-15);
  for (const Point3& up :
       {Point3(0, 1, 0), dihedral_up(6.0), Point3(0.2, 0.9, -0.4).normalized(), Point3(1, 0, 0)}) {
    EXPECT_NEAR(g.volume_below(up, 10.0), g.volume(), 1e-14) << up.transpose();
    EXPECT_NEAR(g.volume_below(up, -10.0), 0.0, 1e-14) << up.transpose();
  }
  // A plane normal to the span cuts the box at x = 0.4.
  EXPECT_NEAR(g.volume_below(Point3(1, 0, 0), 0.4), prism_volume(g.box, 0.0, 0.4), 1e-14);
}

TEST(WingBox, VolumeBelowAnObliquePlaneMatchesAColumnIntegral) {
  const TankGeometry3 g = make_wing_box(small_box());
  const Point3 up = Point3(0.25, 0.9, 0.35).normalized();
  for (const double level : {0.1, 0.2, 0.3}) {
    const double expected = column_volume(g.box, up, level, 1000);
    EXPECT_NEAR(g.volume_below(up, level), expected, 2e-5 * expected) << "level " << level;
  }
}

TEST(WingBox, FillLevelRoundTripUnderDihedral) {
  const TankGeometry3 g = make_wing_box(small_box());
  const Point3 up = dihedral_up(6.0);
  for (const double fraction : {0.3, 0.8}) {
    const double level = fill_level(g, up, fraction);
    EXPECT_NEAR(g.volume_below(up, level), fraction * g.volume(), 1e-12) << fraction;
    // The level again from an integral that does not use the geometry's own clipping.
    EXPECT_NEAR(column_volume(g.box, up, level, 1000), fraction * g.volume(), 1e-5 * g.volume())
        << fraction;
  }
  EXPECT_NEAR(fill_level(g, up, 1.0), up.dot(Point3(1.0, 0.2, 0.3)), 1e-15);  // the tip's top
  EXPECT_LT(fill_level(g, up, 0.3), fill_level(g, up, 0.8));
}

TEST(WingBox, CompartmentsSplitTheVolumeAndTheLowerSkin) {
  const TankGeometry3 g = make_wing_box(small_box());
  ASSERT_EQ(g.compartment_count(), 4u);
  ASSERT_EQ(g.compartment_names.size(), 4u);
  EXPECT_EQ(g.compartment_names.front(), "C01");
  EXPECT_EQ(g.compartment_names.back(), "C04");
  double volume = 0.0, skin = 0.0;
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_NEAR(g.compartment_width(c), 0.25, 1e-15);
    const double x0 = 0.25 * c, x1 = x0 + 0.25;
    EXPECT_NEAR(g.compartment_volume(c), prism_volume(g.box, x0, x1), 1e-15);
    EXPECT_NEAR(g.compartment_skin_area(c), 0.25 * (0.4 - 0.1 * (x0 + x1) / 2.0), 1e-15);
    volume += g.compartment_volume(c);
    skin += g.compartment_skin_area(c);
  }
  EXPECT_NEAR(volume, g.volume(), 1e-15);
  EXPECT_NEAR(skin, 0.35, 1e-15);
  EXPECT_EQ(g.compartment_of(Point3(0.3, 0.1, 0.1)), 1);
  EXPECT_EQ(g.compartment_of(Point3(1.2, 0.1, 0.1)), -1);
}

TEST(WingBox, InvalidSpecsAreRefusedByField) {
  auto message = [](WingBoxSpec s) {
    try {
      make_wing_box(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  WingBoxSpec s = small_box();
  s.span = 0.0;
  EXPECT_NE(message(s).find("span"), std::string::npos) << message(s);
  s = small_box();
  s.slot_fraction = 0.5;
  EXPECT_NE(message(s).find("slot_fraction"), std::string::npos) << message(s);
  s = small_box();
  s.tip_chord = -0.1;
  EXPECT_NE(message(s).find("tip_chord"), std::string::npos) << message(s);
  s = small_box();
  s.hole_width = 0.2;  // two of them do not fit in the 0.3 m tip chord
  EXPECT_NE(message(s).find("hole_width"), std::string::npos) << message(s);
  s = small_box();
  s.periodic_chord = true;  // tapered chord
  EXPECT_NE(message(s).find("periodic_chord"), std::string::npos) << message(s);
  EXPECT_EQ(message(small_box()), "accepted");
  EXPECT_EQ(message(WingBoxSpec{}), "accepted");
}

TEST(WingBox, RibSlotsAndHolesAreOpen) {
  const TankGeometry3 g = make_wing_box(small_box());
  const WingBoxSpec& s = g.box;
  for (std::size_t r = 0; r < 3; ++r) {
    const double x = 0.25 * (r + 1);
    const double h = s.height_at(x), c = s.chord_at(x);
    // Count the slots along the chord, a tenth of the slot height above the lower skin.
    int slots = 0;
    bool was_solid = true;
    const int samples = 4000;
    for (int k = 0; k <= samples; ++k) {
      const bool solid = g.rib_solid(r, 0.05 * s.slot_fraction * h, c * k / samples);
      if (was_solid && !solid) ++slots;
      was_solid = solid;
    }
    const int whole = static_cast<int>(std::floor((c - s.slot_width) / s.slot_pitch)) + 1;
    EXPECT_EQ(slots, whole) << "rib " << r;
    EXPECT_GE(slots, static_cast<int>(std::floor(c / s.slot_pitch))) << "rib " << r;
    EXPECT_LE(slots, static_cast<int>(std::floor(c / s.slot_pitch)) + 1) << "rib " << r;
    // The pattern is centred: the first slot's centre is as far from the front spar as the last
    // one's from the rear spar.
    const double first = 0.5 * c - 0.5 * (whole - 1) * s.slot_pitch;
    const double last = first + (whole - 1) * s.slot_pitch;
    EXPECT_NEAR(first, c - last, 1e-12);
    for (const double y : {0.5 * s.slot_fraction * h, h - 0.5 * s.slot_fraction * h}) {
      EXPECT_FALSE(g.rib_solid(r, y, first)) << "slot centre, rib " << r << " y " << y;
      EXPECT_FALSE(g.rib_solid(r, y, last + 0.4 * s.slot_width)) << "inside the last slot";
      EXPECT_TRUE(g.rib_solid(r, y, first + 0.5 * s.slot_pitch)) << "between slots";
      EXPECT_TRUE(g.rib_solid(r, y, 0.5 * (first - 0.5 * s.slot_width))) << "before the first";
    }
    // The slots are slot_fraction of the local height high.
    EXPECT_FALSE(g.rib_solid(r, 0.99 * s.slot_fraction * h, first));
    EXPECT_TRUE(g.rib_solid(r, 1.01 * s.slot_fraction * h, first));
    EXPECT_TRUE(g.rib_solid(r, h - 1.01 * s.slot_fraction * h, first));
    EXPECT_FALSE(g.rib_solid(r, h + 0.01, 0.5 * c)) << "above the section";
    EXPECT_FALSE(g.rib_solid(r, 0.5 * h, c + 0.01)) << "behind the rear spar";
    // Holes at mid-height in the outboard rib only, centred at chord (k + 1/2) / 2.
    for (int k = 0; k < 2; ++k) {
      const double zc = c * (k + 0.5) / 2.0;
      EXPECT_EQ(g.rib_solid(r, 0.5 * h, zc), r != 2) << "rib " << r << " hole " << k;
      EXPECT_EQ(g.rib_solid(r, 0.5 * h, zc + 0.45 * s.hole_width), r != 2);
      EXPECT_EQ(g.rib_solid(r, 0.5 * h + 0.45 * s.hole_height_fraction * h, zc), r != 2);
      EXPECT_TRUE(g.rib_solid(r, 0.5 * h, zc + 0.55 * s.hole_width)) << "beside the hole";
      EXPECT_TRUE(g.rib_solid(r, 0.5 * h + 0.55 * s.hole_height_fraction * h, zc));
      // The ellipse, not its bounding box: the box's corner is solid.
      EXPECT_TRUE(
          g.rib_solid(r, 0.5 * h + 0.45 * s.hole_height_fraction * h, zc + 0.45 * s.hole_width));
    }
  }
  EXPECT_THROW(g.rib_solid(3, 0.1, 0.1), std::out_of_range);
}

TEST(WingBox, RibBetweenBlocksOnlyWhereTheRibIsSolid) {
  const TankGeometry3 g = make_wing_box(small_box());
  const double h = g.box.height_at(0.25), c = g.box.chord_at(0.25);
  const double first_slot = 0.5 * c - 1.5 * g.box.slot_pitch;  // four slots on this rib
  const double low = 0.5 * g.box.slot_fraction * h;
  EXPECT_TRUE(g.rib_between(Point3(0.2, 0.5 * h, 0.2), Point3(0.3, 0.5 * h, 0.2)));
  EXPECT_FALSE(g.rib_between(Point3(0.2, low, first_slot), Point3(0.3, low, first_slot)))
      << "through a slot at the lower skin";
  EXPECT_FALSE(g.rib_between(Point3(0.2, h - low, first_slot), Point3(0.3, h - low, first_slot)))
      << "through a slot at the upper skin";
  EXPECT_TRUE(
      g.rib_between(Point3(0.2, low, first_slot + 0.05), Point3(0.3, low, first_slot + 0.05)))
      << "between slots";
  EXPECT_FALSE(g.rib_between(Point3(0.1, 0.5 * h, 0.2), Point3(0.2, 0.5 * h, 0.2)))
      << "within one compartment";
  // Through the outboard rib's first hole, and diagonally through its solid middle.
  const double h3 = g.box.height_at(0.75), c3 = g.box.chord_at(0.75);
  EXPECT_FALSE(g.rib_between(Point3(0.7, 0.5 * h3, 0.25 * c3), Point3(0.8, 0.5 * h3, 0.25 * c3)));
  EXPECT_TRUE(g.rib_between(Point3(0.7, 0.5 * h3, 0.4 * c3), Point3(0.8, 0.5 * h3, 0.6 * c3)));
  // Across two ribs, one crossing solid is enough.
  EXPECT_TRUE(g.rib_between(Point3(0.2, low, first_slot), Point3(0.6, low, first_slot + 0.05)));
}

TEST(WingBox, NearestFaceNormalsIncludingTheSlopingUpperSkinAndRearSpar) {
  const TankGeometry3 g = make_wing_box(small_box());
  Point3 n;
  double d = 0.0;
  EXPECT_EQ(g.nearest_face(Point3(0.5, 0.01, 0.15), n, d), BoxFace::lower_skin);
  EXPECT_NEAR((n - Point3(0, 1, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(d, 0.01, 1e-12);
  // Upper skin y = 0.3 - 0.1 x: inward normal (-0.1, -1, 0) / |.|.
  const Point3 upper_normal = Point3(-0.1, -1.0, 0.0).normalized();
  EXPECT_EQ(g.nearest_face(Point3(0.5, 0.24, 0.15), n, d), BoxFace::upper_skin);
  EXPECT_NEAR((n - upper_normal).norm(), 0.0, 1e-12);
  EXPECT_NEAR(d, 0.01 * std::abs(upper_normal.y()), 1e-12);
  // Outside above the upper skin: the same face and normal, the distance to its plane.
  EXPECT_EQ(g.nearest_face(Point3(0.5, 0.27, 0.15), n, d), BoxFace::upper_skin);
  EXPECT_NEAR((n - upper_normal).norm(), 0.0, 1e-12);
  EXPECT_NEAR(d, 0.02 * std::abs(upper_normal.y()), 1e-12);
  // Rear spar z = 0.4 - 0.1 x: inward normal (-0.1, 0, -1) / |.|.
  EXPECT_EQ(g.nearest_face(Point3(0.5, 0.12, 0.345), n, d), BoxFace::rear_spar);
  EXPECT_NEAR((n - Point3(-0.1, 0.0, -1.0).normalized()).norm(), 0.0, 1e-12);
  EXPECT_EQ(g.nearest_face(Point3(0.5, 0.12, 0.005), n, d), BoxFace::front_spar);
  EXPECT_NEAR((n - Point3(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_EQ(g.nearest_face(Point3(0.003, 0.12, 0.2), n, d), BoxFace::root);
  EXPECT_NEAR((n - Point3(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(g.nearest_face(Point3(1.02, 0.1, 0.15), n, d), BoxFace::tip);
  EXPECT_NEAR((n - Point3(-1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(d, 0.02, 1e-12);
  // Beyond an edge the distance is to the edge, not to either plane.
  g.nearest_face(Point3(-0.03, -0.04, 0.2), n, d);
  EXPECT_NEAR(d, 0.05, 1e-12);
  g.nearest_face(Point3(1.03, 0.1, -0.04), n, d);
  EXPECT_NEAR(d, 0.05, 1e-12);
  // Inside, the walls' distance also sees the ribs (a solid middle), not their openings.
  EXPECT_NEAR(g.distance_to_walls(Point3(0.24, 0.14, 0.2)), 0.01, 1e-12);
  EXPECT_NEAR(g.distance_to_ribs(Point3(0.5, 0.125, 0.175)), 0.0, 1e-12);
  const double c3 = g.box.chord_at(0.75), h3 = g.box.height_at(0.75);
  // From the centre of a hole, in the rib's plane: the ellipse's minor half-axis.
  EXPECT_NEAR(g.distance_to_ribs(Point3(0.75, 0.5 * h3, 0.25 * c3)), 0.15 * h3, 1e-9);
  // From a lower slot's centre line at the skin: half the slot's width.
  const double c1 = g.box.chord_at(0.25);
  EXPECT_NEAR(g.distance_to_ribs(Point3(0.25, 0.0, 0.5 * c1 - 0.15)), 0.015, 1e-12);
}

TEST(WingBox, SkinSegmentsAreNumberedAsInTwoDimensionsWithSparsAfter) {
  const TankGeometry3 g = make_wing_box(small_box());
  const std::vector<SkinSegment> skins = skin_segments(g, false);
  ASSERT_EQ(skins.size(), 8u);
  const std::vector<SkinSegment> all = skin_segments(g, true);
  ASSERT_EQ(all.size(), 16u);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(all[2 * c].name, g.compartment_names[c] + "_U");
    EXPECT_TRUE(all[2 * c].upper);
    EXPECT_EQ(all[2 * c + 1].name, g.compartment_names[c] + "_L");
    EXPECT_EQ(all[8 + 2 * c].name, g.compartment_names[c] + "_F");
    EXPECT_EQ(all[8 + 2 * c + 1].name, g.compartment_names[c] + "_R");
    for (const std::size_t s : {2 * c, 2 * c + 1, 8 + 2 * c, 9 + 2 * c}) {
      EXPECT_EQ(all[s].compartment, static_cast<int>(c));
      EXPECT_EQ(all[s].length, 0.0);
    }
    EXPECT_EQ(skins[2 * c + 1].name, all[2 * c + 1].name);
  }
}

// Exact face areas within compartment c, from the slopes: upper skin = chord integral times
// sqrt(1 + h'^2), front spar = height integral, rear spar = height integral times sqrt(1 + c'^2).
struct FaceAreas {
  double lower, upper, front, rear;
};
FaceAreas face_areas(const TankGeometry3& g, std::size_t c) {
  const double x0 = g.stations[c], x1 = g.stations[c + 1];
  const double chord = (x1 - x0) * 0.5 * (g.box.chord_at(x0) + g.box.chord_at(x1));
  const double height = (x1 - x0) * 0.5 * (g.box.height_at(x0) + g.box.height_at(x1));
  const double dh = (g.box.tip_height - g.box.root_height) / g.box.span;
  const double dc = (g.box.tip_chord - g.box.root_chord) / g.box.span;
  return {chord, chord * std::hypot(1.0, dh), height, height * std::hypot(1.0, dc)};
}

TEST(WingBox, LennardJonesWallsCoverEachFaceAndLeaveTheSlotsOpen) {
  const TankGeometry3 g = make_wing_box(small_box());
  std::vector<SkinSegment> segments = skin_segments(g, true);
  ParticleSet<3> walls;
  const double spacing = 0.02;
  place_walls(g, spacing, walls, segments);
  for (std::size_t c = 0; c < 4; ++c) {
    const FaceAreas a = face_areas(g, c);
    EXPECT_NEAR(segments[2 * c].length, a.upper, 0.01 * a.upper) << segments[2 * c].name;
    EXPECT_NEAR(segments[2 * c + 1].length, a.lower, 0.01 * a.lower) << segments[2 * c + 1].name;
    EXPECT_NEAR(segments[8 + 2 * c].length, a.front, 0.01 * a.front) << segments[8 + 2 * c].name;
    EXPECT_NEAR(segments[9 + 2 * c].length, a.rear, 0.01 * a.rear) << segments[9 + 2 * c].name;
  }
  std::size_t rib_particles = 0, outline_particles = 0;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Point3& p = walls.position[w];
    EXPECT_EQ(walls.kind[w], ParticleKind::wall);
    EXPECT_EQ(walls.id[w], static_cast<std::int64_t>(w));
    if (walls.normal[w].isZero()) {
      // A rib particle: on a station, on the solid part of its plate, in no slot.
      ++rib_particles;
      EXPECT_EQ(walls.segment[w], -1);
      const long r = std::lround(p.x() / 0.25) - 1;
      ASSERT_TRUE(r >= 0 && r < 3) << p.transpose();
      EXPECT_NEAR(p.x(), 0.25 * (r + 1), 1e-12);
      const std::size_t rib = static_cast<std::size_t>(r);
      EXPECT_TRUE(g.rib_solid(rib, p.y(), p.z())) << p.transpose();
      const double h = g.box.height_at(p.x()), c = g.box.chord_at(p.x());
      const double first = 0.5 * c - 0.5 * std::floor((c - 0.03) / 0.1) * 0.1;
      const bool at_a_skin = p.y() < 0.1 * h - 1e-9 || p.y() > 0.9 * h + 1e-9;
      const double from_slot = std::remainder(p.z() - first, 0.1);
      EXPECT_FALSE(at_a_skin && std::abs(from_slot) < 0.015 - 1e-9 && p.z() > first - 0.05 &&
                   p.z() < c - first + 0.05)
          << "rib particle in a slot at " << p.transpose();
      continue;
    }
    // An outline particle: on the surface, its normal a unit vector pointing inside.
    ++outline_particles;
    EXPECT_NEAR(walls.normal[w].norm(), 1.0, 1e-12);
    EXPECT_TRUE(g.inside(p + 1e-3 * walls.normal[w])) << p.transpose();
    EXPECT_FALSE(g.inside(p - 1e-3 * walls.normal[w])) << p.transpose();
    Point3 n;
    double d = 0.0;
    g.nearest_face(p, n, d);
    EXPECT_LT(d, 1e-12);
    const int s = walls.segment[w];
    if (s >= 0) {
      EXPECT_EQ(segments[static_cast<std::size_t>(s)].compartment, g.compartment_of(p));
      if (s < 8) {
        EXPECT_EQ(s % 2 == 0, walls.normal[w].y() < 0.0) << "upper skins face down";
      } else {
        EXPECT_EQ(s % 2 == 0, walls.normal[w].z() > 0.0) << "front spars face aft";
      }
    } else {
      EXPECT_NEAR(std::abs(walls.normal[w].x()), 1.0, 1e-12) << "only the ends are unmeasured";
    }
  }
  EXPECT_GT(rib_particles, 3u * 100u);
  EXPECT_GT(outline_particles, 2000u);
  // No particle twice, at the faces' shared edges or anywhere else.
  for (std::size_t a = 0; a < walls.size(); ++a) {
    for (std::size_t b = a + 1; b < walls.size(); ++b) {
      ASSERT_GT((walls.position[a] - walls.position[b]).squaredNorm(), 1e-4 * spacing * spacing)
          << walls.position[a].transpose();
    }
  }
  // Ribs only: the same rib particles, no outline.
  ParticleSet<3> ribs;
  std::vector<SkinSegment> untouched = skin_segments(g, false);
  place_walls(g, spacing, ribs, untouched, false);
  EXPECT_EQ(ribs.size(), rib_particles);
  for (const auto& s : untouched) EXPECT_EQ(s.length, 0.0);
}

TEST(WingBox, BoundaryParticlesWrapTheBoxWithinTheirThickness) {
  const TankGeometry3 g = make_wing_box(small_box());
  std::vector<SkinSegment> segments = skin_segments(g, true);
  ParticleSet<3> walls;
  const double dx = 0.05, thickness = 0.1, rho0 = 800.0;
  place_boundary_particles(g, dx, thickness, rho0, walls, segments);
  ASSERT_GT(walls.size(), 500u);
  std::vector<std::size_t> per_segment(segments.size(), 0);
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const Point3& p = walls.position[w];
    EXPECT_FALSE(g.inside(p)) << p.transpose();
    Point3 n;
    double d = 0.0;
    g.nearest_face(p, n, d);
    EXPECT_LE(d, thickness) << p.transpose();
    EXPECT_NEAR((walls.normal[w] - n).norm(), 0.0, 1e-15);
    EXPECT_EQ(walls.kind[w], ParticleKind::boundary);
    EXPECT_EQ(walls.mass[w], rho0 * dx * dx * dx);
    EXPECT_EQ(walls.density[w], rho0);
    // On the fluid's lattice: cell centres of spacing dx from the origin.
    for (int a = 0; a < 3; ++a) {
      const double cell = p[a] / dx - 0.5;
      EXPECT_NEAR(cell, std::round(cell), 1e-9) << p.transpose();
    }
    const int s = walls.segment[w];
    if (s >= 0) ++per_segment[static_cast<std::size_t>(s)];
    if (s >= 0 && s < 8) {
      EXPECT_EQ(s % 2 == 0, n.y() < 0.0);
    } else if (s >= 8) {
      EXPECT_EQ(s % 2 == 0, n.z() > 0.0);
    }
  }
  // A second pass of layers exists on every face: the thickness is two spacings.
  bool two_layers = false;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    two_layers = two_layers || std::abs(walls.position[w].y() + 0.075) < 1e-9;
  }
  EXPECT_TRUE(two_layers);
  for (std::size_t c = 0; c < 4; ++c) {
    const FaceAreas a = face_areas(g, c);
    EXPECT_NEAR(segments[2 * c + 1].length, g.compartment_skin_area(c), 1e-14);
    EXPECT_NEAR(segments[2 * c].length, a.upper, 1e-14);
    EXPECT_NEAR(segments[8 + 2 * c].length, a.front, 1e-14);
    EXPECT_NEAR(segments[9 + 2 * c].length, a.rear, 1e-14);
    for (const std::size_t s : {2 * c, 2 * c + 1, 8 + 2 * c, 9 + 2 * c})
      EXPECT_GT(per_segment[s], 0u) << segments[s].name;
  }
  // Without the spars' segments the spar particles are unmeasured.
  std::vector<SkinSegment> skins = skin_segments(g, false);
  ParticleSet<3> again;
  place_boundary_particles(g, dx, thickness, rho0, again, skins);
  EXPECT_EQ(again.size(), walls.size());
  for (std::size_t w = 0; w < again.size(); ++w) EXPECT_LT(again.segment[w], 8);
}

// Without a clearance the lattice cells tile the box, so the count measures the filled volume:
// exactly on a level that is a lattice plane, within a few per cent under the dihedral (the
// tilted level cuts the cells).
TEST(WingBox, FluidCountFollowsTheFilledVolume) {
  const TankGeometry3 g = make_wing_box(small_box());
  const TaitEos eos{800.0, 20.0};
  FillSpec fill;
  fill.dx = 0.05;
  fill.clearance = 0.0;
  const double dx3 = fill.dx * fill.dx * fill.dx;
  // Level y = 0.1, on a lattice plane: 0.1 times the lower skin's area 0.35.
  fill.fraction = 0.035 / g.volume();
  ParticleSet<3> level;
  const FillResult flat = place_fluid(g, fill, Point3(0, 1, 0), 9.81, eos, level);
  EXPECT_NEAR(static_cast<double>(flat.particles) * dx3, 0.035, 0.01 * 0.035);
  EXPECT_NEAR(flat.level, 0.1, 1e-9);
  EXPECT_NEAR(flat.fluid_height, 0.1, 1e-9);
  for (const double fraction : {0.3, 0.8}) {
    fill.fraction = fraction;
    ParticleSet<3> tilted;
    const FillResult t = place_fluid(g, fill, dihedral_up(6.0), 9.81, eos, tilted);
    EXPECT_NEAR(static_cast<double>(t.particles) * dx3, fraction * g.volume(),
                0.03 * fraction * g.volume())
        << fraction;
  }
}

TEST(WingBox, FluidFillsBelowTheLevelClearOfTheWallsWithHydrostaticDensities) {
  const TankGeometry3 g = make_wing_box(small_box());
  const TaitEos eos{800.0, 20.0};
  FillSpec fill;
  fill.dx = 0.05;
  fill.fraction = 0.5;
  const Point3 up = dihedral_up(6.0);
  const double dx3 = fill.dx * fill.dx * fill.dx;
  const double level = fill_level(g, up, 0.5);
  fill.clearance = 0.0;
  ParticleSet<3> all;
  place_fluid(g, fill, up, 9.81, eos, all);
  fill.clearance = 0.5 * fill.dx;
  ParticleSet<3> fluid;
  const FillResult result = place_fluid(g, fill, up, 9.81, eos, fluid);
  ASSERT_EQ(result.particles, fluid.size());
  EXPECT_LE(result.level, level);
  EXPECT_GT(result.level, level - fill.dx);
  // The clearance only trims: what it removes lies within it of a wall (half a cell at the
  // faces off the lattice, the sloping rear spar and upper skin).
  std::size_t near_walls = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    near_walls += g.distance_to_walls(all.position[i]) < fill.clearance * (1.0 - 1e-9);
  }
  EXPECT_EQ(fluid.size() + near_walls, all.size());
  EXPECT_GT(fluid.size(), 0.85 * static_cast<double>(all.size()));
  std::vector<std::size_t> per_compartment(4, 0);
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const Point3& p = fluid.position[i];
    EXPECT_TRUE(g.inside(p));
    EXPECT_GE(g.distance_to_walls(p), fill.clearance * (1.0 - 1e-9)) << p.transpose();
    EXPECT_LE(up.dot(p), level) << p.transpose();
    EXPECT_DOUBLE_EQ(fluid.mass[i], eos.rho0 * dx3);
    EXPECT_EQ(fluid.kind[i], ParticleKind::fluid);
    EXPECT_EQ(fluid.id[i], static_cast<std::int64_t>(i));
    EXPECT_EQ(fluid.velocity[i], Point3::Zero());
    EXPECT_EQ(fluid.origin[i], g.compartment_of(p));
    const double depth = result.level - up.dot(p);
    EXPECT_GT(depth, 0.0);
    EXPECT_NEAR(fluid.density[i], eos.density(eos.rho0 * 9.81 * depth), 1e-12);
    EXPECT_GT(fluid.density[i], eos.rho0);
    EXPECT_NEAR(fluid.pressure[i], eos.pressure(fluid.density[i]), 1e-9);
    ++per_compartment[static_cast<std::size_t>(fluid.origin[i])];
  }
  for (std::size_t c = 0; c < 4; ++c) EXPECT_GT(per_compartment[c], 0u);
  // Appended to a set that holds particles already, as in 2-D.
  const std::size_t before = fluid.size();
  place_fluid(g, fill, up, 9.81, eos, fluid);
  EXPECT_EQ(fluid.size(), 2 * before);
  EXPECT_EQ(fluid.id.back(), static_cast<std::int64_t>(2 * before - 1));
}

TEST(WingBox, FluidRefusesTheTwoDimensionalFillOptionsByKey) {
  const TankGeometry3 g = make_wing_box(small_box());
  const TaitEos eos{800.0, 20.0};
  auto refusal = [&](const FillSpec& fill) {
    ParticleSet<3> fluid;
    try {
      place_fluid(g, fill, Point3(0, 1, 0), 9.81, eos, fluid);
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(fluid.size(), 0u);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  FillSpec base;
  base.dx = 0.05;
  base.clearance = 0.025;
  base.fraction = 0.5;
  EXPECT_EQ(refusal(base), "accepted");
  FillSpec f = base;
  f.blocks.push_back({Point2(0, 0), Point2(1, 1)});
  EXPECT_NE(refusal(f).find("fill.blocks"), std::string::npos);
  f = base;
  f.surface_slope = 0.1;
  EXPECT_NE(refusal(f).find("fill.surface_slope"), std::string::npos);
  f = base;
  f.surface_mode = 0.01;
  EXPECT_NE(refusal(f).find("fill.surface_mode"), std::string::npos);
  f = base;
  f.compressed_lattice = true;
  EXPECT_NE(refusal(f).find("fill.lattice"), std::string::npos);
  f = base;
  f.taylor_green = TaylorGreenField{};
  EXPECT_NE(refusal(f).find("fill.initial_velocity"), std::string::npos);
  f = base;
  f.fraction.reset();
  EXPECT_NE(refusal(f).find("fill.fraction"), std::string::npos);
}

TEST(WingBox, PeriodicChordHasNoSparsAndNothingBeyondThePeriod) {
  const TankGeometry3 g = make_wing_box(periodic_box());
  const double chord = 0.2;
  EXPECT_THROW(skin_segments(g, true), std::invalid_argument);
  // Inside, distances and faces ignore z.
  EXPECT_TRUE(g.inside(Point3(0.5, 0.1, 5.0)));
  EXPECT_NEAR(g.distance_to_walls(Point3(0.1, 0.02, 0.001)), 0.02, 1e-12);
  Point3 n;
  double d = 0.0;
  EXPECT_EQ(g.nearest_face(Point3(0.05, 0.1, -0.01), n, d), BoxFace::root);
  EXPECT_NEAR(d, 0.05, 1e-12);
  // The first slot (centre 0.05) is open in every period, and between the slots it is solid.
  const double h = g.box.height_at(0.25);
  for (const double period : {-1.0, 0.0, 1.0}) {
    EXPECT_FALSE(g.rib_solid(0, 0.02 * h, 0.05 + period * chord));
    EXPECT_TRUE(g.rib_solid(0, 0.02 * h, 0.1 + period * chord));
  }

  std::vector<SkinSegment> segments = skin_segments(g, false);
  ParticleSet<3> walls;
  place_walls(g, 0.02, walls, segments);
  for (std::size_t w = 0; w < walls.size(); ++w) {
    EXPECT_EQ(walls.normal[w].z(), 0.0) << "a spar particle";
    EXPECT_GE(walls.position[w].z(), 0.0);
    EXPECT_LT(walls.position[w].z(), chord) << "beyond the period";
  }
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_NEAR(segments[2 * c + 1].length, g.compartment_skin_area(c), 1e-12);
  }

  std::vector<SkinSegment> boundary_segments = skin_segments(g, false);
  ParticleSet<3> boundary;
  const double dx = 0.05;
  place_boundary_particles(g, dx, 0.1, 800.0, boundary, boundary_segments);
  ASSERT_GT(boundary.size(), 0u);
  for (std::size_t w = 0; w < boundary.size(); ++w) {
    const Point3& p = boundary.position[w];
    EXPECT_GT(p.z(), 0.0);
    EXPECT_LT(p.z(), chord) << "beyond the chord period";
    EXPECT_EQ(boundary.normal[w].z(), 0.0);
  }
  // A non-divisor dx would leave a seam: refused.
  EXPECT_THROW(place_boundary_particles(g, 0.03, 0.1, 800.0, boundary, boundary_segments),
               std::invalid_argument);

  FillSpec fill;
  fill.dx = dx;
  fill.clearance = 0.025;
  fill.fraction = 0.4;  // level y = 0.1: two whole layers
  ParticleSet<3> fluid;
  place_fluid(g, fill, Point3(0, 1, 0), 9.81, TaitEos{800.0, 20.0}, fluid);
  ASSERT_GT(fluid.size(), 0u);
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    EXPECT_GT(fluid.position[i].z(), 0.0);
    EXPECT_LT(fluid.position[i].z(), chord);
  }
  // No spars to keep clear of: 20 x 2 x 4 cells, exactly the fraction's volume.
  EXPECT_EQ(fluid.size(), 160u);
  EXPECT_NEAR(static_cast<double>(fluid.size()) * dx * dx * dx, 0.4 * g.volume(), 1e-12);
}

}  // namespace
}  // namespace sloshsph

namespace sloshsph {
namespace {

// The 2-D section's openings extruded along the chord: the gaps and the outboard ribs' slit
// run across the whole chord, so that a chord-periodic box is the 2-D wing tank extruded.
TEST(WingBox, ExtrudedOpeningsRunAcrossTheWholeChord) {
  WingBoxSpec s;
  s.span = 1.0, s.root_height = s.tip_height = 0.5, s.root_chord = s.tip_chord = 0.3;
  s.rib_count = 3, s.ribs_with_holes = 1, s.hole_height_fraction = 0.06;
  s.extruded_openings = true;
  const TankGeometry3 g = make_wing_box(s);
  const double h = 0.5, gap = 0.06 * h, slit = 0.5 * 0.06 * h;
  for (double z = 0.0; z <= 0.3; z += 0.01) {
    for (std::size_t r = 0; r < 3; ++r) {
      EXPECT_FALSE(g.rib_solid(r, 0.5 * gap, z)) << r << " " << z;
      EXPECT_FALSE(g.rib_solid(r, h - 0.5 * gap, z)) << r << " " << z;
      EXPECT_TRUE(g.rib_solid(r, 0.25 * h, z)) << r << " " << z;
      // Only the outboard rib has the slit.
      EXPECT_EQ(g.rib_solid(r, 0.5 * h + 0.5 * slit, z), r != 2) << r << " " << z;
    }
  }
  // Distances to the rib: from a point in the gap, to the gap's edge.
  const double x = g.stations[1];
  EXPECT_NEAR(g.distance_to_ribs(Point3(x, 0.5 * gap, 0.15)), 0.5 * gap, 1e-12);
  EXPECT_TRUE(g.rib_between(Point3(x - 0.01, 0.25, 0.1), Point3(x + 0.01, 0.25, 0.1)));
  EXPECT_FALSE(g.rib_between(Point3(x - 0.01, 0.5 * gap, 0.1), Point3(x + 0.01, 0.5 * gap, 0.1)));
}

}  // namespace
}  // namespace sloshsph
