#pragma once
// Draws one PNG frame of the run: walls, fluid particles, centre of gravity, time and legend.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sloshsph/view.hpp"
#include "sloshsph/viz/offscreen_context.hpp"

namespace sloshsph::viz {

using Rgb = std::array<std::uint8_t, 3>;

// Ten clearly distinguishable colours (the "category10" set), one per compartment C01..C10.
const std::vector<Rgb>& compartment_palette();

enum class ColorBy { compartment, pressure, velocity };

struct FrameStyle {
  int width = 1920;
  int height = 480;
  ColorBy color_by = ColorBy::compartment;
  // What the camera frames. automatic: the compartments that hold (or ever held) fuel;
  // tank: all walls; fixed: `region` = {xmin, ymin, xmax, ymax}.
  enum class Region { automatic, tank, fixed } region_mode = Region::automatic;
  std::array<double, 4> region{0, 0, 0, 0};
  double point_size = 0.0;  // pixels; 0 = from the particle spacing
  // 3-D scenes: a second view below the oblique one, the spanwise section at mid-chord (the
  // fluid within one particle spacing of it, seen along the chord).
  bool section = false;
  std::optional<std::array<double, 2>> color_range;  // pressure / speed; absent = grows with data
  std::vector<Rgb> palette = compartment_palette();  // index = origin compartment
};

class FrameRenderer {
 public:
  FrameRenderer(OffscreenContext& context, FrameStyle style);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  void set_scene(const SceneInfo& scene);
  // Renders into the context; capture or write_png there afterwards.
  void render(const FrameState& state);
  // World box currently framed {xmin, ymin, xmax, ymax} (grows, never shrinks, in auto mode).
  // A 3-D scene (SceneInfo::dim 3) is seen from an oblique camera that frames the whole tank:
  // the box is then the tank's extent along the screen's right and up axes.
  std::array<double, 4> framed_region() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sloshsph::viz
