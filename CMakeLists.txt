cmake_minimum_required(VERSION 3.20)
# C is enabled because VTK's CMake package needs MPI's C component found first.
project(sloshsph VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SLOSHSPH_WITH_VIZ "Build the VTK visualisation pipeline (viz/)" ON)
option(SLOSHSPH_WITH_TESTS "Build the GoogleTest suite" ON)
option(SLOSHSPH_WITH_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(SLOSHSPH_NATIVE "Tune for the build machine (-march=native)" OFF)
set(SLOSHSPH_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined (scripts/sanitize)")
option(SLOSHSPH_WITH_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

if(SLOSHSPH_SANITIZE)
  # Every report is fatal, so that a test or fuzz run cannot pass over one.
  add_compile_options(-fsanitize=${SLOSHSPH_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${SLOSHSPH_SANITIZE})
endif()
if(SLOSHSPH_WITH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SLOSHSPH_WITH_FUZZ needs clang (libFuzzer): CXX=clang++ CC=clang")
  endif()
  # Coverage instrumentation for the library; the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)

add_library(sloshsph_warnings INTERFACE)
target_compile_options(sloshsph_warnings INTERFACE -Wall -Wextra -Wpedantic)
add_library(sloshsph_optimisation INTERFACE)
if(SLOSHSPH_NATIVE)
  target_compile_options(sloshsph_optimisation INTERFACE -march=native)
endif()

# Issue 18's decomposed runs (sloshsph_mpi and its tests) where MPI is found; the solver and the
# plain binary never need it. VTK's CMake package needs MPI's C component found first anyway.
option(SLOSHSPH_WITH_MPI "Build the MPI communicator (sloshsph_mpi) where MPI is found" ON)
if(SLOSHSPH_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()

add_subdirectory(solver)
if(SLOSHSPH_WITH_VIZ)
  add_subdirectory(viz)
endif()
add_subdirectory(apps)

if(SLOSHSPH_WITH_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLOSHSPH_WITH_BENCH)
  add_subdirectory(bench)
endif()
if(SLOSHSPH_WITH_FUZZ)
  add_subdirectory(fuzz)
endif()

# cmake --install: the binary (apps/), the cases with the validation and stress suites (their
# reference data are in the case files), and the docs. An installed binary finds its cases in
# ../share/sloshsph/cases wherever the prefix is (apps/case_lookup.cpp).
install(DIRECTORY cases/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sloshsph/cases
        FILES_MATCHING PATTERN "*.json" PATTERN "*.csv")
install(FILES README.md ARCHITECTURE.md CHANGELOG.md solver/CHECKPOINT.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

# cpack -G DEB (in the build folder): a Debian package whose dependencies dpkg-shlibdeps reads
# off the binary's libraries.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME sloshsph)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "SPH fuel sloshing in aircraft wing tanks, with off-screen VTK output")
set(CPACK_PACKAGE_CONTACT "sloshsph developers <sloshsph@example.org>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "ffmpeg")  # movies; frames and everything else without it
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_STRIP_FILES ON)
include(CPack)
