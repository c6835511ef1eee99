# Tests of the VTK pipeline. They render off-screen through OSMesa, so they run without DISPLAY.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel FiltersSources IOXML
  RenderingCore RenderingOpenGL2)
include(GoogleTest)

add_executable(sloshsph_viz_tests
  test_support.cpp
  test_offscreen_context.cpp
  test_frame_renderer.cpp
  test_vtu_export.cpp
  test_plots.cpp
  test_output_plan.cpp
)
target_link_libraries(sloshsph_viz_tests PRIVATE sloshsph_viz sloshsph_warnings GTest::gtest_main
  VTK::CommonCore VTK::CommonDataModel VTK::FiltersSources VTK::IOXML VTK::RenderingCore
  VTK::RenderingOpenGL2)
vtk_module_autoinit(TARGETS sloshsph_viz_tests MODULES VTK::RenderingOpenGL2)
target_compile_definitions(sloshsph_viz_tests PRIVATE
  SLOSHSPH_VIZ_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SLOSHSPH_VIZ_BASELINES="${CMAKE_CURRENT_SOURCE_DIR}/baseline"
  SLOSHSPH_VIZ_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch")
gtest_discover_tests(sloshsph_viz_tests
  PROPERTIES ENVIRONMENT_MODIFICATION "DISPLAY=unset:"
  DISCOVERY_TIMEOUT 60)

# The MPI tests' comparison of a run's particle series on several ranks (.pvtu pieces) with the
# one-process run's (.vtu), through VTK's readers.
add_executable(same_particle_series same_particle_series.cpp)
target_link_libraries(same_particle_series PRIVATE sloshsph_warnings VTK::CommonCore
  VTK::CommonDataModel VTK::IOXML)
