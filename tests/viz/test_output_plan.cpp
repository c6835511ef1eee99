// Case keys, and a whole (tiny) run through the observers OutputPlan builds.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "sloshsph/viz/observers.hpp"
#include "sloshsph/viz/output_plan.hpp"
#include "test_support.hpp"

namespace sloshsph::viz {
namespace {

OutputPlan parse(const Json& output) {
  static Json resolved;  // the plan keeps no reference to it
  resolved = Json::object();
  ConfigNode node(output, resolved, "/output");
  return OutputPlan::parse(node);
}

TEST(OutputPlan, AbsentKeysBuildNothing) {
  OutputPlan plan = parse(Json::parse(R"({"directory": "out"})"));
  EXPECT_FALSE(plan.wants_anything());
  EXPECT_TRUE(plan.make_observers(testing::scratch_dir("plan_nothing")).empty());
}

TEST(OutputPlan, DefaultsAndGivenValues) {
  OutputPlan plan = parse(Json::parse(R"({
    "frames": {"color_by": "velocity", "region": [0, 0, 9, 0.5], "movie": true},
    "vtu": {"compressor": "lz4"},
    "plots": {"analytic_check": false}})"));
  ASSERT_TRUE(plan.frames && plan.vtu && plan.plots);
  EXPECT_DOUBLE_EQ(plan.frames->every, 0.02);
  EXPECT_EQ(plan.frames->style.width, 1920);
  EXPECT_EQ(plan.frames->style.height, 480);
  EXPECT_EQ(plan.frames->style.color_by, ColorBy::velocity);
  EXPECT_EQ(plan.frames->style.region_mode, FrameStyle::Region::fixed);
  EXPECT_EQ(plan.frames->style.region[2], 9.0);
  EXPECT_TRUE(plan.frames->movie);
  EXPECT_EQ(plan.frames->movie_fps, 25);
  EXPECT_DOUBLE_EQ(plan.vtu->every, 0.1);
  EXPECT_EQ(plan.vtu->compressor, Compressor::lz4);
  EXPECT_TRUE(plan.plots->pressures);
  EXPECT_FALSE(plan.plots->analytic_check);
}

TEST(OutputPlan, BadValuesNameTheirPath) {
  const auto error_path = [](const char* text) {
    try {
      parse(Json::parse(text));
    } catch (const ConfigError& e) {
      return e.path();
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_path(R"({"frames": {"color_by": "rainbow"}})"), "/output/frames/color_by");
  EXPECT_EQ(error_path(R"({"frames": {"every": -1}})"), "/output/frames/every");
  EXPECT_EQ(error_path(R"({"frames": {"region": "wing"}})"), "/output/frames/region");
  EXPECT_EQ(error_path(R"({"frames": {"region": [1, 0, 0, 1]}})"), "/output/frames/region");
  EXPECT_EQ(error_path(R"({"frames": {"width": 1.5}})"), "/output/frames/width");
  EXPECT_EQ(error_path(R"({"frames": {"colour_by": "pressure"}})"), "/output/frames/colour_by");
  EXPECT_EQ(error_path(R"({"vtu": {"compressor": "bzip"}})"), "/output/vtu/compressor");
  EXPECT_EQ(error_path(R"({"plots": true})"), "/output/plots");
}

TEST(OutputPlan, SmallRunWritesFramesVtuMovieAndPlots) {
  const auto dir = testing::scratch_dir("plan_run");
  std::filesystem::copy_file(testing::test_data_dir() / "pressures.csv", dir / "pressures.csv");
  OutputPlan plan = parse(Json::parse(R"({
    "frames": {"every": 0.1, "width": 320, "height": 80, "movie": true, "movie_fps": 5},
    "vtu": {"every": 0.2},
    "plots": {"width": 800, "height": 400}})"));
  auto observers = plan.make_observers(dir);
  ASSERT_EQ(observers.size(), 2u);

  const SceneInfo scene = testing::make_test_scene();
  const auto particles = testing::load_stored_particles();
  for (auto& o : observers) o.observer->begin(scene);
  // What the solver's loop does: observe when due, then advance the trigger.
  for (int step = 0; step <= 10; ++step) {
    const double t = 0.05 * step;
    const FrameState state = testing::make_frame(particles, scene, t, "run");
    for (auto& o : observers) {
      if (o.trigger.due(t)) {
        o.observer->observe(state);
        o.trigger.advance(t);
      }
    }
  }
  for (auto& o : observers) o.observer->end(testing::make_frame(particles, scene, 0.5, "run"));

  const auto report = plan.finish_run(dir);
  std::string all;
  for (const auto& line : report) all += line + "\n";
  EXPECT_TRUE(std::filesystem::exists(dir / "frame_00000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frame_00005.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "frame_00006.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "particles_00002.vtu"));
  EXPECT_TRUE(std::filesystem::exists(dir / "walls.vtu"));
  EXPECT_TRUE(std::filesystem::exists(dir / "particles.pvd"));
  EXPECT_TRUE(std::filesystem::exists(dir / "pressure_histories.png")) << all;
  EXPECT_NE(all.find("skipped analytic_check.png"), std::string::npos) << all;
  EXPECT_TRUE(std::filesystem::exists(dir / "movie.mp4") ||
              std::filesystem::exists(dir / "movie.ogv"))
      << all;
  EXPECT_NE(all.find("frames: 6 frame_NNNNN.png"), std::string::npos) << all;
}

TEST(OutputPlan, PlotsOfRunsWithoutSamplesAreSkippedWithAReason) {
  OutputPlan plan = parse(Json::parse(R"({"plots": {"pressures": true}})"));
  const auto dir = testing::scratch_dir("plan_no_samples");
  {
    // A run stopped during an unrecorded settle: the header, no samples yet.
    std::ofstream csv(dir / "pressures.csv");
    csv << "t,C01_U,C01_L\n";
  }
  const auto report = plan.finish_run(dir);
  std::string all;
  for (const auto& line : report) all += line + "\n";
  EXPECT_NE(all.find("skipped pressure_histories.png (fewer than 2 rows"), std::string::npos)
      << all;
  EXPECT_FALSE(std::filesystem::exists(dir / "pressure_histories.png"));
}

}  // namespace
}  // namespace sloshsph::viz

namespace sloshsph::viz {
namespace {

TEST(Movie, FallsBackToOggTheoraWithoutFfmpeg) {
  const auto dir = testing::scratch_dir("movie_ogg");
  const SceneInfo scene = testing::make_test_scene();
  const auto particles = testing::load_stored_particles();
  FrameStyle style;
  style.width = 320, style.height = 80;
  OffscreenContext context(style.width, style.height);
  FrameRenderer renderer(context, style);
  renderer.set_scene(scene);
  for (int f = 0; f < 3; ++f) {
    renderer.render(testing::make_frame(particles, scene, 0.1 * f, "run"));
    context.write_png(dir / numbered_file("frame", f, ".png"));
  }
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", "", 1);  // hide ffmpeg
  const std::string message = assemble_movie(dir, 5);
  setenv("PATH", path.c_str(), 1);
  EXPECT_NE(message.find("movie.ogv"), std::string::npos) << message;
  EXPECT_TRUE(std::filesystem::exists(dir / "movie.ogv"));
  EXPECT_GT(std::filesystem::file_size(dir / "movie.ogv"), 1000u);
}

}  // namespace
}  // namespace sloshsph::viz
