cmake_minimum_required(VERSION 3.20)
project(demoplan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(DEMOPLAN_BUILD_TESTS "Build the test suite" ON)
option(DEMOPLAN_BUILD_BENCHMARKS "Build the benchmarks in bench/" ON)

option(DEMOPLAN_FUZZ_ONLY "Build only the fuzz targets (tests/fuzz), with clang" OFF)

# Every external dependency is found here, once.
include(DemoplanDependencies)

if(DEMOPLAN_FUZZ_ONLY)
  set(DEMOPLAN_BUILD_TESTS OFF)
  include(DemoplanHelpers)
  add_subdirectory(tests/fuzz)
  return()
endif()

if(DEMOPLAN_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()
include(DemoplanHelpers)

# The shared core (errors, reporter, parameters, hashing, formatting, time,
# files), the artifact types on it, the robot model the stages share, the
# stages, the report, and the worlds and fixtures the tests draw from.
add_subdirectory(common)
add_subdirectory(schemas)
add_subdirectory(robot)
add_subdirectory(stages)
add_subdirectory(reports)
if(DEMOPLAN_BUILD_TESTS)
  add_subdirectory(testing)
endif()
add_subdirectory(datasets)
add_subdirectory(pipeline)
if(DEMOPLAN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(DEMOPLAN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
