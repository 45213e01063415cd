# rosbag_storage and sensor_msgs: ROS 1's message headers build as C++17
# only, so their calls live in a target of their own.
demoplan_library(ingest_bag
  SOURCES bag_file.cc bag_layout.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK demoplan::rosbag)
set_target_properties(demoplan_ingest_bag PROPERTIES CXX_STANDARD 17)

# Session HDF5 files are read by libhdf5 in a child process,
# demoplan-read-hdf5 (hdf5_isolation.h), built next to `demoplan`; the
# stream between the two is both sides' code.
demoplan_library(ingest_hdf5_stream
  SOURCES hdf5_stream.cc
  PUBLIC_LINK demoplan::schemas)
demoplan_library(ingest_hdf5
  SOURCES hdf5_reader.cc
  PUBLIC_LINK demoplan::ingest_hdf5_stream demoplan::schemas
  PRIVATE_LINK HDF5::C)
add_executable(demoplan-read-hdf5 read_hdf5/main.cc)
target_compile_options(demoplan-read-hdf5 PRIVATE -Wall -Wextra)
target_link_libraries(demoplan-read-hdf5 PRIVATE demoplan::ingest_hdf5 demoplan::schemas HDF5::C)
set_target_properties(demoplan-read-hdf5 PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

demoplan_library(ingest
  SOURCES ingest.cc manifest.cc inferred_manifest.cc input_file.cc csv_reader.cc hdf5_spawn.cc
          bag_reader.cc
  PUBLIC_LINK demoplan::schemas demoplan::ingest_hdf5_stream
  PRIVATE_LINK demoplan::robot demoplan::ingest_bag yaml-cpp TBB::tbb)
# The reader in the build tree, for programs run from there (tests); an
# installed demoplan finds it next to itself. Whatever links ingest needs it.
target_compile_definitions(demoplan_ingest PRIVATE
  DEMOPLAN_READ_HDF5_BUILT="$<TARGET_FILE:demoplan-read-hdf5>")
add_dependencies(demoplan_ingest demoplan-read-hdf5)

demoplan_test(ingest ingest_test SOURCES ingest_test.cc
  LINK demoplan::ingest demoplan::schemas HDF5::C)
demoplan_test(ingest csv_reader_test SOURCES csv_reader_test.cc
  LINK demoplan::ingest demoplan::schemas)
demoplan_test(ingest bag_reader_test SOURCES bag_reader_test.cc
  LINK demoplan::ingest demoplan::schemas)
demoplan_test(ingest hdf5_reader_test SOURCES hdf5_reader_test.cc
  LINK demoplan::ingest demoplan::schemas)
demoplan_test(ingest inferred_manifest_test SOURCES inferred_manifest_test.cc
  LINK demoplan::ingest demoplan::schemas)
demoplan_test(ingest hdf5_isolation_test SOURCES hdf5_isolation_test.cc
  LINK demoplan::ingest demoplan::ingest_hdf5 demoplan::schemas)
