# demoplan_library(NAME SOURCES ... [PUBLIC_LINK ...] [PRIVATE_LINK ...])
# builds demoplan_<NAME> with the alias demoplan::<NAME>.
function(demoplan_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  add_library(demoplan_${name} ${ARG_SOURCES})
  add_library(demoplan::${name} ALIAS demoplan_${name})
  target_include_directories(demoplan_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_compile_options(demoplan_${name} PRIVATE -Wall -Wextra)
  target_link_libraries(demoplan_${name} PUBLIC ${ARG_PUBLIC_LINK}
                                         PRIVATE ${ARG_PRIVATE_LINK})
endfunction()

# demoplan_test(MODULE NAME SOURCES ... [LINK ...]) builds one GoogleTest
# binary and registers its tests with ctest as MODULE/Suite.Test.
function(demoplan_test module name)
  if(NOT DEMOPLAN_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_link_libraries(${target} PRIVATE ${ARG_LINK} GTest::gmock GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DEMOPLAN_PYTHON3="${DEMOPLAN_PYTHON3}")
  gtest_discover_tests(${target} TEST_PREFIX "${module}/"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()
