// Measures the in-situ output cost at production size: a 9 m x 0.5 m tank with ten
// compartments, ~141,000 particles in the six inboard ones, frames at 1920 x 480.
// Usage: sloshsph_viz_benchmark [out_dir] [frames]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "sloshsph/viz/frame_renderer.hpp"
#include "sloshsph/viz/observers.hpp"
#include "sloshsph/viz/vtu_export.hpp"

namespace viz = sloshsph::viz;
using Clock = std::chrono::steady_clock;

namespace {

double ms(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

sloshsph::SceneInfo make_tank() {
  sloshsph::SceneInfo scene;
  scene.case_name = "benchmark";
  const double length = 9.0, height = 0.5, bay = length / 10;
  scene.wall_polylines.push_back(
      {{0, 0, 0}, {length, 0, 0}, {length, height, 0}, {0, height, 0}, {0, 0, 0}});
  for (int c = 0; c < 10; ++c) {
    if (c > 0) scene.wall_polylines.push_back({{c * bay, 0.03, 0}, {c * bay, height - 0.03, 0}});
    sloshsph::CompartmentInfo info;
    char name[8];
    std::snprintf(name, sizeof name, "C%02d", c + 1);
    info.name = name;
    info.lower = {c * bay, 0, 0};
    info.upper = {(c + 1) * bay, height, 0};
    info.outline = {info.lower, {info.upper.x(), 0, 0}, info.upper, {info.lower.x(), height, 0}};
    scene.compartments.push_back(info);
  }
  scene.domain_lower = {-0.05, -0.05, 0};
  scene.domain_upper = {length + 0.05, height + 0.05, 0};
  return scene;
}

struct Particles {
  std::vector<double> position, velocity, density, pressure, mass;
  std::vector<std::int32_t> origin;
  std::vector<std::int64_t> id;
};

// Inboard compartments C01..C06 filled to 30 % of the height, sloshed a little.
Particles make_fluid(double spacing) {
  Particles p;
  const double bay = 0.9, fill = 0.15, rho = 800.0;
  for (int c = 0; c < 6; ++c) {
    const int nx = static_cast<int>(bay / spacing), ny = static_cast<int>(fill / spacing);
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        const double x = c * bay + (i + 0.5) * spacing;
        const double tilt = 0.08 * std::sin(3.1 * x) * (x - c * bay - 0.45);
        const double y = (j + 0.5) * spacing * (1.0 + tilt / fill);
        p.position.insert(p.position.end(), {x, y});
        p.velocity.insert(p.velocity.end(), {0.2 * std::sin(7 * x), 0.05 * std::cos(5 * y)});
        p.pressure.push_back(rho * 9.81 * (fill - y));
        p.density.push_back(rho);
        p.mass.push_back(rho * spacing * spacing);
        p.origin.push_back(c);
        p.id.push_back(static_cast<std::int64_t>(p.id.size()));
      }
    }
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path out = argc > 1 ? argv[1] : "viz-benchmark";
  const int frames = argc > 2 ? std::atoi(argv[2]) : 10;
  std::filesystem::create_directories(out);
  const auto scene = make_tank();
  const Particles p = make_fluid(0.0024);
  sloshsph::FrameState state;
  state.phase = "gust";
  state.fluid.count = p.origin.size();
  state.fluid.position = p.position.data();
  state.fluid.velocity = p.velocity.data();
  state.fluid.density = p.density.data();
  state.fluid.pressure = p.pressure.data();
  state.fluid.mass = p.mass.data();
  state.fluid.origin = p.origin.data();
  state.fluid.id = p.id.data();
  state.compartment_mass = {1, 1, 1, 1, 1, 1, 0, 0, 0, 0};
  state.centre_of_gravity = {2.7, 0.075, 0};
  std::printf("particles: %zu\n", state.fluid.count);

  for (const auto color_by : {viz::ColorBy::compartment, viz::ColorBy::pressure}) {
    viz::OffscreenContext context(1920, 480);
    viz::FrameStyle style;
    style.color_by = color_by;
    viz::FrameRenderer renderer(context, style);
    renderer.set_scene(scene);
    auto start = Clock::now();
    renderer.render(state);  // first frame: shader compilation and buffer upload
    const double first = ms(start);
    double render_total = 0, png_total = 0;
    for (int f = 0; f < frames; ++f) {
      state.time = 0.02 * f;
      start = Clock::now();
      renderer.render(state);
      render_total += ms(start);
      start = Clock::now();
      context.write_png(
          out /
          viz::numbered_file(color_by == viz::ColorBy::pressure ? "pressure" : "frame", f, ".png"));
      png_total += ms(start);
    }
    std::printf("%s: first render %.1f ms, render %.1f ms/frame, PNG write %.1f ms/frame\n",
                color_by == viz::ColorBy::pressure ? "pressure colours" : "compartment colours",
                first, render_total / frames, png_total / frames);
  }
  for (const auto compressor : {viz::Compressor::zlib, viz::Compressor::lz4}) {
    viz::ParticleVtuWriter writer(compressor);
    double total = 0;
    for (int f = 0; f < frames; ++f) {
      const auto start = Clock::now();
      writer.write(state, out / viz::numbered_file("particles", f, ".vtu"));
      total += ms(start);
    }
    std::printf("VTU (%s): %.1f ms/file, %.1f MB/file\n",
                compressor == viz::Compressor::lz4 ? "lz4" : "zlib", total / frames,
                static_cast<double>(std::filesystem::file_size(out / "particles_00000.vtu")) / 1e6);
  }
  return 0;
}
