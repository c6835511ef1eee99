find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# The physics library: Eigen, OpenMP and JSON only (HDF5 for checkpoints); never VTK.
add_library(sloshsph_solver
  src/analysis.cpp
  src/body_force.cpp
  src/boundary.cpp
  src/case.cpp
  src/checkpoint.cpp
  src/config.cpp
  src/decomposition.cpp
  src/geometry.cpp
  src/geometry3d.cpp
  src/guard.cpp
  src/integrator.cpp
  src/output_file.cpp
  src/rates.cpp
  src/run.cpp
  src/scene.cpp
  src/scene3d.cpp
  src/validation.cpp
)
target_include_directories(sloshsph_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(HDF5 REQUIRED COMPONENTS C)
# HDF5 stays private: checkpoint.hpp exposes none of its types.
target_include_directories(sloshsph_solver PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(sloshsph_solver PRIVATE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
target_link_libraries(sloshsph_solver PRIVATE ${HDF5_C_LIBRARIES})
target_link_libraries(sloshsph_solver
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
  PRIVATE sloshsph_warnings sloshsph_optimisation)
# The pair loops' SIMD copies (baseline, AVX2) give the same bits only if no copy contracts a
# multiply and an add into an FMA: neither target has FMA, but -march=native (SLOSHSPH_NATIVE)
# would.
target_compile_options(sloshsph_solver PRIVATE -ffp-contract=off)

# The Communicator on MPI (issue 18), apart from the solver so that a build without MPI keeps
# it whole. MPI's C component is found by the top level before VTK.
if(SLOSHSPH_WITH_MPI AND MPI_C_FOUND)
  add_library(sloshsph_mpi src/mpi_communicator.cpp)
  target_link_libraries(sloshsph_mpi PUBLIC sloshsph_solver MPI::MPI_C
    PRIVATE sloshsph_warnings sloshsph_optimisation)
  # The C API only: Open MPI's mpi.h otherwise pulls in its deprecated C++ bindings.
  target_compile_definitions(sloshsph_mpi PUBLIC OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
endif()
