demoplan_library(lift
  SOURCES lift.cc
  PUBLIC_LINK demoplan::schemas Eigen3::Eigen
  PRIVATE_LINK CGAL::CGAL nanoflann::nanoflann)

demoplan_test(lift lift_test SOURCES lift_test.cc LINK demoplan::lift)
