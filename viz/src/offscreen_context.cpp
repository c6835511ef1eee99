#include "sloshsph/viz/offscreen_context.hpp"

#include <GL/osmesa.h>
#include <vtkCallbackCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <cstring>
#include <stdexcept>
#include <vector>

#include "checked_write.hpp"

namespace sloshsph::viz {

struct OffscreenContext::Impl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> pixels;  // OSMesa's default framebuffer, RGBA
  int width = 0;
  int height = 0;
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  vtkNew<vtkCallbackCommand> make_current_callback;
  vtkNew<vtkCallbackCommand> is_current_callback;
  vtkNew<vtkCallbackCommand> supports_gl_callback;
  vtkNew<vtkWindowToImageFilter> grabber;
  vtkNew<vtkPNGWriter> png_writer;

  void make_current() {
    if (!OSMesaMakeCurrent(context, pixels.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw std::runtime_error("OSMesaMakeCurrent failed");
    }
  }
  void resize_buffer(int w, int h) {
    width = w;
    height = h;
    pixels.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4, 0);
    make_current();
  }
};

OffscreenContext::OffscreenContext(int width, int height) : impl_(std::make_unique<Impl>()) {
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            8,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            2,
                            0};
  impl_->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (!impl_->context) {
    throw std::runtime_error("could not create an OSMesa OpenGL 3.2 core context");
  }
  impl_->resize_buffer(width, height);

  Impl* impl = impl_.get();
  auto& window = impl->window;
  impl->make_current_callback->SetClientData(impl);
  impl->make_current_callback->SetCallback([](vtkObject*, unsigned long, void* client, void*) {
    static_cast<Impl*>(client)->make_current();
  });
  impl->is_current_callback->SetClientData(impl);
  impl->is_current_callback->SetCallback([](vtkObject*, unsigned long, void* client, void* data) {
    const bool current = OSMesaGetCurrentContext() == static_cast<Impl*>(client)->context;
    if (data) *static_cast<bool*>(data) = current;
  });
  impl->supports_gl_callback->SetClientData(impl);
  impl->supports_gl_callback->SetCallback([](vtkObject* caller, unsigned long, void*, void*) {
    static_cast<vtkGenericOpenGLRenderWindow*>(caller)->SetSupportsOpenGL(1);
  });
  window->AddObserver(vtkCommand::WindowMakeCurrentEvent, impl->make_current_callback);
  window->AddObserver(vtkCommand::WindowIsCurrentEvent, impl->is_current_callback);
  window->AddObserver(vtkCommand::WindowSupportsOpenGLEvent, impl->supports_gl_callback);
  window->SetIsDirect(1);
  window->SetSupportsOpenGL(1);
  window->SetIsCurrent(true);
  window->SetMultiSamples(0);  // plain points and lines; llvmpipe MSAA costs a lot at 1920 px
  window->SetOffScreenRendering(1);
  window->SetSize(width, height);
  window->SetReadyForRendering(true);

  impl->grabber->SetInput(window);
  impl->grabber->SetInputBufferTypeToRGB();
  impl->grabber->ReadFrontBufferOff();
  impl->grabber->ShouldRerenderOff();
  impl->png_writer->SetCompressionLevel(1);  // frames are mostly flat colour: fast and still small
  impl->png_writer->SetInputConnection(impl->grabber->GetOutputPort());
}

OffscreenContext::~OffscreenContext() {
  impl_->make_current();
  impl_->window->Finalize();
  OSMesaDestroyContext(impl_->context);
}

void OffscreenContext::set_size(int width, int height) {
  if (width == impl_->width && height == impl_->height) return;
  impl_->resize_buffer(width, height);
  impl_->window->SetSize(width, height);
}

int OffscreenContext::width() const {
  return impl_->width;
}
int OffscreenContext::height() const {
  return impl_->height;
}

void OffscreenContext::show(std::initializer_list<vtkRenderer*> renderers) {
  vtkRendererCollection* current = impl_->window->GetRenderers();
  bool same = current->GetNumberOfItems() == static_cast<int>(renderers.size());
  int index = 0;
  for (vtkRenderer* r : renderers) {
    same = same && current->GetItemAsObject(index++) == r;
  }
  if (same) return;
  while (current->GetNumberOfItems() > 0) {
    impl_->window->RemoveRenderer(vtkRenderer::SafeDownCast(current->GetItemAsObject(0)));
  }
  for (vtkRenderer* r : renderers) impl_->window->AddRenderer(r);
}

void OffscreenContext::render() {
  impl_->make_current();
  impl_->window->Render();
  impl_->window->WaitForCompletion();  // so that render timings include the GPU (llvmpipe) work
  impl_->grabber->Modified();          // the window changed; the grabber cannot tell by itself
}

Image OffscreenContext::capture() {
  impl_->grabber->Update();
  vtkImageData* data = impl_->grabber->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  Image image;
  image.width = dims[0];
  image.height = dims[1];
  image.rgb.resize(static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]) * 3);
  const auto* source = static_cast<const std::uint8_t*>(data->GetScalarPointer());
  const std::size_t row = static_cast<std::size_t>(dims[0]) * 3;
  for (int y = 0; y < dims[1]; ++y) {  // VTK images are bottom row first
    std::memcpy(image.rgb.data() + row * static_cast<std::size_t>(y),
                source + row * static_cast<std::size_t>(dims[1] - 1 - y), row);
  }
  return image;
}

void OffscreenContext::write_png(const std::filesystem::path& file) {
  write_checked(impl_->png_writer.GetPointer(), file);
}

vtkRenderWindow* OffscreenContext::window() {
  return impl_->window;
}

}  // namespace sloshsph::viz
