# Registration of each stage in the graph: register_<stage>.cc adapts the
# stage's typed Run to the driver's StageDef. Add a stage's file and library
# here once it builds.
set(DEMOPLAN_STAGE_REGISTRATIONS
  register_ingest.cc
  register_denoise.cc
  register_neighbours.cc
  register_embed.cc
  register_residual.cc
  register_lift.cc
  register_safeset.cc
  register_regions.cc
  register_plan.cc
  register_assess.cc
  register_report.cc
)
set(DEMOPLAN_STAGE_LIBRARIES
  demoplan::ingest
  demoplan::denoise
  demoplan::neighbours
  demoplan::embed
  demoplan::residual
  demoplan::lift
  demoplan::safeset
  demoplan::regions
  demoplan::plan
  demoplan::assess
  demoplan::reports
)

demoplan_library(pipeline
  SOURCES stage_graph.cc store.cc lock.cc driver.cc default_graph.cc run_compare.cc run_facts.cc
          ${DEMOPLAN_STAGE_REGISTRATIONS}
  PUBLIC_LINK demoplan::schemas ${DEMOPLAN_STAGE_LIBRARIES} Threads::Threads
  PRIVATE_LINK yaml-cpp)

# The command line: a table of commands (cli.cc), one file per command.
demoplan_library(cli
  SOURCES cli.cc cli_run.cc cli_info.cc cli_stage.cc cli_plan.cc cli_simulate.cc cli_assess.cc
          cli_compare.cc cli_export.cc cli_init.cc
  PUBLIC_LINK demoplan::pipeline demoplan::datasets CLI11::CLI11)
target_compile_definitions(demoplan_cli PRIVATE DEMOPLAN_VERSION="${PROJECT_VERSION}"
  DEMOPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(demoplan main.cc)
target_link_libraries(demoplan PRIVATE demoplan::cli)
set_target_properties(demoplan PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)


demoplan_test(pipeline driver_test SOURCES driver_test.cc LINK demoplan::pipeline)
demoplan_test(pipeline run_compare_test SOURCES run_compare_test.cc LINK demoplan::pipeline)
demoplan_test(pipeline run_facts_test SOURCES run_facts_test.cc LINK demoplan::pipeline)

demoplan_test(pipeline cli_plan_test SOURCES cli_plan_test.cc LINK demoplan::pipeline demoplan::plan)
target_compile_definitions(pipeline_cli_plan_test PRIVATE DEMOPLAN_BINARY="$<TARGET_FILE:demoplan>")
add_dependencies(pipeline_cli_plan_test demoplan)
