demoplan_library(safeset
  SOURCES safeset.cc robot_safe_area.cc
  PUBLIC_LINK demoplan::schemas demoplan::lift demoplan::robot Eigen3::Eigen
  PRIVATE_LINK fcl octomap::octomap opencv_core opencv_imgproc TBB::tbb)

demoplan_test(safeset safeset_test SOURCES safeset_test.cc LINK demoplan::safeset fcl)
