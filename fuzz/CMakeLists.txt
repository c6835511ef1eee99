# libFuzzer targets (clang only) for the three readers of outside data: the case parser, the
# acceleration-table CSV reader and the checkpoint reader. scripts/sanitize builds them with
# ASan and UBSan and runs each from a seed corpus.
foreach(reader case table checkpoint)
  add_executable(fuzz_${reader} fuzz_${reader}.cpp)
  target_link_libraries(fuzz_${reader} PRIVATE sloshsph_solver sloshsph_warnings)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
