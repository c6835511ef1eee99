// The OSMesa path must render without any X server.
#include <gtest/gtest.h>
#include <vtkActor.h>
#include <vtkNew.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>

#include <cstdlib>

#include "sloshsph/viz/offscreen_context.hpp"

namespace sloshsph::viz {
namespace {

TEST(OffscreenContext, RendersWithDisplayUnset) {
  unsetenv("DISPLAY");
  OffscreenContext context(64, 48);
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.0, 0.0, 1.0);
  vtkNew<vtkSphereSource> sphere;
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(sphere->GetOutputPort());
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(1.0, 0.0, 0.0);
  actor->GetProperty()->LightingOff();
  renderer->AddActor(actor);
  context.show({renderer});
  context.render();
  const Image image = context.capture();
  ASSERT_EQ(image.width, 64);
  ASSERT_EQ(image.height, 48);
  const auto pixel = [&](int x, int y) { return &image.rgb[3 * (y * image.width + x)]; };
  EXPECT_EQ(pixel(0, 0)[2], 255);  // blue background in the corner
  EXPECT_EQ(pixel(0, 0)[0], 0);
  EXPECT_EQ(pixel(32, 24)[0], 255);  // red sphere in the middle
  EXPECT_EQ(pixel(32, 24)[2], 0);

  context.set_size(100, 20);  // resizing keeps working
  context.render();
  EXPECT_EQ(context.capture().width, 100);
}

}  // namespace
}  // namespace sloshsph::viz
