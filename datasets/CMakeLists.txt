# The demonstration simulator and the embedded datasets it writes.
demoplan_library(datasets
  SOURCES simulator.cc sim_common.cc skill_traits.cc bimanual.cc strokes.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK demoplan::robot)
target_compile_definitions(demoplan_datasets PRIVATE
  DEMOPLAN_DATASETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

demoplan_test(datasets simulator_test SOURCES simulator_test.cc LINK demoplan::datasets)
demoplan_test(datasets skill_traits_test SOURCES skill_traits_test.cc LINK demoplan::datasets)
