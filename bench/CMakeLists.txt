# Filled in as the module arrives.
add_executable(neighbours_bench neighbours_bench.cc)
target_link_libraries(neighbours_bench PRIVATE demoplan::neighbours)

add_executable(embed_bench embed_bench.cc)
target_link_libraries(embed_bench PRIVATE demoplan::embed demoplan::neighbours)
target_compile_definitions(embed_bench PRIVATE DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
