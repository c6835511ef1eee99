# sloshsph_viz: the only part of the project that knows VTK. In-situ VTU/PVD export, PNG frames,
# movies and plots, all rendered off-screen through OSMesa (no X server needed).
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/../cmake")

# Debian's VTK CMake package needs MPI's C component found first.
find_package(MPI REQUIRED COMPONENTS C)
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonColor
  IOXML IOImage
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
  RenderingContext2D RenderingContextOpenGL2 ChartsCore
  OPTIONAL_COMPONENTS IOOggTheora)
find_package(OSMesa REQUIRED)

add_library(sloshsph_viz
  src/osmesa_shim.cpp
  src/offscreen_context.cpp
  src/image.cpp
  src/frame_renderer.cpp
  src/vtu_export.cpp
  src/observers.cpp
  src/plots.cpp
  src/output_plan.cpp
  src/movie.cpp
)
target_include_directories(sloshsph_viz PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Link order matters: libOSMesa comes ahead of VTK's GL libraries so that the GL 1.1 entry points
# VTK calls directly bind to OSMesa's, not to glvnd's dispatch (which knows no OSMesa context).
target_link_libraries(sloshsph_viz
  PUBLIC sloshsph_solver OSMesa::OSMesa
  PRIVATE sloshsph_warnings sloshsph_optimisation
    VTK::CommonCore VTK::CommonDataModel VTK::CommonColor VTK::IOXML VTK::IOImage
    VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingAnnotation
    VTK::RenderingContext2D VTK::RenderingContextOpenGL2 VTK::ChartsCore)
if(TARGET VTK::IOOggTheora)
  target_link_libraries(sloshsph_viz PRIVATE VTK::IOOggTheora)
  target_compile_definitions(sloshsph_viz PRIVATE SLOSHSPH_HAVE_OGG_THEORA=1)
endif()

# The GLX shim (src/osmesa_shim.cpp) must be exported from the final executable so that libGLEW
# binds to it instead of libGLX; --undefined keeps the object in the link from the archive.
target_link_options(sloshsph_viz INTERFACE
  "LINKER:--undefined=glXGetProcAddressARB"
  "LINKER:--export-dynamic-symbol=glXGetProcAddressARB"
  "LINKER:--export-dynamic-symbol=glXGetProcAddress"
  "LINKER:--export-dynamic-symbol=glXGetCurrentDisplay"
  "LINKER:--export-dynamic-symbol=glXQueryVersion"
  "LINKER:--export-dynamic-symbol=glXGetClientString")

vtk_module_autoinit(TARGETS sloshsph_viz MODULES
  VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingContextOpenGL2)

# Timing of the in-situ output at production size (not part of the default build).
add_executable(sloshsph_viz_benchmark EXCLUDE_FROM_ALL tools/viz_benchmark.cpp)
target_link_libraries(sloshsph_viz_benchmark PRIVATE sloshsph_viz sloshsph_warnings)
