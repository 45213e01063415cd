# The skill assessment over simulated datasets whose groups differ in one
# trait: the library both the sweep test and bench/assess_sweep run.
add_library(demoplan_skill_sweep STATIC skill_sweep.cc)
target_include_directories(demoplan_skill_sweep PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(demoplan_skill_sweep PUBLIC demoplan::assess demoplan::ingest demoplan::denoise
  demoplan::datasets)

if(DEMOPLAN_BUILD_TESTS)
  demoplan_test(sweep skill_sweep_test SOURCES skill_sweep_test.cc LINK demoplan_skill_sweep)
endif()
