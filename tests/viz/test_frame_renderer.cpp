// Image regression of the frame renderer against committed baselines.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "sloshsph/viz/frame_renderer.hpp"
#include "test_support.hpp"

namespace sloshsph::viz {
namespace {

using testing::compare_with_baseline;
using testing::images_match;

FrameStyle small_style() {
  FrameStyle style;
  style.width = 640;
  style.height = 160;
  return style;
}

Image render_stored_state(const FrameStyle& style) {
  OffscreenContext context(style.width, style.height);
  FrameRenderer renderer(context, style);
  const SceneInfo scene = testing::make_test_scene();
  renderer.set_scene(scene);
  const auto particles = testing::load_stored_particles();
  renderer.render(testing::make_frame(particles, scene, 1.234, "gust"));
  return context.capture();
}

TEST(FrameRenderer, RendersWithoutDisplay) {
  EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
  const Image image = render_stored_state(small_style());
  EXPECT_EQ(image.width, 640);
  EXPECT_EQ(image.height, 160);
}

TEST(FrameRenderer, CompartmentColoursMatchBaseline) {
  const auto difference =
      compare_with_baseline(render_stored_state(small_style()), "frame_compartment");
  EXPECT_TRUE(images_match(difference)) << "differing pixels: " << difference.fraction_differing;
}

TEST(FrameRenderer, WrongPaletteFailsTheComparison) {
  if (testing::updating_baselines()) GTEST_SKIP() << "updating baselines";
  FrameStyle style = small_style();
  // Same colours, assigned to the wrong compartments.
  std::rotate(style.palette.begin(), style.palette.begin() + 1, style.palette.end());
  const auto difference = compare_images(
      render_stored_state(style), read_png(testing::baseline_dir() / "frame_compartment.png"));
  EXPECT_FALSE(images_match(difference));
  EXPECT_GT(difference.fraction_differing, 0.01);
}

TEST(FrameRenderer, PressureColoursMatchBaseline) {
  FrameStyle style = small_style();
  style.color_by = ColorBy::pressure;
  const auto difference = compare_with_baseline(render_stored_state(style), "frame_pressure");
  EXPECT_TRUE(images_match(difference)) << "differing pixels: " << difference.fraction_differing;
}

TEST(FrameRenderer, AutoRegionFramesFilledCompartmentsAndOnlyGrows) {
  const FrameStyle style = small_style();
  OffscreenContext context(style.width, style.height);
  FrameRenderer renderer(context, style);
  const SceneInfo scene = testing::make_test_scene();
  renderer.set_scene(scene);
  const auto particles = testing::load_stored_particles();
  FrameState state = testing::make_frame(particles, scene, 0.0, "settle");
  renderer.render(state);
  EXPECT_EQ(renderer.framed_region(), (std::array<double, 4>{1.0, 0.0, 4.0, 0.5}));

  state.compartment_mass[4] = 1.0;  // fuel reaches C05 ...
  renderer.render(state);
  EXPECT_EQ(renderer.framed_region(), (std::array<double, 4>{1.0, 0.0, 5.0, 0.5}));
  state.compartment_mass[4] = 0.0;  // ... and leaves again: the view stays
  renderer.render(state);
  EXPECT_EQ(renderer.framed_region(), (std::array<double, 4>{1.0, 0.0, 5.0, 0.5}));
}

TEST(FrameRenderer, TankRegionFramesAllWalls) {
  FrameStyle style = small_style();
  style.region_mode = FrameStyle::Region::tank;
  OffscreenContext context(style.width, style.height);
  FrameRenderer renderer(context, style);
  const SceneInfo scene = testing::make_test_scene();
  renderer.set_scene(scene);
  renderer.render(testing::make_frame(testing::load_stored_particles(), scene, 0.0, "run"));
  EXPECT_EQ(renderer.framed_region(), (std::array<double, 4>{0.0, 0.0, 5.0, 0.5}));
}

TEST(FrameRenderer, SceneWithoutCompartmentsFramesTheDomain) {
  const FrameStyle style = small_style();
  OffscreenContext context(style.width, style.height);
  FrameRenderer renderer(context, style);
  SceneInfo scene = testing::make_test_scene();
  scene.compartments.clear();
  renderer.set_scene(scene);
  // The particles outlive the frame, which only views them.
  const testing::StoredParticles particles = testing::load_stored_particles();
  const FrameState state = testing::make_frame(particles, scene, 0.0, "run");
  renderer.render(state);
  EXPECT_EQ(renderer.framed_region(), (std::array<double, 4>{-0.1, -0.1, 5.1, 0.6}));
}

}  // namespace
}  // namespace sloshsph::viz
