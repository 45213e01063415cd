# End-to-end, command-line and oracle tests.
foreach(name cli_test e2e_test runs_test assess_cli_test cli_dataset_test)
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

demoplan_test(tests plan_acceptance_test SOURCES plan_acceptance_test.cc
  LINK demoplan::plan demoplan::pipeline nlohmann_json::nlohmann_json)
target_include_directories(tests_plan_acceptance_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(tests_plan_acceptance_test PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(tests_plan_acceptance_test demoplan)

add_subdirectory(oracle)
add_subdirectory(reliability)
add_subdirectory(fuzz)
add_subdirectory(sweep)
