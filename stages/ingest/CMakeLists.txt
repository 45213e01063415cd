demoplan_library(ingest
  SOURCES ingest.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK demoplan::robot yaml-cpp HDF5::C)

demoplan_test(ingest ingest_test SOURCES ingest_test.cc
  LINK demoplan::ingest demoplan::schemas HDF5::C)
