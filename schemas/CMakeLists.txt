demoplan_library(schemas
  SOURCES archive.cc artifact.cc schema.cc trajectories.cc graph.cc embedding.cc liftmap.cc plans.cc residual.cc safeset.cc regions.cc
          assessment.cc report.cc
  PUBLIC_LINK demoplan::common Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_LINK HDF5::C)
target_compile_definitions(demoplan_schemas PRIVATE DEMOPLAN_VERSION="${PROJECT_VERSION}")

demoplan_test(schemas artifact_test SOURCES artifact_test.cc LINK demoplan::schemas HDF5::C)
demoplan_test(schemas archive_test SOURCES archive_test.cc LINK demoplan::schemas)
demoplan_test(schemas schema_defs_test SOURCES schema_defs_test.cc LINK demoplan::schemas)
