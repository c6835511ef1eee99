# Run at build time (cmake -P) so that --version names the commit that was built, not the
# one configured: writes OUTPUT with the source tree's commit, marked "-dirty" when the tree
# has uncommitted changes, and "unknown" outside a git checkout (a source tarball). The file
# is rewritten only when its text changes, so an unchanged tree relinks nothing.
execute_process(COMMAND git -C "${SOURCE_DIR}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE status ERROR_QUIET)
if(NOT status EQUAL 0 OR commit STREQUAL "")
  set(commit "unknown")
else()
  execute_process(COMMAND git -C "${SOURCE_DIR}" status --porcelain --untracked-files=no
                  OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT changes STREQUAL "")
    string(APPEND commit "-dirty")
  endif()
endif()
set(text "// Written by cmake/write_commit.cmake at build time.\n")
string(APPEND text "namespace sloshsph::app {\nconst char* build_commit() { return \"${commit}\"; }\n}\n")
if(EXISTS "${OUTPUT}")
  file(READ "${OUTPUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUTPUT}" "${text}")
endif()
