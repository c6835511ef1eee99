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

// ---------------------------------------------------------------- 3-D frames

// A 5 m x 0.5 m x 1 m box with ribs every metre, its faces with inward normals, and a sloped
// block of fuel in C02..C04, as the 3-D run describes its scene.
struct Scene3d {
  SceneInfo scene;
  std::vector<double> position, velocity, density, pressure, mass;
  std::vector<std::int32_t> origin;
  std::vector<std::int64_t> id;
  FrameState frame(double time) const {
    FrameState state;
    state.time = time;
    state.phase = "gust";
    state.fluid.dim = 3;
    state.fluid.count = origin.size();
    state.fluid.position = position.data();
    state.fluid.velocity = velocity.data();
    state.fluid.density = density.data();
    state.fluid.pressure = pressure.data();
    state.fluid.mass = mass.data();
    state.fluid.origin = origin.data();
    state.fluid.id = id.data();
    state.compartment_mass.assign(scene.compartments.size(), 0.0);
    double total = 0.0;
    for (std::size_t i = 0; i < origin.size(); ++i) {
      const Eigen::Vector3d x(position[3 * i], position[3 * i + 1], position[3 * i + 2]);
      state.centre_of_gravity += mass[i] * x;
      total += mass[i];
      state.compartment_mass[static_cast<std::size_t>(origin[i])] += mass[i];
    }
    state.centre_of_gravity /= total;
    return state;
  }
};

Scene3d make_scene_3d() {
  Scene3d s;
  SceneInfo& scene = s.scene;
  scene.dim = 3;
  scene.case_name = "viz-test-3d";
  const double length = 5.0, height = 0.5, chord = 1.0;
  auto section = [&](double x) {
    return std::vector<Eigen::Vector3d>{
        {x, 0, 0}, {x, height, 0}, {x, height, chord}, {x, 0, chord}, {x, 0, 0}};
  };
  const auto root = section(0.0), tip = section(length);
  scene.wall_polylines = {root, tip};
  for (std::size_t k = 0; k < 4; ++k) scene.wall_polylines.push_back({root[k], tip[k]});
  for (int rib = 1; rib < 5; ++rib) scene.wall_polylines.push_back(section(rib));
  const Eigen::Vector3d l(length, 0, 0), hgt(0, height, 0), c(0, 0, chord);
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  scene.wall_faces = {{o, l, l + c, c},     {hgt, hgt + c, hgt + l + c, hgt + l},
                      {o, hgt, hgt + l, l}, {c, c + l, c + l + hgt, c + hgt},
                      {o, c, c + hgt, hgt}, {l, l + hgt, l + hgt + c, l + c}};
  scene.wall_face_normals = {{0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}};
  for (int k = 0; k < 5; ++k) {
    CompartmentInfo info;
    info.name = "C0" + std::to_string(k + 1);
    info.lower = {double(k), 0, 0};
    info.upper = {double(k + 1), height, chord};
    info.outline = {{double(k), 0, 0},
                    {double(k + 1), 0, 0},
                    {double(k + 1), height, 0},
                    {double(k), height, 0}};
    scene.compartments.push_back(info);
  }
  scene.domain_lower = Eigen::Vector3d::Zero();
  scene.domain_upper = {length, height, chord};
  scene.mid_chord = {{0, 0, 0.5 * chord}, {length, 0, 0.5 * chord}};
  const double dx = 0.05;
  for (int i = 0; i < 60; ++i) {
    for (int k = 0; k < 20; ++k) {
      const double x = 1.0 + (i + 0.5) * dx, z = (k + 0.5) * dx;
      const double level = 0.35 - 0.06 * (x - 1.0);  // a sloped surface
      for (int j = 0; (j + 0.5) * dx < level; ++j) {
        s.position.insert(s.position.end(), {x, (j + 0.5) * dx, z});
        s.velocity.insert(s.velocity.end(), {0.0, 0.0, 0.0});
        s.density.push_back(817.0);
        s.pressure.push_back(817.0 * 9.81 * (level - (j + 0.5) * dx));
        s.mass.push_back(817.0 * dx * dx * dx);
        s.origin.push_back(static_cast<std::int32_t>(x));
        s.id.push_back(static_cast<std::int64_t>(s.id.size()));
      }
    }
  }
  return s;
}

Image render_3d(const Scene3d& s, const FrameStyle& style) {
  OffscreenContext context(style.width, style.height);
  FrameRenderer renderer(context, style);
  renderer.set_scene(s.scene);
  renderer.render(s.frame(0.75));
  return context.capture();
}

TEST(FrameRenderer, ThreeDimensionalFrameMatchesBaseline) {
  const Scene3d s = make_scene_3d();
  const Image image = render_3d(s, small_style());
  const auto difference = compare_with_baseline(image, "frame_3d");
  EXPECT_TRUE(images_match(difference)) << "differing pixels: " << difference.fraction_differing;
  // The centre of gravity's red marker is drawn over the fuel, not hidden inside it.
  std::size_t red = 0;
  for (std::size_t p = 0; p + 2 < image.rgb.size(); p += 3)
    red += image.rgb[p] > 200 && image.rgb[p + 1] < 40 && image.rgb[p + 2] < 40;
  EXPECT_GT(red, 10u);
}

TEST(FrameRenderer, ThreeDimensionalSectionViewMatchesBaseline) {
  FrameStyle style = small_style();
  style.height = 240;
  style.section = true;
  const Image image = render_3d(make_scene_3d(), style);
  const auto difference = compare_with_baseline(image, "frame_3d_section");
  EXPECT_TRUE(images_match(difference)) << "differing pixels: " << difference.fraction_differing;
  // The lower 40 % holds the section: the fuel's compartment colours (orange, C02) appear there.
  std::size_t orange = 0;
  for (int y = image.height * 6 / 10; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = &image.rgb[3 * (static_cast<std::size_t>(y) * image.width + x)];
      orange += p[0] > 230 && p[1] > 100 && p[1] < 150 && p[2] < 40;
    }
  }
  EXPECT_GT(orange, 50u);
}

TEST(FrameRenderer, ThreeDimensionalSceneSeenFlatFailsTheComparison) {
  if (testing::updating_baselines()) GTEST_SKIP() << "updating baselines";
  Scene3d s = make_scene_3d();
  s.scene.dim = 2;  // the 2-D camera: looking along z, no faces
  const auto difference = compare_images(render_3d(s, small_style()),
                                         read_png(testing::baseline_dir() / "frame_3d.png"));
  EXPECT_FALSE(images_match(difference));
  EXPECT_GT(difference.fraction_differing, 0.01);
}

}  // namespace
}  // namespace sloshsph::viz
