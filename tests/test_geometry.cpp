#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

#include "sloshsph/eos.hpp"
#include "sloshsph/geometry.hpp"
#include "sloshsph/run.hpp"
#include "sloshsph/scene.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

TEST(WingTank, TenCompartmentsOfEqualWidth) {
  const TankGeometry g = make_wing_tank(WingTankSpec{});
  ASSERT_EQ(g.compartment_count(), 10u);
  EXPECT_EQ(g.compartment_names.front(), "C01");
  EXPECT_EQ(g.compartment_names.back(), "C10");
  for (std::size_t c = 0; c < 10; ++c) EXPECT_NEAR(g.compartment_width(c), 0.9, 1e-12);
  EXPECT_NEAR(g.area(), 9.0 * 0.5, 1e-12);  // mean height 0.5 m: length / height = 18
}

TEST(WingTank, RibGapsAreTheRequestedFractionOfTheLocalRibHeight) {
  WingTankSpec spec;
  spec.gap_fractions = {0.04, 0.05, 0.06, 0.07, 0.08, 0.06, 0.06, 0.06, 0.06};
  const TankGeometry g = make_wing_tank(spec);
  std::size_t piece = 0;
  for (int r = 0; r < 9; ++r) {
    const double x = 0.9 * (r + 1);
    const double height = spec.height_at(x);
    const bool hole = r >= 5;
    const Polyline2& lower_piece = g.ribs[piece];
    const Polyline2& upper_piece = g.ribs[piece + (hole ? 1 : 0)];
    EXPECT_NEAR(lower_piece.front().x(), x, 1e-12);
    EXPECT_NEAR(lower_piece.front().y() / height, spec.gap_fractions[static_cast<std::size_t>(r)],
                1e-12)
        << "rib " << r;
    EXPECT_NEAR((height - upper_piece.back().y()) / height,
                spec.gap_fractions[static_cast<std::size_t>(r)], 1e-12);
    if (hole) {
      // Lightening hole at mid-height, 6 % of the rib height.
      const double hole_low = lower_piece.back().y(), hole_high = upper_piece.front().y();
      EXPECT_NEAR(0.5 * (hole_low + hole_high), 0.5 * height, 1e-12);
      EXPECT_NEAR((hole_high - hole_low) / height, 0.06, 1e-12);
    }
    piece += hole ? 2 : 1;
  }
  EXPECT_EQ(piece, g.ribs.size());
  EXPECT_EQ(g.ribs.size(), 5u + 2u * 4u);  // holes in the four outboard ribs only
}

TEST(WingTank, UpperSkinTapersFromRootToTip) {
  const TankGeometry g = make_wing_tank(WingTankSpec{});
  EXPECT_TRUE(g.inside(Point2(0.1, 0.59)));
  EXPECT_FALSE(g.inside(Point2(8.9, 0.45)));
  EXPECT_TRUE(g.inside(Point2(8.9, 0.39)));
}

TEST(Scene, SkinSegmentsCoverEachCompartmentSkin) {
  const TankGeometry g = make_wing_tank(WingTankSpec{});
  std::vector<SkinSegment> segments = skin_segments(g);
  ParticleSet<2> walls;
  place_walls(g, 0.01, walls, segments);
  ASSERT_EQ(segments.size(), 20u);
  EXPECT_EQ(segments[0].name, "C01_U");
  EXPECT_EQ(segments[1].name, "C01_L");
  for (std::size_t c = 0; c < 10; ++c) {
    EXPECT_NEAR(segments[2 * c + 1].length, 0.9, 0.011) << segments[2 * c + 1].name;
    EXPECT_NEAR(segments[2 * c].length, std::hypot(0.9, 0.02), 0.011) << segments[2 * c].name;
  }
  for (std::size_t w = 0; w < walls.size(); ++w) {
    if (walls.segment[w] < 0) continue;
    const bool upper = walls.segment[w] % 2 == 0;
    EXPECT_EQ(upper, walls.normal[w].y() < 0.0);  // inward normals
  }
}

TEST(Scene, FillFractionUnderTiltedGravity) {
  const TankGeometry g = make_wing_tank(WingTankSpec{});
  const double angle = 5.0 * M_PI / 180.0;
  const Point2 up(std::sin(angle), std::cos(angle));
  for (const double fraction : {0.3, 0.8}) {
    const double level = fill_level(g, up, fraction);
    EXPECT_NEAR(std::abs(polygon_area(clip_below(g.outline, up, level))), fraction * g.area(),
                1e-9);
  }
}

std::size_t fill_count(const std::string& file) {
  const CaseSpec spec = testing::parse(testing::load_case(file));
  const TankRun run(spec);
  return run.state().fluid.size();
}

TEST(Scene, ReferenceCasesStartWithTheStudysParticleCounts) {
  EXPECT_NEAR(static_cast<double>(fill_count("cases/wingtank_30.json")), 49333.0, 0.02 * 49333.0);
  EXPECT_NEAR(static_cast<double>(fill_count("cases/wingtank_80.json")), 141306.0, 0.02 * 141306.0);
}

TEST(Scene, ThirtyPercentFillHoldsFuelOnlyInboard) {
  const CaseSpec spec =
      testing::parse(testing::load_case("cases/wingtank_30.json", {"resolution.dx=0.02"}));
  const TankRun run(spec);
  const CompartmentTally t = tally_compartments(spec.geometry, run.state().fluid);
  for (std::size_t c = 0; c < 6; ++c) EXPECT_GT(t.mass[c], 0.0) << "C0" << c + 1;
  for (std::size_t c = 7; c < 10; ++c) EXPECT_EQ(t.mass[c], 0.0) << "C" << c + 1;
  for (std::size_t c = 0; c + 1 < 10; ++c) EXPECT_GE(t.mass[c], t.mass[c + 1]);
}

// Masses are rho0 dx^2: the fill's mass is rho0 times its lattice area, and a box filled to f
// (f H a whole number of rows) reads f, in the summary and in compartments.csv, not f times
// the mean hydrostatic compression (1 + 0.09 % here at c0 = 40 m/s).
TEST(Scene, FluidMassIsRho0TimesTheFilledAreaAndABoxReadsItsFill) {
  Json doc = testing::load_case("cases/full_compartment.json",
                                {"fill.fraction=0.5", "output.cog.every=1e-5"});
  doc["phases"] = Json::array({{{"name", "hold"}, {"duration", 1e-4}}});
  const CaseSpec spec = testing::parse(doc);
  const auto dir = testing::scratch_dir("fill_mass");
  TankRun run(spec);
  attach_case_analyzers(run, dir);
  const double dx = spec.model.dx, rho0 = spec.model.rho0;
  const double filled_area = 0.5 * 0.9 * 0.6;
  const auto& fluid = run.state().fluid;
  ASSERT_EQ(fluid.size(), 45u * 15u);  // whole rows: the lattice area is the filled area
  EXPECT_NEAR(static_cast<double>(fluid.size()) * dx * dx, filled_area, 1e-12);
  double mass = 0.0;
  for (const double m : fluid.mass) mass += m;
  EXPECT_NEAR(mass, rho0 * filled_area, 1e-12 * rho0 * filled_area);
  ASSERT_GT(fluid.density.front(), rho0 * 1.001);  // the densities start hydrostatic

  ASSERT_TRUE(run.run());
  const Json summary = run.summary();
  EXPECT_NEAR(summary["phases"][0]["fill_fraction_at_end"]["C01"].get<double>(), 0.5, 1e-12);
  std::ifstream csv(dir / "compartments.csv");
  std::string header, row;
  std::getline(csv, header);
  ASSERT_EQ(header, "t,C01_mass,C01_fill");
  int rows = 0;
  while (std::getline(csv, row)) {
    ++rows;
    EXPECT_NEAR(std::stod(row.substr(row.rfind(',') + 1)), 0.5, 1e-8) << row;  // 9 digits
  }
  EXPECT_GT(rows, 0);
}

TEST(Scene, FluidKeepsClearOfWallsAndIsTaggedByCompartment) {
  // The study's Lennard-Jones walls: half a spacing clear of every wall line.
  const CaseSpec spec =
      testing::parse(testing::load_case("cases/study/wingtank_80.json", {"resolution.dx=0.02"}));
  const TankRun run(spec);
  const auto& f = run.state().fluid;
  for (std::size_t i = 0; i < f.size(); ++i) {
    ASSERT_GE(spec.geometry.distance_to_walls(f.position[i]), 0.5 * spec.model.dx * (1 - 1e-9));
    ASSERT_EQ(f.origin[i], spec.geometry.compartment_of(f.position[i]));
  }
}

TEST(Scene, AdamiFluidKeepsClearOfTheRibLinesOnly) {
  const CaseSpec spec =
      testing::parse(testing::load_case("cases/wingtank_80.json", {"resolution.dx=0.02"}));
  const TankRun run(spec);
  const auto& f = run.state().fluid;
  std::size_t within_half_a_spacing = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    ASSERT_TRUE(spec.geometry.inside(f.position[i]));
    ASSERT_GE(spec.geometry.distance_to_ribs(f.position[i]), 0.5 * spec.model.dx * (1 - 1e-9));
    ASSERT_EQ(f.origin[i], spec.geometry.compartment_of(f.position[i]));
    within_half_a_spacing +=
        spec.geometry.distance_to_walls(f.position[i]) < 0.5 * spec.model.dx * (1 - 1e-9);
  }
  // The sloping upper skin crosses the lattice planes: somewhere it passes within dx / 2 of
  // lattice points inside, which are fluid now (they were the gap).
  EXPECT_GT(within_half_a_spacing, 0u);
}

// Fluid particles with a lattice neighbour that is neither fluid nor dummy, looking along each
// axis but up (the free surface's side): where the fluid meets Adami dummies there is no gap.
template <int Dim>
std::size_t fluid_facing_a_gap(const ParticleSet<Dim>& fluid, const ParticleSet<Dim>& dummies,
                               const Vec<Dim>& lower, double dx) {
  using Key = std::array<long, Dim>;
  auto key_of = [&](const Vec<Dim>& x) {
    Key k;
    for (int d = 0; d < Dim; ++d) k[d] = std::lround((x[d] - lower[d]) / dx - 0.5);
    return k;
  };
  std::set<Key> occupied;
  for (const auto& x : fluid.position) occupied.insert(key_of(x));
  for (const auto& x : dummies.position) occupied.insert(key_of(x));
  std::size_t facing = 0;
  for (const auto& x : fluid.position) {
    for (int d = 0; d < Dim; ++d) {
      for (const int step : {-1, 1}) {
        if (d == 1 && step == 1) continue;  // up: the free surface
        Key k = key_of(x);
        k[d] += step;
        if (!occupied.contains(k)) {
          ++facing;
          d = Dim;
          break;
        }
      }
    }
  }
  return facing;
}

// The case's fill against its dummies, and the same fill kept `clearance` off the outline as
// Lennard-Jones walls keep it: (gaps with the case's fill, gaps with the cleared one).
template <int Dim>
std::pair<std::size_t, std::size_t> fill_gaps(const CaseSpec& spec) {
  const BasicTankRun<Dim> run(spec);
  Vec<Dim> lower, upper;
  tank_geometry<Dim>(spec).bounds(lower, upper);
  const auto& state = run.state();
  EXPECT_GT(state.fluid.size(), 0u);
  FillSpec cleared = spec.fill;
  cleared.outline_clearance = true;
  ParticleSet<Dim> held_off;
  place_fluid(tank_geometry<Dim>(spec), cleared, Vec<Dim>::Unit(1), spec.gravity,
              TaitEos{1000.0, 20.0}, held_off);
  return {fluid_facing_a_gap(state.fluid, state.boundary, lower, spec.model.dx),
          fluid_facing_a_gap(held_off, state.boundary, lower, spec.model.dx)};
}

TEST(Scene, AdamiFluidMeetsItsDummiesWithoutAGapWhereTheWallIsOffTheLattice) {
  // 0.5 m is 16.67 spacings of 30 mm: the right wall falls between lattice planes.
  const auto [gaps, cleared_gaps] = fill_gaps<2>(
      testing::parse(testing::load_case("cases/validation/hydrostatic_adami_offlattice.json")));
  EXPECT_EQ(gaps, 0u);
  // A clearance from the dummies' wall leaves a column of lattice points that are neither.
  EXPECT_GT(cleared_gaps, 10u);
}

TEST(Scene, AdamiFluidMeetsItsDummiesWithoutAGapIn3D) {
  // A 0.5 m square section at 42 mm: span and chord are 11.9 spacings.
  const auto [gaps, cleared_gaps] = fill_gaps<3>(
      testing::parse(testing::load_case("cases/validation/hydrostatic_3d_offlattice.json")));
  EXPECT_EQ(gaps, 0u);
  EXPECT_GT(cleared_gaps, 100u);
}

TankGeometry box_of(double width, double height) {
  BoxTankSpec box;
  box.width = width;
  box.height = height;
  return make_box_tank(box);
}

// A lattice of spacing dx, half a spacing clear of the walls.
FillSpec lattice_fill(double dx) {
  FillSpec fill;
  fill.dx = dx;
  fill.clearance = 0.5 * dx;
  return fill;
}

// The compressed lattice: each row sits where the Tait fluid at rest puts it, so the volume
// m / rho of a particle is the area its rows and columns leave it, and the pressure at each
// actual depth is the Tait hydrostatic one (not rho0 g times the lattice depth).
TEST(Scene, CompressedLatticeCarriesTheHydrostaticCompression) {
  const TaitEos eos{1000.0, 20.0};
  const double g = 9.81, s = 0.5, p0 = eos.p0();
  // The closed form against a midpoint sum of rho0 / rho(rho0 g u).
  double sum = 0.0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double u = (k + 0.5) * s / n;
    sum += eos.rho0 / eos.density(eos.rho0 * g * u) * s / n;
  }
  EXPECT_NEAR(compressed_depth(eos, g, s), sum, 1e-10);
  // Shallower by about rho0 g s^2 / (14 P0): less to first order than that, by the next term.
  EXPECT_LT(compressed_depth(eos, g, s), s);
  EXPECT_GT(compressed_depth(eos, g, s), s * (1.0 - eos.rho0 * g * s / (14.0 * p0)));

  const TankGeometry tank = box_of(0.1, 0.6);
  FillSpec fill = lattice_fill(0.01);
  fill.blocks = {{Point2(0.0, 0.0), Point2(0.1, 0.5)}};
  ParticleSet<2> uniform, compressed;
  place_fluid(tank, fill, Point2(0.0, 1.0), g, eos, uniform);
  fill.compressed_lattice = true;
  place_fluid(tank, fill, Point2(0.0, 1.0), g, eos, compressed);
  ASSERT_EQ(uniform.size(), compressed.size());
  ASSERT_EQ(uniform.size(), 500u);
  double bottom = 1.0, top = 0.0;
  for (std::size_t i = 0; i < compressed.size(); ++i) {
    EXPECT_EQ(compressed.density[i], uniform.density[i]);  // the weight above is the same
    EXPECT_EQ(compressed.position[i].x(), uniform.position[i].x());
    EXPECT_LE(compressed.position[i].y(), uniform.position[i].y());
    bottom = std::min(bottom, compressed.position[i].y());
    top = std::max(top, compressed.position[i].y());
  }
  EXPECT_DOUBLE_EQ(bottom, 0.005);  // the lowest row stays at its clearance
  // Rows j and j + 1 of one column (ids are row-major, 10 per row): their spacing is dx times
  // rho0 / rho halfway between them, to second order in dx.
  for (std::size_t j = 0; j + 1 < 50; ++j) {
    const std::size_t a = 10 * j, b = 10 * (j + 1);
    const double spacing = compressed.position[b].y() - compressed.position[a].y();
    const double rho_mid = 0.5 * (compressed.density[a] + compressed.density[b]);
    EXPECT_NEAR(spacing, fill.dx * eos.rho0 / rho_mid, 1e-9) << j;
  }
  // The top row's height above the bottom one: the compressed depth between them.
  EXPECT_NEAR(top - bottom, compressed_depth(eos, g, 0.495) - compressed_depth(eos, g, 0.005),
              1e-12);
}

// The lowest sloshing mode's surface: each column's top follows level + A cos(pi x / L) to
// within a spacing, the fill keeps its area, and the depth counts from each column's own top.
TEST(Scene, ModeSurfaceFollowsTheCosineAndKeepsTheFill) {
  const TaitEos eos{1000.0, 15.0};
  const TankGeometry tank = box_of(1.0, 0.8);
  FillSpec fill = lattice_fill(0.01);
  fill.fraction = 0.625;
  ParticleSet<2> flat, wavy;
  place_fluid(tank, fill, Point2(0.0, 1.0), 9.81, eos, flat);
  fill.surface_mode = 0.02;
  place_fluid(tank, fill, Point2(0.0, 1.0), 9.81, eos, wavy);
  EXPECT_NEAR(static_cast<double>(wavy.size()), static_cast<double>(flat.size()),
              0.01 * flat.size());
  std::vector<double> top(100, 0.0);
  for (const auto& p : wavy.position) {
    auto& t = top[static_cast<std::size_t>(p.x() / 0.01)];
    t = std::max(t, p.y());
  }
  for (std::size_t i = 0; i < top.size(); ++i) {
    const double x = (i + 0.5) * 0.01;
    EXPECT_NEAR(top[i] + 0.005, 0.5 + 0.02 * std::cos(std::numbers::pi * x), 0.0101) << x;
  }
  // A top particle sits half a spacing under its column's surface: pressure rho0 g dx / 2.
  for (std::size_t k = 0; k < wavy.size(); ++k) {
    const auto i = static_cast<std::size_t>(wavy.position[k].x() / 0.01);
    if (wavy.position[k].y() == top[i]) {
      EXPECT_NEAR(wavy.pressure[k], 1000.0 * 9.81 * 0.005, 1e-6) << k;
    }
  }
}

}  // namespace
}  // namespace sloshsph
