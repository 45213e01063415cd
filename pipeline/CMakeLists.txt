# Registration of each stage in the graph: register_<stage>.cc adapts the
# stage's typed Run to the driver's StageDef. Add a stage's file and library
# here once it builds.
set(DEMOPLAN_STAGE_REGISTRATIONS
  register_lift.cc
)
set(DEMOPLAN_STAGE_LIBRARIES
  demoplan::lift
)

demoplan_library(pipeline
  SOURCES stage_graph.cc default_graph.cc
          ${DEMOPLAN_STAGE_REGISTRATIONS}
  PUBLIC_LINK demoplan::schemas ${DEMOPLAN_STAGE_LIBRARIES} Threads::Threads
  PRIVATE_LINK spdlog::spdlog)
