# Writes the header OUTPUT with the git commit of SOURCE_DIR, for the provenance of results
# files and `oddsweep --version`. Run at every build (the custom target oddsweep_git_commit in
# CMakeLists.txt), not at configure time, so a file records the commit its binary was built
# from; "-dirty" is appended when tracked files differ from that commit. The header is
# rewritten only when its text changes, so only its includers recompile, and only then.
#   cmake -DSOURCE_DIR=... -DOUTPUT=.../git_commit.hpp -P git_commit.cmake
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE status ERROR_QUIET)
if(NOT status EQUAL 0 OR NOT commit)
  set(commit "unknown")
else()
  execute_process(COMMAND git status --porcelain --untracked-files=no
                  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE changes ERROR_QUIET)
  if(changes)
    string(APPEND commit "-dirty")
  endif()
endif()
file(WRITE ${OUTPUT}.new
     "// Generated at build time by cmake/git_commit.cmake: do not edit.\n"
     "#pragma once\n"
     "#define ODDSWEEP_GIT_COMMIT \"${commit}\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUTPUT}.new ${OUTPUT})
file(REMOVE ${OUTPUT}.new)
