set(DEMOPLAN_SCHEMA_DEFS
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/trajectories.v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/graph.v2.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/embedding.v2.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/residual.v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/liftmap.v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/plans.v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/safeset.v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/regions.v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/assessment.v2.json
  ${CMAKE_CURRENT_SOURCE_DIR}/defs/report.v1.json
)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/schemas_embedded.cc)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DDEFS_DIR=${CMAKE_CURRENT_SOURCE_DIR}/defs -DOUTPUT=${embedded}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_schemas.cmake
  DEPENDS ${DEMOPLAN_SCHEMA_DEFS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_schemas.cmake
  COMMENT "Embedding artifact schemas")

demoplan_library(schemas
  SOURCES artifact.cc file_io.cc hash.cc hdf5_file.cc interrupt.cc params.cc yaml_strict.cc schema.cc trajectories.cc graph.cc embedding.cc liftmap.cc plans.cc residual.cc safeset.cc regions.cc
          assessment.cc report.cc
          ${embedded}
  PUBLIC_LINK Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp fmt::fmt
  PRIVATE_LINK HDF5::C OpenSSL::Crypto)
target_compile_definitions(demoplan_schemas PRIVATE DEMOPLAN_VERSION="${PROJECT_VERSION}")

demoplan_test(schemas artifact_test SOURCES artifact_test.cc LINK demoplan::schemas HDF5::C)
demoplan_test(schemas params_test SOURCES params_test.cc LINK demoplan::schemas)
demoplan_test(schemas format_test SOURCES format_test.cc LINK demoplan::schemas)
