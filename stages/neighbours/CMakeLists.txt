demoplan_library(neighbours
  SOURCES neighbours.cc
  PUBLIC_LINK demoplan::schemas Eigen3::Eigen
  PRIVATE_LINK nanoflann::nanoflann TBB::tbb)

demoplan_test(neighbours neighbours_test SOURCES neighbours_test.cc LINK demoplan::neighbours)
