// The 3-D wing box run end to end: the case reader, the run layer, the analyzers and
// checkpoints in three dimensions.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <string>
#include <utility>

#include "sloshsph/analysis.hpp"
#include "sloshsph/checkpoint.hpp"
#include "sloshsph/validation.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

// A small box (0.6 m span, 0.3 m deep, 0.3 m of chord, one rib in the middle) half full, at
// dx = 30 mm: about a thousand fluid particles, the wing tanks' scheme.
Json small_box_case() {
  return Json::parse(R"({
    "name": "box3d",
    "dimension": 3,
    "gravity": {"magnitude": 9.80665},
    "geometry": {"type": "wing_box", "span": 0.6, "root_height": 0.3, "tip_height": 0.3,
                 "root_chord": 0.3, "tip_chord": 0.3, "rib_count": 1, "ribs_with_holes": 0},
    "fill": {"fraction": 0.5},
    "resolution": {"dx": 0.03},
    "physics": {"dissipation": "riemann",
                "density_diffusion": {"enabled": true, "formulation": "molteni_colagrossi"}},
    "walls": {"model": "adami"},
    "time": {"cfl": 0.8},
    "phases": [{"name": "settle", "duration": 0.6, "damping_time": 0.1},
               {"name": "hold", "duration": 0.2}],
    "output": {"pressures": {"every": 0.05}, "analytic_check": {"compartment": "C01"},
               "cog": {"every": 0.05}, "extremes": {"every": 0.05}}
  })");
}

std::string first_line(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

TEST(WingBoxRun, StillFuelPressesTheLowerSkinWithItsWeight) {
  const CaseSpec spec = testing::parse(small_box_case());
  ASSERT_EQ(spec.dimension, 3);
  const auto dir = testing::scratch_dir("box3d_still");
  TankRun3 run(spec);
  attach_case_analyzers(run, dir);
  ASSERT_GT(run.state().fluid.size(), 500u);
  ASSERT_TRUE(run.run());
  const Json summary = run.summary();
  // m_c g / A on the full-compartment check's lower skin (the compartment is half full, so
  // the check is flagged, but its lower-skin load is the fuel's weight all the same).
  EXPECT_LT(summary["analytic_check"]["relative_l2_error"].get<double>(), 0.01);
  EXPECT_FALSE(summary["analytic_check"]["compartment_full"].get<bool>());
  const double weight_per_area = spec.model.rho0 * spec.gravity * run.state().fluid.size() *
                                 std::pow(spec.model.dx, 3) / 2.0 /
                                 spec.geometry3.compartment_skin_area(0);
  for (const char* skin : {"C01_L", "C02_L"}) {
    const double peak = summary["peak_skin_pressure"][skin]["peak_pressure_pa"].get<double>();
    EXPECT_NEAR(peak, weight_per_area, 0.01 * weight_per_area) << skin;
  }
  for (const char* skin : {"C01_U", "C02_U"})
    EXPECT_EQ(summary["peak_skin_pressure"][skin]["peak_pressure_pa"].get<double>(), 0.0) << skin;
  // Compartment fills come from the compartment volumes: the two halves hold the same.
  const auto& fill = summary["phases"][1]["fill_fraction_at_end"];
  EXPECT_NEAR(fill["C01"].get<double>(), fill["C02"].get<double>(), 1e-12);
  EXPECT_NEAR(fill["C01"].get<double>(), 0.5, 0.06);
  EXPECT_EQ(first_line(dir / "cog.csv"), "t,x,y,z,C01_x,C01_y,C01_z,C02_x,C02_y,C02_z");
  EXPECT_EQ(first_line(dir / "pressures.csv"), "t,C01_U,C01_L,C02_U,C02_L");
  // The still fuel keeps its centre of gravity in the middle of the chord.
  EXPECT_NEAR(run.frame_state().centre_of_gravity.z(), 0.15, 1e-9);
}

TEST(WingBoxRun, ContinuedFromACheckpointIsBitIdentical) {
  Json d = small_box_case();
  // Through the settle's end into a gust with all three components.
  d["phases"][0]["duration"] = 0.05;
  d["phases"][1] = Json::parse(R"({"name": "gust", "duration": 0.2, "tank_acceleration": {
      "normal": {"type": "decaying_sine", "amplitude_g": -2.0, "frequency": 4.0, "decay_time": 1.0},
      "span": {"type": "decaying_sine", "amplitude_g": 0.5, "frequency": 4.0, "decay_time": 1.0},
      "chord": {"type": "decaying_sine", "amplitude_g": 0.5, "frequency": 4.0, "decay_time": 1.0}}})");
  const CaseSpec spec = testing::parse(d);
  const auto r = testing::run_straight_and_split<3>(spec, 60, "box3d_split");
  ASSERT_GT(r.restored_step, 0u);
  ASSERT_EQ(r.straight.fluid.size(), r.split.fluid.size());
  EXPECT_EQ(r.straight.step, r.split.step);
  EXPECT_EQ(r.straight.fluid.position, r.split.fluid.position);
  EXPECT_EQ(r.straight.fluid.velocity, r.split.fluid.velocity);
  EXPECT_EQ(r.straight.fluid.density, r.split.fluid.density);
  // The chordwise gust moved the fuel off the middle of the chord.
  double z = 0.0;
  for (const auto& p : r.straight.fluid.position) z += p.z();
  EXPECT_GT(std::abs(z / r.straight.fluid.size() - 0.15), 1e-4);
  std::ifstream straight(r.straight_dir / "pressures.csv"), split(r.split_dir / "pressures.csv");
  const std::string a((std::istreambuf_iterator<char>(straight)), {}),
      b((std::istreambuf_iterator<char>(split)), {});
  EXPECT_EQ(a, b);
}

TEST(WingBoxRun, ACheckpointOfOneDimensionIsRefusedByTheOther) {
  const CaseSpec spec3 = testing::parse(small_box_case());
  const auto dir = testing::scratch_dir("box3d_dimension");
  TankRun3 run(spec3);
  run.save_checkpoint(dir / "three.h5");
  EXPECT_EQ(checkpoint_dimension(dir / "three.h5"), 3);
  try {
    (void)read_checkpoint<2>(dir / "three.h5");
    FAIL() << "a 3-D checkpoint read as 2-D";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("3-D case"), std::string::npos) << e.what();
  }
}

TEST(WingBoxRun, CaseKeysThatAreTwoDimensionalAreRefusedByName) {
  auto refused = [](const std::string& override_text, const std::string& path) {
    Json d = small_box_case();
    apply_override(d, override_text);
    try {
      testing::parse(d);
      ADD_FAILURE() << override_text << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  refused("fill.surface_slope=0.1", "/fill/surface_slope");
  refused("geometry.type=\"wing_tank\"", "/geometry/type");
  refused("geometry.slot_fraction=0.2", "/geometry/slot_fraction");
  {
    Json d = small_box_case();
    apply_override(d, "geometry.periodic_chord=true");
    apply_override(d, "geometry.tip_chord=0.2");
    EXPECT_THROW(testing::parse(d), ConfigError);
  }
  // A chordwise gust needs three dimensions.
  Json two = testing::load_case("cases/demo.json");
  two["phases"][1]["tank_acceleration"]["chord"] = two["phases"][1]["tank_acceleration"]["span"];
  try {
    testing::parse(two);
    ADD_FAILURE() << "a 2-D case with a chordwise gust accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/tank_acceleration/chord"), std::string::npos)
        << e.what();
  }
}

TEST(WingBoxRun, TheTwoDimensionalSectionOfTheConsistencyCaseIsTheExtrudedTank) {
  const Json three = testing::load_case("cases/validation/consistency_2d_3d.json");
  const Json two = two_d_section_of(three);
  EXPECT_EQ(two["dimension"], 2);
  EXPECT_EQ(two["geometry"]["type"], "wing_tank");
  EXPECT_EQ(two["geometry"]["hole_fraction"], three["geometry"]["hole_height_fraction"]);
  EXPECT_FALSE(two.contains("validation"));
  EXPECT_EQ(two["phases"], three["phases"]);
  const CaseSpec spec2 = testing::parse(two), spec3 = testing::parse(three);
  // The section's area times the chord is the box's volume; the ribs are at the same stations.
  EXPECT_NEAR(spec2.geometry.area() * 0.48, spec3.geometry3.volume(), 1e-9);
  EXPECT_EQ(spec2.geometry.stations, spec3.geometry3.stations);
}

TEST(WingBoxRun, TheConsistencyCaseFillsTheExtrudedLatticeOfItsSection) {
  const Json three = testing::load_case("cases/validation/consistency_2d_3d.json");
  const CaseSpec spec2 = testing::parse(two_d_section_of(three)), spec3 = testing::parse(three);
  const TankRun two(spec2);
  const TankRun3 box(spec3);
  const auto layers = std::lround(spec3.geometry3.box.root_chord / spec3.model.dx);
  std::set<std::pair<long, long>> section, extruded;
  auto cell = [&](double x, double y) {
    return std::pair(std::lround(x / spec2.model.dx - 0.5), std::lround(y / spec2.model.dx - 0.5));
  };
  for (const Point2& p : two.state().fluid.position) section.insert(cell(p.x(), p.y()));
  for (const Point3& p : box.state().fluid.position) extruded.insert(cell(p.x(), p.y()));
  EXPECT_EQ(static_cast<long>(box.state().fluid.size()),
            layers * static_cast<long>(two.state().fluid.size()));
  for (const auto& c : section) EXPECT_TRUE(extruded.contains(c)) << c.first << " " << c.second;
  for (const auto& c : extruded) EXPECT_TRUE(section.contains(c)) << c.first << " " << c.second;
}

TEST(WingBoxRun, PeakLoadsAreComparedOnTheLoadedSkinsOnly) {
  auto summary = [](double c01, double c02, double c03) {
    return Json{{"peak_skin_pressure",
                 {{"C01_L", {{"peak_pressure_pa", c01}}},
                  {"C02_L", {{"peak_pressure_pa", c02}}},
                  {"C03_L", {{"peak_pressure_pa", c03}}}}}};
  };
  // C03 carries under 2 % of the largest load: its factor 3 does not count.
  const ValidationOutcome same = compare_peak_loads(summary(1000, 500, 30), summary(1000, 500, 10));
  EXPECT_DOUBLE_EQ(same.error, 0.0);
  const ValidationOutcome off = compare_peak_loads(summary(1000, 600, 10), summary(1000, 500, 10));
  EXPECT_NEAR(off.error, 0.2, 1e-12);
  // A suction peak is no load: its sign change does not count.
  const ValidationOutcome suction =
      compare_peak_loads(summary(1000, 500, 300), summary(1000, 500, -300));
  EXPECT_DOUBLE_EQ(suction.error, 0.0);
  EXPECT_NE(off.detail.find("C02_L"), std::string::npos) << off.detail;
}

}  // namespace
}  // namespace sloshsph
