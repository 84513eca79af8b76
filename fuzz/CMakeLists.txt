# libFuzzer harnesses (scripts/fuzz builds them with clang in build-fuzz/, where the whole
# project is compiled with -fsanitize=fuzzer-no-link,address,undefined).
foreach(harness IN ITEMS fuzz_study fuzz_journal fuzz_results)
  add_executable(${harness} ${harness}.cpp)
  target_include_directories(${harness} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${harness} PRIVATE ${ODDSWEEP_WARNINGS})
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${harness} PRIVATE oddsweep_engine oddsweep_studies)
endforeach()
