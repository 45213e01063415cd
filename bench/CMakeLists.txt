# Filled in as the module arrives.
add_executable(neighbours_bench neighbours_bench.cc)
target_link_libraries(neighbours_bench PRIVATE demoplan::neighbours)
