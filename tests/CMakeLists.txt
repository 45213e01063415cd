# End-to-end, command-line and oracle tests.
foreach(name cli_test e2e_test runs_test rerun_test assess_cli_test cli_dataset_test
    log_levels_test)
  demoplan_test(tests ${name} SOURCES ${name}.cc LINK nlohmann_json::nlohmann_json)
  target_include_directories(tests_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(tests_${name} PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
  add_dependencies(tests_${name} demoplan)
endforeach()

# Snakemake (scripts/packages.txt) runs an exported sweep.
demoplan_test(tests snakemake_test SOURCES snakemake_test.cc
  LINK demoplan::schemas nlohmann_json::nlohmann_json)
target_include_directories(tests_snakemake_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(tests_snakemake_test PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(tests_snakemake_test demoplan)

demoplan_test(tests planar_regions_test SOURCES planar_regions_test.cc
  LINK demoplan::regions nlohmann_json::nlohmann_json)
target_include_directories(tests_planar_regions_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(tests_planar_regions_test PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(tests_planar_regions_test demoplan)

# The planning half's acceptance: one ctest entry per dataset, since the
# checks of a dataset share one pipeline run (gtest_discover_tests would run
# it once per check).
if(DEMOPLAN_BUILD_TESTS)
  foreach(variant plan_acceptance_test plan_acceptance_wam1000)
    add_executable(tests_${variant} plan_acceptance_test.cc)
    target_compile_options(tests_${variant} PRIVATE -Wall -Wextra)
    target_link_libraries(tests_${variant} PRIVATE demoplan::plan demoplan::pipeline
      nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
    target_include_directories(tests_${variant} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(tests_${variant} PRIVATE
      DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
    add_dependencies(tests_${variant} demoplan)
  endforeach()
  foreach(case wam_touch3 planar_slot planar_slot_obstacle planar_slot_ball wam_wide_starts wam100
               strokes_s strokes_c strokes_l strokes_angle strokes_spoon strokes_sine)
    add_test(NAME tests/PlanAcceptance.${case} COMMAND tests_plan_acceptance_test
      --gtest_filter=Datasets/PlanAcceptance.*/${case} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    # A case name that matches no test must not pass.
    set_tests_properties(tests/PlanAcceptance.${case} PROPERTIES FAIL_REGULAR_EXPRESSION "Running 0 tests")
  endforeach()
  # The full 1,000-session WAM set: about ten minutes on two cores, label `long`,
  # left out of scripts/test.sh (run it with `ctest -L long`).
  target_compile_definitions(tests_plan_acceptance_wam1000 PRIVATE DEMOPLAN_ACCEPTANCE_WAM1000)
  add_test(NAME tests/PlanAcceptance.wam1000 COMMAND tests_plan_acceptance_wam1000
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(tests/PlanAcceptance.wam1000 PROPERTIES LABELS long TIMEOUT 3600)
endif()

add_subdirectory(oracle)
add_subdirectory(reliability)
add_subdirectory(fuzz)
add_subdirectory(sweep)
