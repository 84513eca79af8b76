# oddsweep: parameter sweeps of odd active matter (see README.md).
#
# Targets (ARCHITECTURE.md draws them): each engine layer is a folder of engine/ and a library
# whose include path is its own folder and those of the layers it links, so a layer can name
# only what lies below it.
#   oddsweep_model_api  what a model sees (engine/api/): the model interface, the registry and
#                     the error hierarchy. Its folder is the only engine include path of
#                     the models, so the boundary holds by include path.
#   oddsweep_core      engine/core/: what every layer passes on (JobResult, exit codes) and the
#                     byte-level helpers (CRC-32, safe file reading)
#   oddsweep_study     engine/study/: the study schema and its YAML reader, identity, plan
#   oddsweep_integrate engine/integrate/: the integrators and the evaluation of one job
#   oddsweep_search    engine/search/: threshold search, Hopf analysis, calibration, the
#                     deterministic parallel map
#   oddsweep_store     engine/store/: the HDF5 results file
#   oddsweep_run       engine/run/: scheduler, MPI, journal, the run's stages, Slurm, the
#                     process's thread count
#   oddsweep_engine   all of the engine (an interface library: what tests, benches and fuzz
#                     harnesses link). No physics: it cannot include studies/.
#   oddsweep_studies  the models (studies/): link oddsweep_model_api (plus Eigen) only;
#                     never YAML, HDF5, NLopt or threads.
#   oddsweep          the command line (app/: CLI and main): engine + studies.
#   test_*            one GoogleTest executable per file in tests/engine and tests/studies.
#   fuzz_*            libFuzzer harnesses (-DODDSWEEP_FUZZ=ON with clang; scripts/fuzz).
cmake_minimum_required(VERSION 3.25)
project(oddsweep VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# On in CI, which builds in a folder of its own (scripts/build): an option read from the
# environment would flip the flags, and so rebuild everything, at every switch.
option(ODDSWEEP_WERROR "Treat warnings as errors (on in CI)" OFF)
set(ODDSWEEP_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(ODDSWEEP_WERROR)
  list(APPEND ODDSWEEP_WARNINGS -Werror)
endif()

# ---- dependencies (all from Debian packages; scripts/setup installs them) -----------------
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(NLopt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(yaml-cpp REQUIRED)
# GoogleTest only for the tests: scripts/demo's machine may not have it (scripts/setup --test).
find_package(GTest)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Odeint (small non-stiff models), Math
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)  # the C API, serial build
# Dimension scales (H5DS) live in the high-level library, which hdf5-serial.pc does not list.
find_library(HDF5_HL_LIBRARY NAMES hdf5_hl HINTS ${HDF5_LIBRARY_DIRS} NO_DEFAULT_PATH REQUIRED)
pkg_check_modules(MUPARSER REQUIRED IMPORTED_TARGET muparser)
option(ODDSWEEP_MPI "Share sweeps among MPI ranks (needs Open MPI)" ON)
if(ODDSWEEP_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(STATUS "MPI not found: oddsweep runs in one process per shard")
    set(ODDSWEEP_MPI OFF)
  endif()
endif()

# ---- the boundary: the engine knows no physics --------------------------------------------
file(GLOB_RECURSE ENGINE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/*.cpp)
file(GLOB_RECURSE ENGINE_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/*.hpp)
foreach(f IN LISTS ENGINE_SOURCES ENGINE_HEADERS)
  file(STRINGS ${f} bad REGEX "#include *[<\"](\\.\\./)*studies/")
  if(bad)
    message(FATAL_ERROR "${f} includes a header from studies/: the engine must know no physics")
  endif()
endforeach()

# The commit the binary is built from (provenance), refreshed at every build.
set(ODDSWEEP_GENERATED_DIR ${PROJECT_BINARY_DIR}/generated)
add_custom_target(oddsweep_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUTPUT=${ODDSWEEP_GENERATED_DIR}/git_commit.hpp
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${ODDSWEEP_GENERATED_DIR}/git_commit.hpp)

# ---- the model API: all that a model may see of the engine --------------------------------
file(GLOB MODEL_API_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/api/*.cpp)
add_library(oddsweep_model_api STATIC ${MODEL_API_SOURCES})
target_include_directories(oddsweep_model_api PUBLIC ${PROJECT_SOURCE_DIR}/engine/api)
target_compile_options(oddsweep_model_api PRIVATE ${ODDSWEEP_WARNINGS})
target_link_libraries(oddsweep_model_api PUBLIC Eigen3::Eigen)

# ---- the engine's layers, lowest first --------------------------------------------------
# oddsweep_engine_layer(NAME FOLDER): the library of engine/FOLDER, its include path that folder.
# FOLDER/detail/ holds the headers that include a library the layer links privately (yaml-cpp,
# muparser, HDF5): it is on the layer's own include path only, so no layer above can name them.
function(oddsweep_engine_layer name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/${folder}/*.cpp)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/engine/${folder})
  if(EXISTS ${PROJECT_SOURCE_DIR}/engine/${folder}/detail)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/engine/${folder}/detail)
  endif()
  target_compile_options(${name} PRIVATE ${ODDSWEEP_WARNINGS})
endfunction()

oddsweep_engine_layer(oddsweep_core core)

oddsweep_engine_layer(oddsweep_study study)
target_link_libraries(oddsweep_study PUBLIC oddsweep_core oddsweep_model_api
                      PRIVATE yaml-cpp PkgConfig::MUPARSER)

oddsweep_engine_layer(oddsweep_integrate integrate)
target_link_libraries(oddsweep_integrate PUBLIC oddsweep_study
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunmatrixsparse_shared SUNDIALS::sunlinsolklu_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared Boost::headers)

oddsweep_engine_layer(oddsweep_search search)
target_link_libraries(oddsweep_search PUBLIC oddsweep_integrate
                      PRIVATE NLopt::nlopt OpenMP::OpenMP_CXX)

# Periodic orbits (shooting, Floquet multipliers, branches). CVODES, whose forward sensitivities
# give the monodromy matrix, is also the integrate layer's CVODE: both libraries define the same
# CVode* symbols with different memory layouts, so one process links only CVODES, the superset.
oddsweep_engine_layer(oddsweep_orbit orbit)
target_link_libraries(oddsweep_orbit PUBLIC oddsweep_search
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixsparse_shared
          SUNDIALS::sunlinsolklu_shared OpenMP::OpenMP_CXX)

# The store names the search's results (the /threshold and /calibration groups) only in its
# sources: its header declares them, so what links the store does not see the search.
oddsweep_engine_layer(oddsweep_store store)
add_dependencies(oddsweep_store oddsweep_git_commit)
target_include_directories(oddsweep_store PRIVATE ${ODDSWEEP_GENERATED_DIR})
target_compile_definitions(oddsweep_store PRIVATE ODDSWEEP_VERSION="${PROJECT_VERSION}")
target_link_libraries(oddsweep_store PUBLIC oddsweep_study
  PRIVATE oddsweep_search oddsweep_orbit ${HDF5_HL_LIBRARY} PkgConfig::HDF5
          SUNDIALS::cvodes_shared)

oddsweep_engine_layer(oddsweep_run run)
if(ODDSWEEP_MPI)
  target_compile_definitions(oddsweep_run PRIVATE ODDSWEEP_WITH_MPI)
  target_link_libraries(oddsweep_run PRIVATE MPI::MPI_CXX)
endif()
target_link_libraries(oddsweep_run PUBLIC oddsweep_store oddsweep_search oddsweep_orbit
                      PRIVATE OpenMP::OpenMP_CXX)

add_library(oddsweep_engine INTERFACE)
target_link_libraries(oddsweep_engine INTERFACE oddsweep_run oddsweep_store oddsweep_orbit
                      oddsweep_search
                      oddsweep_integrate oddsweep_study oddsweep_core)

# ---- the models: see only the model API ---------------------------------------------------
# The include path holds the boundary: studies/ and engine/api/ are all a model can name.
# The check below gives the message a newcomer needs when they try anyway (and catches
# third-party headers, which no include path keeps out).
file(GLOB STUDY_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/studies/*.cpp)
file(GLOB STUDY_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/studies/*.hpp)
foreach(f IN LISTS STUDY_SOURCES STUDY_HEADERS)
  file(STRINGS ${f} bad REGEX "#include *[<\"](yaml-cpp|hdf5|H5|nlopt|omp|mpi|CLI|muParser|(\\.\\./)*engine/)")
  if(bad)
    message(FATAL_ERROR "${f}: a model may include only the model API (engine/api: "
                        "model.hpp, registry.hpp, error.hpp, declare.hpp), never YAML, HDF5, NLopt, "
                        "threads or MPI (found: ${bad})")
  endif()
endforeach()
add_library(oddsweep_studies STATIC ${STUDY_SOURCES})
target_include_directories(oddsweep_studies PUBLIC ${PROJECT_SOURCE_DIR}/studies)
target_compile_options(oddsweep_studies PRIVATE ${ODDSWEEP_WARNINGS})
target_link_libraries(oddsweep_studies PUBLIC Eigen3::Eigen oddsweep_model_api)

add_executable(oddsweep app/main.cpp app/cli.cpp)
add_dependencies(oddsweep oddsweep_git_commit)
target_include_directories(oddsweep PRIVATE ${PROJECT_SOURCE_DIR}/app ${ODDSWEEP_GENERATED_DIR})
target_compile_options(oddsweep PRIVATE ${ODDSWEEP_WARNINGS})
target_compile_definitions(oddsweep PRIVATE ODDSWEEP_VERSION="${PROJECT_VERSION}")
target_link_libraries(oddsweep PRIVATE oddsweep_engine oddsweep_studies CLI11::CLI11)

# ---- tests ---------------------------------------------------------------------------------
if(GTest_FOUND)
  enable_testing()
  include(GoogleTest)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/engine/test_*.cpp
       ${PROJECT_SOURCE_DIR}/tests/studies/test_*.cpp)
  foreach(src IN LISTS TEST_SOURCES)
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${ODDSWEEP_WARNINGS})
    target_compile_definitions(${name} PRIVATE
      ODDSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ODDSWEEP_BINARY="$<TARGET_FILE:oddsweep>")
    target_link_libraries(${name} PRIVATE oddsweep_engine oddsweep_studies GTest::gtest_main
                          OpenMP::OpenMP_CXX PkgConfig::HDF5)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
  # A real Slurm on localhost (skipped, exit 77, unless `scripts/setup --slurm` installed it).
  add_test(NAME slurm_array
           COMMAND ${PROJECT_SOURCE_DIR}/tests/cluster/slurm_array.sh $<TARGET_FILE:oddsweep>
                   ${PROJECT_SOURCE_DIR}/tests/data/studies/block_small.yaml)
  set_tests_properties(slurm_array PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 300)
else()
  message(STATUS "GoogleTest not found: the tests are not built (scripts/setup --test installs it)")
endif()

# ---- fuzzing (scripts/fuzz: clang, libFuzzer, ASan and UBSan; fuzz/README.md) -----------
option(ODDSWEEP_FUZZ "Build the libFuzzer harnesses of fuzz/ (needs clang)" OFF)
if(ODDSWEEP_FUZZ)
  add_subdirectory(fuzz)
endif()

# ---- benchmarks (scripts/bench; bench/README.md says what each one measures) --------------
option(ODDSWEEP_BENCH "Build the benchmark executables of bench/" ON)
if(ODDSWEEP_BENCH)
  add_library(oddsweep_bench STATIC bench/sweep_jobs.cpp)
  target_include_directories(oddsweep_bench PUBLIC ${PROJECT_SOURCE_DIR}/bench)
  target_compile_options(oddsweep_bench PRIVATE ${ODDSWEEP_WARNINGS})
  target_link_libraries(oddsweep_bench PUBLIC oddsweep_engine oddsweep_studies CLI11::CLI11
                        OpenMP::OpenMP_CXX)
  add_executable(bench_bare_sundials bench/bare_sundials.cpp)
  target_link_libraries(bench_bare_sundials PRIVATE oddsweep_bench SUNDIALS::arkode_shared
                        SUNDIALS::nvecserial_shared)
  add_executable(bench_odeint bench/odeint.cpp)
  target_link_libraries(bench_odeint PRIVATE oddsweep_bench Boost::headers)
  add_executable(bench_wall_impact bench/wall_impact.cpp)
  target_link_libraries(bench_wall_impact PRIVATE oddsweep_bench)
  foreach(target IN ITEMS bench_bare_sundials bench_odeint bench_wall_impact)
    target_compile_options(${target} PRIVATE ${ODDSWEEP_WARNINGS})
  endforeach()
endif()
