demoplan_library(neighbours
  SOURCES neighbours.cc st_search.cc window_tree.cc
  PUBLIC_LINK demoplan::schemas Eigen3::Eigen
  PRIVATE_LINK nanoflann::nanoflann TBB::tbb)

demoplan_test(neighbours neighbours_test SOURCES neighbours_test.cc LINK demoplan::neighbours)
demoplan_test(neighbours window_tree_test SOURCES window_tree_test.cc LINK demoplan::neighbours)
