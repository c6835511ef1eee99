find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(solver_tests
  test_config.cpp
  test_kernels.cpp
  test_cell_list.cpp
  test_decomposition.cpp
  test_forces.cpp
  test_corrections.cpp
  test_geometry.cpp
  test_cases.cpp
  test_wingtank.cpp
  test_optimised_rates.cpp
  test_checkpoint.cpp
  test_verlet_list.cpp
  test_periodic.cpp
  test_convergence.cpp
  test_probes.cpp
  test_box_tank_3d.cpp
  test_taylor_green.cpp
  test_three_d.cpp
  test_wing_box.cpp
  test_wing_box_run.cpp
)
target_link_libraries(solver_tests PRIVATE sloshsph_solver sloshsph_warnings GTest::gtest_main)
# The damaged-checkpoint tests rewrite a dataset's layout through HDF5 itself.
find_package(HDF5 REQUIRED COMPONENTS C)
target_include_directories(solver_tests PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(solver_tests PRIVATE ${HDF5_C_DEFINITIONS} ${HDF5_DEFINITIONS})
target_link_libraries(solver_tests PRIVATE ${HDF5_C_LIBRARIES})
target_compile_definitions(solver_tests PRIVATE SLOSHSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# One thread per test: ctest runs tests side by side, and oversubscribed OpenMP threads spin.
gtest_discover_tests(solver_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")

if(TARGET sloshsph_viz AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viz/CMakeLists.txt)
  add_subdirectory(viz)
endif()

# The sloshsph binary end to end (sweeps, convergence studies, signals, --from).
find_package(nlohmann_json 3 REQUIRED)
add_executable(app_tests test_sweep.cpp test_converge.cpp test_faults.cpp)
# The solver library only to read checkpoints back (fault tests compare final states).
target_link_libraries(app_tests PRIVATE sloshsph_solver nlohmann_json::nlohmann_json sloshsph_warnings
                                        GTest::gtest_main)
target_compile_definitions(app_tests PRIVATE SLOSHSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SLOSHSPH_BINARY="$<TARGET_FILE:sloshsph>")
if(TARGET sloshsph_viz)
  target_compile_definitions(app_tests PRIVATE SLOSHSPH_HAVE_VIZ)  # the binary draws plots
endif()
add_dependencies(app_tests sloshsph)
gtest_discover_tests(app_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=1")

# Quick validation (coarsest resolutions, each error under its case's bound) and the shortened
# stress suite, through the command line as users run them.
add_test(NAME validate_quick
  COMMAND sloshsph validate --quick --suite validation
          --out ${CMAKE_CURRENT_BINARY_DIR}/validate_quick)
add_test(NAME stress_quick
  COMMAND sloshsph validate --quick --suite stress --out ${CMAKE_CURRENT_BINARY_DIR}/stress_quick)
set_tests_properties(validate_quick stress_quick PROPERTIES TIMEOUT 1200 ENVIRONMENT "OMP_NUM_THREADS=1")

# cmake --install into a temporary prefix, then a shipped case by name from there.
add_test(NAME install_and_run_by_name
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_and_run_by_name PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=1")

# Tests run through mpiexec: Open MPI refuses root and more ranks than cores unless told (CI
# containers run as root), and each rank gets one thread. Under the sanitizers
# (scripts/sanitize): Open MPI 4.1 leaves about 95 blocks from MPI_Init and MPI_Finalize, on its
# progress threads and in MCA components it has unloaded by then, so no suppression can name
# them; every frame below main is Open MPI's. Leak checks are off for these tests alone; ASan's
# and UBSan's other checks stay on.
function(sloshsph_rank_test name timeout)
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout}
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMP_NUM_THREADS=1")
  if(SLOSHSPH_SANITIZE MATCHES "address")
    set_tests_properties(${name} PROPERTIES
      ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::detect_leaks=0")
  endif()
endfunction()

# Issue 18's groundwork: Open MPI's HDF5 (for parallel checkpoints) and VTK's IO modules, which
# link the serial HDF5, in one process, on 2 ranks. Built where Open MPI, the hdf5-openmpi
# package and VTK's IOHDF module are installed: Debian's libvtk9-dev pulls in the first two
# (libhdf5-mpi-dev, mpi-default-dev), so scripts/setup-deps provides them.
find_package(MPI COMPONENTS C QUIET)
find_package(PkgConfig QUIET)
if(MPI_C_FOUND AND PkgConfig_FOUND)
  pkg_check_modules(HDF5_OPENMPI QUIET IMPORTED_TARGET hdf5-openmpi)
  find_package(VTK QUIET COMPONENTS IOHDF CommonCore)
endif()
if(HDF5_OPENMPI_FOUND AND TARGET VTK::IOHDF AND MPIEXEC_EXECUTABLE)
  add_executable(hdf5_mpi_coexist mpi/hdf5_mpi_coexist.cpp)
  target_link_libraries(hdf5_mpi_coexist PRIVATE PkgConfig::HDF5_OPENMPI MPI::MPI_C VTK::IOHDF
                                                 VTK::CommonCore sloshsph_warnings)
  add_test(NAME hdf5_mpi_and_vtk_share_a_process
    COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:hdf5_mpi_coexist>
            ${CMAKE_CURRENT_BINARY_DIR}/hdf5_mpi_coexist.h5)
  sloshsph_rank_test(hdf5_mpi_and_vtk_share_a_process 120)
endif()

if(TARGET sloshsph_mpi AND MPIEXEC_EXECUTABLE)
  # Issue 18: the slab decomposition on 1 to 4 ranks (oversubscribed on 2 cores) against
  # the one-process run, bit for bit: 400 steps of the dam break at dx = 5 mm (3,200
  # particles), with Lennard-Jones and with Adami walls (the case's own), crossing 20 reorders
  # and rebalances; and stopped mid-phase after 300 steps, checkpointed by rank 0 and
  # continued decomposed: the whole run's final state.
  add_executable(decomposition_mpi mpi/decomposition_mpi.cpp)
  target_link_libraries(decomposition_mpi PRIVATE sloshsph_mpi sloshsph_warnings)
  # "corrected": Adami walls with the kernel correction, Antuono's diffusion and the viscous
  # correction, whose per-particle passes widen the halo.
  set(scheme_lennard_jones walls.model="lennard_jones")
  set(scheme_adami walls.model="adami")
  set(scheme_corrected walls.model="adami" physics.kernel_correction.enabled=true
      physics.density_diffusion.formulation="antuono" physics.viscous_correction.enabled=true)
  foreach(scheme lennard_jones adami corrected)
    foreach(ranks 1 2 3 4)
      set(stepped decomposition_${scheme}_bit_identical_on_${ranks}_ranks)
      set(restarted decomposition_${scheme}_restart_bit_identical_on_${ranks}_ranks)
      add_test(NAME ${stepped}
        COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks}
                $<TARGET_FILE:decomposition_mpi> ${PROJECT_SOURCE_DIR}/cases 400
                resolution.dx=0.005 ${scheme_${scheme}})
      add_test(NAME ${restarted}
        COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks}
                $<TARGET_FILE:decomposition_mpi> ${PROJECT_SOURCE_DIR}/cases 300
                --restart ${CMAKE_CURRENT_BINARY_DIR}/${restarted}
                resolution.dx=0.005 phases.0.duration=0.03 ${scheme_${scheme}})
      sloshsph_rank_test(${stepped} 300)
      sloshsph_rank_test(${restarted} 300)
    endforeach()
  endforeach()
  # Slabs that follow the ranks' measured speeds (--balance cost) move the cuts with the timing
  # noise; the results must not move with them.
  foreach(ranks 2 3)
    set(test decomposition_adami_cost_balance_bit_identical_on_${ranks}_ranks)
    add_test(NAME ${test}
      COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks}
              $<TARGET_FILE:decomposition_mpi> ${PROJECT_SOURCE_DIR}/cases 400 --balance cost
              resolution.dx=0.005 ${scheme_adami})
    sloshsph_rank_test(${test} 300)
  endforeach()

  # The command line under mpiexec against one process, and the settle's checkpoint continued
  # on another rank count: the study's method (Lennard-Jones walls) on 2 ranks continued on 1,
  # the recommended scheme (Adami walls) on 3 and on 4 continued on 2, and the 3-D wing box of
  # the 3-D demo on 2 continued on 1.
  if(TARGET same_particle_series)
    set(same_series $<TARGET_FILE:same_particle_series>)
  else()
    set(same_series none)
  endif()
  foreach(run "study/wingtank_30.json;study;2;1;0.03;0.1" "wingtank_30.json;recommended;3;2;0.03;0.1"
              "wingtank_30.json;recommended;4;2;0.03;0.1" "demo3d.json;wing_box_3d;2;1;0.05;0.04")
    list(GET run 0 case)
    list(GET run 1 scheme)
    list(GET run 2 ranks)
    list(GET run 3 continue_ranks)
    list(GET run 4 dx)
    list(GET run 5 duration)
    set(test run_${scheme}_on_${ranks}_ranks_writes_the_one_process_outputs)
    add_test(NAME ${test}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/run_on_ranks.sh $<TARGET_FILE:sloshsph>
              ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cases/${case}
              ${CMAKE_CURRENT_BINARY_DIR}/${test} ${ranks} ${continue_ranks} ${dx} ${duration}
              ${same_series})
    sloshsph_rank_test(${test} 600)
  endforeach()

  # A guard stop and an output error on 2 ranks: one message each, every rank stopped.
  add_test(NAME faults_on_2_ranks_stop_every_rank_with_one_message
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/faults_on_ranks.sh $<TARGET_FILE:sloshsph>
            ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cases
            ${CMAKE_CURRENT_BINARY_DIR}/faults_on_2_ranks 2)
  sloshsph_rank_test(faults_on_2_ranks_stop_every_rank_with_one_message 300)
endif()
