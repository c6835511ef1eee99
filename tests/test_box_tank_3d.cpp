// The 3-D box tank with obstacles (the MARIN dam break's scene), block fills in 3-D, pressure
// probes and water-height gauges in both dimensions, and the gauge-experiment comparison.
#include <gtest/gtest.h>

#include <cmath>

#include "sloshsph/analysis.hpp"
#include "sloshsph/validation.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

using testing::load_case;
using testing::parse;
using testing::refusal;
using testing::scratch_dir;

// A 1.2 x 0.6 x 0.4 m box with a 0.2 m cube on its floor, a 0.3 m deep column of water at the
// far end, dx = 25 mm.
Json box_case() {
  return Json::parse(R"({
    "name": "box3d_obstacle",
    "dimension": 3,
    "fluid": {"density": 1000.0, "viscosity": 0.001},
    "gravity": {"magnitude": 9.81},
    "geometry": {"type": "box", "length": 1.2, "height": 0.6, "width": 0.4,
                 "obstacles": [{"lower": [0.3, 0.0, 0.1], "upper": [0.5, 0.2, 0.3]}]},
    "fill": {"blocks": [{"lower": [0.8, 0.0, 0.0], "upper": [1.2, 0.3, 0.4]}]},
    "resolution": {"dx": 0.025},
    "walls": {"model": "adami"},
    "phases": [{"name": "collapse", "duration": 0.1}]
  })");
}

TEST(BoxTank3, VolumeAndInsideLeaveTheObstacleOut) {
  const TankGeometry3 g =
      make_box_tank(1.2, 0.6, 0.4, {SolidBlock{Point3(0.3, 0.0, 0.1), Point3(0.5, 0.2, 0.3)}});
  EXPECT_NEAR(g.volume(), 1.2 * 0.6 * 0.4 - 0.2 * 0.2 * 0.2, 1e-12);
  EXPECT_NEAR(g.compartment_volume(0), g.volume(), 1e-12);
  ASSERT_EQ(g.compartment_names, std::vector<std::string>{"C01"});
  EXPECT_FALSE(g.inside(Point3(0.4, 0.1, 0.2)));  // in the obstacle
  EXPECT_TRUE(g.inside(Point3(0.4, 0.25, 0.2)));  // above it
  EXPECT_TRUE(g.inside(Point3(0.4, 0.1, 0.05)));  // beside it
  // From outside: the distance to the nearest face, edge or corner of the block.
  EXPECT_NEAR(g.distance_to_obstacles(Point3(0.55, 0.1, 0.2)), 0.05, 1e-12);
  EXPECT_NEAR(g.distance_to_obstacles(Point3(0.53, 0.24, 0.2)), 0.05, 1e-12);
  EXPECT_NEAR(g.distance_to_walls(Point3(0.55, 0.1, 0.2)), 0.05, 1e-12);
  // Obstacles outside the box are refused.
  EXPECT_THROW(
      make_box_tank(1.0, 0.5, 0.4, {SolidBlock{Point3(0.9, 0.0, 0.1), Point3(1.1, 0.2, 0.3)}}),
      std::invalid_argument);
}

TEST(BoxTank3, ObstacleDepthIsMeasuredFromItsWettedFacesNotTheFloor) {
  const TankGeometry3 g =
      make_box_tank(1.2, 0.6, 0.4, {SolidBlock{Point3(0.3, 0.0, 0.1), Point3(0.5, 0.2, 0.3)}});
  Point3 normal;
  double depth = 0.0;
  // Near the floor, in the middle of the block: the floor face holds no fluid, so the nearest
  // wetted face is a side 0.1 m away, not the floor 0.01 m away.
  ASSERT_TRUE(g.obstacle_depth(Point3(0.4, 0.01, 0.2), normal, depth));
  EXPECT_NEAR(depth, 0.1, 1e-12);
  // Just under the top face: the top, normal +y.
  ASSERT_TRUE(g.obstacle_depth(Point3(0.4, 0.19, 0.2), normal, depth));
  EXPECT_NEAR(depth, 0.01, 1e-12);
  EXPECT_EQ(normal, Point3(0, 1, 0));
  // Behind the face toward +x.
  ASSERT_TRUE(g.obstacle_depth(Point3(0.49, 0.1, 0.2), normal, depth));
  EXPECT_NEAR(depth, 0.01, 1e-12);
  EXPECT_EQ(normal, Point3(1, 0, 0));
  EXPECT_FALSE(g.obstacle_depth(Point3(0.6, 0.1, 0.2), normal, depth));
}

TEST(BoxTank3, DummiesFillTheObstacleToTheBoundaryThicknessAndTheFluidKeepsClear) {
  Json d = box_case();
  // A 0.4 m block: deeper than the dummy layers, so its core stays empty.
  d["geometry"]["obstacles"][0] =
      Json::parse(R"({"lower": [0.3, 0.0, 0.0], "upper": [0.7, 0.4, 0.4]})");
  const CaseSpec spec = parse(d);
  TankRun3 run(spec);
  const TankGeometry3& g = spec.geometry3;
  const double thickness = spec.model.support() + 0.5 * spec.model.dx;
  std::size_t in_block = 0;
  for (const Point3& p : run.state().boundary.position) {
    Point3 normal;
    double depth = 0.0;
    if (!g.obstacle_depth(p, normal, depth)) continue;
    ++in_block;
    EXPECT_LE(depth, thickness + 1e-12);
  }
  // The block's wetted faces: the top (0.4 x 0.4) and the two faces across x (0.4 x 0.4 each);
  // its other faces lie on the tank's walls. Their layers hold about area x thickness / dx^3
  // lattice points, less the overlaps along the edges.
  const double dx = spec.model.dx;
  EXPECT_GT(in_block, static_cast<std::size_t>(0.6 * 3 * 0.16 * thickness / (dx * dx * dx)));
  EXPECT_LT(in_block, static_cast<std::size_t>(1.0 * 3 * 0.16 * thickness / (dx * dx * dx)));
  // The block is deeper than the layers: a point at its centre has no dummy near it.
  for (const Point3& p : run.state().boundary.position)
    EXPECT_GT((p - Point3(0.5, 0.2, 0.2)).norm(), 0.5 * dx);
  // The fill lies in its block only, clear of every wall.
  const auto& fluid = run.state().fluid;
  ASSERT_EQ(fluid.size(), static_cast<std::size_t>(std::lround(0.4 * 0.3 * 0.4 / (dx * dx * dx))));
  for (const Point3& p : fluid.position) {
    EXPECT_GE(p.x(), 0.8);
    EXPECT_LE(p.y(), 0.3);
    EXPECT_TRUE(g.inside(p));
  }
}

TEST(BoxTank3, CaseKeysAreCheckedByName) {
  Json outside = box_case();
  outside["geometry"]["obstacles"][0]["upper"] = {1.3, 0.2, 0.3};
  EXPECT_NE(refusal(outside).find("/geometry/obstacles/0"), std::string::npos) << refusal(outside);
  Json inverted = box_case();
  inverted["geometry"]["obstacles"][0]["upper"] = {0.2, 0.2, 0.3};
  EXPECT_NE(refusal(inverted).find("/geometry/obstacles/0/upper"), std::string::npos);
  Json fraction = box_case();
  fraction["fill"] = {{"fraction", 0.3}};
  EXPECT_NE(refusal(fraction).find("/fill/fraction"), std::string::npos) << refusal(fraction);
  Json both = box_case();
  both["fill"]["fraction"] = 0.3;
  EXPECT_NE(refusal(both).find("/fill"), std::string::npos);
  Json lj = box_case();
  lj["walls"]["model"] = "lennard_jones";
  EXPECT_NE(refusal(lj).find("/walls/model"), std::string::npos) << refusal(lj);
  Json wing_key = box_case();
  wing_key["geometry"]["rib_count"] = 3;
  EXPECT_NE(refusal(wing_key).find("/geometry/rib_count"), std::string::npos);
  Json flat_block = box_case();
  flat_block["fill"]["blocks"][0]["lower"] = {0.8, 0.0};
  EXPECT_NE(refusal(flat_block).find("/fill/blocks/0/lower"), std::string::npos);
  // A probe inside the obstacle is inside a wall; one on its face is flush-mounted.
  Json probe_in = box_case();
  probe_in["output"]["probes"] =
      Json::parse(R"({"points": [{"name": "P", "x": 0.4, "y": 0.1, "z": 0.2}]})");
  EXPECT_NE(refusal(probe_in).find("inside a wall"), std::string::npos) << refusal(probe_in);
  Json probe_face = probe_in;
  probe_face["output"]["probes"]["points"][0]["x"] = 0.5;
  EXPECT_EQ(refusal(probe_face), "accepted");
  // A gauge must stand on the floor where the fluid can be, and needs its z in 3-D.
  Json gauge_on_block = box_case();
  gauge_on_block["output"]["gauges"] =
      Json::parse(R"({"points": [{"name": "H", "x": 0.4, "z": 0.2}]})");
  EXPECT_NE(refusal(gauge_on_block).find("does not stand"), std::string::npos);
  Json gauge_no_z = box_case();
  gauge_no_z["output"]["gauges"] = Json::parse(R"({"points": [{"name": "H", "x": 0.6}]})");
  EXPECT_NE(refusal(gauge_no_z).find("/output/gauges/points/0/z"), std::string::npos);
}

TEST(HeightGauges, StillWaterReadsItsDepthInTwoAndThreeDimensions) {
  // 2-D: cases/hydrostatic.json, water 0.5 m deep, dx = 20 mm.
  Json d2 = load_case("cases/hydrostatic.json");
  d2["output"]["gauges"] = Json::parse(R"({"every": 0.01, "points": [
      {"name": "middle", "x": 0.5}, {"name": "off_lattice", "x": 0.3333}, {"name": "wall", "x": 0.001}]})");
  const CaseSpec spec2 = parse(d2);
  TankRun run2(spec2);
  HeightGauges<2> gauges2(spec2.geometry, spec2.model, periodic_box(spec2), spec2.output.gauges,
                          0.01, scratch_dir("gauges_2d"));
  for (const double h : gauges2.read(run2.state().fluid))
    EXPECT_NEAR(h, 0.5, 0.25 * spec2.model.dx) << "2-D";
  // 3-D: the box's column, 0.3 m deep; a gauge outside it reads a dry floor.
  Json d3 = box_case();
  d3["output"]["gauges"] = Json::parse(R"({"every": 0.01, "points": [
      {"name": "column", "x": 1.0, "z": 0.2}, {"name": "corner", "x": 1.19, "z": 0.39},
      {"name": "dry", "x": 0.6, "z": 0.2}]})");
  const CaseSpec spec3 = parse(d3);
  TankRun3 run3(spec3);
  HeightGauges<3> gauges3(spec3.geometry3, spec3.model, periodic_box<3>(spec3), spec3.output.gauges,
                          0.01, scratch_dir("gauges_3d"));
  const auto h3 = gauges3.read(run3.state().fluid);
  EXPECT_NEAR(h3[0], 0.3, 0.25 * spec3.model.dx);
  EXPECT_NEAR(h3[1], 0.3, 0.25 * spec3.model.dx);
  EXPECT_EQ(h3[2], 0.0);
}

TEST(Probes3, StillWaterReadsRhoGDepth) {
  Json d = box_case();
  d["output"]["probes"] = Json::parse(R"({"points": [
      {"name": "inside", "x": 1.0, "y": 0.1, "z": 0.2}, {"name": "end_wall", "x": 1.2, "y": 0.15, "z": 0.2},
      {"name": "side_wall", "x": 1.0, "y": 0.2, "z": 0.0}]})");
  const CaseSpec spec = parse(d);
  TankRun3 run(spec);
  BasicPressureProbes<3> probes(spec.geometry3, spec.model, periodic_box<3>(spec),
                                spec.output.probes, 0.001, scratch_dir("probes_3d"));
  const auto readings = probes.read(run.state().fluid);
  const double rho_g = spec.model.rho0 * spec.gravity, dx = spec.model.dx;
  for (std::size_t k = 0; k < readings.size(); ++k) {
    const double y = spec.output.probes[k].position.y();
    EXPECT_TRUE(readings[k].wet) << spec.output.probes[k].name;
    EXPECT_NEAR(readings[k].pressure, rho_g * (0.3 - y), 0.03 * rho_g * dx)
        << spec.output.probes[k].name;
  }
  EXPECT_NEAR(probes.support_share()[0], 1.0, 1e-12);
  EXPECT_NEAR(probes.support_share()[1], 0.5, 0.02);  // on a wall: half the support
}

TEST(SurgeFront3, TheExtrudedDamBreaksFrontFollowsTheTwoDimensionalOne) {
  // A 0.2 m square column at the root of a 0.8 x 0.4 m box, released; in 3-D the box is
  // 0.1 m wide (free-slip side walls), so the flow is the 2-D one extruded.
  Json d3 = Json::parse(R"({
    "name": "front3d", "dimension": 3,
    "fluid": {"density": 1000.0, "viscosity": 0.001}, "gravity": {"magnitude": 9.81},
    "geometry": {"type": "box", "length": 0.8, "height": 0.4, "width": 0.1},
    "fill": {"blocks": [{"lower": [0.0, 0.0, 0.0], "upper": [0.2, 0.2, 0.1]}]},
    "resolution": {"dx": 0.02}, "sound_speed": {"expected_max_speed": 3.0},
    "physics": {"dissipation": "riemann"}, "walls": {"model": "adami"}, "time": {"cfl": 0.8},
    "phases": [{"name": "collapse", "duration": 0.2}],
    "output": {"front": {"every": 0.02}}
  })");
  Json d2 = d3;
  d2["dimension"] = 2;
  d2["geometry"] = {{"type", "box"}, {"width", 0.8}, {"height", 0.4}};
  d2["fill"]["blocks"][0] = {{"lower", {0.0, 0.0}}, {"upper", {0.2, 0.2}}};
  const auto dir3 = scratch_dir("front_3d"), dir2 = scratch_dir("front_2d");
  TankRun3 run3(parse(d3));
  attach_case_analyzers(run3, dir3);
  run3.run();
  TankRun run2(parse(d2));
  attach_case_analyzers(run2, dir2);
  run2.run();
  auto front3 = testing::csv_rows(dir3 / "front.csv");
  auto front2 = testing::csv_rows(dir2 / "front.csv");
  ASSERT_EQ(front3.at(0), (std::vector<std::string>{"t", "front_x", "column_height"}));
  front3.erase(front3.begin());  // the headers
  front2.erase(front2.begin());
  ASSERT_GE(front3.size(), 10u);
  ASSERT_EQ(front3.size(), front2.size());
  EXPECT_NEAR(std::stod(front3.front()[1]), 0.2, 0.5 * 0.02);  // the column's face at the start
  EXPECT_GT(std::stod(front3.back()[1]), 0.4);                 // the surge has run out
  for (std::size_t k = 0; k < front3.size(); ++k)
    EXPECT_NEAR(std::stod(front3[k][1]), std::stod(front2[k][1]), 2.0 * 0.02) << "row " << k;
}

TEST(GaugeComparison, RmsPerGaugeAndTheProbeMean) {
  GaugeExperimentSpec e;
  e.length_scale = 0.5;
  e.t = {0.0, 0.1, 0.2, 0.3};
  e.heights = {{"A", {0.1, 0.2, 0.3, 0.4}}, {"B", {0.0, 0.0, 0.0, 0.0}}};
  // The run: A 0.05 m high throughout (linear between its samples), B exact.
  const std::vector<double> run_t = {0.0, 0.15, 0.3};
  const std::vector<std::vector<double>> run_h = {{0.15, 0.30, 0.45}, {0.0, 0.0, 0.0}};
  GaugeComparison c = compare_gauges(e, run_t, run_h, {}, {});
  ASSERT_EQ(c.rms.size(), 2u);
  EXPECT_NEAR(c.rms[0].second, 0.05 / 0.5, 1e-12);
  EXPECT_EQ(c.rms[1].second, 0.0);
  EXPECT_NEAR(c.error, 0.1, 1e-12);
  EXPECT_EQ(c.times, 4u);
  // The probe's mean over its window, against the experiment's: 10 % high is an error of 0.1,
  // and it counts when it is the worst.
  e.mean_probe = "P";
  e.mean_window = {0.1, 0.2};
  e.mean_pressure = 1000.0;
  c = compare_gauges(e, run_t, run_h, {0.0, 0.1, 0.15, 0.2, 0.3},
                     {0.0, 1200.0, 1000.0, 1100.0, 0.0});
  EXPECT_NEAR(c.run_mean, 1100.0, 1e-9);
  EXPECT_NEAR(c.mean_error, 0.1, 1e-12);
  // A run with no sample in the window cannot be compared: NaN, not 0.
  c = compare_gauges(e, run_t, run_h, {0.0}, {0.0});
  EXPECT_TRUE(std::isnan(c.error));
  c = compare_gauges(e, {}, {{}, {}}, {}, {});
  EXPECT_TRUE(std::isnan(c.error));
}

}  // namespace
}  // namespace sloshsph
