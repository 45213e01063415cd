# Benchmarks: built with the project, run by hand; each prints its figures
# and the ratio against its target or peer.
add_executable(neighbours_bench neighbours_bench.cc)
target_link_libraries(neighbours_bench PRIVATE demoplan::neighbours)

add_executable(plan_bench plan_bench.cc)
target_link_libraries(plan_bench PRIVATE demoplan::pipeline demoplan::plan)
target_compile_definitions(plan_bench PRIVATE DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(embed_bench embed_bench.cc)
target_link_libraries(embed_bench PRIVATE demoplan::embed demoplan::neighbours)
target_compile_definitions(embed_bench PRIVATE DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(rerun_bench rerun_bench.cc)
target_compile_definitions(rerun_bench PRIVATE DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(rerun_bench demoplan)

if(NOT TARGET demoplan_skill_sweep)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/sweep ${CMAKE_BINARY_DIR}/tests/sweep)
endif()
add_executable(assess_sweep assess_sweep.cc)
target_link_libraries(assess_sweep PRIVATE demoplan_skill_sweep)
add_executable(pipeline_bench pipeline_bench.cc)
target_link_libraries(pipeline_bench PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(pipeline_bench PRIVATE DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(pipeline_bench demoplan)
