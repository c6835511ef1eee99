add_executable(sloshsph main.cpp run_command.cpp bench_command.cpp progress.cpp)
target_sources(sloshsph PRIVATE signals.cpp child_runs.cpp sweep_command.cpp converge_command.cpp)
target_sources(sloshsph PRIVATE validate_command.cpp case_lookup.cpp build_info.cpp
                                rank_session.cpp)
target_compile_definitions(sloshsph PRIVATE SLOSHSPH_CASES_DIR="${PROJECT_SOURCE_DIR}/cases"
                                            SLOSHSPH_VERSION="${PROJECT_VERSION}")
# The commit is read at every build, so that --version names the tree that was built.
set(commit_source ${CMAKE_CURRENT_BINARY_DIR}/build_commit.cpp)
add_custom_target(sloshsph_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${commit_source}
          -P ${PROJECT_SOURCE_DIR}/cmake/write_commit.cmake
  BYPRODUCTS ${commit_source}
  COMMENT "Reading the source tree's commit")
target_sources(sloshsph PRIVATE ${commit_source})
add_dependencies(sloshsph sloshsph_commit)
target_link_libraries(sloshsph PRIVATE sloshsph_solver sloshsph_warnings sloshsph_optimisation)
if(TARGET sloshsph_viz)
  target_link_libraries(sloshsph PRIVATE sloshsph_viz)
  target_compile_definitions(sloshsph PRIVATE SLOSHSPH_HAVE_VIZ)
endif()

# Decomposed runs under mpirun (issue 18), where the MPI communicator is built.
if(TARGET sloshsph_mpi)
  target_link_libraries(sloshsph PRIVATE sloshsph_mpi)
  target_compile_definitions(sloshsph PRIVATE SLOSHSPH_HAVE_MPI)
endif()

install(TARGETS sloshsph RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
