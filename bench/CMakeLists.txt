# Micro-benchmarks of the solver's stages (Google Benchmark). Timings are never part of ctest.
find_package(benchmark REQUIRED)

add_executable(sloshsph_stage_bench stage_bench.cpp)
target_link_libraries(sloshsph_stage_bench PRIVATE sloshsph_solver sloshsph_warnings sloshsph_optimisation
                                                   benchmark::benchmark)
target_compile_definitions(sloshsph_stage_bench PRIVATE SLOSHSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
