#pragma once
// The one GL context of a run: an OSMesa pixel buffer driving a VTK render window, so that
// frames and plots render with no X server (DISPLAY unset). Create one per run and hand it
// to everything that draws; each user shows its own renderers before rendering.
#include <filesystem>
#include <initializer_list>
#include <memory>

#include "sloshsph/viz/image.hpp"

class vtkRenderer;
class vtkRenderWindow;

namespace sloshsph::viz {

class OffscreenContext {
 public:
  OffscreenContext(int width, int height);
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  void set_size(int width, int height);
  int width() const;
  int height() const;

  // Makes exactly these renderers the window's renderers (no-op when they already are).
  void show(std::initializer_list<vtkRenderer*> renderers);
  void render();
  // What the last render drew, rows top first.
  Image capture();
  void write_png(const std::filesystem::path& file);

  vtkRenderWindow* window();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sloshsph::viz
