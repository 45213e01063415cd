# libFuzzer targets for every reader of user input. They need clang: the
# readers are compiled again with coverage instrumentation and sanitizers,
# in a build of their own (the project configured with DEMOPLAN_FUZZ_ONLY
# and clang), and ctest runs each for a bounded time from its committed
# seed corpus (label `fuzz`).
include(${CMAKE_CURRENT_LIST_DIR}/targets.cmake)

if(DEMOPLAN_FUZZ_ONLY)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(${PROJECT_SOURCE_DIR}/common ${PROJECT_BINARY_DIR}/common)
  add_subdirectory(${PROJECT_SOURCE_DIR}/schemas ${PROJECT_BINARY_DIR}/schemas)
  add_subdirectory(${PROJECT_SOURCE_DIR}/robot ${PROJECT_BINARY_DIR}/robot)
  add_subdirectory(${PROJECT_SOURCE_DIR}/stages/ingest ${PROJECT_BINARY_DIR}/ingest)
  foreach(target ${DEMOPLAN_FUZZ_TARGETS})
    add_executable(fuzz_${target} fuzz_${target}.cc)
    target_link_libraries(fuzz_${target} PRIVATE demoplan::ingest demoplan::robot
                          demoplan::schemas HDF5::C)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
  return()
endif()

# The inputs that crash or hang libhdf5 itself, run through `demoplan run`
# in every build (no clang needed).
demoplan_test(fuzz hdf5_findings_test SOURCES hdf5_findings_test.cc)
if(DEMOPLAN_BUILD_TESTS)
  target_include_directories(fuzz_hdf5_findings_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(fuzz_hdf5_findings_test PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
  add_dependencies(fuzz_hdf5_findings_test demoplan)
endif()

find_program(DEMOPLAN_CLANGXX NAMES clang++-14 clang++)
find_program(DEMOPLAN_CLANG NAMES clang-14 clang)
if(NOT DEMOPLAN_CLANGXX OR NOT DEMOPLAN_CLANG)
  message(WARNING "clang not found: the fuzz targets are not built (scripts/packages.txt lists it)")
  return()
endif()

set(DEMOPLAN_FUZZ_SECONDS 30 CACHE STRING "How long ctest runs each fuzz target (s)")
set(DEMOPLAN_FUZZ_SEED 1 CACHE STRING
    "libFuzzer's -seed in the ctest runs: fixed, so a run is reproducible; 0 draws one")
set(fuzz_binary_dir ${CMAKE_CURRENT_BINARY_DIR}/clang)
set(fuzz_launcher "")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(fuzz_launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                    -DCMAKE_C_COMPILER_LAUNCHER=${CMAKE_C_COMPILER_LAUNCHER})
endif()
include(ExternalProject)
ExternalProject_Add(demoplan_fuzzers
  SOURCE_DIR ${PROJECT_SOURCE_DIR}
  BINARY_DIR ${fuzz_binary_dir}
  CMAKE_GENERATOR ${CMAKE_GENERATOR}
  CMAKE_ARGS -DDEMOPLAN_FUZZ_ONLY=ON -DCMAKE_BUILD_TYPE=Release
             -DCMAKE_CXX_COMPILER=${DEMOPLAN_CLANGXX} -DCMAKE_C_COMPILER=${DEMOPLAN_CLANG}
             ${fuzz_launcher}
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON
  USES_TERMINAL_BUILD ON)

foreach(target ${DEMOPLAN_FUZZ_TARGETS})
  add_test(NAME fuzz/${target}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh
                   ${fuzz_binary_dir}/tests/fuzz/fuzz_${target}
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} ${DEMOPLAN_FUZZ_SECONDS}
                   ${DEMOPLAN_FUZZ_SEED})
  set_tests_properties(fuzz/${target} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
