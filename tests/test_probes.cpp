// Pressure probes: Shepard interpolation in still water, dry probes, refused placements,
// probes.csv columns and times, and a continued run that carries probes.csv on.
#include <gtest/gtest.h>

#include "sloshsph/checkpoint.hpp"
#include "test_support.hpp"

namespace sloshsph {
namespace {

namespace fs = std::filesystem;
using testing::csv_rows;
using testing::file_text;
using testing::load_case;
using testing::parse;
using testing::refusal;
using testing::scratch_dir;

Json probe(const std::string& name, double x, double y) {
  return {{"name", name}, {"x", x}, {"y", y}};
}

// cases/hydrostatic.json (water 0.5 m deep in a 1.0 x 0.7 m box, dx = 20 mm) with probes.
// (A vector, not a Json initializer list: one element would read as an object.)
Json hydrostatic_with(const std::vector<Json>& points, double every = 0.001) {
  Json d = load_case("cases/hydrostatic.json");
  d["output"]["probes"] = {{"every", every}, {"points", Json(points)}};
  return d;
}

TEST(Probes, StillWaterReadsRhoGDepthAtSeveralDepths) {
  // The fill's hydrostatic state: p_b = rho0 g (H - y_b) exactly, H = 0.5 m.
  const std::vector<Json> points = {probe("deep", 0.5, 0.1),   probe("mid", 0.5, 0.25),
                                    probe("high", 0.5, 0.4),   probe("off_lattice", 0.373, 0.1713),
                                    probe("side", 0.0, 0.2),   probe("floor", 0.5, 0.0),
                                    probe("corner", 0.0, 0.0), probe("near_side", 0.004, 0.3)};
  const CaseSpec spec = parse(hydrostatic_with(points));
  TankRun run(spec);
  PressureProbes probes(spec.geometry, spec.model, periodic_box(spec), spec.output.probes,
                        spec.output.probes_every, scratch_dir("probes_still"));
  const auto readings = probes.read(run.state().fluid);
  const double rho_g = spec.model.rho0 * spec.gravity, depth = 0.5, dx = spec.model.dx;
  ASSERT_EQ(readings.size(), points.size());
  for (std::size_t k = 0; k < readings.size(); ++k) {
    const auto& p = spec.output.probes[k];
    const double expected = rho_g * (depth - p.position.y());
    const double error = readings[k].pressure - expected;
    EXPECT_TRUE(readings[k].wet) << p.name;
    // Interior probes: the lattice's kernel moments are those of the continuous kernel to within
    // a small fraction of dx. Probes on a vertical wall see a half support that is symmetric in
    // height. A floor probe averages over the half support above it, whose kernel-weighted
    // centroid lies (2 / pi) (0.25 / 0.35) h = 0.45 h up for the continuous cubic spline, 0.49 h
    // on this lattice: it reads low by about rho g 0.47 h.
    const bool on_floor = p.position.y() == 0.0;
    const double tolerance = on_floor ? 0.03 * rho_g * spec.model.h : 0.02 * rho_g * dx;
    const double bias = on_floor ? -0.47 * rho_g * spec.model.h : 0.0;
    EXPECT_NEAR(error, bias, tolerance)
        << p.name << " reads " << readings[k].pressure << " Pa, rho g depth = " << expected;
    // A full support where the tank is: the wet fraction is about 1 on walls as inside.
    EXPECT_NEAR(readings[k].wet_fraction, 1.0, 0.05) << p.name;
  }
  EXPECT_NEAR(probes.support_share()[0], 1.0, 1e-12);  // inside: the whole kernel
  EXPECT_NEAR(probes.support_share()[4], 0.5, 1e-3);   // on a wall: half
  EXPECT_NEAR(probes.support_share()[6], 0.25, 1e-3);  // in a corner: a quarter
}

TEST(Probes, DryProbeReportsZero) {
  // Free surface at 0.5 m: a probe 2 h above it sees no fluid, one just over it too little.
  const CaseSpec spec = parse(hydrostatic_with(
      {probe("air", 0.5, 0.65), probe("spray_height", 0.5, 0.53), probe("wet", 0.5, 0.45)}));
  TankRun run(spec);
  PressureProbes probes(spec.geometry, spec.model, periodic_box(spec), spec.output.probes,
                        spec.output.probes_every, scratch_dir("probes_dry"));
  const auto readings = probes.read(run.state().fluid);
  EXPECT_FALSE(readings[0].wet);
  EXPECT_EQ(readings[0].pressure, 0.0);
  EXPECT_EQ(readings[0].kernel_sum, 0.0);
  EXPECT_FALSE(readings[1].wet);
  EXPECT_GT(readings[1].kernel_sum, 0.0);
  EXPECT_LT(readings[1].wet_fraction, PressureProbes::wet_threshold);
  EXPECT_EQ(readings[1].pressure, 0.0);
  EXPECT_TRUE(readings[2].wet);
  EXPECT_GT(readings[2].pressure, 0.0);
}

TEST(Probes, AProbeSeesOnlyItsSideOfARib) {
  // The wing tank's first rib stands at x = 0.9 m; fluid only on its outboard side.
  const CaseSpec spec = parse(load_case("cases/wingtank_30.json", {"resolution.dx=0.03"}));
  const double dx = spec.model.dx;
  ParticleSet<2> fluid;
  for (double x = 0.9 + 0.5 * dx; x < 1.1; x += dx) {
    for (double y = 0.1 + 0.5 * dx; y < 0.5; y += dx) {
      fluid.resize(fluid.size() + 1);
      fluid.position.back() = Point2(x, y);
      fluid.density.back() = spec.model.rho0;
      fluid.mass.back() = spec.model.rho0 * dx * dx;
      fluid.pressure.back() = 1000.0;
    }
  }
  const std::vector<ProbeSpec> points = {{"inboard_face", Point2(0.9 - 0.2 * dx, 0.3)},
                                         {"outboard_face", Point2(0.9 + 0.2 * dx, 0.3)}};
  PressureProbes probes(spec.geometry, spec.model, periodic_box(spec), points, 0.001,
                        scratch_dir("probes_rib"));
  const auto readings = probes.read(fluid);
  EXPECT_EQ(readings[0].kernel_sum, 0.0);
  EXPECT_FALSE(readings[0].wet);
  EXPECT_TRUE(readings[1].wet);
  EXPECT_NEAR(readings[1].pressure, 1000.0, 1e-9);
  // The rib hides what lies behind it: a little over half the support is in view of each.
  for (double share : probes.support_share()) {
    EXPECT_GT(share, 0.5);
    EXPECT_LT(share, 0.75);
  }
}

TEST(Probes, APeriodicChannelsProbeSeesAcrossTheSeam) {
  // Channel 1 x 1 mm, periodic along x: a probe on the seam reads as one mid-period does.
  const CaseSpec spec = parse(load_case("cases/validation/poiseuille.json"));
  TankRun run(spec);
  const std::vector<ProbeSpec> points = {{"seam", Point2(0.0, 0.0005)},
                                         {"middle", Point2(0.0005, 0.0005)}};
  PressureProbes probes(spec.geometry, spec.model, periodic_box(spec), points, 0.001,
                        scratch_dir("probes_seam"));
  const auto readings = probes.read(run.state().fluid);
  EXPECT_NEAR(probes.support_share()[0], 1.0, 1e-12);
  EXPECT_NEAR(readings[0].kernel_sum, readings[1].kernel_sum, 1e-12);
  EXPECT_TRUE(readings[0].wet);
  // In a case, any x names a point of the period.
  Json d = load_case("cases/validation/poiseuille.json");
  d["output"]["probes"] = {
      {"points", Json::array({probe("A", 0.0, 0.0005), probe("B", 0.0012, 0.0005)})}};
  const CaseSpec wrapped = parse(d);
  EXPECT_NEAR(wrapped.output.probes[1].position.x(), 0.0002, 1e-15);
}

TEST(Probes, ProbesInsideAWallOrOutsideTheTankAreRefusedWithTheirKey) {
  // dx = 20 mm: a probe may sit up to 10 mm past a wall (flush-mounted sensors).
  const std::string outside =
      refusal(hydrostatic_with({probe("P1", 0.5, 0.2), probe("P2", 1.5, 0.2)}));
  EXPECT_EQ(outside.rfind("/output/probes/points/1: probe P2 at (1.5, 0.2) lies inside a wall or "
                          "outside the tank",
                          0),
            0u)
      << outside;
  const std::string in_wall = refusal(hydrostatic_with({probe("P1", -0.011, 0.2)}));
  EXPECT_EQ(in_wall.rfind("/output/probes/points/0: ", 0), 0u) << in_wall;
  EXPECT_NE(in_wall.find("inside a wall"), std::string::npos) << in_wall;
  const std::string below = refusal(hydrostatic_with({probe("P1", 0.3, -0.05)}));
  EXPECT_EQ(below.rfind("/output/probes/points/0: ", 0), 0u) << below;

  // Within dx/2 past a wall, or on it: accepted, the distance echoed (negative: past it).
  const CaseSpec flush = parse(hydrostatic_with({probe("P1", -0.009, 0.2), probe("P2", 1.0, 0.2)}));
  ASSERT_EQ(flush.output.probes.size(), 2u);
  const Json& resolved = flush.resolved["output"]["probes"];
  EXPECT_EQ(resolved["every"], 0.001);
  EXPECT_NEAR(resolved["points"][0]["wall_distance"].get<double>(), -0.009, 1e-12);
  EXPECT_NEAR(resolved["points"][1]["wall_distance"].get<double>(), 0.0, 1e-12);

  // On a rib's line: which face would it measure?
  Json wing = load_case("cases/wingtank_30.json");
  wing["output"]["probes"] = {{"points", Json::array({probe("R1", 0.9, 0.3)})}};
  const std::string rib = refusal(wing);
  EXPECT_EQ(rib.rfind("/output/probes/points/0: probe R1 at (0.9, 0.3) lies on a rib", 0), 0u)
      << rib;

  // Names head the CSV columns; unknown keys and missing coordinates are named.
  EXPECT_EQ(refusal(hydrostatic_with({probe("P1", 0.5, 0.2), probe("P1", 0.5, 0.3)}))
                .rfind("/output/probes/points/1/name: ", 0),
            0u);
  EXPECT_EQ(
      refusal(hydrostatic_with({probe("a,b", 0.5, 0.2)})).rfind("/output/probes/points/0/name", 0),
      0u);
  Json extra = probe("P1", 0.5, 0.2);
  extra["z"] = 0.0;
  EXPECT_EQ(refusal(hydrostatic_with({extra})).rfind("/output/probes/points/0/z", 0), 0u);
  Json no_y = probe("P1", 0.5, 0.2);
  no_y.erase("y");
  EXPECT_EQ(refusal(hydrostatic_with({no_y})).rfind("/output/probes/points/0/y", 0), 0u);
  EXPECT_EQ(refusal(hydrostatic_with({})).rfind("/output/probes/points: ", 0), 0u);
  EXPECT_EQ(
      refusal(hydrostatic_with({probe("P1", 0.5, 0.2)}, -1.0)).rfind("/output/probes/every", 0),
      0u);
}

TEST(Probes, NoProbesNoAnalyzerAndNoFile) {
  const CaseSpec spec = parse(load_case("cases/dam_break.json"));
  EXPECT_TRUE(spec.output.probes.empty());
  EXPECT_FALSE(spec.resolved["output"].contains("probes"));
  const auto dir = scratch_dir("probes_none");
  {
    TankRun run(spec);
    attach_case_analyzers(run, dir);
    run.run({}, 5);
    EXPECT_FALSE(run.summary().contains("probes"));
  }
  EXPECT_FALSE(fs::exists(dir / "probes.csv"));
}

// The dam break with a probe on the far wall's foot, one in the column and one in the air.
CaseSpec dam_break_with_probes(double every) {
  Json d = load_case("cases/dam_break.json");
  d["output"]["probes"] = {
      {"every", every},
      {"points",
       {probe("wall_3mm", 1.0, 0.003), probe("column", 0.1, 0.1), probe("air", 0.5, 0.5)}}};
  return parse(d);
}

TEST(Probes, CsvHasOneColumnPerProbeAndARowPerPeriod) {
  const double every = 0.002;
  const CaseSpec spec = dam_break_with_probes(every);
  const auto dir = scratch_dir("probes_csv");
  double end_time = 0.0, max_dt = 0.0;
  Json summary;
  {
    TankRun run(spec);
    attach_case_analyzers(run, dir);
    for (int k = 0; k < 300; ++k) {
      run.run({}, 1);
      max_dt = std::max(max_dt, run.state().dt);
    }
    end_time = run.state().time;
    summary = run.summary();
  }
  const auto rows = csv_rows(dir / "probes.csv");
  ASSERT_GE(rows.size(), 3u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"t", "wall_3mm", "column", "air"}));
  // A row at the first step at or after each multiple of `every` (the first after t = 0).
  const std::size_t samples = rows.size() - 1;
  EXPECT_EQ(samples, static_cast<std::size_t>(std::floor(end_time / every)) + 1);
  EXPECT_EQ(summary["probe_samples"], samples);
  for (std::size_t k = 0; k < samples; ++k) {
    const auto& row = rows[k + 1];
    ASSERT_EQ(row.size(), 4u);
    const double t = std::stod(row[0]);
    EXPECT_GE(t, k * every - 1e-9 * every) << "row " << k + 1;
    EXPECT_LT(t, k * every + max_dt * (1.0 + 1e-9)) << "row " << k + 1;
    EXPECT_NE(row[2], "0") << "the column is wet, row " << k + 1;
    EXPECT_EQ(row[3], "0") << "the air is dry, row " << k + 1;
  }
  EXPECT_EQ(summary["probes"]["air"]["wet_samples"], 0);
  EXPECT_EQ(summary["probes"]["column"]["wet_samples"], samples);
}

TEST(Probes, ContinuedRunCarriesProbesCsvOnWithoutRepeatingOrMissingARow) {
  // About one row per 6 steps; the interrupted run wrote rows after its checkpoint.
  const auto r = testing::run_straight_and_split(dam_break_with_probes(0.0005), 150, "probes");
  EXPECT_EQ(r.straight_summary["probes"], r.split_summary["probes"]);
  EXPECT_EQ(r.straight_summary["probe_samples"], r.split_summary["probe_samples"]);
  EXPECT_GT(csv_rows(r.straight_dir / "probes.csv").size(), 40u);
  EXPECT_EQ(file_text(r.straight_dir / "probes.csv"), file_text(r.split_dir / "probes.csv"));
}

TEST(Probes, ContinuingWithOtherProbesStartsTheirFileAfresh) {
  const CaseSpec before = dam_break_with_probes(0.001);
  const auto dir = scratch_dir("probes_changed");
  {
    TankRun run(before);
    attach_case_analyzers(run, dir);
    run.run({}, 50);
    run.save_checkpoint(dir / "checkpoint.h5");
  }
  Json d = load_case("cases/dam_break.json");
  d["output"]["probes"] = {{"every", 0.001}, {"points", Json::array({probe("Q", 0.05, 0.05)})}};
  const CaseSpec after = parse(d);
  TankRun run(after);
  attach_case_analyzers(run, dir);
  run.restore(read_checkpoint(dir / "checkpoint.h5"));
  run.run({}, 50);
  const auto rows = csv_rows(dir / "probes.csv");
  ASSERT_GE(rows.size(), 2u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"t", "Q"}));
  EXPECT_GT(std::stod(rows[1][0]), 0.001 * 4);  // from the checkpoint on
}

}  // namespace
}  // namespace sloshsph
