# rosbag_storage and sensor_msgs: ROS 1's message headers build as C++17
# only, so their calls live in a target of their own.
demoplan_library(ingest_bag
  SOURCES bag_file.cc bag_layout.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK demoplan::rosbag)
set_target_properties(demoplan_ingest_bag PROPERTIES CXX_STANDARD 17)

demoplan_library(ingest
  SOURCES ingest.cc manifest.cc inferred_manifest.cc input_file.cc csv_reader.cc hdf5_reader.cc bag_reader.cc
  PUBLIC_LINK demoplan::schemas
  PRIVATE_LINK demoplan::robot demoplan::ingest_bag yaml-cpp HDF5::C TBB::tbb)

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
