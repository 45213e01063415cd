# The core every other folder builds on: errors and exit codes, the
# progress reporter and interruption, the parameter table, hashing, numbers
# and timestamps for people, file and YAML reading, and the one HDF5 file
# wrapper (with the lock Debian's serial libhdf5 needs).
demoplan_library(common
  SOURCES file_io.cc hash.cc hdf5_file.cc interrupt.cc params.cc yaml_strict.cc
  PUBLIC_LINK nlohmann_json::nlohmann_json yaml-cpp fmt::fmt HDF5::C
  PRIVATE_LINK OpenSSL::Crypto)

demoplan_test(common params_test SOURCES params_test.cc LINK demoplan::common)
demoplan_test(common format_test SOURCES format_test.cc LINK demoplan::common)
demoplan_test(common file_io_test SOURCES file_io_test.cc LINK demoplan::common)
