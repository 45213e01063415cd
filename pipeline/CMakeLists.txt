# Every stage of stages/CMakeLists.txt's DEMOPLAN_STAGES: the register_<folder>.cc
# in its folder adapts the stage's typed Run to the driver's StageDef (it is
# compiled here, into the pipeline: the stage's own library never sees the
# driver), demoplan::<folder> is its library, and stage_list.h (generated)
# lists <Folder>[<Variant>]Stage() for stages.h and default_graph.cc.
if(NOT TARGET demoplan::report)
  add_library(demoplan::report ALIAS demoplan_reports)
endif()
set(DEMOPLAN_STAGE_REGISTRATIONS)
set(DEMOPLAN_STAGE_LIBRARIES)
foreach(folder IN LISTS DEMOPLAN_STAGE_FOLDERS)
  if(folder STREQUAL "report")
    list(APPEND DEMOPLAN_STAGE_REGISTRATIONS ${PROJECT_SOURCE_DIR}/reports/register_report.cc)
  else()
    list(APPEND DEMOPLAN_STAGE_REGISTRATIONS ${PROJECT_SOURCE_DIR}/stages/${folder}/register_${folder}.cc)
  endif()
  list(APPEND DEMOPLAN_STAGE_LIBRARIES demoplan::${folder})
endforeach()
set(stage_list "// Generated from DEMOPLAN_STAGES in stages/CMakeLists.txt.\n")
foreach(stage IN LISTS DEMOPLAN_STAGES)
  # neighbours.isomap -> NeighboursIsomapStage
  string(REPLACE "." ";" parts ${stage})
  set(function "")
  foreach(part IN LISTS parts)
    string(SUBSTRING ${part} 0 1 first)
    string(SUBSTRING ${part} 1 -1 rest)
    string(TOUPPER ${first} first)
    string(APPEND function ${first}${rest})
  endforeach()
  string(APPEND stage_list "DEMOPLAN_STAGE(${function}Stage)\n")
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/pipeline/stage_list.h
     CONTENT "${stage_list}")

demoplan_library(pipeline
  SOURCES stage_graph.cc store.cc lock.cc driver.cc default_graph.cc run_compare.cc run_facts.cc
          ${DEMOPLAN_STAGE_REGISTRATIONS}
  PUBLIC_LINK demoplan::schemas ${DEMOPLAN_STAGE_LIBRARIES} Threads::Threads
  PRIVATE_LINK yaml-cpp TBB::tbb)
target_include_directories(demoplan_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The command line: a table of commands (cli.cc), one file per command.
demoplan_library(cli
  SOURCES cli.cc cli_run.cc cli_info.cc cli_stage.cc cli_plan.cc cli_simulate.cc cli_assess.cc
          cli_compare.cc cli_export.cc cli_init.cc log.cc huge_pages.cc
  PUBLIC_LINK demoplan::pipeline demoplan::datasets CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(demoplan_cli PRIVATE DEMOPLAN_VERSION="${PROJECT_VERSION}"
  DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(demoplan main.cc)
target_link_libraries(demoplan PRIVATE demoplan::cli)
set_target_properties(demoplan PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)


demoplan_test(pipeline driver_test SOURCES driver_test.cc LINK demoplan::pipeline)
demoplan_test(pipeline run_compare_test SOURCES run_compare_test.cc LINK demoplan::pipeline)
demoplan_test(pipeline run_facts_test SOURCES run_facts_test.cc LINK demoplan::pipeline)
demoplan_test(pipeline huge_pages_test SOURCES huge_pages_test.cc LINK demoplan::cli)

demoplan_test(pipeline cli_plan_test SOURCES cli_plan_test.cc LINK demoplan::pipeline demoplan::plan)
target_compile_definitions(pipeline_cli_plan_test PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(pipeline_cli_plan_test demoplan)
